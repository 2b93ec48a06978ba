#include "opd/mesh_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>
#include <unordered_map>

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
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE)
      fail("expected an integer (" + std::string(context) + "), got \"" + t + "\"", at_line);
    return v;
  }
  double real(const char* context) {
    const int at_line = line();
    const std::string& t = next(context);
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v))
      fail("expected a finite number (" + std::string(context) + "), got \"" + t + "\"", at_line);
    return v;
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

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Signed measure (times 2 or 6) of cell k.
double signed_measure(const SimplexMesh& m, int k) {
  const auto& c = m.cells[k];
  const Vec3 &a = m.points[c[0]], &b = m.points[c[1]], &d = m.points[c[2]];
  if (m.dimension == 2) return (b.x() - a.x()) * (d.y() - a.y()) - (b.y() - a.y()) * (d.x() - a.x());
  return (b - a).dot((d - a).cross(m.points[c[3]] - a));
}

// One orientation for all cells: flip all if the mesh is negatively oriented;
// an element against the majority is inverted, a flat one degenerate.
void orient(SimplexMesh& m, const std::string& name) {
  const int n = int(m.cells.size());
  int positive = 0;
  double scale = 0;
  for (const Vec3& p : m.points) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  for (int k = 0; k < n; ++k) positive += signed_measure(m, k) > 0;
  const bool flip = 2 * positive < n;
  const char* kind = m.dimension == 2 ? "triangle" : "tetrahedron";
  for (int k = 0; k < n; ++k) {
    const double s = signed_measure(m, k);
    const auto& c = m.cells[k];
    double extent = 0;
    for (int v = 0; v <= m.dimension; ++v) extent = std::max(extent, (m.points[c[v]] - m.points[c[0]]).norm());
    const std::string at = m.cell_file[0] + ":" + std::to_string(m.cell_line[k]) + ": ";
    if (!(std::abs(s) > 1e-13 * std::pow(extent, m.dimension)))
      throw std::invalid_argument(at + kind + " " + std::to_string(k + 1) + " is degenerate (zero " +
                                  (m.dimension == 2 ? "area)" : "volume)"));
    if ((s > 0) == flip)
      throw std::invalid_argument(at + kind + " " + std::to_string(k + 1) + " is inverted (its orientation disagrees with " +
                                  std::to_string(flip ? n - positive : positive) + " of the " + std::to_string(n) +
                                  " elements)");
  }
  if (flip)
    for (auto& c : m.cells) std::swap(c[0], c[1]);
  (void)name;
}

// Where node p / element k was read ("FILE:LINE"), for messages. A mesh built
// in code may have no point lines: then the node is named by its index.
std::string node_at(const SimplexMesh& m, int p) {
  if (p < int(m.point_line.size()) && !m.point_file.empty()) return m.point_file + ":" + std::to_string(m.point_line[p]);
  return m.cell_file[0] + ": node " + std::to_string(p + 1);
}
std::string element_at(const SimplexMesh& m, int k) { return m.cell_file[0] + ":" + std::to_string(m.cell_line[k]); }

template <int D>
Vec<D> point(const SimplexMesh& m, int p) {
  return m.points[p].head<D>();
}

template <int D>
Box<D> element_box(const SimplexMesh& m, int k) {
  Box<D> b{point<D>(m, m.cells[k][0]), point<D>(m, m.cells[k][0])};
  for (int v = 1; v <= D; ++v) {
    b.lo = b.lo.cwiseMin(point<D>(m, m.cells[k][v]));
    b.hi = b.hi.cwiseMax(point<D>(m, m.cells[k][v]));
  }
  return b;
}

// Two nodes used by elements at one position (within 1e-12 of the mesh's
// extent): the elements on them overlap or are stacked (the fuzz_mesh_reader
// finding: triangles (1,2,3) and (1,2,4) with nodes 3 and 4 coincident share
// edge (1,2) as if it were interior, and the domain counted their area twice).
// Found through a box index of the nodes: O(n) for a mesh, not all pairs.
template <int D>
void check_coincident_nodes(const SimplexMesh& m) {
  std::vector<int> used;
  for (const auto& c : m.cells)
    for (int v = 0; v <= D; ++v) used.push_back(c[v]);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::vector<Box<D>> boxes;
  for (int p : used) boxes.push_back(Box<D>{point<D>(m, p), point<D>(m, p)});
  Box<D> bounds = boxes[0];
  for (const Box<D>& b : boxes) {
    bounds.lo = bounds.lo.cwiseMin(b.lo);
    bounds.hi = bounds.hi.cwiseMax(b.hi);
  }
  const double tolerance = 1e-12 * (bounds.hi - bounds.lo).maxCoeff();
  const BoxIndex<D> index(boxes);
  std::vector<int> found;
  // Report the pair whose later node comes first in the file: the error names
  // the first line a user would have to look at.
  int worst_second = -1, worst_first = -1;
  for (int k = 0; k < int(used.size()); ++k) {
    const Vec<D> margin = Vec<D>::Constant(tolerance);
    index.overlapping(Box<D>{boxes[k].lo - margin, boxes[k].hi + margin}, found);
    for (int j : found) {
      if (j >= k) continue;  // each pair once, k the later node (used is ascending)
      if (worst_second < 0 || used[k] < worst_second || (used[k] == worst_second && used[j] < worst_first)) {
        worst_second = used[k];
        worst_first = used[j];
      }
    }
  }
  if (worst_second >= 0)
    throw std::invalid_argument(node_at(m, worst_second) + ": this node coincides with the node at " +
                                node_at(m, worst_first) + " (within 1e-12 of the mesh's extent) and both are used by "
                                "elements: elements on duplicated nodes overlap or are disconnected; merge the nodes");
}

