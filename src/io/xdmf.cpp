// XDMF 3 text for a 2D result: a 2DRectMesh of the cell faces with cell-centred HDF5 attributes,
// plus an optional temporal collection that selects time slices of (nt, ny, nx) series datasets.
#include "ngf/io/xdmf.hpp"

#include <fmt/core.h>

#include <cmath>
#include <cstddef>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "ngf/io/hdf5_writer.hpp"

namespace ngf {

namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("xdmf: " + what); }

// Escapes text for use in XML character data and attribute values.
std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

void check_faces(const std::vector<double>& f, const char* name) {
  if (f.size() < 2) bad(fmt::format("{} needs at least 2 entries (got {})", name, f.size()));
  for (std::size_t i = 0; i < f.size(); ++i)
    if (!std::isfinite(f[i])) bad(fmt::format("{}[{}] is not finite ({})", name, i, f[i]));
  for (std::size_t i = 1; i < f.size(); ++i)
    if (!(f[i] > f[i - 1]))
      bad(fmt::format("{} must be strictly increasing ({}[{}] = {:.17g} after {}[{}] = {:.17g})", name,
                      name, i, f[i], name, i - 1, f[i - 1]));
}

void check_paths(const std::vector<std::string>& paths, const char* name) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const std::string& p = paths[i];
    if (p.empty() || p.back() == '/') bad(fmt::format("{}[{}] ('{}') is not a dataset path", name, i, p));
    for (char c : p)
      if (static_cast<unsigned char>(c) < 0x20) bad(fmt::format("{}[{}] contains a control character", name, i));
    if (!seen.insert(p).second) bad(fmt::format("{} lists '{}' more than once", name, p));
  }
}

void validate(const XdmfGrid2D& g) {
  if (g.h5_file.empty()) bad("h5_file is empty (the HDF5 file name, relative to the XDMF file)");
  for (char c : g.h5_file)
    if (static_cast<unsigned char>(c) < 0x20) bad("h5_file contains a control character");
  check_faces(g.x_faces, "x_faces");
  check_faces(g.y_faces, "y_faces");
  check_paths(g.cell_fields, "cell_fields");
  check_paths(g.series_fields, "series_fields");
  if (!g.series_fields.empty() && g.times.empty()) bad("series_fields given without times");
  if (g.series_fields.empty() && !g.times.empty()) bad("times given without series_fields");
  for (std::size_t i = 0; i < g.times.size(); ++i)
    if (!std::isfinite(g.times[i])) bad(fmt::format("times[{}] is not finite ({})", i, g.times[i]));
}

// Attribute names: the last path component; where two paths of one list share it, the whole
// path with '/' replaced by '_' (so "/fields/w" and "/local/w" stay distinguishable).
std::vector<std::string> attribute_names(const std::vector<std::string>& paths) {
  auto last = [](const std::string& p) {
    const auto k = p.find_last_of('/');
    return k == std::string::npos ? p : p.substr(k + 1);
  };
  std::vector<std::string> names;
  for (const auto& p : paths) {
    std::size_t same = 0;
    for (const auto& q : paths) same += last(q) == last(p) ? 1 : 0;
    if (same == 1) {
      names.push_back(last(p));
    } else {
      std::string n = p.front() == '/' ? p.substr(1) : p;
      for (char& c : n)
        if (c == '/') c = '_';
      names.push_back(n);
    }
  }
  return names;
}

std::string number_list(const std::vector<double>& v, const std::string& indent) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i % 6 == 0) out += (i == 0 ? "" : "\n") + indent;
    else out += ' ';
    out += fmt::format("{:.17g}", v[i]);
  }
  return out;
}

