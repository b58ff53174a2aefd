// Tests of the XDMF writer: the text is parsed by a small self-contained XML parser and checked
// (dimensions, fields, file references, the two forms of each time slice, times); bad input
// throws; writes are atomic. tests/paraview/check_paraview.py opens real results in ParaView.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ngf/io/xdmf.hpp"

namespace fs = std::filesystem;

namespace {

// ---- a minimal XML parser: elements, attributes, text, comments, <?...?>; throws if ill-formed ----
struct Node {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attrs;
  std::string text;
  std::vector<std::unique_ptr<Node>> children;

  const std::string* attr(const std::string& k) const {
    for (const auto& [a, v] : attrs)
      if (a == k) return &v;
    return nullptr;
  }
  std::string at(const std::string& k) const {
    const auto* v = attr(k);
    if (!v) throw std::runtime_error("<" + name + "> has no attribute " + k);
    return *v;
  }
  std::vector<const Node*> all(const std::string& n) const {
    std::vector<const Node*> out;
    for (const auto& c : children)
      if (c->name == n) out.push_back(c.get());
    return out;
  }
  const Node& one(const std::string& n) const {
    const auto v = all(n);
    if (v.size() != 1) throw std::runtime_error("<" + name + "> has " + std::to_string(v.size()) + " <" + n + ">");
    return *v[0];
  }
};

class XmlParser {
 public:
  explicit XmlParser(const std::string& s) : s_(s) {}

  std::unique_ptr<Node> parse() {
    skip_misc();
    if (peek() != '<') fail("expected the root element");
    auto root = element();
    skip_misc();
    if (i_ != s_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& m) const {
    throw std::runtime_error("XML error at offset " + std::to_string(i_) + ": " + m);
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  bool starts(const char* p) const { return s_.compare(i_, std::char_traits<char>::length(p), p) == 0; }
  void skip_ws() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void skip_until(const char* end) {
    const auto k = s_.find(end, i_);
    if (k == std::string::npos) fail(std::string("unterminated, missing ") + end);
    i_ = k + std::char_traits<char>::length(end);
  }
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<?")) skip_until("?>");
      else if (starts("<!--")) skip_until("-->");
      else return;
    }
  }
  std::string name() {
    const std::size_t b = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_' || s_[i_] == ':' ||
                              s_[i_] == '-' || s_[i_] == '.'))
      ++i_;
    if (i_ == b) fail("expected a name");
    return s_.substr(b, i_ - b);
  }
  std::string unescape(const std::string& t) const {
    std::string out;
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (t[k] == '<') fail("'<' in text or attribute value");
      if (t[k] != '&') {
        out += t[k];
        continue;
      }
      const auto e = t.find(';', k);
      if (e == std::string::npos) fail("unterminated entity");
      const std::string ent = t.substr(k + 1, e - k - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else fail("unknown entity &" + ent + ";");
      k = e;
    }
    return out;
  }
  std::unique_ptr<Node> element() {
    ++i_;  // '<'
    auto n = std::make_unique<Node>();
    n->name = name();
    for (;;) {
      skip_ws();
      if (starts("/>")) {
        i_ += 2;
        return n;
      }
      if (peek() == '>') {
        ++i_;
        break;
      }
      const std::string a = name();
      if (n->attr(a)) fail("duplicate attribute " + a);
      skip_ws();
      if (peek() != '=') fail("expected '=' after attribute " + a);
      ++i_;
      skip_ws();
      const char q = peek();
      if (q != '"' && q != '\'') fail("attribute value not quoted");
      const auto e = s_.find(q, i_ + 1);
      if (e == std::string::npos) fail("unterminated attribute value");
      n->attrs.emplace_back(a, unescape(s_.substr(i_ + 1, e - i_ - 1)));
      i_ = e + 1;
    }
    for (;;) {  // content
      const auto lt = s_.find('<', i_);
      if (lt == std::string::npos) fail("unterminated element <" + n->name + ">");
      n->text += unescape(s_.substr(i_, lt - i_));
      i_ = lt;
      if (starts("<!--")) {
        skip_until("-->");
      } else if (starts("</")) {
        i_ += 2;
        const std::string close = name();
        if (close != n->name) fail("</" + close + "> closes <" + n->name + ">");
        skip_ws();
        if (peek() != '>') fail("expected '>'");
        ++i_;
        return n;
      } else {
        n->children.push_back(element());
      }
    }
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

std::unique_ptr<Node> parse_xml(const std::string& s) { return XmlParser(s).parse(); }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<double> numbers(const std::string& s) {
  std::istringstream in(s);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) v.push_back(std::stod(tok));
  return v;
}

