#include "opd/power_cell_3d.h"

#include "opd/clip_tolerance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace opd {
namespace {

// Distance to a clip plane, relative to the cell's radius, below which a
// vertex is taken to lie on the plane.
constexpr double kOnPlane = 1e-14;
// |det| of three unit normals above which intersecting the planes is accurate.
constexpr double kWellConditioned = 1e-4;
// Conflict zones of at most this many triangles find their boundary by
// comparing edges pairwise (find_zone_boundary).
constexpr int kFewConflicts = 5;

// A range over the first `size` entries of a buffer.
template <class T>
struct Span {
  T* first;
  int size;
  T* begin() const { return first; }
  T* end() const { return first + size; }
};
template <class T>
Span(T*, int) -> Span<T>;

}  // namespace

Vec3 PowerCell3::intersect(int a, int b, int c) const {
  const Plane &A = planes_[a], &B = planes_[b], &C = planes_[c];
  const Vec3 bc = B.normal.cross(C.normal);
  const double det = A.normal.dot(bc);
  return (A.offset * bc + B.offset * C.normal.cross(A.normal) +
          C.offset * A.normal.cross(B.normal)) /
         det;
}

// The vertex where the cell edge between planes a and b meets the new plane
// (the last one). Usually the intersection of the three planes; when that is
// ill-conditioned (the three planes nearly share a line, e.g. a plane through
// an existing edge), interpolate along the edge from the conflict vertex
// (triangle t) to the surviving vertex across it, exact in the degenerate limit.
inline Vec3 PowerCell3::edge_point(int a, int b, int t) const {
  const int p = int(planes_.size()) - 1;
  const Plane &A = planes_[a], &B = planes_[b];
  const double offset = planes_[p].offset;
  // cross_new_[q] = n_q x normal for the zone's boundary planes (cut): each is
  // the start of one boundary edge and the end of another. normal x n_a is
  // exactly -(n_a x normal).
  const Vec3& bp = cross_new_[b];
  const double det = A.normal.dot(bp);
  if (std::abs(det) > kWellConditioned)
    return (A.offset * bp - B.offset * cross_new_[a] + offset * A.normal.cross(B.normal)) / det;
  return edge_point_along(a, b, t);
}

Vec3 PowerCell3::edge_point_along(int a, int b, int t) const {
  const int p = int(planes_.size()) - 1;
  const Vec3& normal = planes_[p].normal;
  const double offset = planes_[p].offset;
  const int n = vertex_count();
  for (int u = 0; u < n; ++u) {
    const int* q = triangle_[u].plane;
    if ((q[0] == b && q[1] == a) || (q[1] == b && q[2] == a) || (q[2] == b && q[0] == a)) {
      const double s_in = normal.dot(point_[u]) - offset, s_out = normal.dot(point_[t]) - offset;
      const double f = s_out / (s_out - s_in);  // may exceed 1 when s_in is inside the band
      return point_[t] + std::min(f, 1.0) * (point_[u] - point_[t]);
    }
  }
  return intersect(a, b, p);
}

void PowerCell3::reset(const Vec3& lo, const Vec3& hi, const int* face_tag) {
  degenerate_clips_ = 0;
  // Planes 2k (lower side) and 2k+1 (upper side) of axis k.
  planes_.resize(6);
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 n = Vec3::Zero();
    n[axis] = -1;
    planes_[2 * axis] = {n, -lo[axis], face_tag ? face_tag[2 * axis] : kDomainBoundary};
    n[axis] = 1;
    planes_[2 * axis + 1] = {n, hi[axis], face_tag ? face_tag[2 * axis + 1] : kDomainBoundary};
  }
  // Corner c is on the planes (c & 1 ? 1 : 0), (c & 2 ? 3 : 2), (c & 4 ? 5 : 4),
  // listed so that det(n_a, n_b, n_c) > 0: the normals' signs are (c & 1 ?
  // + : -), ..., so corners with an odd number of lower sides swap b and c.
  static constexpr Triangle kCorner[8] = {{{0, 4, 2}}, {{1, 2, 4}}, {{0, 3, 4}}, {{1, 4, 3}},
                                          {{0, 2, 5}}, {{1, 5, 2}}, {{0, 5, 3}}, {{1, 3, 5}}};
  reserve(8);
  size_ = 8;
  for (int corner = 0; corner < 8; ++corner) {
    triangle_[corner] = kCorner[corner];
    point_[corner] = Vec3((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(), (corner & 4) ? hi.z() : lo.z());
  }
  update_radius_and_coordinates();
}

