#include "opd/power_cell_3d.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace opd {
namespace {

double det3(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); }

// Marks a conflict edge whose reverse is also in the zone (not on its boundary).
constexpr std::uint64_t kInterior = ~std::uint64_t(0);
// |det| of three unit normals above which intersecting the planes is accurate.
constexpr double kWellConditioned = 1e-4;

std::uint64_t edge_key(int a, int b) {
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

}  // namespace

Vec3 PowerCell3::intersect(int a, int b, int c) const {
  const Plane &A = planes_[a], &B = planes_[b], &C = planes_[c];
  const Vec3 bc = B.normal.cross(C.normal);
  const double det = A.normal.dot(bc);
  return (A.offset * bc + B.offset * C.normal.cross(A.normal) +
          C.offset * A.normal.cross(B.normal)) /
         det;
}

// The vertex where the cell edge between planes a and b meets the new plane.
// Usually the intersection of the three planes; when that is ill-conditioned
// (the three planes nearly share a line, e.g. a plane through an existing
// edge), interpolate along the edge from the conflict vertex (triangle t) to
// the surviving vertex across it, which is exact in the degenerate limit.
Vec3 PowerCell3::edge_point(int a, int b, int t, const Vec3& normal, double offset) const {
  const Vec3 bc = planes_[b].normal.cross(normal);
  const double det = planes_[a].normal.dot(bc);
  if (std::abs(det) > kWellConditioned) return intersect(a, b, int(planes_.size()) - 1);
  const int n = vertex_count();
  for (int u = 0; u < n; ++u) {
    if (conflict_[u]) continue;
    const int* p = triangle_[u].plane;
    if ((p[0] == b && p[1] == a) || (p[1] == b && p[2] == a) || (p[2] == b && p[0] == a)) {
      const double s_in = normal.dot(point_[u]) - offset, s_out = normal.dot(point_[t]) - offset;
      return point_[t] + (s_out / (s_out - s_in)) * (point_[u] - point_[t]);
    }
  }
  return intersect(a, b, int(planes_.size()) - 1);
}

void PowerCell3::reset(const Vec3& lo, const Vec3& hi) {
  degenerate_clips_ = 0;
  // Planes 2k (lower side) and 2k+1 (upper side) of axis k.
  planes_.clear();
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 n = Vec3::Zero();
    n[axis] = -1;
    planes_.push_back({n, -lo[axis], kDomainBoundary});
    n[axis] = 1;
    planes_.push_back({n, hi[axis], kDomainBoundary});
  }
  triangle_.clear();
  point_.clear();
  for (int corner = 0; corner < 8; ++corner) {
    Triangle t{{(corner & 1) ? 1 : 0, (corner & 2) ? 3 : 2, (corner & 4) ? 5 : 4}};
    if (det3(planes_[t.plane[0]].normal, planes_[t.plane[1]].normal,
             planes_[t.plane[2]].normal) < 0)
      std::swap(t.plane[1], t.plane[2]);
    triangle_.push_back(t);
    point_.emplace_back((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                        (corner & 4) ? hi.z() : lo.z());
  }
}

bool PowerCell3::clip(const Vec3& normal, double offset, int tag) {
  const int n = vertex_count();
  if (n == 0) return false;
  conflict_.resize(n);
  // Vertices strictly outside are in conflict. When the plane passes through a
  // vertex or an edge (regular lattices, shared domain faces), rounding may
  // scatter the conflicts so that the zone is no longer a disk; then vertices
  // within a small band of the plane are kept, which restores a disk at a cost
  // of at most that band in measure.
  double band = 0;
  for (int attempt = 0;; ++attempt) {
    int conflicts = 0;
    for (int t = 0; t < n; ++t) {
      const bool c = normal.dot(point_[t]) - offset > band;
      conflict_[t] = c;
      conflicts += c;
    }
    if (conflicts == 0) return false;
    if (conflicts == n) {
      make_empty();
      return true;
    }
    // Directed edges of the conflict zone; an edge whose reverse is not in the
    // zone lies on its boundary. The zone is small (a few triangles), so a
    // quadratic search beats any hashing.
    conflict_edge_.clear();
    conflict_triangle_.clear();
    for (int t = 0; t < n; ++t) {
      if (!conflict_[t]) continue;
      const int* p = triangle_[t].plane;
      conflict_edge_.push_back(edge_key(p[0], p[1]));
      conflict_edge_.push_back(edge_key(p[1], p[2]));
      conflict_edge_.push_back(edge_key(p[2], p[0]));
      conflict_triangle_.insert(conflict_triangle_.end(), {t, t, t});
    }
    for (std::size_t k = 0; k < conflict_edge_.size(); ++k) {
      const std::uint64_t e = conflict_edge_[k];
      if (e == kInterior) continue;
      const int a = int(e >> 32), b = int(e & 0xffffffffu);
      const auto reverse =
          std::find(conflict_edge_.begin() + k + 1, conflict_edge_.end(), edge_key(b, a));
      if (reverse != conflict_edge_.end()) *reverse = conflict_edge_[k] = kInterior;
    }
    if (boundary_is_one_cycle()) break;
    if (attempt == 2) {
      ++degenerate_clips_;
      break;
    }
    if (attempt == 0) {
      double scale = 0;
      for (int t = 0; t < n; ++t) scale = std::max(scale, point_[t].cwiseAbs().maxCoeff());
      band = 1e-12 * scale;
    } else {
      band *= 1e3;
    }
  }
  // Boundary edges each get a new triangle (a, b, new plane): same edge
  // direction, so orientation stays consistent with the surviving neighbour (b, a, .).
  const int new_plane = int(planes_.size());
  planes_.push_back({normal, offset, tag});

  next_triangle_.clear();
  next_point_.clear();
  for (int t = 0; t < n; ++t) {
    if (conflict_[t]) continue;
    next_triangle_.push_back(triangle_[t]);
    next_point_.push_back(point_[t]);
  }
  for (std::size_t k = 0; k < conflict_edge_.size(); ++k) {
    const std::uint64_t e = conflict_edge_[k];
    if (e == kInterior) continue;
    const int a = int(e >> 32), b = int(e & 0xffffffffu);
    next_triangle_.push_back(Triangle{{a, b, new_plane}});
    next_point_.push_back(edge_point(a, b, conflict_triangle_[k], normal, offset));
  }
  triangle_.swap(next_triangle_);
  point_.swap(next_point_);
  return true;
}

