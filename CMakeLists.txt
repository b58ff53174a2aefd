cmake_minimum_required(VERSION 3.22)
project(ngf VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
option(NGF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(NOT CMAKE_BUILD_TYPE)
  if(NGF_SANITIZE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo)  # line numbers in sanitizer reports
  else()
    set(CMAKE_BUILD_TYPE Release)
  endif()
endif()

# Every ASan/UBSan finding is fatal (no "recover and go on"); float-cast-overflow (a double out of
# an integer's range, NaN included, converted to it) is UB that -fsanitize=undefined leaves out.
# The CI stage is scripts/test_sanitized.sh.
if(NGF_SANITIZE)
  set(NGF_SANITIZERS -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all)
  add_compile_options(${NGF_SANITIZERS} -fno-omit-frame-pointer)
  add_link_options(${NGF_SANITIZERS})
endif()

# A missing dependency names the Debian package that provides it.
macro(ngf_require pkg)
  find_package(${ARGN})
  if(NOT ${ARGV1}_FOUND)
    message(FATAL_ERROR "ngf: ${ARGV1} not found: install the Debian package '${pkg}' (or run scripts/setup.sh)")
  endif()
endmacro()

ngf_require(libsundials-dev SUNDIALS 6.4 CONFIG COMPONENTS ida kinsol nvecserial sunmatrixband
            sunlinsolband sunmatrixsparse sunlinsolklu)
ngf_require(libhdf5-dev HDF5 COMPONENTS C)
ngf_require(libfmt-dev fmt CONFIG)
ngf_require(libtomlplusplus-dev tomlplusplus CONFIG)
ngf_require(libcli11-dev CLI11 CONFIG)
ngf_require(nlohmann-json3-dev nlohmann_json CONFIG)
ngf_require(libeigen3-dev Eigen3 CONFIG)

configure_file(include/ngf/version.hpp.in ${CMAKE_BINARY_DIR}/generated/ngf/version.hpp @ONLY)

add_library(ngf_core STATIC
  src/physics/rheology.cpp
  src/mesh/grid.cpp
  src/discretization/face_grid.cpp
  src/discretization/interpolation.cpp
  src/discretization/remap.cpp
  src/model/antiplane_model.cpp
  src/model/linear_stability.cpp
  src/solvers/sundials_common.cpp
  src/solvers/ida_driver.cpp
  src/solvers/kinsol_driver.cpp
  src/config/config.cpp
  src/config/schema.cpp
  src/config/validate.cpp
  src/io/hdf5_writer.cpp
  src/io/summary.cpp
  src/io/xdmf.cpp
  src/io/result_dir.cpp
  src/io/state_reader.cpp
  src/scenes/scene.cpp
  src/scenes/column_scene.cpp
  src/scenes/planar_shear.cpp
  src/scenes/annular.cpp
  src/scenes/chute.cpp
  src/scenes/split_bottom.cpp
  src/scenes/local_limit.cpp
  src/scenes/band_fit.cpp
  src/sim/simulation.cpp
  src/sim/observers.cpp
  src/sim/protocol.cpp
  src/sim/result_files.cpp
  src/studies/check.cpp
  src/studies/series.cpp
  src/studies/onset.cpp
  src/studies/bench.cpp
  src/studies/work_precision.cpp
)
target_include_directories(ngf_core PUBLIC include ${CMAKE_BINARY_DIR}/generated)
target_include_directories(ngf_core SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(ngf_core
  PUBLIC fmt::fmt nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE SUNDIALS::ida SUNDIALS::kinsol SUNDIALS::nvecserial SUNDIALS::sunmatrixband
          SUNDIALS::sunlinsolband SUNDIALS::sunmatrixsparse SUNDIALS::sunlinsolklu
          tomlplusplus::tomlplusplus ${HDF5_C_LIBRARIES})
target_compile_options(ngf_core PRIVATE -Wall -Wextra)

add_executable(ngf src/app/main.cpp)
target_link_libraries(ngf PRIVATE ngf_core CLI11::CLI11)
target_compile_definitions(ngf PRIVATE NGF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(ngf PRIVATE -Wall -Wextra)

enable_testing()
add_subdirectory(tests)