// Two elements on the same set of nodes (in any order).
void check_duplicate_elements(const SimplexMesh& m) {
  const int corners = m.dimension + 1;
  std::vector<std::pair<std::array<int, 4>, int>> keys;
  for (int k = 0; k < int(m.cells.size()); ++k) {
    std::array<int, 4> key = m.cells[k];
    if (corners == 3) key[3] = -1;  // unused slot: equal for all triangles
    std::sort(key.begin(), key.end());
    keys.push_back({key, k});
  }
  std::sort(keys.begin(), keys.end());
  int first = -1, second = -1;
  for (std::size_t a = 1; a < keys.size(); ++a)
    if (keys[a].first == keys[a - 1].first && (second < 0 || keys[a].second < second)) {
      first = keys[a - 1].second;
      second = keys[a].second;
    }
  if (second >= 0)
    throw std::invalid_argument(element_at(m, second) + ": this element uses the same nodes as the element at " +
                                element_at(m, first) + " (duplicate element)");
}

// Whether two simplices (D + 1 vertices each) have intersecting interiors, by
// the separating axis theorem: convex polytopes have disjoint interiors iff
// some axis has the one's projection wholly on one side of the other's, and
// the candidate axes (the facet normals of their Minkowski difference) are the
// facet normals of both and, in 3D, the cross products of an edge of each.
// Projections that overlap by rounding only count as separated, so elements
// sharing a facet, an edge or a vertex (identical projections of the shared
// points, up to the rounding of the axis) are not overlapping. An axis from
// two vectors u, v is n = u x v; its direction is known to about
// eps |u| |v| / |n|, so the tolerance grows as the two vectors get parallel.
template <int D>
bool interiors_overlap(const std::array<Vec<D>, D + 1>& a_world, const std::array<Vec<D>, D + 1>& b_world) {
  // Coordinates relative to one vertex: rounding is relative to the pair's size,
  // not to the distance from the origin (shared points still map to equal values).
  const Vec<D> origin = a_world[0];
  std::array<Vec<D>, D + 1> a, b;
  double scale = 0, magnitude = 0;
  for (int v = 0; v <= D; ++v) {
    a[v] = a_world[v] - origin;
    b[v] = b_world[v] - origin;
    scale = std::max({scale, a[v].norm(), b[v].norm()});
    magnitude = std::max({magnitude, a_world[v].cwiseAbs().maxCoeff(), b_world[v].cwiseAbs().maxCoeff()});
  }
  constexpr double eps = std::numeric_limits<double>::epsilon();
  // Translating by `origin` rounds by eps * magnitude; an axis adds its own error.
  auto separates = [&](const Vec<D>& n, double quality) {
    const double tolerance = 64 * eps * scale / quality + 4 * eps * magnitude;
    double a_lo = INFINITY, a_hi = -INFINITY, b_lo = INFINITY, b_hi = -INFINITY;
    for (int v = 0; v <= D; ++v) {
      const double pa = n.dot(a[v]), pb = n.dot(b[v]);
      a_lo = std::min(a_lo, pa);
      a_hi = std::max(a_hi, pa);
      b_lo = std::min(b_lo, pb);
      b_hi = std::max(b_hi, pb);
    }
    return a_hi - b_lo <= tolerance || b_hi - a_lo <= tolerance;
  };
  if constexpr (D == 2) {
    for (const auto* s : {&a, &b})
      for (int v = 0; v < 3; ++v) {
        const Vec2 e = (*s)[(v + 1) % 3] - (*s)[v];
        if (separates(Vec2(e.y(), -e.x()) / e.norm(), 1)) return false;
      }
    return true;
  } else {
    static constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    auto axis = [&](const Vec3& u, const Vec3& v, bool skip_parallel) {
      const Vec3 n = u.cross(v);
      const double length = n.norm(), quality = length / (u.norm() * v.norm());
      // Nearly parallel edges span no facet of the Minkowski difference worth
      // testing (exactly parallel ones span none); their n is mostly rounding.
      if (!(quality > (skip_parallel ? 1e-6 : 0))) return false;
      return separates(n / length, quality);
    };
    for (const auto* s : {&a, &b})
      for (const auto& f : kFace)
        if (axis((*s)[f[1]] - (*s)[f[0]], (*s)[f[2]] - (*s)[f[0]], false)) return false;
    for (const auto& ea : kEdge)
      for (const auto& eb : kEdge)
        if (axis(a[ea[1]] - a[ea[0]], b[eb[1]] - b[eb[0]], true)) return false;
    return true;
  }
}