bool PowerCell3::boundary_is_one_cycle() const {
  // Follow a -> b along boundary edges from the first one; a disk's boundary
  // returns to its start after visiting every boundary edge exactly once.
  int edges = 0, start = -1;
  for (std::size_t k = 0; k < conflict_edge_.size(); ++k)
    if (conflict_edge_[k] != kInterior) {
      ++edges;
      if (start < 0) start = int(k);
    }
  const int first = int(conflict_edge_[start] >> 32);
  int at = int(conflict_edge_[start] & 0xffffffffu), steps = 1;
  while (at != first) {
    int next = -1, found = 0;
    for (const std::uint64_t e : conflict_edge_)
      if (e != kInterior && int(e >> 32) == at) {
        next = int(e & 0xffffffffu);
        ++found;
      }
    if (found != 1 || ++steps > edges) return false;
    at = next;
  }
  return steps == edges;
}

double PowerCell3::max_squared_radius() const {
  double r2 = 0;
  for (const Vec3& p : point_) r2 = std::max(r2, p.squaredNorm());
  return r2;
}

void PowerCell3::facets(std::vector<int>& facet_plane, std::vector<int>& facet_size,
                        std::vector<int>& loop_vertex) const {
  facet_plane.clear();
  facet_size.clear();
  loop_vertex.clear();
  const int np = int(planes_.size()), n = vertex_count();
  // Bucket the triangles by plane (counting sort), then chain each bucket.
  plane_count_.assign(np + 1, 0);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) ++plane_count_[triangle_[t].plane[k] + 1];
  plane_first_.assign(np + 1, 0);
  for (int p = 0; p < np; ++p) plane_first_[p + 1] = plane_first_[p] + plane_count_[p + 1];
  around_.resize(3 * n);
  std::fill(plane_count_.begin(), plane_count_.end(), 0);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const int p = triangle_[t].plane[k];
      around_[plane_first_[p] + plane_count_[p]++] = t;
    }
  for (int p = 0; p < np; ++p) {
    const int first = plane_first_[p], count = plane_first_[p + 1] - first;
    if (count < 3) continue;  // the plane no longer cuts a facet
    // With triangle (p, q, r) in orientation order, the next vertex counter-
    // clockwise around facet p (seen from outside) is the triangle (p, r, s).
    auto rotated = [&](int t, int& q, int& r) {
      const int* tp = triangle_[t].plane;
      const int k = tp[0] == p ? 0 : tp[1] == p ? 1 : 2;
      q = tp[(k + 1) % 3];
      r = tp[(k + 2) % 3];
    };
    const int start = around_[first];
    int t = start, emitted = 0;
    do {
      loop_vertex.push_back(t);
      ++emitted;
      int q, r;
      rotated(t, q, r);
      int next = -1;
      for (int k = 0; k < count; ++k) {
        const int u = around_[first + k];
        int uq, ur;
        rotated(u, uq, ur);
        if (uq == r) {
          next = u;
          break;
        }
      }
      assert(next >= 0 && "dual triangulation is not closed");
      if (next < 0) break;
      t = next;
    } while (t != start && emitted <= count);
    facet_plane.push_back(p);
    facet_size.push_back(emitted);
  }
}

}  // namespace opd
