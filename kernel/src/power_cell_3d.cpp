#include "opd/power_cell_3d.h"

#include <algorithm>
#include <cassert>

namespace opd {
namespace {

double det3(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); }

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

void PowerCell3::reset(const Vec3& lo, const Vec3& hi) {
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
  int conflicts = 0;
  for (int t = 0; t < n; ++t) {
    const bool c = normal.dot(point_[t]) > offset;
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
  for (int t = 0; t < n; ++t) {
    if (!conflict_[t]) continue;
    const int* p = triangle_[t].plane;
    conflict_edge_.push_back(edge_key(p[0], p[1]));
    conflict_edge_.push_back(edge_key(p[1], p[2]));
    conflict_edge_.push_back(edge_key(p[2], p[0]));
  }
  const int new_plane = int(planes_.size());
  planes_.push_back({normal, offset, tag});

  next_triangle_.clear();
  next_point_.clear();
  for (int t = 0; t < n; ++t) {
    if (conflict_[t]) continue;
    next_triangle_.push_back(triangle_[t]);
    next_point_.push_back(point_[t]);
  }
  for (const std::uint64_t e : conflict_edge_) {
    const int a = int(e >> 32), b = int(e & 0xffffffffu);
    const std::uint64_t reverse = edge_key(b, a);
    if (std::find(conflict_edge_.begin(), conflict_edge_.end(), reverse) != conflict_edge_.end())
      continue;
    // Replaces the removed triangle across edge (a, b): same edge direction, so
    // orientation stays consistent with the surviving neighbour (b, a, .).
    next_triangle_.push_back(Triangle{{a, b, new_plane}});
    next_point_.push_back(intersect(a, b, new_plane));
  }
  triangle_.swap(next_triangle_);
  point_.swap(next_point_);
  return true;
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
