#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include <Eigen/Dense>

#include "opd/polytopal_mesh.h"
#include "mesh_support.h"
#include "opd/domain_index.h"

namespace opd {
namespace {

// A vertex name: kind, feature id, then up to kMaxSites sorted site ids (-1 padded).
constexpr int kMaxSites = 5;
using Name = std::array<int, 3 + kMaxSites>;
enum NameKind { kSitesOnly = 0, kOnPlane = 1, kOnLine = 2, kOnPoint = 3, kUnique = 4 };

// Entities of a facet: a site j >= 0, or a domain plane p encoded -2 - p.
inline int plane_entity(int p) { return -2 - p; }
inline bool is_plane(int e) { return e <= -2; }
inline int plane_of(int e) { return -2 - e; }

// The domain's planes, lines and vertices, recognized across its pieces by
// rounded coefficients (see polytopal_mesh.h).
template <int D>
class DomainFeatures {
 public:
  explicit DomainFeatures(const Domain<D>& domain) : domain_(domain) {
    const Box<D>& b = domain.bounding_box();
    center_ = 0.5 * (b.lo + b.hi);
    extent_ = (b.hi - b.lo).maxCoeff();
  }

  // The domain plane holding the facet with vertices `v` (outward normal
  // `normal`, not normalized): the best-fitting plane of the pieces whose boxes
  // meet the facet's. `local` gets that plane's index in its piece (half-spaces,
  // then box faces 2 * axis + side).
  // `kind` gets the piece's tag of that plane (kDomainBoundary or
  // kInteriorFace): the kernel tags a facet by whichever coincident plane cut
  // it first, and a piece's box face (always kDomainBoundary) may lie on an
  // interface, so the facet's own tag is not used. Half-spaces win ties.
  int facet_plane(const std::vector<Vec<D>>& v, const Vec<D>& normal, int& local, int& kind) {
    Box<D> box{v[0], v[0]};
    for (const Vec<D>& p : v) {
      box.lo = box.lo.cwiseMin(p);
      box.hi = box.hi.cwiseMax(p);
    }
    const double pad = 1e-9 * extent_;
    box.lo.array() -= pad;
    box.hi.array() += pad;
    domain_.index().pieces.overlapping(box, found_);
    if (found_.empty())
      for (int k = 0; k < int(domain_.pieces().size()); ++k) found_.push_back(k);
    double best = INFINITY;
    HalfSpace<D> plane{Vec<D>::Zero(), 0};
    local = -1;
    const bool oriented = normal.norm() > 1e-12 * std::pow(extent_, D - 1);
    Vec<D> middle = Vec<D>::Zero();
    for (const Vec<D>& p : v) middle += p / double(v.size());
    for (int k : found_) {
      const ConvexPiece<D>& piece = domain_.pieces()[k];
      const int nh = int(piece.halfspaces.size());
      // The facet must lie in the piece: its planes (box faces too) may touch
      // another piece's only at a vertex.
      double outside = std::max(0.0, (piece.box.lo - middle).maxCoeff());
      outside = std::max(outside, (middle - piece.box.hi).maxCoeff());
      for (const HalfSpace<D>& h : piece.halfspaces) outside = std::max(outside, h.normal.dot(middle) - h.offset);
      for (int h = 0; h < nh + 2 * D; ++h) {
        HalfSpace<D> c;
        if (h < nh) {
          c = piece.halfspaces[h];
        } else {
          const int a = (h - nh) / 2, side = (h - nh) % 2;
          c.normal = Vec<D>::Zero();
          c.normal[a] = side ? 1 : -1;
          c.offset = side ? piece.box.hi[a] : -piece.box.lo[a];
        }
        double residual = 0;
        for (const Vec<D>& p : v) residual = std::max(residual, std::abs(c.normal.dot(p) - c.offset));
        // The part lies on the inner side (a facet of no area has no say).
        if (oriented && c.normal.dot(normal) < -0.5 * normal.norm()) residual += extent_;
        residual += outside;
        if (h >= nh) residual += 1e-12 * extent_;  // half-spaces win ties, in any piece order
        if (residual < best) {
          best = residual, plane = c, local = h;
          if (h < nh)
            kind = piece.halfspace_tag.empty() ? kDomainBoundary : piece.halfspace_tag[h];
          else
            kind = piece.box_tag[h - nh];
        }
      }
    }
    if (!(best < 1e-6 * extent_))
      throw std::invalid_argument("build_mesh: a cell facet lies on none of the domain's planes "
                                  "(diagram computed on another domain?)");
    return plane_id(plane);
  }