std::vector<std::size_t> sizes(const std::string& s) {
  std::vector<std::size_t> v;
  for (double d : numbers(s)) v.push_back(static_cast<std::size_t>(d));
  return v;
}

std::size_t product(const std::vector<std::size_t>& v) {
  return std::accumulate(v.begin(), v.end(), std::size_t{1}, std::multiplies<>());
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::size_t b = 0;
  for (std::size_t e; (e = s.find(sep, b)) != std::string::npos; b = e + 1) parts.push_back(s.substr(b, e - b));
  parts.push_back(s.substr(b));
  return parts;
}

// The element names of a node's children, in order.
std::vector<std::string> child_names(const Node& n) {
  std::vector<std::string> v;
  for (const auto& c : n.children) v.push_back(c->name);
  return v;
}

// ---- fixtures ----
ngf::XdmfGrid2D small_grid() {
  ngf::XdmfGrid2D g;
  g.h5_file = "split_bottom.h5";
  g.x_faces = {0.0, 0.1, 1.0 / 3.0, 0.7};  // nx = 3
  g.y_faces = {-0.05, 2.0 / 7.0, 0.9};     // ny = 2
  g.cell_fields = {"/fields/w", "/fields/w_norm", "/fields/g", "/fields/mu"};
  return g;
}

ngf::XdmfGrid2D series_grid() {
  auto g = small_grid();
  g.series_fields = {"/series/w", "/series/g"};
  g.times = {0.0, 0.1, 1.0 / 3.0, 2.5e-7 + 1.0};
  return g;
}

// A 1D result of 5 cells as a column.
ngf::XdmfGrid2D column_grid(bool series) {
  ngf::XdmfGrid2D g;
  g.h5_file = "annular.h5";
  ngf::set_column(g, {0.02, 0.021, 0.025, 0.03, 0.045, 0.06}, "r");
  g.cell_fields = {"/fields/w", "/fields/w_norm", "/fields/g"};
  if (series) {
    g.series_fields = {"/series/w", "/series/g"};
    g.times = {0.0, 1e-3, 0.5};
  }
  return g;
}

// The shape of one field as stored: (ny, nx), or (ny) for a column.
std::vector<std::size_t> field_shape(const ngf::XdmfGrid2D& g) {
  const std::size_t nx = g.x_faces.size() - 1, ny = g.y_faces.size() - 1;
  return g.column ? std::vector<std::size_t>{ny} : std::vector<std::size_t>{ny, nx};
}

std::size_t cells(const ngf::XdmfGrid2D& g) { return (g.x_faces.size() - 1) * (g.y_faces.size() - 1); }

void check_mesh(const Node& grid, const ngf::XdmfGrid2D& g) {
  const Node& topo = grid.one("Topology");
  EXPECT_EQ(topo.at("TopologyType"), "2DRectMesh");
  EXPECT_EQ(sizes(topo.at("Dimensions")), (std::vector<std::size_t>{g.y_faces.size(), g.x_faces.size()}));
  const Node& geo = grid.one("Geometry");
  EXPECT_EQ(geo.at("GeometryType"), "VXVY");
  const auto items = geo.all("DataItem");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0]->at("Format"), "XML");
  EXPECT_EQ(items[0]->at("Dimensions"), std::to_string(g.x_faces.size()));
  EXPECT_EQ(items[1]->at("Dimensions"), std::to_string(g.y_faces.size()));
  EXPECT_EQ(items[0]->at("Name"), g.x_name);
  EXPECT_EQ(items[1]->at("Name"), g.y_name);
  EXPECT_EQ(numbers(items[0]->text), g.x_faces);  // exact: full precision round trip
  EXPECT_EQ(numbers(items[1]->text), g.y_faces);
}