// Any two elements whose interiors intersect. Candidates are the pairs whose
// boxes overlap, from a box index of the elements (O(n k), k the elements near
// one), not all pairs.
template <int D>
void check_overlapping_elements(const SimplexMesh& m) {
  const int n = int(m.cells.size());
  std::vector<Box<D>> boxes;
  for (int k = 0; k < n; ++k) boxes.push_back(element_box<D>(m, k));
  const BoxIndex<D> index(boxes);
  std::vector<int> found;
  auto corners = [&](int k) {
    std::array<Vec<D>, D + 1> c;
    for (int v = 0; v <= D; ++v) c[v] = point<D>(m, m.cells[k][v]);
    return c;
  };
  for (int k = 0; k < n; ++k) {
    index.overlapping(boxes[k], found);
    const auto ck = corners(k);
    for (int j : found) {
      if (j <= k || !interiors_overlap<D>(ck, corners(j))) continue;
      throw std::invalid_argument(element_at(m, j) + ": elements at " + element_at(m, k) + " and " + element_at(m, j) +
                                  " overlap (their interiors intersect)");
    }
  }
}

// The checks of the header, after orient() (no flat element is left).
template <int D>
void check_overlaps(const SimplexMesh& m) {
  check_coincident_nodes<D>(m);
  check_duplicate_elements(m);
  check_overlapping_elements<D>(m);
}

// The physical groups of the mesh's boundary elements by their sorted nodes:
// tags the domain's boundary faces (BoundaryTag: id = index in the domain's
// boundary list, group = the element's physical tag or -1).
template <int D>
class FacetGroups {
 public:
  explicit FacetGroups(const SimplexMesh& mesh) {
    for (std::size_t k = 0; k < mesh.facets.size(); ++k) {
      std::array<int, D> key;
      for (int v = 0; v < D; ++v) key[v] = mesh.facets[k][v];
      std::sort(key.begin(), key.end());
      const int g = k < mesh.facet_group.size() ? mesh.facet_group[k] : -1;
      if (g >= 0) group_.emplace(key, g);  // the first element on these nodes
    }
  }
  BoundaryTagger<D> tagger() const {
    return [this, count = 0](const std::array<int, D>& face) mutable {
      std::array<int, D> key = face;
      std::sort(key.begin(), key.end());
      const auto it = group_.find(key);
      return BoundaryTag{count++, it == group_.end() ? -1 : it->second};
    };
  }

 private:
  std::map<std::array<int, D>, int> group_;
};

}  // namespace

SimplexMesh read_mesh_file(const std::string& path) {
  if (ends_with(path, ".msh")) return read_gmsh(path);
  if (ends_with(path, ".mesh")) return read_medit(path);
  if (ends_with(path, ".node") || ends_with(path, ".ele"))
    return read_tetgen(path.substr(0, path.rfind('.')));
  throw std::invalid_argument(path + ": unknown mesh format (extensions: .msh Gmsh 4 ASCII, .mesh Medit, "
                              ".node/.ele TetGen)");
}

int mesh_file_dimension(const std::string& path) { return read_mesh_file(path).dimension; }

Domain2 mesh_domain2(SimplexMesh mesh, const std::string& name) {
  if (mesh.dimension != 2)
    throw std::invalid_argument(name + ": a tetrahedral (3D) mesh where a 2D domain is needed");
  double z_lo = INFINITY, z_hi = -INFINITY, scale = 0;
  for (const auto& c : mesh.cells)
    for (int v = 0; v < 3; ++v) {
      z_lo = std::min(z_lo, mesh.points[c[v]].z());
      z_hi = std::max(z_hi, mesh.points[c[v]].z());
      scale = std::max(scale, mesh.points[c[v]].cwiseAbs().maxCoeff());
    }
  if (z_hi - z_lo > 1e-12 * scale)
    throw std::invalid_argument(name + ": the triangles do not lie in one plane z = constant (a surface mesh?)");
  orient(mesh, name);
  check_overlaps<2>(mesh);
  std::vector<Vec2> points;
  for (const Vec3& p : mesh.points) points.emplace_back(p.x(), p.y());
  std::vector<std::vector<int>> triangles;
  for (const auto& c : mesh.cells) triangles.push_back({c[0], c[1], c[2]});
  const FacetGroups<2> groups(mesh);
  return convex_polygons_domain(points, triangles, "mesh " + name, groups.tagger());
}

Domain3 mesh_domain3(SimplexMesh mesh, const std::string& name) {
  if (mesh.dimension != 3) throw std::invalid_argument(name + ": a triangle (2D) mesh where a 3D domain is needed");
  orient(mesh, name);
  check_overlaps<3>(mesh);
  const FacetGroups<3> groups(mesh);
  return tetrahedra_domain(mesh.points, mesh.cells, "mesh " + name, TetrahedraMerge::convex_pieces, groups.tagger());
}

Domain2 mesh_file_domain2(const std::string& path) { return mesh_domain2(read_mesh_file(path), path); }
Domain3 mesh_file_domain3(const std::string& path) { return mesh_domain3(read_mesh_file(path), path); }

}  // namespace opd