  int line(int a, int b) {
    if (a > b) std::swap(a, b);
    const auto cached = line_of_.find({a, b});
    if (cached != line_of_.end()) return cached->second;
    Vec3 na = Vec3::Zero(), nb = Vec3::Zero();
    na.template head<D>() = plane_[a].normal;
    nb.template head<D>() = plane_[b].normal;
    Vec3 d = na.cross(nb);
    int id = -1;
    if (d.norm() > 1e-9) {
      d = canonical(Vec3(d.normalized()));
      Eigen::Matrix3d m;
      m.row(0) = na;
      m.row(1) = nb;
      m.row(2) = d;
      Vec3 c = Vec3::Zero();
      c.template head<D>() = center_;
      const Vec3 rhs(plane_[a].offset, plane_[b].offset, d.dot(c));
      const Vec3 p = m.fullPivLu().solve(rhs);
      std::array<long long, 6> key;
      for (int k = 0; k < 3; ++k) {
        key[k] = std::llround(d[k] * 1e9);
        key[3 + k] = std::llround((p[k] - c[k]) / extent_ * 1e9);
      }
      id = int(lines_.emplace(key, int(lines_.size())).first->second);
    }
    line_of_[{a, b}] = id;
    return id;
  }

  // The domain vertex where the planes `p` (sorted) meet; -1 if they do not
  // meet in one point.
  int point(const std::vector<int>& p) {
    const auto cached = point_of_.find(p);
    if (cached != point_of_.end()) return cached->second;
    Eigen::Matrix<double, D, D> a = Eigen::Matrix<double, D, D>::Zero();
    Vec<D> rhs = Vec<D>::Zero();
    for (int k : p) {
      const HalfSpace<D>& h = plane_[k];
      a += h.normal * h.normal.transpose();
      rhs += h.normal * (h.offset - h.normal.dot(center_));
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> eig(a);
    int id = -1;
    if (eig.eigenvalues()[0] > 1e-6 * eig.eigenvalues()[D - 1]) {
      const Vec<D> x = center_ + a.ldlt().solve(rhs);
      std::array<long long, D> key;
      for (int k = 0; k < D; ++k) key[k] = std::llround((x[k] - center_[k]) / extent_ * 1e9);
      const auto ins = points_.emplace(key, int(point_.size()));
      if (ins.second) point_.push_back(x);
      id = ins.first->second;
    }
    point_of_[p] = id;
    return id;
  }
  const Vec<D>& point_position(int id) const { return point_[id]; }
  double extent() const { return extent_; }

 private:
  template <int E>
  static Vec<E> canonical(Vec<E> n) {
    for (int k = 0; k < E; ++k)
      if (std::abs(n[k]) > 1e-6) {
        if (n[k] < 0) n = -n;
        break;
      }
    return n;
  }
  int plane_id(HalfSpace<D> h) {
    const double length = h.normal.norm();
    h.normal /= length;
    h.offset /= length;
    const Vec<D> n = canonical<D>(h.normal);
    if (n.dot(h.normal) < 0) h.offset = -h.offset;
    h.normal = n;
    std::array<long long, D + 1> key;
    for (int k = 0; k < D; ++k) key[k] = std::llround(n[k] * 1e9);
    key[D] = std::llround((h.offset - n.dot(center_)) / extent_ * 1e9);
    const auto ins = planes_.emplace(key, int(plane_.size()));
    if (ins.second) plane_.push_back(h);
    return ins.first->second;
  }

  const Domain<D>& domain_;
  Vec<D> center_;
  double extent_;
  std::vector<int> found_;
  std::map<std::array<long long, D + 1>, int> planes_;
  std::vector<HalfSpace<D>> plane_;
  std::map<std::array<long long, 6>, int> lines_;
  std::map<std::pair<int, int>, int> line_of_;
  std::map<std::array<long long, D>, int> points_;
  std::vector<Vec<D>> point_;
  std::map<std::vector<int>, int> point_of_;
};

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  bool unite(int a, int b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    if (b < a) std::swap(a, b);
    parent[b] = a;  // the lower id is the representative: deterministic
    return true;
  }
};

// A face of a cell being assembled: its entity (neighbour site or domain
// plane) and its node loop.
struct CellFace {
  int entity;       // site, or plane entity
  int local_plane;  // boundary: the plane's index in its piece (convex-domain tags)
  bool boundary;    // the diagram's kDomainBoundary
  std::vector<int> nodes;
};

// Removes repeated consecutive nodes of a loop (cyclically).
void drop_repeats(std::vector<int>& v) {
  std::size_t write = 0;
  for (std::size_t r = 0; r < v.size(); ++r)
    if (write == 0 || v[write - 1] != v[r]) v[write++] = v[r];
  while (write > 1 && v[write - 1] == v[0]) --write;
  v.resize(write);
}

// 3D: the fragments of one face (same entity: the parts of a cell split by
// the domain's piece interfaces) merged into polygons: shared edges cancel,
// the rest chain into loops. Records, per node on a piece interface, the
// largest number of one cell's faces it lies on.
template <int D>
int merge_fragments(std::vector<CellFace>& faces, const std::vector<Vec<D>>& position,
                    const std::vector<char>& node_interior, std::vector<int>& max_degree) {
  int inserted = 0;
  std::map<int, std::vector<int>> by_entity;
  for (std::size_t k = 0; k < faces.size(); ++k) by_entity[faces[k].entity].push_back(int(k));
  std::vector<CellFace> out;
  for (const auto& group : by_entity) {
    const std::vector<int>& g = group.second;
    if (g.size() == 1) {
      out.push_back(faces[g[0]]);
      continue;
    }
    // Merged convex pieces need not meet facet to facet: a fragment's edge
    // along an interface may hold another fragment's vertex (a T-junction).
    // Split such edges at those vertices so that shared edges cancel.
    std::vector<int> group_nodes;
    for (int k : g) group_nodes.insert(group_nodes.end(), faces[k].nodes.begin(), faces[k].nodes.end());
    std::sort(group_nodes.begin(), group_nodes.end());
    group_nodes.erase(std::unique(group_nodes.begin(), group_nodes.end()), group_nodes.end());
    for (int k : g) {
      std::vector<int>& v = faces[k].nodes;
      std::vector<int> split;
      std::vector<std::pair<double, int>> on;
      for (std::size_t j = 0; j < v.size(); ++j) {
        split.push_back(v[j]);
        const Vec<D> &a = position[v[j]], &b = position[v[(j + 1) % v.size()]];
        const double length2 = (b - a).squaredNorm();
        if (!(length2 > 0)) continue;
        on.clear();
        for (int w : group_nodes) {
          if (w == v[j] || w == v[(j + 1) % v.size()]) continue;
          const double t = (position[w] - a).dot(b - a) / length2;
          if (t <= 1e-9 || t >= 1 - 1e-9) continue;
          if ((a + t * (b - a) - position[w]).squaredNorm() < 1e-18 * length2) on.push_back({t, w});
        }
        std::sort(on.begin(), on.end());
        for (const auto& t : on) split.push_back(t.second);
        inserted += int(on.size());
      }
      v = split;
    }
    std::map<std::pair<int, int>, int> directed;  // edge -> multiplicity
    for (int k : g) {
      const std::vector<int>& v = faces[k].nodes;
      for (std::size_t j = 0; j < v.size(); ++j) ++directed[{v[j], v[(j + 1) % v.size()]}];
    }
    std::vector<std::pair<int, int>> left;
    for (const auto& e : directed) {
      const auto back = directed.find({e.first.second, e.first.first});
      const int cancel = back == directed.end() ? 0 : back->second;
      for (int r = cancel; r < e.second; ++r) left.push_back(e.first);
    }
    std::vector<char> used(left.size(), 0);
    for (std::size_t s = 0; s < left.size(); ++s) {
      if (used[s]) continue;
      CellFace f = faces[g[0]];
      f.nodes.clear();
      std::size_t e = s;
      while (true) {
        used[e] = 1;
        f.nodes.push_back(left[e].first);
        const int w = left[e].second;
        if (w == left[s].first) break;
        std::size_t next = left.size();
        // Edges are sorted: those leaving w form a run.
        auto it = std::lower_bound(left.begin(), left.end(), std::make_pair(w, -1));
        for (; it != left.end() && it->first == w; ++it)
          if (!used[it - left.begin()]) {
            next = std::size_t(it - left.begin());
            break;
          }
        if (next == left.size()) break;  // open chain: kept as far as it goes (check_mesh reports it)
        e = next;
      }
      if (f.nodes.size() >= 3) out.push_back(f);
    }
  }
  faces.swap(out);
  // Per interface node, the largest number of one cell's faces it lies on.
  std::map<int, int> degree;
  for (const CellFace& f : faces)
    for (int v : f.nodes)
      if (node_interior[v]) ++degree[v];
  for (const auto& d : degree) max_degree[d.first] = std::max(max_degree[d.first], d.second);
  return inserted;
}

// Mid-edge interface nodes (on at most two faces of every cell that has
// them) leave the loops.
void drop_mid_edge_nodes(std::vector<CellFace>& faces, const std::vector<char>& node_interior,
                         const std::vector<int>& max_degree) {
  std::vector<CellFace> out;
  for (CellFace& f : faces) {
    std::vector<int> kept;
    for (int v : f.nodes)
      if (!node_interior[v] || max_degree[v] >= 3) kept.push_back(v);
    f.nodes = kept;
    if (f.nodes.size() >= 3) out.push_back(std::move(f));
  }
  faces.swap(out);
}

}  // namespace

template <int D>
PolytopalMesh<D> build_mesh(const PowerDiagram<D>& diagram, const Domain<D>& domain, MeshBuildReport* report_out) {
  MeshBuildReport report;
  DomainFeatures<D> features(domain);
  const int n = diagram.size();
  report.sites = n;

  // 1. Name every vertex of every part.
  struct Instance {
    Name name;
    int cell, vertex;  // vertex index in the cell's arrays
    bool interior;     // on a facet between two pieces of the domain (kInteriorFace)
    bool boundary;     // on a boundary facet
  };
  std::vector<Instance> instance;
  std::vector<int> cell_first_instance(n + 1, 0);
  // Per facet of every cell (in the cell's facet order): entity and local plane.
  std::vector<int> facet_entity, facet_local, facet_kind, cell_first_facet(n + 1, 0);
  int unique_names = 0;
  std::vector<Vec<D>> pts;
  std::vector<std::array<int, 4>> vertex_entity;  // (vertex in part, entity, interior facet, boundary facet)
  std::vector<int> sites, planes;
  std::vector<std::pair<int, int>> adjacent;
  const double weld_tolerance = 1e-11 * features.extent();
  for (int i = 0; i < n; ++i) {
    cell_first_instance[i] = int(instance.size());
    cell_first_facet[i] = int(facet_entity.size());
    const CellView<D> cell = diagram.cell(i);
    if (cell.empty) {
      ++report.empty_sites;
      continue;
    }
    report.degenerate_cells += cell.degenerate;
    if (cell.part_count > 1) ++report.merged_sites;
    for (int p = 0; p < std::max(cell.part_count, 1); ++p) {
      const CellView<D> part = cell.part(p);
      const int vertex_base = int(part.vertex - cell.vertex);
      vertex_entity.clear();
      for (int k = 0; k < part.facet_count; ++k) {
        const Facet& f = part.facet[k];
        int entity = f.neighbor, local = -1;
        pts.clear();
        Vec<D> normal = Vec<D>::Zero();
        if constexpr (D == 2) {
          const Vec2 &a = part.vertex[k], &b = part.vertex[(k + 1) % part.vertex_count];
          pts = {a, b};
          normal = Vec2(b.y() - a.y(), a.x() - b.x());
        } else {
          for (int j = 0; j < f.size; ++j) pts.push_back(part.vertex[part.loop[f.first + j]]);
          Vec3 area = Vec3::Zero();
          for (int j = 1; j + 1 < f.size; ++j) area += (pts[j] - pts[0]).cross(pts[j + 1] - pts[0]);
          normal = area;
        }
        int kind = f.neighbor, plane_kind = f.neighbor;
        if (entity < 0) entity = plane_entity(features.facet_plane(pts, normal, local, plane_kind));
        // A facet of no measure keeps the kernel's tag (its plane is any through its point).
        if (f.measure > 1e-12 * std::pow(features.extent(), D - 1)) kind = plane_kind;
        facet_entity.push_back(entity);
        facet_local.push_back(local);
        facet_kind.push_back(kind);
        const int interior = kind == kInteriorFace, boundary = kind == kDomainBoundary;
        if constexpr (D == 2) {
          vertex_entity.push_back({k, entity, interior, boundary});
          vertex_entity.push_back({(k + 1) % part.vertex_count, entity, interior, boundary});
        } else {
          for (int j = 0; j < f.size; ++j) vertex_entity.push_back({part.loop[f.first + j], entity, interior, boundary});
        }
      }
      std::sort(vertex_entity.begin(), vertex_entity.end());
      vertex_entity.erase(std::unique(vertex_entity.begin(), vertex_entity.end()), vertex_entity.end());
      std::size_t at = 0;
      for (int v = 0; v < part.vertex_count; ++v) {
        sites.assign(1, i);
        planes.clear();
        bool interior = false, on_boundary = false;
        while (at < vertex_entity.size() && vertex_entity[at][0] == v) {
          interior |= vertex_entity[at][2] != 0;
          on_boundary |= vertex_entity[at][3] != 0;
          const int e = vertex_entity[at++][1];
          if (is_plane(e))
            planes.push_back(plane_of(e));
          else
            sites.push_back(e);
        }
        std::sort(sites.begin(), sites.end());
        sites.erase(std::unique(sites.begin(), sites.end()), sites.end());
        std::sort(planes.begin(), planes.end());
        Name name;
        name.fill(-1);
        name[0] = kSitesOnly;
        if (!planes.empty()) {
          const int np = int(planes.size());
          if (np == 1) {
            name[0] = kOnPlane, name[1] = planes[0];
          } else if (D == 3 && np == 2) {
            name[0] = kOnLine, name[1] = features.line(planes[0], planes[1]);
          } else {
            const int point = features.point(planes);
            if (point >= 0) {
              name[0] = kOnPoint, name[1] = point;
              sites.clear();  // a domain vertex: one node whatever cells meet there
            } else if (D == 3) {
              name[0] = kOnLine, name[1] = features.line(planes[0], planes[1]);
            } else {
              name[1] = -1;
            }
          }
          if (name[1] < 0) name[0] = kUnique, name[1] = unique_names++;
        }
        if (int(sites.size()) > kMaxSites) {
          name[0] = kUnique, name[1] = unique_names++;
          sites.clear();
        }
        name[2] = int(sites.size());
        for (std::size_t s = 0; s < sites.size(); ++s) name[3 + s] = sites[s];
        instance.push_back({name, i, vertex_base + v, interior, on_boundary});
      }
      // Vertices their facets do not pin down (where more than D planes meet,
      // clipping leaves copies joined by edges of no length): named as their
      // nearest neighbour along an edge of the part that is pinned down, if
      // within the welding distance (a farther one is a real vertex whose name
      // is merely short: welding or the checks deal with it).
      const int inst0 = int(instance.size()) - part.vertex_count;
      auto determined = [&](const Name& m) {
        switch (m[0]) {
          case kOnPoint: return true;
          case kSitesOnly: return m[2] >= D + 1;
          case kOnPlane: return m[2] >= D;
          case kOnLine: return m[2] >= 2;
          default: return false;
        }
      };
      bool any = false;
      for (int v = 0; v < part.vertex_count && !any; ++v) any = !determined(instance[inst0 + v].name);
      if (!any) continue;
      adjacent.clear();
      if constexpr (D == 2) {
        for (int v = 0; v < part.vertex_count; ++v) {
          adjacent.push_back({v, (v + 1) % part.vertex_count});
          adjacent.push_back({(v + 1) % part.vertex_count, v});
        }
      } else {
        for (int k = 0; k < part.facet_count; ++k) {
          const Facet& f = part.facet[k];
          for (int j = 0; j < f.size; ++j) {
            const int a = part.loop[f.first + j], b = part.loop[f.first + (j + 1) % f.size];
            adjacent.push_back({a, b});
            adjacent.push_back({b, a});
          }
        }
      }
      std::sort(adjacent.begin(), adjacent.end());
      for (int pass = 0; pass < 4; ++pass) {
        bool changed = false;
        for (int v = 0; v < part.vertex_count; ++v) {
          if (determined(instance[inst0 + v].name)) continue;
          int best = -1;
          double best_distance = INFINITY;
          for (auto it = std::lower_bound(adjacent.begin(), adjacent.end(), std::make_pair(v, -1));
               it != adjacent.end() && it->first == v; ++it) {
            const int w = it->second;
            if (!determined(instance[inst0 + w].name)) continue;
            const double d = (part.vertex[v] - part.vertex[w]).norm();
            if (d < best_distance && d <= weld_tolerance) best_distance = d, best = w;
          }
          if (best < 0) continue;
          instance[inst0 + v].name = instance[inst0 + best].name;
          instance[inst0 + v].interior = instance[inst0 + v].interior || instance[inst0 + best].interior;
          ++report.degenerate_vertices;
          changed = true;
        }
        if (!changed) break;
      }
    }
  }
  cell_first_instance[n] = int(instance.size());
  cell_first_facet[n] = int(facet_entity.size());

  // 2. Nodes: one per name, numbered by first appearance.
  std::vector<int> order(instance.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return instance[a].name < instance[b].name || (instance[a].name == instance[b].name && a < b);
  });
  std::vector<int> node_of(instance.size(), -1);
  std::vector<int> group_first;  // per group: its first instance (lowest index)
  std::vector<int> group_of(instance.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k == 0 || instance[order[k]].name != instance[order[k - 1]].name) group_first.push_back(order[k]);
    group_of[order[k]] = int(group_first.size()) - 1;
  }
  // Renumber groups by first appearance.
  std::vector<int> group_rank(group_first.size());
  {
    std::vector<int> g(group_first.size());
    std::iota(g.begin(), g.end(), 0);
    std::sort(g.begin(), g.end(), [&](int a, int b) { return group_first[a] < group_first[b]; });
    for (std::size_t r = 0; r < g.size(); ++r) group_rank[g[r]] = int(r);
  }
  const int raw_nodes = int(group_first.size());
  for (std::size_t k = 0; k < instance.size(); ++k) node_of[k] = group_rank[group_of[k]];
  std::vector<Vec<D>> raw_position(raw_nodes, Vec<D>::Zero());
  std::vector<int> raw_count(raw_nodes, 0);
  std::vector<char> unmatched(raw_nodes, 0);
  for (std::size_t k = 0; k < instance.size(); ++k) {
    const int v = node_of[k];
    raw_position[v] += diagram.cell(instance[k].cell).vertex[instance[k].vertex];
    ++raw_count[v];
  }
  for (int v = 0; v < raw_nodes; ++v) raw_position[v] /= raw_count[v];
  // A name is matched when every site it names uses it.
  for (std::size_t a = 0; a < order.size();) {
    std::size_t b = a;
    while (b < order.size() && instance[order[b]].name == instance[order[a]].name) ++b;
    const Name& name = instance[order[a]].name;
    const int v = node_of[order[a]];
    if (name[0] == kOnPoint) raw_position[v] = features.point_position(name[1]);
    if (name[0] == kUnique) unmatched[v] = 1;
    bool interior = false;
    for (std::size_t c = a; c < b; ++c) interior |= instance[order[c]].interior;
    if (interior) {  // piece-interface vertices are dropped where virtual
      a = b;
      continue;
    }
    for (int s = 0; s < name[2] && !unmatched[v]; ++s) {
      const int site = name[3 + s];
      if (diagram.empty(site)) continue;
      bool used = false;
      for (std::size_t c = a; c < b && !used; ++c) used = instance[order[c]].cell == site;
      if (!used) unmatched[v] = 1;
    }
    a = b;
  }
  for (char u : unmatched) report.unmatched_names += u;

  // 3. Fallback: weld nodes closer than 1e-11 of the extent.
  UnionFind weld(raw_nodes);
  {
    const std::vector<std::pair<int, int>> close = close_pairs<D>(raw_position, weld_tolerance);
    for (const auto& pr : close) {
      report.welded_nodes += weld.unite(pr.first, pr.second);
    }
  }
  std::vector<int> final_of(raw_nodes, -1);
  PolytopalMesh<D> mesh;
  {
    std::vector<int> count;
    for (int v = 0; v < raw_nodes; ++v) {
      const int r = weld.find(v);
      if (final_of[r] < 0) {
        final_of[r] = int(mesh.node.size());
        mesh.node.push_back(Vec<D>::Zero());
        count.push_back(0);
      }
      final_of[v] = final_of[r];
      mesh.node[final_of[v]] += raw_position[v];
      ++count[final_of[v]];
    }
    for (std::size_t v = 0; v < mesh.node.size(); ++v) mesh.node[v] /= count[v];
  }
  auto node_at = [&](int instance_index) { return final_of[node_of[instance_index]]; };

  // 4. Cells and faces.
  std::vector<char> node_interior(mesh.node.size(), 0), node_corner(mesh.node.size(), 0);
  for (std::size_t k = 0; k < instance.size(); ++k) {
    if (instance[k].interior) node_interior[node_at(int(k))] = 1;
    // A domain vertex on the boundary stays (boundary tags change there).
    if (instance[k].boundary && instance[k].name[0] == kOnPoint) node_corner[node_at(int(k))] = 1;
  }
  std::unordered_map<std::uint64_t, int> edge_face;  // 2D
  std::map<std::vector<int>, int> polygon_face;      // 3D: sorted nodes
  std::vector<char> face_boundary;                    // the diagram called it boundary
  std::vector<int> face_local;
  std::vector<int> sorted_nodes;
  auto add_face = [&](int cell, const std::vector<int>& nodes, const CellFace& pf) {
    const int size = int(nodes.size());
    int id;
    bool fresh = false;
    if constexpr (D == 2) {
      const std::uint64_t key = (std::uint64_t(std::min(nodes[0], nodes[1])) << 32) | std::uint64_t(std::max(nodes[0], nodes[1]));
      const auto ins = edge_face.emplace(key, mesh.face_count());
      id = ins.first->second;
      fresh = ins.second;
    } else {
      sorted_nodes = nodes;
      std::sort(sorted_nodes.begin(), sorted_nodes.end());
      const auto ins = polygon_face.emplace(sorted_nodes, mesh.face_count());
      id = ins.first->second;
      fresh = ins.second;
    }
    if (fresh) {
      mesh.face_node.insert(mesh.face_node.end(), nodes.begin(), nodes.end());
      mesh.face_start.push_back(int(mesh.face_node.size()));
      mesh.face_cell.push_back({cell, -1});
      face_boundary.push_back(pf.boundary);
      face_local.push_back(pf.local_plane);
      return id;
    }
    // Seen from the other side: reversed if its first node's successor differs.
    const int* stored = &mesh.face_node[mesh.face_start[id]];
    bool reversed;
    if constexpr (D == 2) {
      reversed = stored[0] == nodes[1];
    } else {
      int at = 0;
      while (at < size && stored[at] != nodes[0]) ++at;
      reversed = at < size && stored[(at + size - 1) % size] == nodes[1];
    }
    if (mesh.face_cell[id][1] < 0 && mesh.face_cell[id][0] != cell) mesh.face_cell[id][1] = cell;
    return reversed ? ~id : id;
  };

  std::vector<std::vector<CellFace>> cell_faces(n);
  std::vector<int> max_degree(mesh.node.size(), 0);
  for (int i = 0; i < n; ++i) {
    const CellView<D> cell = diagram.cell(i);
    if (cell.empty) continue;
    // The cell's non-interior facets as node lists.
    std::vector<CellFace>& faces = cell_faces[i];
    int facet_index = cell_first_facet[i];
    for (int p = 0; p < std::max(cell.part_count, 1); ++p) {
      const CellView<D> part = cell.part(p);
      const int vertex_base = int(part.vertex - cell.vertex);
      // Instances are in vertex order per cell.
      const int inst0 = cell_first_instance[i] + vertex_base;
      for (int k = 0; k < part.facet_count; ++k, ++facet_index) {
        const Facet& f = part.facet[k];
        const int kind = facet_kind[facet_index];
        if (kind == kInteriorFace) continue;
        CellFace pf{facet_entity[facet_index], facet_local[facet_index], kind == kDomainBoundary, {}};
        if constexpr (D == 2) {
          pf.nodes = {node_at(inst0 + k), node_at(inst0 + (k + 1) % part.vertex_count)};
        } else {
          for (int j = 0; j < f.size; ++j) pf.nodes.push_back(node_at(inst0 + part.loop[f.first + j]));
        }
        drop_repeats(pf.nodes);
        if (int(pf.nodes.size()) < (D == 2 ? 2 : 3)) {
          ++report.dropped_faces;
          continue;
        }
        faces.push_back(std::move(pf));
      }
    }
    if constexpr (D == 3) report.interface_junctions += merge_fragments<D>(faces, mesh.node, node_interior, max_degree);
  }
  if constexpr (D == 3) {
    // Fallback: a node of one cell on another's face edge (names that did not
    // match, in degenerate configurations) joins that edge.
    std::vector<char> used(mesh.node.size(), 0);
    double total = 0;
    int count = 0;
    for (int i = 0; i < n; ++i) {
      drop_mid_edge_nodes(cell_faces[i], node_interior, max_degree);
      for (const CellFace& f : cell_faces[i])
        for (std::size_t j = 0; j < f.nodes.size(); ++j) {
          used[f.nodes[j]] = 1;
          total += (mesh.node[f.nodes[j]] - mesh.node[f.nodes[(j + 1) % f.nodes.size()]]).norm();
          ++count;
        }
    }
    const SegmentNodes<D> on_segment(mesh.node, used, std::max(count ? total / count : 1.0, 1e-9 * features.extent()));
    std::vector<std::pair<double, int>> inside;
    for (int i = 0; i < n; ++i)
      for (CellFace& f : cell_faces[i]) {
        std::vector<int> loop;
        for (std::size_t j = 0; j < f.nodes.size(); ++j) {
          loop.push_back(f.nodes[j]);
          on_segment.find(f.nodes[j], f.nodes[(j + 1) % f.nodes.size()], inside);
          for (const auto& t : inside) loop.push_back(t.second);
          report.inserted_nodes += int(inside.size());
        }
        f.nodes = loop;
      }
  }
  for (int i = 0; i < n; ++i) {
    if (diagram.empty(i)) continue;
    std::vector<CellFace>& faces = cell_faces[i];
    std::vector<std::vector<int>> pieces;  // per piece, its faces (indices into `faces`)
    std::vector<std::vector<int>> loops;   // 2D: per piece, its outer loop's nodes
    if constexpr (D == 2) {
      // Chain the edges into loops; drop the loops' vertices where a piece
      // interface crosses a straight edge (same entity on both sides).
      std::vector<std::vector<int>> loop_edges;
      std::vector<double> loop_area;
      std::vector<char> used(faces.size(), 0);
      std::vector<CellFace> merged;
      for (std::size_t s0 = 0; s0 < faces.size(); ++s0) {
        if (used[s0]) continue;
        std::vector<int> edges;
        int e = int(s0);
        const int start = faces[s0].nodes[0];
        while (true) {
          used[e] = 1;
          edges.push_back(e);
          const int w = faces[e].nodes[1];
          if (w == start) break;
          int next = -1;
          for (std::size_t t = 0; t < faces.size() && next < 0; ++t)
            if (!used[t] && faces[t].nodes[0] == w) next = int(t);
          if (next < 0)
            throw std::runtime_error("build_mesh: the boundary of cell " + std::to_string(i) + " does not close (a bug)");
          e = next;
        }
        // Merge runs: a node reached by two edges of one entity, on a piece interface.
        const int m = int(edges.size());
        int first = 0;  // start the walk at a node that stays
        while (first < m && node_interior[faces[edges[first]].nodes[0]] && !node_corner[faces[edges[first]].nodes[0]] &&
               faces[edges[first]].entity == faces[edges[(first + m - 1) % m]].entity)
          ++first;
        std::vector<int> loop;
        if (first == m) first = 0;
        for (int r = 0; r < m; ++r) {
          const CellFace& cur = faces[edges[(first + r) % m]];
          if (r > 0 && node_interior[cur.nodes[0]] && !node_corner[cur.nodes[0]] && cur.entity == merged.back().entity) {
            merged.back().nodes[1] = cur.nodes[1];
            continue;
          }
          merged.push_back(cur);
          loop.push_back(int(merged.size()) - 1);
        }
        double area = 0;
        for (int k : loop) {
          const Vec2 &u = mesh.node[merged[k].nodes[0]], &w = mesh.node[merged[k].nodes[1]];
          area += u.x() * w.y() - u.y() * w.x();
        }
        loop_edges.push_back(loop);
        loop_area.push_back(0.5 * area);
      }
      faces.swap(merged);
      std::vector<int> outer;
      for (std::size_t l = 0; l < loop_edges.size(); ++l)
        if (loop_area[l] > 0) outer.push_back(int(l));
      pieces.assign(outer.size(), {});
      for (std::size_t o = 0; o < outer.size(); ++o) pieces[o] = loop_edges[outer[o]];
      for (std::size_t l = 0; l < loop_edges.size(); ++l) {
        if (loop_area[l] > 0) continue;
        ++report.cells_with_holes;
        // The outer loop holding this one's first node.
        const Vec2& x = mesh.node[faces[loop_edges[l][0]].nodes[0]];
        std::size_t host = 0;
        for (std::size_t o = 0; o < outer.size(); ++o) {
          bool inside = false;
          for (int e : loop_edges[outer[o]]) {
            const Vec2 &a = mesh.node[faces[e].nodes[0]], &b = mesh.node[faces[e].nodes[1]];
            if ((a.y() > x.y()) != (b.y() > x.y()) && x.x() < a.x() + (x.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
              inside = !inside;
          }
          if (inside) host = o;
        }
        if (!pieces.empty()) pieces[host].insert(pieces[host].end(), loop_edges[l].begin(), loop_edges[l].end());
      }
      for (std::size_t o = 0; o < outer.size(); ++o) {
        std::vector<int> loop;
        for (int e : loop_edges[outer[o]]) loop.push_back(faces[e].nodes[0]);
        loops.push_back(loop);
      }
    } else {
      UnionFind uf(int(faces.size()));
      std::map<std::pair<int, int>, int> edge_owner;
      for (std::size_t a = 0; a < faces.size(); ++a) {
        const std::vector<int>& v = faces[a].nodes;
        for (std::size_t j = 0; j < v.size(); ++j) {
          const int u = v[j], w = v[(j + 1) % v.size()];
          const auto ins = edge_owner.emplace(std::make_pair(std::min(u, w), std::max(u, w)), int(a));
          if (!ins.second) uf.unite(int(a), ins.first->second);
        }
      }
      std::map<int, int> piece_of_root;
      for (std::size_t a = 0; a < faces.size(); ++a) {
        const int r = uf.find(int(a));
        const auto ins = piece_of_root.emplace(r, int(pieces.size()));
        if (ins.second) pieces.emplace_back();
        pieces[ins.first->second].push_back(int(a));
      }
    }
    if (pieces.size() > 1) {
      ++report.disconnected_sites;
      report.disconnected.push_back(i);
    }
    for (std::size_t q = 0; q < pieces.size(); ++q) {
      const int c = mesh.cell_count();
      mesh.cell_site.push_back(i);
      for (int e : pieces[q]) mesh.cell_face.push_back(add_face(c, faces[e].nodes, faces[e]));
      mesh.cell_face_start.push_back(int(mesh.cell_face.size()));
      if constexpr (D == 2) {
        mesh.cell_node.insert(mesh.cell_node.end(), loops[q].begin(), loops[q].end());
      } else {
        std::vector<int> nodes;
        for (int e : pieces[q]) nodes.insert(nodes.end(), faces[e].nodes.begin(), faces[e].nodes.end());
        std::sort(nodes.begin(), nodes.end());
        nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
        mesh.cell_node.insert(mesh.cell_node.end(), nodes.begin(), nodes.end());
      }
      mesh.cell_node_start.push_back(int(mesh.cell_node.size()));
    }
  }

  // Nodes that only virtual vertices used (mid-edge, inside faces or cells) go.
  {
    std::vector<int> renumber(mesh.node.size(), -1);
    for (int v : mesh.face_node) renumber[v] = 0;
    int kept = 0;
    for (std::size_t v = 0; v < mesh.node.size(); ++v)
      if (renumber[v] == 0) {
        mesh.node[kept] = mesh.node[v];
        renumber[v] = kept++;
      }
    mesh.node.resize(kept);
    for (int& v : mesh.face_node) v = renumber[v];
    for (int& v : mesh.cell_node) v = renumber[v];
    if constexpr (D == 3)
      for (int c = 0; c < mesh.cell_count(); ++c)
        std::sort(mesh.cell_node.begin() + mesh.cell_node_start[c], mesh.cell_node.begin() + mesh.cell_node_start[c + 1]);
  }

  // 5. Measures, centroids, boundary tags.
  const int nf = mesh.face_count();
  mesh.face_measure.resize(nf);
  mesh.face_tag.assign(nf, BoundaryTag{});
  for (int f = 0; f < nf; ++f) mesh.face_measure[f] = face_measure_of<D>(mesh, f);
  const bool convex = domain.pieces().size() == 1 && domain.boundary_faces().empty();
  std::vector<int> found;
  for (int f = 0; f < nf; ++f) {
    if (!mesh.is_boundary(f) || !face_boundary[f]) continue;
    if (convex) {
      mesh.face_tag[f] = BoundaryTag{face_local[f], -1};
      continue;
    }
    const Vec<D> x = face_centroid_of<D>(mesh, f);
    double pad = 1e-9 * features.extent();
    int best = -1;
    double best_distance = INFINITY;
    while (best < 0 && pad < 10 * features.extent()) {
      domain.index().boundary_faces.overlapping(Box<D>{x.array() - pad, x.array() + pad}, found);
      for (int b : found) {
        const double d = distance_to_face<D>(domain.boundary_faces()[b], x);
        if (d < best_distance) best_distance = d, best = b;
      }
      pad *= 100;
    }
    if (best >= 0) mesh.face_tag[f] = domain.boundary_faces()[best].tag;
  }
  const int nc = mesh.cell_count();
  mesh.cell_measure.resize(nc);
  mesh.cell_centroid.resize(nc);
  for (int c = 0; c < nc; ++c) cell_measure_of<D>(mesh, c, mesh.cell_measure[c], mesh.cell_centroid[c]);
  if (report_out) *report_out = report;
  return mesh;
}

template PolytopalMesh<2> build_mesh<2>(const PowerDiagram<2>&, const Domain<2>&, MeshBuildReport*);
template PolytopalMesh<3> build_mesh<3>(const PowerDiagram<3>&, const Domain<3>&, MeshBuildReport*);

}  // namespace opd