// A whole dataset: <Attribute><DataItem Format="HDF" Dimensions=field shape>file:path</DataItem>.
void check_field_attribute(const Node& a, const ngf::XdmfGrid2D& g, const std::string& name, const std::string& path) {
  EXPECT_EQ(a.at("Name"), name);
  EXPECT_EQ(a.at("AttributeType"), "Scalar");
  EXPECT_EQ(a.at("Center"), "Cell");
  EXPECT_EQ(child_names(a), std::vector<std::string>{"DataItem"});
  const Node& d = a.one("DataItem");
  EXPECT_EQ(d.attr("ItemType"), nullptr);
  EXPECT_EQ(d.at("Format"), "HDF");
  EXPECT_EQ(d.at("NumberType"), "Float");
  EXPECT_EQ(d.at("Precision"), "8");
  EXPECT_EQ(sizes(d.at("Dimensions")), field_shape(g));
  EXPECT_EQ(product(sizes(d.at("Dimensions"))), cells(g));
  EXPECT_EQ(trim(d.text), g.h5_file + ":" + path);
}

// Time slice k of an (nt, <field shape>) dataset: a Function over an HDF DataItem with a selection
// (the Xdmf3 readers' form), then a HyperSlab (the Xdmf2 reader's); both select the same values.
void check_snapshot_attribute(const Node& a, const ngf::XdmfGrid2D& g, const std::string& name,
                              const std::string& path, std::size_t k) {
  const auto shape = field_shape(g);
  const std::size_t rank = shape.size(), nt = g.times.size();
  std::vector<std::size_t> start(rank + 1, 0), stride(rank + 1, 1), count{1}, source{nt};
  start[0] = k;
  count.insert(count.end(), shape.begin(), shape.end());
  source.insert(source.end(), shape.begin(), shape.end());

  EXPECT_EQ(a.at("Name"), name);
  EXPECT_EQ(a.at("Center"), "Cell");
  ASSERT_EQ(child_names(a), (std::vector<std::string>{"Function", "DataItem"})) << "the order matters to the readers";

  const Node& fn = a.one("Function");
  EXPECT_EQ(fn.at("ItemType"), "Function");
  EXPECT_EQ(fn.at("Function"), "$0");
  EXPECT_EQ(fn.at("Expression"), "X");
  EXPECT_EQ(fn.at("VariableNames"), "X");
  EXPECT_EQ(sizes(fn.at("Dimensions")), shape);
  const Node& sel = fn.one("DataItem");
  EXPECT_EQ(sel.at("Format"), "HDF");
  EXPECT_EQ(sel.at("Precision"), "8");
  EXPECT_EQ(sizes(sel.at("Dimensions")), count);
  const auto content = split(trim(sel.text), '|');
  ASSERT_EQ(content.size(), 2u) << sel.text;
  EXPECT_EQ(content[0], g.h5_file + ":" + path);
  const auto parts = split(content[1], ':');
  ASSERT_EQ(parts.size(), 4u) << "start:stride:count:dataspace, got " << content[1];
  EXPECT_EQ(sizes(parts[0]), start) << "start of slice " << k;
  EXPECT_EQ(sizes(parts[1]), stride);
  EXPECT_EQ(sizes(parts[2]), count);
  EXPECT_EQ(sizes(parts[3]), source);
  EXPECT_EQ(product(sizes(parts[2])), cells(g));

  const Node& slab = a.one("DataItem");
  EXPECT_EQ(slab.at("ItemType"), "HyperSlab");
  EXPECT_EQ(sizes(slab.at("Dimensions")), shape) << "the result's shape, without the time axis";
  EXPECT_EQ(product(sizes(slab.at("Dimensions"))), cells(g));
  const auto items = slab.all("DataItem");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0]->at("Format"), "XML");
  EXPECT_EQ(items[0]->at("NumberType"), "Int");
  EXPECT_EQ(sizes(items[0]->at("Dimensions")), (std::vector<std::size_t>{3, rank + 1}));
  std::vector<std::size_t> sss = start;
  sss.insert(sss.end(), stride.begin(), stride.end());
  sss.insert(sss.end(), count.begin(), count.end());
  EXPECT_EQ(sizes(items[0]->text), sss) << "start/stride/count of slice " << k;
  EXPECT_EQ(items[1]->at("Format"), "HDF");
  EXPECT_EQ(items[1]->at("Precision"), "8");
  EXPECT_EQ(sizes(items[1]->at("Dimensions")), source);
  EXPECT_EQ(trim(items[1]->text), g.h5_file + ":" + path);
}