void PowerCell3::reserve(int vertices) {
  if (int(triangle_.size()) >= vertices) return;
  triangle_.resize(2 * vertices);
  point_.resize(2 * vertices);
}

void PowerCell3::update_radius_and_coordinates() {
  const int n = vertex_count();
  if (int(px_.size()) < n) {
    px_.resize(2 * n);
    py_.resize(2 * n);
    pz_.resize(2 * n);
    side_.resize(2 * n);
  }
  double r2 = 0;
  for (int t = 0; t < n; ++t) {
    const Vec3& q = point_[t];
    px_[t] = q.x();
    py_[t] = q.y();
    pz_[t] = q.z();
    r2 = std::max(r2, q.squaredNorm());
  }
  radius2_ = r2;
}

// From the coordinate arrays, two vertices at a time, each |v|^2 summed in
// squaredNorm's order (x^2 + y^2) + z^2: the same value.
void PowerCell3::update_radius() {
  const int n = vertex_count();
  const double* x = px_.data();
  const double* y = py_.data();
  const double* z = pz_.data();
  double r2 = 0;
  int t = 0;
#if defined(__SSE2__)
  __m128d h = _mm_setzero_pd();
  for (; t + 2 <= n; t += 2) {
    const __m128d a = _mm_loadu_pd(x + t), b = _mm_loadu_pd(y + t), c = _mm_loadu_pd(z + t);
    h = _mm_max_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(a, a), _mm_mul_pd(b, b)), _mm_mul_pd(c, c)), h);
  }
  double pair[2];
  _mm_storeu_pd(pair, h);
  r2 = std::max(pair[0], pair[1]);
#endif
  for (; t < n; ++t) r2 = std::max(r2, (x[t] * x[t] + y[t] * y[t]) + z[t] * z[t]);
  radius2_ = r2;
}

// Two vertices at a time (SSE2 is part of x86-64), with the same products
// and sums, in the same order, as direction.dot(v) - level.
double PowerCell3::highest_side(const Vec3& direction, double level) {
  const int n = vertex_count();
  const double* x = px_.data();
  const double* y = py_.data();
  const double* z = pz_.data();
  double* side = side_.data();
  double highest = -std::numeric_limits<double>::infinity();
  int t = 0;
#if defined(__SSE2__)
  const __m128d dx = _mm_set1_pd(direction.x()), dy = _mm_set1_pd(direction.y()), dz = _mm_set1_pd(direction.z());
  const __m128d l = _mm_set1_pd(level);
  __m128d h = _mm_set1_pd(highest);
  for (; t + 2 <= n; t += 2) {
    const __m128d d = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, _mm_loadu_pd(x + t)), _mm_mul_pd(dy, _mm_loadu_pd(y + t))),
                                 _mm_mul_pd(dz, _mm_loadu_pd(z + t)));
    const __m128d s = _mm_sub_pd(d, l);
    _mm_storeu_pd(side + t, s);
    h = _mm_max_pd(s, h);
  }
  double pair[2];
  _mm_storeu_pd(pair, h);
  highest = std::max(pair[0], pair[1]);
#endif
  for (; t < n; ++t) {
    side[t] = (direction.x() * x[t] + direction.y() * y[t] + direction.z() * z[t]) - level;
    highest = std::max(highest, side[t]);
  }
  return highest;
}

bool PowerCell3::clip_scaled(const Vec3& direction, double level, double scale2, int tag) {
  if (empty()) return false;
  // The same test as clip's first one, scaled by |direction|.
  const double above = highest_side(direction, level);
  const double band = kOnPlane * std::sqrt(radius2_);
  if (!(above > 0) || within_clip_tolerance(above, band * band, scale2)) return false;
  const double length = std::sqrt(scale2);
  return cut(direction / length, level / length, tag, length);
}

bool PowerCell3::clip(const Vec3& normal, double offset, int tag) {
  if (empty()) return false;
  // Most planes tested cut nothing (43.9 tests for 16.2 cuts per random
  // cell): one vectorized pass of the vertices' sides tells so (and a cut
  // reuses the sides).
  if (!(highest_side(normal, offset) > kOnPlane * std::sqrt(radius2_))) return false;
  return cut(normal, offset, tag, 1.0);
}

