// Tests of the XDMF writer: the text is parsed by a small self-contained XML parser and checked
// (dimensions, fields, file references, temporal hyperslabs); bad input throws; writes are atomic.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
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

void check_mesh(const Node& grid, const ngf::XdmfGrid2D& g) {
  const Node& topo = grid.one("Topology");
  EXPECT_EQ(topo.at("TopologyType"), "2DRectMesh");
  EXPECT_EQ(topo.at("Dimensions"), "3 4");
  const Node& geo = grid.one("Geometry");
  EXPECT_EQ(geo.at("GeometryType"), "VXVY");
  const auto items = geo.all("DataItem");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0]->at("Format"), "XML");
  EXPECT_EQ(items[0]->at("Dimensions"), "4");
  EXPECT_EQ(items[1]->at("Dimensions"), "3");
  EXPECT_EQ(numbers(items[0]->text), g.x_faces);  // exact: full precision round trip
  EXPECT_EQ(numbers(items[1]->text), g.y_faces);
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
  EXPECT_FALSE(grid.at("Name").empty());
  check_mesh(grid, g);

  const auto attrs = grid.all("Attribute");
  ASSERT_EQ(attrs.size(), g.cell_fields.size());
  const std::vector<std::string> names = {"w", "w_norm", "g", "mu"};
  for (std::size_t i = 0; i < attrs.size(); ++i) {
    EXPECT_EQ(attrs[i]->at("Name"), names[i]);
    EXPECT_EQ(attrs[i]->at("AttributeType"), "Scalar");
    EXPECT_EQ(attrs[i]->at("Center"), "Cell");
    const Node& d = attrs[i]->one("DataItem");
    EXPECT_EQ(d.at("Format"), "HDF");
    EXPECT_EQ(d.at("NumberType"), "Float");
    EXPECT_EQ(d.at("Precision"), "8");
    EXPECT_EQ(d.at("Dimensions"), "2 3");
    EXPECT_EQ(trim(d.text), "split_bottom.h5:" + g.cell_fields[i]);
  }
  // every field referenced exactly once
  for (const auto& f : g.cell_fields) {
    std::size_t count = 0;
    for (auto k = text.find(":" + f + "<"); k != std::string::npos; k = text.find(":" + f + "<", k + 1)) ++count;
    EXPECT_EQ(count, 1u) << f;
  }
  EXPECT_EQ(text.find("Temporal"), std::string::npos);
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
  std::unique_ptr<Node> root;
  ASSERT_NO_THROW(root = parse_xml(text)) << text;
  const auto grids = root->one("Domain").all("Grid");
  ASSERT_EQ(grids.size(), 2u);
  EXPECT_EQ(grids[0]->at("GridType"), "Uniform");
  EXPECT_EQ(grids[0]->all("Attribute").size(), g.cell_fields.size());
  const Node& coll = *grids[1];
  EXPECT_EQ(coll.at("GridType"), "Collection");
  EXPECT_EQ(coll.at("CollectionType"), "Temporal");
  const auto steps = coll.all("Grid");
  const std::size_t nt = g.times.size();
  ASSERT_EQ(steps.size(), nt);
  for (std::size_t k = 0; k < nt; ++k) {
    const Node& s = *steps[k];
    EXPECT_EQ(s.at("GridType"), "Uniform");
    EXPECT_EQ(std::stod(s.one("Time").at("Value")), g.times[k]) << k;  // exact
    check_mesh(s, g);
    const auto attrs = s.all("Attribute");
    ASSERT_EQ(attrs.size(), g.series_fields.size());
    for (std::size_t i = 0; i < attrs.size(); ++i) {
      EXPECT_EQ(attrs[i]->at("Name"), i == 0 ? "w" : "g");
      EXPECT_EQ(attrs[i]->at("Center"), "Cell");
      const Node& slab = attrs[i]->one("DataItem");
      EXPECT_EQ(slab.at("ItemType"), "HyperSlab");
      EXPECT_EQ(slab.at("Dimensions"), "1 2 3");
      const auto parts = slab.all("DataItem");
      ASSERT_EQ(parts.size(), 2u);
      EXPECT_EQ(parts[0]->at("Dimensions"), "3 3");
      EXPECT_EQ(parts[0]->at("Format"), "XML");
      const std::vector<double> sel = {double(k), 0, 0, 1, 1, 1, 1, 2, 3};
      EXPECT_EQ(numbers(parts[0]->text), sel) << "start/stride/count of slice " << k;
      EXPECT_EQ(parts[1]->at("Format"), "HDF");
      EXPECT_EQ(parts[1]->at("Precision"), "8");
      EXPECT_EQ(parts[1]->at("Dimensions"), "4 2 3");
      EXPECT_EQ(trim(parts[1]->text), "split_bottom.h5:" + g.series_fields[i]);
    }
  }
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
  const fs::path p = dir_ / "case.xdmf";
  ngf::write_xdmf(p.string(), series_grid());
  const std::string cmd = "/usr/bin/python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' '" +
                          p.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

TEST_F(XdmfFileTest, ReferencedDatasetsExistWithMatchingShapes) {
  if (!have_python_module("h5py") || !have_python_module("numpy")) GTEST_SKIP() << "h5py not available";
  const auto g = series_grid();
  const fs::path h5 = dir_ / g.h5_file;
  const fs::path xdmf = dir_ / "split_bottom.xdmf";
  ngf::write_xdmf(xdmf.string(), g);
  // An h5 file with the documented 2D layout: fields (nz, nr), series (nt, nz, nr).
  const fs::path script = dir_ / "check.py";
  write(script, R"PY(
import sys, os, re, h5py, numpy as np, xml.etree.ElementTree as E
xdmf, h5 = sys.argv[1], sys.argv[2]
with h5py.File(h5, "w") as f:
    for n in ["w", "w_norm", "g", "mu"]:
        f["fields/" + n] = np.zeros((2, 3))
    for n in ["w", "g"]:
        f["series/" + n] = np.zeros((4, 2, 3))
bad = 0
with h5py.File(h5, "r") as f:
    for d in E.parse(xdmf).iter("DataItem"):
        if d.get("Format") != "HDF":
            continue
        name, path = d.text.strip().split(":", 1)
        dims = tuple(int(x) for x in d.get("Dimensions").split())
        if not os.path.exists(os.path.join(os.path.dirname(xdmf), name)) or path not in f \
                or f[path].shape != dims:
            print("bad reference:", d.text.strip(), dims); bad += 1
sys.exit(1 if bad else 0)
)PY");
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + xdmf.string() + "' '" + h5.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}