// The whole text of a transient: the snapshots' temporal collection, then the final fields' one.
void check_transient(const std::string& text, const ngf::XdmfGrid2D& g, const std::vector<std::string>& cell_names,
                     const std::vector<std::string>& series_names) {
  std::unique_ptr<Node> root;
  ASSERT_NO_THROW(root = parse_xml(text)) << text;
  const auto grids = root->one("Domain").all("Grid");
  ASSERT_EQ(grids.size(), 2u);
  const std::size_t nt = g.times.size();

  const Node& series = *grids[0];
  EXPECT_EQ(series.at("Name"), "series");
  EXPECT_EQ(series.at("GridType"), "Collection");
  EXPECT_EQ(series.at("CollectionType"), "Temporal");
  const auto steps = series.all("Grid");
  ASSERT_EQ(steps.size(), nt);
  std::vector<double> listed;
  for (std::size_t k = 0; k < nt; ++k) {
    SCOPED_TRACE("snapshot " + std::to_string(k));
    const Node& s = *steps[k];
    EXPECT_EQ(s.at("GridType"), "Uniform");
    listed.push_back(std::stod(s.one("Time").at("Value")));
    check_mesh(s, g);
    const auto attrs = s.all("Attribute");
    ASSERT_EQ(attrs.size(), g.series_fields.size());
    for (std::size_t i = 0; i < attrs.size(); ++i) check_snapshot_attribute(*attrs[i], g, series_names[i], g.series_fields[i], k);
  }
  EXPECT_EQ(listed, g.times) << "every output time, exactly";

  const Node& fields = *grids[1];
  EXPECT_EQ(fields.at("Name"), "fields");
  EXPECT_EQ(fields.at("GridType"), "Collection");
  EXPECT_EQ(fields.at("CollectionType"), "Temporal");
  const Node& last = fields.one("Grid");
  EXPECT_EQ(last.at("GridType"), "Uniform");
  EXPECT_EQ(std::stod(last.one("Time").at("Value")), g.times.back()) << "the final fields at the last output time";
  check_mesh(last, g);
  const auto attrs = last.all("Attribute");
  ASSERT_EQ(attrs.size(), g.cell_fields.size());
  for (std::size_t i = 0; i < attrs.size(); ++i) check_field_attribute(*attrs[i], g, cell_names[i], g.cell_fields[i]);
}

bool have_python_module(const std::string& mod) {
  if (!fs::exists("/usr/bin/python3")) return false;
  const std::string cmd = "/usr/bin/python3 -c 'import " + mod + "' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

class XdmfFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("ngf_test_xdmf_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  void write(const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary);
    out << text;
  }
  fs::path dir_;
};

}  // namespace

// ---- the parser itself rejects ill-formed text (so the checks below mean something) ----
TEST(XmlChecker, RejectsIllFormed) {
  EXPECT_NO_THROW(parse_xml("<?xml version=\"1.0\"?>\n<a x=\"1\"><b/><c>t &amp; u</c></a>\n"));
  EXPECT_THROW(parse_xml("<a><b></a></b>"), std::runtime_error);
  EXPECT_THROW(parse_xml("<a><b></a>"), std::runtime_error);
  EXPECT_THROW(parse_xml("<a x=1/>"), std::runtime_error);
  EXPECT_THROW(parse_xml("<a>x & y</a>"), std::runtime_error);
  EXPECT_THROW(parse_xml("<a/><b/>"), std::runtime_error);
  EXPECT_THROW(parse_xml("<a x=\"1\" x=\"2\"/>"), std::runtime_error);
}

// ---- steady result ----
TEST(Xdmf, SteadyGridIsWellFormedWithRightDimensions) {
  const auto g = small_grid();
  const std::string text = ngf::xdmf_text(g);
  std::unique_ptr<Node> root;
  ASSERT_NO_THROW(root = parse_xml(text)) << text;
  EXPECT_EQ(root->name, "Xdmf");
  EXPECT_EQ(root->at("Version"), "3.0");
  const Node& domain = root->one("Domain");
  const auto grids = domain.all("Grid");
  ASSERT_EQ(grids.size(), 1u) << "no temporal collection without series";
  const Node& grid = *grids[0];
  EXPECT_EQ(grid.at("GridType"), "Uniform");
  EXPECT_EQ(grid.at("Name"), "fields");
  EXPECT_TRUE(grid.all("Time").empty());
  check_mesh(grid, g);
  EXPECT_EQ(grid.one("Topology").at("Dimensions"), "3 4");

  const auto attrs = grid.all("Attribute");
  ASSERT_EQ(attrs.size(), g.cell_fields.size());
  const std::vector<std::string> names = {"w", "w_norm", "g", "mu"};
  for (std::size_t i = 0; i < attrs.size(); ++i) check_field_attribute(*attrs[i], g, names[i], g.cell_fields[i]);
  EXPECT_EQ(attrs[0]->one("DataItem").at("Dimensions"), "2 3");
  // every field referenced exactly once
  for (const auto& f : g.cell_fields) {
    std::size_t count = 0;
    for (auto k = text.find(":" + f + "<"); k != std::string::npos; k = text.find(":" + f + "<", k + 1)) ++count;
    EXPECT_EQ(count, 1u) << f;
  }
  EXPECT_EQ(text.find("Temporal"), std::string::npos);
  EXPECT_EQ(text.find("HyperSlab"), std::string::npos);
}