// Topology and geometry of one uniform grid, indented by `ind`.
std::string mesh_xml(const XdmfGrid2D& g, const std::string& ind) {
  const std::size_t nxf = g.x_faces.size(), nyf = g.y_faces.size();
  std::string out;
  out += fmt::format("{}<Topology TopologyType=\"2DRectMesh\" Dimensions=\"{} {}\"/>\n", ind, nyf, nxf);
  out += fmt::format("{}<Geometry GeometryType=\"VXVY\">\n", ind);
  out += fmt::format("{}  <DataItem Name=\"{}\" Format=\"XML\" NumberType=\"Float\" Precision=\"8\" Dimensions=\"{}\">\n",
                     ind, xml_escape(g.x_name), nxf);
  out += number_list(g.x_faces, ind + "    ") + "\n";
  out += fmt::format("{}  </DataItem>\n", ind);
  out += fmt::format("{}  <DataItem Name=\"{}\" Format=\"XML\" NumberType=\"Float\" Precision=\"8\" Dimensions=\"{}\">\n",
                     ind, xml_escape(g.y_name), nyf);
  out += number_list(g.y_faces, ind + "    ") + "\n";
  out += fmt::format("{}  </DataItem>\n", ind);
  out += fmt::format("{}</Geometry>\n", ind);
  return out;
}

}  // namespace

std::string xdmf_text(const XdmfGrid2D& g) {
  validate(g);
  const std::size_t nx = g.x_faces.size() - 1, ny = g.y_faces.size() - 1, nt = g.times.size();
  const std::string file = xml_escape(g.h5_file);

  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<Xdmf Version=\"3.0\">\n";
  out += "  <Domain>\n";

  // Steady (final) fields.
  out += "    <Grid Name=\"fields\" GridType=\"Uniform\">\n";
  out += mesh_xml(g, "      ");
  const auto cell_names = attribute_names(g.cell_fields);
  for (std::size_t i = 0; i < g.cell_fields.size(); ++i) {
    out += fmt::format("      <Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Cell\">\n",
                       xml_escape(cell_names[i]));
    out += fmt::format("        <DataItem Format=\"HDF\" NumberType=\"Float\" Precision=\"8\" Dimensions=\"{} {}\">"
                       "{}:{}</DataItem>\n",
                       ny, nx, file, xml_escape(g.cell_fields[i]));
    out += "      </Attribute>\n";
  }
  out += "    </Grid>\n";

  // Transient snapshots: time slice k of each (nt, ny, nx) dataset.
  if (nt > 0) {
    const auto series_names = attribute_names(g.series_fields);
    out += "    <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < nt; ++k) {
      out += fmt::format("      <Grid Name=\"series_{}\" GridType=\"Uniform\">\n", k);
      out += fmt::format("        <Time Value=\"{:.17g}\"/>\n", g.times[k]);
      out += mesh_xml(g, "        ");
      for (std::size_t i = 0; i < g.series_fields.size(); ++i) {
        out += fmt::format("        <Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Cell\">\n",
                           xml_escape(series_names[i]));
        out += fmt::format("          <DataItem ItemType=\"HyperSlab\" Dimensions=\"1 {} {}\" Type=\"HyperSlab\">\n",
                           ny, nx);
        out += fmt::format("            <DataItem Dimensions=\"3 3\" Format=\"XML\">{} 0 0 1 1 1 1 {} {}</DataItem>\n",
                           k, ny, nx);
        out += fmt::format("            <DataItem Format=\"HDF\" NumberType=\"Float\" Precision=\"8\" "
                           "Dimensions=\"{} {} {}\">{}:{}</DataItem>\n",
                           nt, ny, nx, file, xml_escape(g.series_fields[i]));
        out += "          </DataItem>\n";
        out += "        </Attribute>\n";
      }
      out += "      </Grid>\n";
    }
    out += "    </Grid>\n";
  }

  out += "  </Domain>\n";
  out += "</Xdmf>\n";
  return out;
}

void write_xdmf(const std::string& path, const XdmfGrid2D& grid) {
  const std::string text = xdmf_text(grid);  // validates before anything touches the disk
  write_text_atomic(path, text);
}

}  // namespace ngf
