// The mesh file formats: Gmsh MSH 4 ASCII, Medit, TetGen / Triangle.
#include "mesh_formats.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "opd/parse_number.h"

namespace opd {
namespace {

// Whitespace-separated tokens with their line numbers; '#' starts a comment
// (Medit, TetGen; harmless for Gmsh, whose numeric sections have none).
class Tokens {
 public:
  Tokens(const std::string& path, bool comments) : path_(path) {
    std::ifstream in(path);
    if (!in) throw std::invalid_argument(path + ": cannot open the mesh file");
    std::string text;
    int line = 0;
    while (std::getline(in, text)) {
      ++line;
      if (comments) {
        const auto hash = text.find('#');
        if (hash != std::string::npos) text.resize(hash);
      }
      std::size_t at = 0;
      while (true) {
        at = text.find_first_not_of(" \t\r,", at);
        if (at == std::string::npos) break;
        const auto end = text.find_first_of(" \t\r,", at);
        token_.push_back(text.substr(at, end == std::string::npos ? std::string::npos : end - at));
        line_.push_back(line);
        at = end;
      }
    }
    last_line_ = line;
  }
  bool done() const { return at_ >= token_.size(); }
  int line() const { return at_ < line_.size() ? line_[at_] : last_line_; }
  const std::string& peek() const { return token_[at_]; }
  [[noreturn]] void fail(const std::string& what, int line = -1) const {
    throw std::invalid_argument(path_ + ":" + std::to_string(line < 0 ? this->line() : line) + ": " + what);
  }
  const std::string& next(const char* context) {
    if (done()) fail(std::string("unexpected end of file (truncated?) while reading ") + context);
    return token_[at_++];
  }
  long integer(const char* context) {
    const int at_line = line();
    const std::string& t = next(context);
    const std::optional<long> v = parse_long(t);
    if (!v) fail("expected an integer (" + std::string(context) + "), got \"" + t + "\"", at_line);
    return *v;
  }
  double real(const char* context) {
    const int at_line = line();
    const std::string& t = next(context);
    const std::optional<double> v = parse_finite_double(t);
    if (!v) fail("expected a finite number (" + std::string(context) + "), got \"" + t + "\"", at_line);
    return *v;
  }
  void expect(const std::string& word) {
    const int at_line = line();
    const std::string& t = next(word.c_str());
    if (t != word) fail("expected \"" + word + "\", got \"" + t + "\"", at_line);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> token_;
  std::vector<int> line_;
  std::size_t at_ = 0;
  int last_line_ = 0;
};

// Node id -> index, for formats with arbitrary ids.
struct NodeIds {
  std::unordered_map<long, int> index;
  int find(long id, Tokens& t, int line) const {
    const auto it = index.find(id);
    if (it == index.end()) t.fail("node " + std::to_string(id) + " is not defined (missing node)", line);
    return it->second;
  }
};

int gmsh_nodes_per_element(long type) {
  static const std::map<long, int> kNodes = {
      {1, 2},   {2, 3},   {3, 4},   {4, 4},   {5, 8},   {6, 6},   {7, 5},   {8, 3},   {9, 6},
      {10, 9},  {11, 10}, {12, 27}, {13, 18}, {14, 14}, {15, 1},  {16, 8},  {17, 20}, {18, 15},
      {19, 13}, {20, 9},  {21, 10}, {22, 12}, {23, 15}, {24, 15}, {25, 21}, {26, 4},  {27, 5},
      {28, 6},  {29, 20}, {30, 35}, {31, 56}, {92, 64}, {93, 125}};
  const auto it = kNodes.find(type);
  return it == kNodes.end() ? -1 : it->second;
}

void skip_section(Tokens& t, const std::string& name) {
  const std::string end = "$End" + name.substr(1);
  while (true) {
    if (t.done()) t.fail("unexpected end of file (truncated?): no " + end);
    if (t.next(end.c_str()) == end) return;
  }
}

}  // namespace

SimplexMesh read_gmsh(const std::string& path) {
  Tokens t(path, false);
  SimplexMesh mesh;
  NodeIds ids;
  std::vector<std::array<int, 4>> triangles, tetrahedra;
  std::vector<int> triangle_line, tetrahedron_line;
  // Physical groups: per (entity dimension, entity tag) its first physical tag.
  std::map<std::pair<long, long>, int> physical;
  std::vector<std::array<int, 3>> lines;  // line elements (type 1), [2] unused
  std::vector<int> line_group, triangle_group;
  double msh_version = 4.1;
  bool format = false, nodes = false;
  while (!t.done()) {
    const int section_line = t.line();
    const std::string section = t.next("a section");
    if (section.empty() || section[0] != '$') t.fail("expected a section ($MeshFormat, $Nodes, ...), got \"" + section + "\"", section_line);
    if (section == "$MeshFormat") {
      const int version_line = t.line();
      const double version = t.real("the MSH version");
      const long binary = t.integer("the file type");
      t.integer("the data size");
      if (version < 4 || version >= 5)
        t.fail("MSH version " + std::to_string(version) + " is not supported (only MSH 4 ASCII; "
               "gmsh -format msh4)", version_line);
      if (binary != 0) t.fail("binary MSH files are not supported (use ASCII)", version_line);
      t.expect("$EndMeshFormat");
      format = true;
      msh_version = version;
    } else if (section == "$Entities") {
      long count[4];
      for (long& c : count) {
        c = t.integer("an entity count");
        if (c < 0) t.fail("negative entity count", section_line);
      }
      for (int dim = 0; dim < 4; ++dim)
        for (long e = 0; e < count[dim]; ++e) {
          const long tag = t.integer("an entity tag");
          // MSH 4.1 points have x y z; curves and up (and 4.0 points) a box.
          const int reals = dim == 0 && msh_version >= 4.1 ? 3 : 6;
          for (int k = 0; k < reals; ++k) t.real("an entity's coordinates");
          const long groups = t.integer("an entity's physical tag count");
          if (groups < 0) t.fail("negative physical tag count");
          for (long g = 0; g < groups; ++g) {
            const long group = t.integer("a physical tag");
            if (g == 0) physical[{dim, tag}] = int(group);
          }
          if (dim > 0) {
            const long bounding = t.integer("an entity's bounding entity count");
            if (bounding < 0) t.fail("negative bounding entity count");
            for (long b = 0; b < bounding; ++b) t.integer("a bounding entity tag");
          }
        }
      t.expect("$EndEntities");
    } else if (section == "$Nodes") {
      if (!format) t.fail("$Nodes before $MeshFormat", section_line);
      const long blocks = t.integer("the number of node blocks");
      const long count = t.integer("the number of nodes");
      t.integer("the minimum node tag");
      t.integer("the maximum node tag");
      if (blocks < 0 || count < 0) t.fail("negative node counts", section_line);
      for (long b = 0; b < blocks; ++b) {
        t.integer("a node block's entity dimension");
        t.integer("a node block's entity tag");
        const long parametric = t.integer("a node block's parametric flag");
        const long in_block = t.integer("a node block's node count");
        if (in_block < 0) t.fail("negative node count in a block");
        // Grown as tags are read, not sized from the announced count: a count of 1e9
        // in a 100-byte file allocated 33 GB (fuzz_mesh_reader).
        std::vector<long> tags;
        for (long k = 0; k < in_block; ++k) tags.push_back(t.integer("a node tag"));
        for (long k = 0; k < in_block; ++k) {
          const int line = t.line();
          Vec3 p;
          for (int a = 0; a < 3; ++a) p[a] = t.real("a node's coordinates");
          if (parametric)
            t.fail("parametric nodes are not supported (save without parametric coordinates)", line);
          if (!ids.index.emplace(tags[k], int(mesh.points.size())).second)
            t.fail("node " + std::to_string(tags[k]) + " is defined twice", line);
          mesh.points.push_back(p);
          mesh.point_line.push_back(line);
          mesh.point_id.push_back(tags[k]);
        }
      }
      if (long(mesh.points.size()) != count)
        t.fail("$Nodes announced " + std::to_string(count) + " nodes, the blocks hold " +
               std::to_string(mesh.points.size()));
      t.expect("$EndNodes");
      nodes = true;
    } else if (section == "$Elements") {
      if (!nodes) t.fail("$Elements before $Nodes", section_line);
      const long blocks = t.integer("the number of element blocks");
      t.integer("the number of elements");
      t.integer("the minimum element tag");
      t.integer("the maximum element tag");
      for (long b = 0; b < blocks; ++b) {
        const long entity_dim = t.integer("an element block's entity dimension");
        const long entity_tag = t.integer("an element block's entity tag");
        const auto group_it = physical.find({entity_dim, entity_tag});
        const int group = group_it == physical.end() ? -1 : group_it->second;
        const int type_line = t.line();
        const long type = t.integer("an element block's element type");
        const long in_block = t.integer("an element block's element count");
        const int per = gmsh_nodes_per_element(type);
        if (per < 0) t.fail("unknown element type " + std::to_string(type), type_line);
        for (long k = 0; k < in_block; ++k) {
          const int line = t.line();
          t.integer("an element tag");
          std::array<int, 4> cell{0, 0, 0, 0};
          for (int v = 0; v < per; ++v) {
            const int node_line = t.line();
            const long id = t.integer("an element's node tags");
            if (type == 1 || type == 2 || type == 4) cell[v] = ids.find(id, t, node_line);
          }
          if (type == 1) {
            lines.push_back({cell[0], cell[1], 0});
            line_group.push_back(group);
          } else if (type == 2) {
            triangles.push_back(cell);
            triangle_line.push_back(line);
            triangle_group.push_back(group);
          } else if (type == 4) {
            tetrahedra.push_back(cell);
            tetrahedron_line.push_back(line);
          }
        }
      }
      t.expect("$EndElements");
    } else {
      skip_section(t, section);
    }
  }
  if (!format) t.fail("no $MeshFormat section (not a Gmsh MSH file?)");
  mesh.dimension = tetrahedra.empty() ? 2 : 3;
  mesh.cells = tetrahedra.empty() ? triangles : tetrahedra;
  mesh.cell_line = tetrahedra.empty() ? triangle_line : tetrahedron_line;
  if (tetrahedra.empty()) {
    mesh.facets = lines;
    mesh.facet_group = line_group;
  } else {
    for (const auto& c : triangles) mesh.facets.push_back({c[0], c[1], c[2]});
    mesh.facet_group = triangle_group;
  }
  if (mesh.cells.empty()) t.fail("no triangles nor tetrahedra in the mesh");
  mesh.cell_file.assign(1, path);
  mesh.point_file = path;
  return mesh;
}

bool is_keyword(const std::string& s) { return !s.empty() && std::isalpha(static_cast<unsigned char>(s[0])); }

SimplexMesh read_medit(const std::string& path) {
  Tokens t(path, true);
  SimplexMesh mesh;
  std::vector<std::array<int, 4>> triangles, tetrahedra;
  std::vector<int> triangle_line, tetrahedron_line;
  int dimension = 0;
  bool ended = false;
  while (!t.done() && !ended) {
    const int line = t.line();
    const std::string word = t.next("a keyword");
    if (!is_keyword(word)) t.fail("expected a keyword (Vertices, Triangles, Tetrahedra...), got \"" + word + "\"", line);
    if (word == "MeshVersionFormatted") {
      t.integer("the format version");
    } else if (word == "Dimension") {
      dimension = int(t.integer("the dimension"));
      if (dimension != 2 && dimension != 3) t.fail("dimension must be 2 or 3, got " + std::to_string(dimension), line);
    } else if (word == "Vertices") {
      if (!dimension) t.fail("Vertices before Dimension", line);
      const long count = t.integer("the number of vertices");
      if (count < 0) t.fail("negative vertex count", line);
      for (long k = 0; k < count; ++k) {
        const int vertex_line = t.line();
        Vec3 p = Vec3::Zero();
        for (int a = 0; a < dimension; ++a) p[a] = t.real("a vertex's coordinates");
        t.integer("a vertex's reference");
        mesh.points.push_back(p);
        mesh.point_line.push_back(vertex_line);
      }
    } else if (word == "Triangles" || word == "Tetrahedra") {
      const int per = word == "Triangles" ? 3 : 4;
      const long count = t.integer("the number of elements");
      if (count < 0) t.fail("negative element count", line);
      for (long k = 0; k < count; ++k) {
        const int cell_line = t.line();
        std::array<int, 4> cell{0, 0, 0, 0};
        for (int v = 0; v < per; ++v) {
          const int node_line = t.line();
          const long id = t.integer("an element's vertices");
          if (id < 1 || id > long(mesh.points.size()))
            t.fail("vertex " + std::to_string(id) + " is not defined (missing node; " +
                   std::to_string(mesh.points.size()) + " vertices before this line)", node_line);
          cell[v] = int(id - 1);
        }
        t.integer("an element's reference");
        (per == 3 ? triangles : tetrahedra).push_back(cell);
        (per == 3 ? triangle_line : tetrahedron_line).push_back(cell_line);
      }
    } else if (word == "End") {
      ended = true;
    } else {  // a section we do not use: skip to the next keyword
      while (!t.done() && !is_keyword(t.peek())) t.next("");
    }
  }
  if (!dimension) t.fail("no Dimension keyword (not a Medit mesh?)");
  mesh.dimension = tetrahedra.empty() ? 2 : 3;
  mesh.cells = tetrahedra.empty() ? triangles : tetrahedra;
  mesh.cell_line = tetrahedra.empty() ? triangle_line : tetrahedron_line;
  if (mesh.cells.empty()) t.fail("no Triangles nor Tetrahedra in the mesh");
  mesh.cell_file.assign(1, path);
  mesh.point_file = path;
  return mesh;
}

SimplexMesh read_tetgen(const std::string& base) {
  SimplexMesh mesh;
  NodeIds ids;
  Tokens node(base + ".node", true);
  const long count = node.integer("the number of nodes");
  const int dim_line = node.line();
  const long dimension = node.integer("the dimension");
  const long attributes = node.integer("the number of attributes");
  const long markers = node.integer("the boundary marker flag");
  if (dimension != 2 && dimension != 3) node.fail("dimension must be 2 or 3, got " + std::to_string(dimension), dim_line);
  if (count < 0 || attributes < 0 || markers < 0 || markers > 1) node.fail("bad .node header", dim_line);
  for (long k = 0; k < count; ++k) {
    const int line = node.line();
    const long id = node.integer("a node index");
    Vec3 p = Vec3::Zero();
    for (int a = 0; a < dimension; ++a) p[a] = node.real("a node's coordinates");
    for (long a = 0; a < attributes; ++a) node.real("a node's attributes");
    if (markers) node.integer("a node's boundary marker");
    if (!ids.index.emplace(id, int(mesh.points.size())).second)
      node.fail("node " + std::to_string(id) + " is defined twice", line);
    mesh.points.push_back(p);
    mesh.point_line.push_back(line);
  }
  Tokens ele(base + ".ele", true);
  const long cells = ele.integer("the number of elements");
  const int per_line = ele.line();
  const long per = ele.integer("the nodes per element");
  const long cell_attributes = ele.integer("the number of attributes");
  const int corners = dimension == 3 ? 4 : 3;
  if (per < corners || cells < 0 || cell_attributes < 0)
    ele.fail("bad .ele header (" + std::to_string(per) + " nodes per element, need at least " + std::to_string(corners) + ")",
             per_line);
  for (long k = 0; k < cells; ++k) {
    const int line = ele.line();
    ele.integer("an element index");
    std::array<int, 4> cell{0, 0, 0, 0};
    for (long v = 0; v < per; ++v) {
      const int node_line = ele.line();
      const long id = ele.integer("an element's nodes");
      if (v < corners) cell[v] = ids.find(id, ele, node_line);
    }
    for (long a = 0; a < cell_attributes; ++a) ele.real("an element's attributes");
    mesh.cells.push_back(cell);
    mesh.cell_line.push_back(line);
  }
  if (mesh.cells.empty()) ele.fail("no elements");
  mesh.dimension = int(dimension);
  mesh.cell_file.assign(1, base + ".ele");
  mesh.point_file = base + ".node";
  return mesh;
}

}  // namespace opd