TEST(Xdmf, NoFieldsStillGivesAMesh) {
  auto g = small_grid();
  g.cell_fields.clear();
  const auto root = parse_xml(ngf::xdmf_text(g));
  const Node& grid = root->one("Domain").one("Grid");
  check_mesh(grid, g);
  EXPECT_TRUE(grid.all("Attribute").empty());
}

TEST(Xdmf, SpecialCharactersAreEscaped) {
  auto g = small_grid();
  g.h5_file = "a&b <c> \"d\".h5";
  g.x_name = "r<&>";
  const std::string text = ngf::xdmf_text(g);
  std::unique_ptr<Node> root;
  ASSERT_NO_THROW(root = parse_xml(text)) << text;
  const Node& grid = root->one("Domain").one("Grid");
  EXPECT_EQ(trim(grid.all("Attribute")[0]->one("DataItem").text), "a&b <c> \"d\".h5:/fields/w");
  EXPECT_EQ(grid.one("Geometry").all("DataItem")[0]->at("Name"), "r<&>");
}

TEST(Xdmf, SameLastComponentGivesDistinctNames) {
  auto g = small_grid();
  g.cell_fields = {"/fields/w", "/local/w", "/fields/g"};
  const auto root = parse_xml(ngf::xdmf_text(g));
  const auto attrs = root->one("Domain").one("Grid").all("Attribute");
  ASSERT_EQ(attrs.size(), 3u);
  EXPECT_EQ(attrs[0]->at("Name"), "fields_w");
  EXPECT_EQ(attrs[1]->at("Name"), "local_w");
  EXPECT_EQ(attrs[2]->at("Name"), "g");
}

// ---- transient series ----
TEST(Xdmf, TemporalCollectionSelectsTimeSlices) {
  const auto g = series_grid();
  const std::string text = ngf::xdmf_text(g);
  check_transient(text, g, {"w", "w_norm", "g", "mu"}, {"w", "g"});
  // the slices of the 2 x 3 grid in the 4 x 2 x 3 datasets, spelled out once
  EXPECT_NE(text.find("split_bottom.h5:/series/g|3 0 0:1 1 1:1 2 3:4 2 3</DataItem>"), std::string::npos) << text;
  EXPECT_NE(text.find("<DataItem ItemType=\"HyperSlab\" Dimensions=\"2 3\">"), std::string::npos);
  EXPECT_NE(text.find(">3 0 0 1 1 1 1 2 3</DataItem>"), std::string::npos);
  EXPECT_EQ(text.find("Dimensions=\"1 2 3\" Type"), std::string::npos) << "no HyperSlab of shape 1 x ny x nx";
}

TEST(Xdmf, OneSnapshotIsAlsoATemporalCollection) {
  auto g = series_grid();
  g.times = {0.25};
  check_transient(ngf::xdmf_text(g), g, {"w", "w_norm", "g", "mu"}, {"w", "g"});
}

// ---- 1D results: a column one cell wide ----
TEST(Xdmf, SetColumnMakesAMeshOneCellWide) {
  const auto g = column_grid(false);
  EXPECT_TRUE(g.column);
  EXPECT_EQ(g.y_faces, (std::vector<double>{0.02, 0.021, 0.025, 0.03, 0.045, 0.06}));
  EXPECT_EQ(g.y_name, "r");
  ASSERT_EQ(g.x_faces.size(), 2u);
  EXPECT_EQ(g.x_faces[0], 0.0);
  EXPECT_DOUBLE_EQ(g.x_faces[1], 0.004);  // a tenth of the length
  ngf::XdmfGrid2D h;
  ngf::set_column(h, {}, "y");  // no faces: no width from them; validation reports the faces
  EXPECT_EQ(h.x_faces.size(), 2u);
  h.h5_file = "x.h5";
  EXPECT_THROW((void)ngf::xdmf_text(h), std::invalid_argument);
}