bool PowerCell3::cut(const Vec3& normal, double offset, int tag, double length) {
  const int n = vertex_count();
  // Vertices outside by more than rounding (kOnPlane of the radius) are in
  // conflict. When the plane passes through a vertex or an edge (regular
  // lattices, shared domain faces), rounding may still scatter the conflicts so
  // that the zone is no longer a disk; then vertices within a wider band of the
  // plane are kept, which restores a disk at a cost of at most that band.
  double band = kOnPlane * std::sqrt(radius2_);
  bool disk = false;
  for (int attempt = 0;; ++attempt) {
    // Branch-free scan into a buffer sized for the worst case.
    if (int(conflict_.size()) < n) conflict_.resize(2 * n);
    int* out = conflict_.data();
    int conflicts = 0;
    const double* side = side_.data();  // length times the distances
    const double scaled_band = band * length;
    for (int t = 0; t < n; ++t) {
      out[conflicts] = t;
      conflicts += side[t] > scaled_band;
    }
    if (conflicts == 0) return false;
    conflict_count_ = conflicts;
    if (conflicts == n) {
      make_empty();
      return true;
    }
    if (find_zone_boundary()) {
      disk = true;
      break;
    }
    if (attempt == 2) {
      ++degenerate_clips_;
      break;
    }
    band = (attempt == 0 ? 1e-12 : 1e-9) * std::sqrt(radius2_);
  }
  // Each boundary edge (a, b) of the zone gets a triangle (a, b, new plane):
  // same edge direction, so orientation stays consistent with the surviving
  // neighbour (b, a, .). New triangles reuse the conflict slots first.
  const int new_plane = int(planes_.size());
  planes_.push_back({normal, offset, tag});
  if (cross_new_.size() < planes_.size()) cross_new_.resize(2 * planes_.size());
  // A disk's boundary is one cycle: every plane that ends an edge starts one.
  const BoundaryEdge* boundary = boundary_.data();
  const int edges = boundary_count_;
  for (int k = 0; k < edges; ++k) cross_new_[boundary[k].a] = planes_[boundary[k].a].normal.cross(normal);
  if (!disk)
    for (int k = 0; k < edges; ++k) cross_new_[boundary[k].b] = planes_[boundary[k].b].normal.cross(normal);
  if (int(new_point_.size()) < edges) new_point_.resize(2 * edges);
  for (int k = 0; k < edges; ++k) new_point_[k] = edge_point(boundary[k].a, boundary[k].b, boundary[k].t);
  const int reused = std::min(conflict_count_, edges);
  // The coordinate arrays follow point_ slot by slot (only the slots written).
  const int most = n + edges;
  reserve(most);
  if (int(px_.size()) < most) {
    px_.resize(2 * most);
    py_.resize(2 * most);
    pz_.resize(2 * most);
    side_.resize(2 * most);
  }
  const auto mirror = [this](int t) {
    const Vec3& q = point_[t];
    px_[t] = q.x();
    py_[t] = q.y();
    pz_[t] = q.z();
  };
  for (int k = 0; k < reused; ++k) {
    triangle_[conflict_[k]] = Triangle{{boundary[k].a, boundary[k].b, new_plane}};
    point_[conflict_[k]] = new_point_[k];
    mirror(conflict_[k]);
  }
  int size = n;
  for (int k = reused; k < edges; ++k, ++size) {
    triangle_[size] = Triangle{{boundary[k].a, boundary[k].b, new_plane}};
    point_[size] = new_point_[k];
    mirror(size);
  }
  // Leftover conflict slots (ascending): fill each from the end, largest first,
  // so the element moved in is never itself a leftover.
  for (int k = conflict_count_ - 1; k >= reused; --k) {
    const int hole = conflict_[k];
    --size;
    if (hole != size) {
      triangle_[hole] = triangle_[size];
      point_[hole] = point_[size];
      mirror(hole);
    }
  }
  size_ = size;
  update_radius();
  return true;
}

