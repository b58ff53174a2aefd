// XDMF 3 text for a result: a 2DRectMesh of the cell faces with cell-centred HDF5 attributes;
// for a transient, temporal collections of the snapshots, time slices of (nt, <field shape>)
// series datasets, and of the final fields.
//
// What ParaView 5.11's two XDMF readers accept (checked by tests/paraview/check_paraview.py):
// - a whole dataset as a plain HDF DataItem: both readers;
// - a time slice as a HyperSlab DataItem whose Dimensions are the result's shape (the cell shape,
//   not "1 ny nx"): only the XDMF Reader (Xdmf2). The Xdmf3 readers skip such an attribute
//   (its number type is unknown until read) and their own HyperSlab selects wrong values;
// - a time slice as an HDF DataItem with a selection in its content,
//   "file:/path|start:stride:count:dataspace": only the Xdmf3 readers (Xdmf2 cannot open it).
// So a snapshot attribute holds both: first a Function over the selected HDF DataItem (Xdmf3
// evaluates it when parsing, so its type is known; Xdmf2 does not know the element and looks
// further), then the HyperSlab. Each reader takes the first child it can read as the data.
// The Xdmf3 readers skip a grid without time in a file with time steps, so a transient's final
// fields are a temporal collection of one grid at the last output time, after the snapshots' one.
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

// The readers split a DataItem's content "file:/path|selection" at ':' (Xdmf2: every one) and '|'.
void check_reference_text(const std::string& s, const std::string& what) {
  for (char c : s) {
    if (static_cast<unsigned char>(c) < 0x20) bad(what + " contains a control character");
    if (c == ':' || c == '|') bad(fmt::format("{} contains '{}', which the XDMF readers take as a separator", what, c));
  }
}

void check_paths(const std::vector<std::string>& paths, const char* name) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const std::string& p = paths[i];
    if (p.empty() || p.back() == '/') bad(fmt::format("{}[{}] ('{}') is not a dataset path", name, i, p));
    check_reference_text(p, fmt::format("{}[{}]", name, i));
    if (!seen.insert(p).second) bad(fmt::format("{} lists '{}' more than once", name, p));
  }
}

void validate(const XdmfGrid2D& g) {
  if (g.h5_file.empty()) bad("h5_file is empty (the HDF5 file name, relative to the XDMF file)");
  check_reference_text(g.h5_file, "h5_file");
  check_faces(g.x_faces, "x_faces");
  check_faces(g.y_faces, "y_faces");
  if (g.column && g.x_faces.size() != 2)
    bad(fmt::format("a column is one cell wide: x_faces needs 2 entries (got {})", g.x_faces.size()));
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

// Space-separated integers, as XDMF writes shapes and selections.
std::string int_list(const std::vector<std::size_t>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ' ';
    out += std::to_string(v[i]);
  }
  return out;
}

std::vector<std::size_t> with_front(std::size_t first, const std::vector<std::size_t>& rest) {
  std::vector<std::size_t> v{first};
  v.insert(v.end(), rest.begin(), rest.end());
  return v;
}

// Everything an attribute's DataItems need to know.
struct Layout {
  std::string file;                // escaped HDF5 file name
  std::vector<std::size_t> shape;  // of one field as stored: (ny, nx) or, for a column, (ny)
  std::size_t nt = 0;
};