TEST(Xdmf, SteadyColumnReadsWholeOneDimensionalDatasets) {
  const auto g = column_grid(false);
  const auto root = parse_xml(ngf::xdmf_text(g));
  const Node& grid = root->one("Domain").one("Grid");
  check_mesh(grid, g);
  EXPECT_EQ(grid.one("Topology").at("Dimensions"), "6 2");
  const auto attrs = grid.all("Attribute");
  ASSERT_EQ(attrs.size(), 3u);
  for (std::size_t i = 0; i < attrs.size(); ++i)
    check_field_attribute(*attrs[i], g, std::vector<std::string>{"w", "w_norm", "g"}[i], g.cell_fields[i]);
  EXPECT_EQ(attrs[0]->one("DataItem").at("Dimensions"), "5");
}

TEST(Xdmf, TransientColumnSelectsRowsOfTheSeries) {
  const auto g = column_grid(true);
  const std::string text = ngf::xdmf_text(g);
  check_transient(text, g, {"w", "w_norm", "g"}, {"w", "g"});
  EXPECT_NE(text.find("annular.h5:/series/w|2 0:1 1:1 5:3 5</DataItem>"), std::string::npos) << text;
  EXPECT_NE(text.find(">2 0 1 1 1 5</DataItem>"), std::string::npos);
}

// ---- bad input ----
TEST(Xdmf, BadInputThrowsInvalidArgument) {
  auto expect_bad = [](ngf::XdmfGrid2D g, const std::string& word) {
    try {
      (void)ngf::xdmf_text(g);
      ADD_FAILURE() << "no exception; expected one mentioning '" << word << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto g = small_grid();
  g.h5_file.clear();
  expect_bad(g, "h5_file");
  g = small_grid();
  g.x_faces = {0.0};
  expect_bad(g, "x_faces");
  g = small_grid();
  g.y_faces.clear();
  expect_bad(g, "y_faces");
  g = small_grid();
  g.x_faces = {0.0, 0.2, 0.2, 0.3};
  expect_bad(g, "increasing");
  g = small_grid();
  g.y_faces = {1.0, 0.5, 0.0};
  expect_bad(g, "increasing");
  g = small_grid();
  g.x_faces[1] = nan;
  expect_bad(g, "finite");
  g = small_grid();
  g.y_faces[2] = inf;
  expect_bad(g, "finite");
  g = series_grid();
  g.times.clear();
  expect_bad(g, "without times");
  g = series_grid();
  g.series_fields.clear();
  expect_bad(g, "without series");
  g = series_grid();
  g.times[2] = nan;
  expect_bad(g, "finite");
  g = small_grid();
  g.cell_fields.push_back("");
  expect_bad(g, "cell_fields");
  g = small_grid();
  g.cell_fields.push_back("/fields/w");
  expect_bad(g, "more than once");
  // the readers split "file:/path|selection" at ':' and '|'
  g = small_grid();
  g.h5_file = "c:result.h5";
  expect_bad(g, "separator");
  g = series_grid();
  g.series_fields[0] = "/series/w|x";
  expect_bad(g, "separator");
  g = small_grid();
  g.h5_file = "a\nb.h5";
  expect_bad(g, "control character");
  g = column_grid(false);
  g.x_faces = {0.0, 0.1, 0.2};
  expect_bad(g, "one cell wide");
}

// ---- writing ----
TEST_F(XdmfFileTest, WriteIsAtomicAndMatchesText) {
  const auto g = series_grid();
  const fs::path p = dir_ / "split_bottom.xdmf";
  ASSERT_NO_THROW(ngf::write_xdmf(p.string(), g));
  ASSERT_TRUE(fs::exists(p));
  EXPECT_EQ(read(p), ngf::xdmf_text(g));
  EXPECT_FALSE(fs::exists(p.string() + ".partial"));
  // overwriting an existing file works the same way
  ASSERT_NO_THROW(ngf::write_xdmf(p.string(), small_grid()));
  EXPECT_EQ(read(p), ngf::xdmf_text(small_grid()));
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1u);
}

TEST_F(XdmfFileTest, BadInputWritesNothing) {
  auto g = small_grid();
  g.h5_file.clear();
  const fs::path p = dir_ / "bad.xdmf";
  EXPECT_THROW(ngf::write_xdmf(p.string(), g), std::invalid_argument);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p.string() + ".partial"));
}

