// Private to src/io: what the HDF5 writer and the state reader share of the HDF5 C API: RAII
// handles, the silencing of HDF5's own error printing, and the message of the call that failed.
#pragma once
#include <hdf5.h>

#include <string>
#include <utility>

namespace ngf::io_detail {

// Owns one hid_t and releases it with Close. close() releases it and says whether that worked
// (a write checks it); the destructor releases it silently (the exception path, a read).
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // true when there was nothing to close or the close succeeded
  bool close() { return !valid() || Close(std::exchange(id_, H5I_INVALID_HID)) >= 0; }

 private:
  void reset() {
    if (valid()) Close(std::exchange(id_, H5I_INVALID_HID));
  }
  hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Space = Handle<H5Sclose>;
using Dataset = Handle<H5Dclose>;
using Attribute = Handle<H5Aclose>;
using Datatype = Handle<H5Tclose>;
using PropList = Handle<H5Pclose>;

// Turns off HDF5's automatic printing of error stacks for its lifetime (errors are reported by
// exceptions instead) and restores the previous handler afterwards.
class SilenceHdf5Errors {
 public:
  SilenceHdf5Errors() {
    saved_ = H5Eget_auto2(H5E_DEFAULT, &func_, &data_) >= 0;
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  SilenceHdf5Errors(const SilenceHdf5Errors&) = delete;
  SilenceHdf5Errors& operator=(const SilenceHdf5Errors&) = delete;
  ~SilenceHdf5Errors() {
    if (saved_) H5Eset_auto2(H5E_DEFAULT, func_, data_);
  }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
  bool saved_ = false;
};

// The most specific message on HDF5's error stack (set by the call that just failed), as
// " (message)", or "" if there is none.
inline std::string hdf5_detail() {
  std::string desc;
  auto innermost = [](unsigned n, const H5E_error2_t* err, void* client) -> herr_t {
    if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(client) = err->desc;
    return 0;
  };
  if (H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &desc) < 0 || desc.empty()) return {};
  return " (" + desc + ")";
}

}  // namespace ngf::io_detail