bool PowerCell3::find_zone_boundary() {
  // A directed edge (a, b) of a conflict triangle is on the zone's boundary iff
  // its reverse (b, a) is not an edge of another conflict triangle.
  const int np = int(planes_.size());
  const int conflicts = conflict_count_;
  const int* conflict = conflict_.data();
  if (int(boundary_.size()) < 3 * conflicts) boundary_.resize(6 * conflicts);
  BoundaryEdge* out = boundary_.data();  // a conflict triangle has 3 edges
  int count = 0;
  if (conflicts == 1) {  // a corner cut off (17% of random cells' cuts): its three edges, a disk
    const int t = conflict[0];
    const int* p = triangle_[t].plane;
    out[count++] = {p[0], p[1], t};
    out[count++] = {p[1], p[2], t};
    out[count++] = {p[2], p[0], t};
    boundary_count_ = count;
    return true;
  }
  if (conflicts == 2) {  // 24% of the cuts: a disk iff the two share an edge
    const int t = conflict[0], u = conflict[1];
    const int* p = triangle_[t].plane;
    const int* q = triangle_[u].plane;
    for (int k = 0; k < 3; ++k)
      for (int m = 0; m < 3; ++m) {
        const int k1 = k == 2 ? 0 : k + 1, k2 = k1 == 2 ? 0 : k1 + 1;
        const int m1 = m == 2 ? 0 : m + 1, m2 = m1 == 2 ? 0 : m1 + 1;
        if (q[m] != p[k1] || q[m1] != p[k] || p[k2] == q[m2]) continue;
        // Edge k of t is edge m of u reversed; the other four, in the general
        // path's order (t's edges, then u's), are one cycle.
        for (int e = 0; e < 3; ++e)
          if (e != k) out[count++] = {p[e], p[e == 2 ? 0 : e + 1], t};
        for (int e = 0; e < 3; ++e)
          if (e != m) out[count++] = {q[e], q[e == 2 ? 0 : e + 1], u};
        boundary_count_ = count;
        return true;
      }
  }
  if (conflicts <= kFewConflicts && np < (1 << 15)) {
    // Few triangles (3 to 5 in 47% of the cuts): each edge's reverse looked
    // for among all the zone's edges, as integers in registers (the bit masks
    // below go through memory, one read-modify-write per edge).
    constexpr int kEdges = 4 * kFewConflicts;  // 3 per triangle, padded to a multiple of 4
    std::uint32_t key[kEdges];
    int m = 0;
    for (const int t : Span{conflict, conflicts}) {
      const int* p = triangle_[t].plane;
      for (int k = 0; k < 3; ++k) key[m++] = std::uint32_t(p[k]) << 16 | std::uint32_t(p[k == 2 ? 0 : k + 1]);
    }
    const int lanes = (m + 3) & ~3;  // the edges padded to whole SSE2 vectors
    for (int e = m; e < lanes; ++e) key[e] = ~std::uint32_t(0);  // no edge: planes are below 2^15
    for (int e = 0; e < m; ++e) {
      const std::uint32_t reverse = key[e] >> 16 | key[e] << 16;
#if defined(__SSE2__)
      const __m128i r = _mm_set1_epi32(int(reverse));
      __m128i hit = _mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(key)), r);
      for (int f = 4; f < lanes; f += 4)
        hit = _mm_or_si128(hit, _mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(key + f)), r));
      const bool found = _mm_movemask_epi8(hit) != 0;
#else
      bool found = false;
      for (int f = 0; f < lanes; ++f) found |= key[f] == reverse;
#endif
      out[count] = {int(key[e] >> 16), int(key[e] & 0xffff), conflict[e / 3]};
      count += !found;
    }
  } else if (np <= 64) {
    // One bit per plane: out_mask_[a] has bit b iff (a, b) is a conflict edge.
    out_mask_.resize(np);
    for (const int t : Span{conflict, conflicts})
      for (int k = 0; k < 3; ++k) out_mask_[triangle_[t].plane[k]] = 0;
    for (const int t : Span{conflict, conflicts}) {
      const int* p = triangle_[t].plane;
      for (int k = 0; k < 3; ++k) out_mask_[p[k]] |= std::uint64_t(1) << p[(k + 1) % 3];
    }
    // Written without a branch (whether an edge is on the boundary is not
    // predictable).
    for (const int t : Span{conflict, conflicts}) {
      const int* p = triangle_[t].plane;
      for (int k = 0; k < 3; ++k) {
        const int a = p[k], b = p[k == 2 ? 0 : k + 1];
        out[count] = {a, b, t};
        count += !((out_mask_[b] >> a) & 1);
      }
    }
  } else {
    for (const int t : Span{conflict, conflicts}) {
      const int* p = triangle_[t].plane;
      for (int k = 0; k < 3; ++k) {
        const int a = p[k], b = p[(k + 1) % 3];
        bool interior = false;
        for (const int u : Span{conflict, conflicts}) {
          const int* q = triangle_[u].plane;
          if ((q[0] == b && q[1] == a) || (q[1] == b && q[2] == a) || (q[2] == b && q[0] == a)) {
            interior = true;
            break;
          }
        }
        if (!interior) out[count++] = {a, b, t};
      }
    }
  }
  boundary_count_ = count;
  // A disk's boundary is one cycle through distinct planes: follow a -> b.
  if (int(next_plane_.size()) < np) next_plane_.resize(np, -1);
  bool valid = count > 0;
  for (const BoundaryEdge& e : Span{out, count}) {
    if (next_plane_[e.a] != -1) valid = false;
    next_plane_[e.a] = e.b;
  }
  if (valid) {
    const int first = out[0].a;
    int at = first, steps = 0;
    do {
      at = next_plane_[at];
      ++steps;
    } while (at >= 0 && at != first && steps <= count);
    valid = at == first && steps == count;
  }
  for (const BoundaryEdge& e : Span{out, count}) next_plane_[e.a] = -1;
  return valid;
}