TEST_F(XdmfFileTest, UnwritableDirectoryThrowsRuntimeError) {
  const fs::path p = dir_ / "no_such_dir" / "x.xdmf";
  EXPECT_THROW(ngf::write_xdmf(p.string(), small_grid()), std::runtime_error);
  EXPECT_FALSE(fs::exists(p));
}

// ---- optional cross-checks with the system Python (skipped when unavailable) ----
TEST_F(XdmfFileTest, PythonXmlParserAccepts) {
  if (!have_python_module("xml.etree.ElementTree")) GTEST_SKIP() << "/usr/bin/python3 with xml.etree not available";
  for (const auto& g : {series_grid(), column_grid(true)}) {
    const fs::path p = dir_ / "case.xdmf";
    ngf::write_xdmf(p.string(), g);
    const std::string cmd = "/usr/bin/python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' '" +
                            p.string() + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
  }
}

// Every HDF reference names a dataset of the right shape, and every selection lies inside it.
TEST_F(XdmfFileTest, ReferencedDatasetsExistWithMatchingShapes) {
  if (!have_python_module("h5py") || !have_python_module("numpy")) GTEST_SKIP() << "h5py not available";
  const fs::path script = dir_ / "check.py";
  write(script, R"PY(
import sys, os, h5py, numpy as np, xml.etree.ElementTree as E
xdmf, h5, shape = sys.argv[1], sys.argv[2], tuple(int(x) for x in sys.argv[3].split(","))
nt = 4
with h5py.File(h5, "w") as f:  # the documented layout: fields <shape>, series (nt, <shape>)
    for n in ["w", "w_norm", "g", "mu"]:
        f["fields/" + n] = np.zeros(shape)
    for n in ["w", "g"]:
        f["series/" + n] = np.zeros((nt,) + shape)
ints = lambda s: tuple(int(x) for x in s.split())
bad = 0
def problem(*what):
    global bad
    print("bad:", *what); bad += 1
with h5py.File(h5, "r") as f:
    root = E.parse(xdmf).getroot()
    for slab in root.iter("DataItem"):  # HyperSlabs: the start/stride/count inside the source
        if slab.get("ItemType") != "HyperSlab":
            continue
        sel, src = list(slab)
        start, stride, count = np.array(ints(sel.text)).reshape(3, -1)
        path = src.text.strip().split(":", 1)[1]
        if path not in f or np.any(start + (count - 1) * stride >= np.array(f[path].shape)):
            problem("selection outside the dataset", sel.text, src.text)
        if np.prod(count) != np.prod(ints(slab.get("Dimensions"))):
            problem("HyperSlab result size", slab.get("Dimensions"), sel.text)
    for d in root.iter("DataItem"):  # HDF references: whole datasets, or "|start:stride:count:dataspace"
        if d.get("Format") != "HDF":
            continue
        content = d.text.strip().split("|")
        name, path = content[0].split(":", 1)
        dims = ints(d.get("Dimensions"))
        if not os.path.exists(os.path.join(os.path.dirname(xdmf), name)) or path not in f:
            problem("no dataset", d.text); continue
        if len(content) == 1:
            if f[path].shape != dims:
                problem("shape", d.text, dims, f[path].shape)
        else:
            start, stride, count, space = (np.array(ints(p)) for p in content[1].split(":"))
            if tuple(space) != f[path].shape or tuple(count) != dims or np.any(start + (count - 1) * stride >= space):
                problem("selection", d.text, dims, f[path].shape)
sys.exit(1 if bad else 0)
)PY");
  for (const auto& g : {series_grid(), column_grid(true)}) {
    SCOPED_TRACE(g.h5_file);
    auto grid = g;
    grid.times = {0.0, 0.1, 0.2, 0.3};  // nt = 4, as the script writes
    const fs::path h5 = dir_ / grid.h5_file;
    const fs::path xdmf = dir_ / "case.xdmf";
    ngf::write_xdmf(xdmf.string(), grid);
    std::string shape;
    for (std::size_t n : field_shape(grid)) {
      if (!shape.empty()) shape += ',';
      shape += std::to_string(n);
    }
    const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + xdmf.string() + "' '" + h5.string() +
                            "' " + shape;
    EXPECT_EQ(std::system(cmd.c_str()), 0);
  }
}