std::string hdf_item(const std::vector<std::size_t>& dims, const std::string& content) {
  return fmt::format("<DataItem Format=\"HDF\" NumberType=\"Float\" Precision=\"8\" Dimensions=\"{}\">{}</DataItem>",
                     int_list(dims), content);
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

// A whole dataset of one field.
std::string field_attribute(const Layout& l, const std::string& name, const std::string& path, const std::string& ind) {
  std::string out;
  out += fmt::format("{}<Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Cell\">\n", ind, xml_escape(name));
  out += ind + "  " + hdf_item(l.shape, l.file + ":" + xml_escape(path)) + "\n";
  out += ind + "</Attribute>\n";
  return out;
}

// Time slice k of a (nt, <shape>) series dataset, in the two forms (see the top of the file).
std::string snapshot_attribute(const Layout& l, const std::string& name, const std::string& path, std::size_t k,
                               const std::string& ind) {
  const std::size_t rank = l.shape.size();
  const std::vector<std::size_t> start = with_front(k, std::vector<std::size_t>(rank, 0));
  const std::vector<std::size_t> stride(rank + 1, 1);
  const std::vector<std::size_t> count = with_front(1, l.shape);
  const std::vector<std::size_t> source = with_front(l.nt, l.shape);
  const std::string dataset = l.file + ":" + xml_escape(path);
  const std::string shape = int_list(l.shape);
  std::string out;
  out += fmt::format("{}<Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Cell\">\n", ind, xml_escape(name));
  out += fmt::format("{}  <Function Expression=\"X\" VariableNames=\"X\" ItemType=\"Function\" Function=\"$0\" "
                     "Dimensions=\"{}\">\n",
                     ind, shape);
  out += ind + "    " +
         hdf_item(count,
                  fmt::format("{}|{}:{}:{}:{}", dataset, int_list(start), int_list(stride), int_list(count),
                              int_list(source))) +
         "\n";
  out += ind + "  </Function>\n";
  out += fmt::format("{}  <DataItem ItemType=\"HyperSlab\" Dimensions=\"{}\">\n", ind, shape);
  out += fmt::format("{}    <DataItem Format=\"XML\" NumberType=\"Int\" Dimensions=\"3 {}\">{} {} {}</DataItem>\n", ind,
                     rank + 1, int_list(start), int_list(stride), int_list(count));
  out += ind + "    " + hdf_item(source, dataset) + "\n";
  out += ind + "  </DataItem>\n";
  out += ind + "</Attribute>\n";
  return out;
}

}  // namespace

void set_column(XdmfGrid2D& grid, const std::vector<double>& faces, const std::string& coordinate) {
  grid.column = true;
  grid.y_faces = faces;
  grid.y_name = coordinate;
  grid.x_name = "width";
  const double length = faces.size() >= 2 ? faces.back() - faces.front() : 0.0;
  grid.x_faces = {0.0, std::isfinite(length) && length > 0 ? length / 10 : 1.0};
}

std::string xdmf_text(const XdmfGrid2D& g) {
  validate(g);
  const std::size_t nx = g.x_faces.size() - 1, ny = g.y_faces.size() - 1, nt = g.times.size();
  Layout l;
  l.file = xml_escape(g.h5_file);
  l.shape = g.column ? std::vector<std::size_t>{ny} : std::vector<std::size_t>{ny, nx};
  l.nt = nt;
  const auto cell_names = attribute_names(g.cell_fields);

  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<Xdmf Version=\"3.0\">\n";
  out += "  <Domain>\n";

  if (nt == 0) {  // steady: the fields on one grid
    out += "    <Grid Name=\"fields\" GridType=\"Uniform\">\n";
    out += mesh_xml(g, "      ");
    for (std::size_t i = 0; i < g.cell_fields.size(); ++i)
      out += field_attribute(l, cell_names[i], g.cell_fields[i], "      ");
    out += "    </Grid>\n";
  } else {
    out += "    <!-- A snapshot's attribute gives its data twice: a Function over an HDF5 selection for the\n"
           "         Xdmf3 readers, then a HyperSlab for the XDMF (Xdmf2) reader; each reader uses the first\n"
           "         form it can read. The final fields are shown at the last output time. -->\n";
    const auto series_names = attribute_names(g.series_fields);
    out += "    <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < nt; ++k) {
      out += fmt::format("      <Grid Name=\"series_{}\" GridType=\"Uniform\">\n", k);
      out += fmt::format("        <Time Value=\"{:.17g}\"/>\n", g.times[k]);
      out += mesh_xml(g, "        ");
      for (std::size_t i = 0; i < g.series_fields.size(); ++i)
        out += snapshot_attribute(l, series_names[i], g.series_fields[i], k, "        ");
      out += "      </Grid>\n";
    }
    out += "    </Grid>\n";

    // After the series: the XDMF Reader finds no time steps when the first grid is this one.
    out += "    <Grid Name=\"fields\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    out += "      <Grid Name=\"fields\" GridType=\"Uniform\">\n";
    out += fmt::format("        <Time Value=\"{:.17g}\"/>\n", g.times.back());
    out += mesh_xml(g, "        ");
    for (std::size_t i = 0; i < g.cell_fields.size(); ++i)
      out += field_attribute(l, cell_names[i], g.cell_fields[i], "        ");
    out += "      </Grid>\n";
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