bool PowerCell3::has_tag(int tag) const {
  for (int t = 0; t < size_; ++t)
    for (int k = 0; k < 3; ++k)
      if (planes_[triangle_[t].plane[k]].tag == tag) return true;
  return false;
}

bool PowerCell3::facets(std::vector<int>& facet_plane, std::vector<int>& facet_size,
                        std::vector<int>& loop_vertex) const {
  bool closed = true;
  facet_plane.clear();
  facet_size.clear();
  loop_vertex.clear();
  const int np = int(planes_.size()), n = vertex_count();
  // Bucket the corners of the triangles by plane (counting sort), each with
  // the two planes that follow its own in orientation order, then chain each
  // bucket through a per-plane successor table. (A search of the bucket for
  // each successor was 9% of a 3D evaluation's cycles: its branches mispredict.)
  // The scratch tables only grow; the first np (+ 1) entries are in use.
  const auto grow = [](auto& table, int size) {
    if (int(table.size()) < size) table.resize(2 * size);
  };
  grow(plane_count_, np + 1);
  grow(plane_first_, np + 1);
  grow(around_, 3 * n);
  grow(successor_, np);
  grow(successor_owner_, np);
  std::fill_n(plane_count_.data(), np + 1, 0);
  for (int t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) ++plane_count_[triangle_[t].plane[k] + 1];
  plane_first_[0] = 0;
  for (int p = 0; p < np; ++p) plane_first_[p + 1] = plane_first_[p] + plane_count_[p + 1];
  std::fill_n(plane_count_.data(), np + 1, 0);
  for (int t = 0; t < n; ++t) {
    const int* tp = triangle_[t].plane;
    for (int k = 0; k < 3; ++k) {
      const int p = tp[k];
      around_[plane_first_[p] + plane_count_[p]++] = Corner{t, tp[(k + 1) % 3], tp[(k + 2) % 3]};
    }
  }
  // successor_[q]: the bucket entry whose triangle follows the edge on plane
  // q, valid while successor_owner_[q] is the facet being chained (the first
  // such entry wins, as the search did, should rounding give two).
  std::fill_n(successor_owner_.data(), np, -1);
  for (int p = 0; p < np; ++p) {
    const int first = plane_first_[p], count = plane_first_[p + 1] - first;
    if (count < 3) continue;  // the plane no longer cuts a facet
    for (int k = first; k < first + count; ++k) {
      const int q = around_[k].q;
      if (successor_owner_[q] != p) {
        successor_owner_[q] = p;
        successor_[q] = k;
      }
    }
    // With triangle (p, q, r) in orientation order, the next vertex counter-
    // clockwise around facet p (seen from outside) is the triangle (p, r, s).
    int at = first, emitted = 0;
    do {
      loop_vertex.push_back(around_[at].t);
      ++emitted;
      const int r = around_[at].r;
      // No successor: the dual triangulation is not closed (rounding made the
      // clipping inconsistent, e.g. a cell far larger than its features). The
      // facet is cut short and the cell's measure is wrong: report it, never
      // return a wrong cell silently (an assert here vanished in Release, where
      // the caller went on with the broken loop).
      if (successor_owner_[r] != p) {
        closed = false;
        break;
      }
      at = successor_[r];
    } while (at != first && emitted <= count);
    if (at != first) closed = false;  // the walk did not come back within the plane's triangles
    facet_plane.push_back(p);
    facet_size.push_back(emitted);
  }
  return closed;
}

}  // namespace opd
