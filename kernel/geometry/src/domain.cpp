// Longer than most files: every domain constructor (box, convex, disk, ball,
// convex polygons, tetrahedra, linear images) shares the piece and tag helpers here.
#include "opd/domain.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "convex_merge.h"
#include "opd/domain_index.h"
#include "opd/halfspace_intersection.h"
#include "opd/symmetric_eigen.h"

namespace opd {

template <int E>
Domain<E> make_domain(ConvexPiece<E> piece, std::string description) {
  Domain<E> d;
  d.box_ = piece.box;
  d.measure_ = piece.measure;
  d.description_ = std::move(description);
  d.pieces_.push_back(std::move(piece));
  d.superset_ = d.pieces_.front();
  d.index_ = std::make_shared<const DomainIndex<E>>(DomainIndex<E>{BoxIndex<E>({d.box_}), BoxIndex<E>()});
  return d;
}

namespace {

// A convex superset of a domain, tighter than its bounding box: the box cut
// by the planes normal to the diagonal directions (2D: 2, 3D: 10) that
// support the pieces' boxes. An L-shaped part's is its convex hull; in its
// box, power cells along the inner faces reached across the empty corner.
template <int D>
ConvexPiece<D> diagonal_superset(const Box<D>& box, const std::vector<ConvexPiece<D>>& pieces) {
  std::vector<Vec<D>> directions;
  if constexpr (D == 2) {
    directions = {Vec2(1, 1), Vec2(1, -1)};
  } else {
    directions = {Vec3(1, 1, 0), Vec3(1, -1, 0), Vec3(1, 0, 1), Vec3(1, 0, -1), Vec3(0, 1, 1),
                  Vec3(0, 1, -1), Vec3(1, 1, 1),  Vec3(1, 1, -1), Vec3(1, -1, 1), Vec3(-1, 1, 1)};
  }
  const double margin = 1e-9 * (box.hi - box.lo).norm();
  std::vector<HalfSpace<D>> planes;
  for (Vec<D> d : directions) {
    d.normalize();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const ConvexPiece<D>& piece : pieces)
      for (int corner = 0; corner < (1 << D); ++corner) {
        Vec<D> c;
        for (int a = 0; a < D; ++a) c[a] = (corner >> a) & 1 ? piece.box.hi[a] : piece.box.lo[a];
        lo = std::min(lo, d.dot(c));
        hi = std::max(hi, d.dot(c));
      }
    planes.push_back(HalfSpace<D>{d, hi + margin});
    planes.push_back(HalfSpace<D>{-d, -lo + margin});
  }
  return ConvexPiece<D>(box, std::move(planes), box.measure());
}

template <int D>
std::string format_vec(const Vec<D>& v) {
  std::ostringstream s;
  s.precision(17);
  s << "(";
  for (int a = 0; a < D; ++a) s << (a ? ", " : "") << v[a];
  s << ")";
  return s.str();
}

}  // namespace

template <int D>
Domain<D> Domain<D>::box(const Vec<D>& lo, const Vec<D>& hi) {
  if (!lo.allFinite() || !hi.allFinite())
    throw std::invalid_argument("box domain: non-finite corner " + format_vec<D>(lo) + " " +
                                format_vec<D>(hi));
  for (int a = 0; a < D; ++a)
    if (!(hi[a] > lo[a]))
      throw std::invalid_argument("box domain: empty or inverted along axis " + std::to_string(a) +
                                  " (" + std::to_string(lo[a]) + " >= " + std::to_string(hi[a]) +
                                  ")");
  // As flat as convex() allows at most: box:0,1e-300,0,1e300 (measure 1) broke the
  // cells' rounding tolerances, which are relative to the cell size (fuzz_domain_spec).
  const Vec<D> extent = hi - lo;
  if (!(extent.minCoeff() >= 1e-12 * extent.maxCoeff()))
    throw std::invalid_argument("box domain: too flat (extents " + std::to_string(extent.minCoeff()) + " and " +
                                std::to_string(extent.maxCoeff()) + "; need a ratio of at least 1e-12)");
  const double measure = Box<D>{lo, hi}.measure();
  // Found by fuzz_domain_spec: box:0,1e300,0,1e300 had measure inf, box:0,1e-300,0,1e-300 zero.
  if (!(measure > 0) || !std::isfinite(measure))
    throw std::invalid_argument("box domain: its measure " + std::to_string(measure) +
                                " is not a positive finite number (extents too large or too small)");
  ConvexPiece<D> piece{Box<D>{lo, hi}, {}, measure};
  return make_domain<D>(piece, "box");
}

template <int D>
const DomainIndex<D>& Domain<D>::index() const {
  static const DomainIndex<D> none;  // a default-constructed domain's
  return index_ ? *index_ : none;
}

template <int D>
bool Domain<D>::contains(const Vec<D>& x) const {
  // The index visits only the pieces whose box holds x (one bucket's list).
  return index().pieces.any_at(x, [&](int k) {
    bool inside = true;
    for (const HalfSpace<D>& h : pieces_[k].halfspaces) inside = inside && h.normal.dot(x) <= h.offset;
    return inside;
  });
}

template <int D>
Domain<D> Domain<D>::from_pieces(std::vector<ConvexPiece<D>> pieces, std::vector<BoundaryFace<D>> boundary,
                                 std::string description) {
  if (pieces.empty()) throw std::invalid_argument(description + ": no piece of positive measure");
  Domain<D> d;
  d.box_ = pieces[0].box;
  std::vector<Box<D>> boxes;
  for (const ConvexPiece<D>& p : pieces) {
    d.box_.lo = d.box_.lo.cwiseMin(p.box.lo);
    d.box_.hi = d.box_.hi.cwiseMax(p.box.hi);
    d.measure_ += p.measure;
    boxes.push_back(p.box);
  }
  if (!(d.measure_ > 0)) throw std::invalid_argument(description + ": zero measure");
  BoxIndex<D> piece_index(boxes);
  boxes.clear();
  for (const BoundaryFace<D>& f : boundary) {
    Box<D> b{f.vertex[0], f.vertex[0]};
    for (const Vec<D>& v : f.vertex) {
      b.lo = b.lo.cwiseMin(v);
      b.hi = b.hi.cwiseMax(v);
    }
    boxes.push_back(b);
  }
  d.index_ = std::make_shared<const DomainIndex<D>>(DomainIndex<D>{std::move(piece_index), BoxIndex<D>(boxes)});
  d.superset_ = pieces.size() == 1 ? pieces.front() : diagonal_superset<D>(d.box_, pieces);
  d.pieces_ = std::move(pieces);
  d.boundary_ = std::move(boundary);
  d.description_ = std::move(description);
  return d;
}

namespace {

// The axis a if normal is exactly +-e_a, else -1. (|normal[a]| == 1 alone is
// not enough: the unit normal of a slope of 1e-9 has a first component of
// exactly 1 in double precision, fuzz_polygon_reader.)
template <int D>
int axis_of(const Vec<D>& normal) {
  for (int a = 0; a < D; ++a)
    if (std::abs(normal[a]) == 1 && (normal.array() == 0).count() == D - 1) return a;
  return -1;
}

// A plane that is an axis-aligned face of the piece's box is that face: give
// its tag to the box face and drop it, or cells would be clipped twice by it
// (and the box face's tag, not the plane's, would survive the no-op clip).
template <int D>
void add_plane(ConvexPiece<D>& piece, const HalfSpace<D>& h, int tag) {
  const int a = axis_of<D>(h.normal);
  if (a >= 0) {
    const int side = h.normal[a] > 0 ? 1 : 0;
    const double face = side ? piece.box.hi[a] : piece.box.lo[a];
    if (h.normal[a] * h.offset == face) {
      piece.box_tag[2 * a + side] = tag;
      return;
    }
  }
  piece.halfspaces.push_back(h);
  piece.halfspace_tag.push_back(tag);
}

}  // namespace

template <int D>
Domain<D> Domain<D>::convex(const std::vector<HalfSpace<D>>& halfspaces) {
  if (halfspaces.size() < D + 1)
    throw std::invalid_argument("convex domain: need at least " + std::to_string(D + 1) +
                                " half-spaces to be bounded, got " +
                                std::to_string(halfspaces.size()));
  std::vector<HalfSpace<D>> hs;
  for (std::size_t k = 0; k < halfspaces.size(); ++k) {
    const auto& h = halfspaces[k];
    const double length = h.normal.norm();
    if (!h.normal.allFinite() || !std::isfinite(h.offset) || !(length > 0))
      throw std::invalid_argument("convex domain: half-space " + std::to_string(k) +
                                  " has a zero or non-finite normal or offset");
    hs.push_back({h.normal / length, h.offset / length});
  }
  // Pass 0 in a huge box finds the polytope roughly and proves it bounded;
  // pass 1 in a box just larger than it gets vertices at full precision.
  //
  // Pass 0 works around the least-squares point x0 of the planes (min sum of
  // (n_k . x0 - offset_k)^2), with its box sized by the offsets' spread seen from
  // x0, not from the origin: a box 1e6 times the offsets themselves (1e14 for a
  // region of size 1 at 1e8) left the 3D clipper's tolerances, relative to the
  // box, larger than the region, and its dual triangulation came out open.
  // Seen from x0, the offsets are of the region's size (unless some half-space
  // is redundant and far away), whatever its distance from the origin.
  Eigen::Matrix<double, D, D> normal_moments = Eigen::Matrix<double, D, D>::Zero();
  Vec<D> moment = Vec<D>::Zero();
  for (const auto& h : hs) {
    normal_moments += h.normal * h.normal.transpose();
    moment += h.offset * h.normal;
  }
  // Normals that do not span R^D leave the region unbounded; pass 0 proves it
  // (from the origin, as x0 is then not unique).
  Vec<D> center = normal_moments.ldlt().solve(moment);
  const Vec<D> spectrum = symmetric_eigen<D>(normal_moments).values;
  if (!center.allFinite() || !(spectrum[0] > 1e-12 * spectrum[D - 1]))
    center.setZero();
  std::vector<HalfSpace<D>> centered;
  double spread = 0;
  for (const auto& h : hs) {
    centered.push_back({h.normal, h.offset - h.normal.dot(center)});
    spread = std::max(spread, std::abs(centered.back().offset));
  }
  // All planes through x0: a cone (unbounded) or a point (empty); any box tells.
  if (!(spread > 0)) spread = 1;
  double big = 1e6 * spread;
  Box<D> box{Vec<D>::Constant(-big), Vec<D>::Constant(big)};
  for (int pass = 0; pass < 2; ++pass) {
    const ConvexPolytope<D> polytope = intersect_halfspaces<D>(box, pass == 0 ? centered : hs);
    const CellView<D> cell = polytope.view();
    if (cell.degenerate)
      throw std::invalid_argument("convex domain: the polytope could not be clipped consistently (rounding: "
                                  "nearly coincident half-spaces, or a region too small for its distance "
                                  "from the origin?)");
    if (cell.empty || !(cell.measure > 0))
      throw std::invalid_argument("convex domain: the half-spaces have an empty intersection");
    Vec<D> lo = cell.vertex[0], hi = cell.vertex[0];
    for (int v = 1; v < cell.vertex_count; ++v) {
      lo = lo.cwiseMin(cell.vertex[v]);
      hi = hi.cwiseMax(cell.vertex[v]);
    }
    if (pass == 0) {
      const bool reaches_box = (lo.array() <= -0.5 * big).any() || (hi.array() >= 0.5 * big).any();
      if (reaches_box && big < 1e12 * spread) {
        // A thin region reaches far past its planes' distances from x0 (the
        // tip of a triangle 5e5 times longer than wide lies 1e6 spreads
        // away): once more in a box 1e6 times larger, before calling it unbounded.
        big = 1e12 * spread;
        box = Box<D>{Vec<D>::Constant(-big), Vec<D>::Constant(big)};
        pass = -1;
        continue;
      }
      if (reaches_box) throw std::invalid_argument("convex domain: the half-spaces do not bound a region");
      lo += center;
      hi += center;
      // Half-spaces hold absolute offsets: a region of size s at distance c from the
      // origin is cut out with rounding eps * c, i.e. a relative error eps * c / s in
      // every cell clipped by it (4e-6 for ball:1e11,0,0,1, found by fuzz_domain_spec).
      // Keep it near 1e-10.
      const double distance = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
      if (!((hi - lo).maxCoeff() >= 1e-6 * distance))
        throw std::invalid_argument("convex domain: the region (size " + std::to_string((hi - lo).maxCoeff()) +
                                    ") is too small for its distance from the origin (" +
                                    std::to_string(distance) +
                                    "); need size >= 1e-6 * distance: translate it towards the origin");
      const Vec<D> margin = Vec<D>::Constant(0.01 * (hi - lo).maxCoeff());
      box = Box<D>{lo - margin, hi + margin};
    } else {
      if (!((hi - lo).array() > 1e-12 * (hi - lo).maxCoeff()).all())
        throw std::invalid_argument("convex domain: the region is flat (zero measure)");
      // Axis-aligned half-spaces are faces of the bounding box: snap the box to
      // them and drop them, or every cell would be clipped twice by one plane.
      std::vector<HalfSpace<D>> kept;
      for (const auto& h : hs) {
        const int axis = axis_of<D>(h.normal);
        if (axis < 0) {
          kept.push_back(h);
        } else if (h.normal[axis] > 0) {
          hi[axis] = h.offset;
        } else {
          lo[axis] = -h.offset;
        }
      }
      ConvexPiece<D> piece{Box<D>{lo, hi}, kept, cell.measure};
      return make_domain<D>(piece, "convex");
    }
  }
  throw std::logic_error("unreachable");
}

namespace {

// The same precision rule as Domain::convex's (size >= 1e-6 * distance from the
// origin), checked before any clipping: a tiny region far away is first cut out of
// a box 1e6 times its offsets, where the 3D clipper's own tolerances break down
// (fuzz_domain_spec: ball:99100000,9999101,1,01,1 failed an assertion there).
void require_size_for_distance(const char* what, double size, double distance) {
  if (!(size >= 1e-6 * distance))
    throw std::invalid_argument(std::string(what) + ": the region (size " + std::to_string(size) +
                                ") is too small for its distance from the origin (" + std::to_string(distance) +
                                "); need size >= 1e-6 * distance: translate it towards the origin");
}

}  // namespace

Domain2 convex_polygon_domain(const std::vector<Vec2>& vertices) {
  const int n = int(vertices.size());
  if (n < 3)
    throw std::invalid_argument("convex polygon: need at least 3 vertices, got " + std::to_string(n));
  double twice_area = 0, extent = 0;
  for (int k = 0; k < n; ++k) {
    if (!vertices[k].allFinite())
      throw std::invalid_argument("convex polygon: vertex " + std::to_string(k) + " is not finite");
    const Vec2 &a = vertices[k], &b = vertices[(k + 1) % n];
    twice_area += a.x() * b.y() - a.y() * b.x();
    extent = std::max(extent, (b - a).norm());
  }
  if (!(std::abs(twice_area) > 1e-14 * extent * extent))
    throw std::invalid_argument("convex polygon: zero area (collinear vertices)");
  const double orientation = twice_area > 0 ? 1 : -1;
  std::vector<HalfSpace<2>> hs;
  for (int k = 0; k < n; ++k) {
    const Vec2 &a = vertices[k], &b = vertices[(k + 1) % n];
    const Vec2 edge = orientation * (b - a);
    if (!(edge.norm() > 1e-14 * extent))
      throw std::invalid_argument("convex polygon: vertices " + std::to_string(k) + " and " +
                                  std::to_string((k + 1) % n) + " coincide");
    const Vec2 normal(edge.y(), -edge.x());  // outward for a counter-clockwise loop
    // Convex iff every vertex lies on the inner side of every edge's line
    // (this also rejects loops that wind twice, like a pentagram).
    for (int m = 0; m < n; ++m)
      if (normal.dot(vertices[m] - a) > 1e-12 * extent * edge.norm())
        throw std::invalid_argument("convex polygon: not convex (vertex " + std::to_string(m) +
                                    " lies outside the line of edge " + std::to_string(k) + ")");
    hs.push_back({normal, normal.dot(a)});
  }
  Domain2 d = Domain2::convex(hs);
  return d;
}

Domain2 convex_polygons_domain(const std::vector<Vec2>& points, const std::vector<std::vector<int>>& polygons,
                               std::string description, const BoundaryTagger<2>& tagger) {
  const int np = int(points.size());
  // Undirected edge -> number of polygons using it (sorted list, no map).
  std::vector<std::pair<std::pair<int, int>, int>> edges;  // ((min, max), polygon)
  std::vector<char> kept(polygons.size(), 0);
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    const std::vector<int>& poly = polygons[k];
    const int n = int(poly.size());
    if (n < 3)
      throw std::invalid_argument(description + ": polygon " + std::to_string(k) + " has fewer than 3 vertices");
    double twice = 0, extent = 0;
    for (int v = 0; v < n; ++v) {
      if (poly[v] < 0 || poly[v] >= np)
        throw std::invalid_argument(description + ": polygon " + std::to_string(k) + " uses vertex " +
                                    std::to_string(poly[v]) + " of " + std::to_string(np));
      const Vec2 &a = points[poly[v]], &b = points[poly[(v + 1) % n]];
      twice += (a.x() - points[poly[0]].x()) * (b.y() - points[poly[0]].y()) -
               (a.y() - points[poly[0]].y()) * (b.x() - points[poly[0]].x());
      extent = std::max(extent, (b - a).norm());
    }
    if (twice < -1e-12 * extent * extent)
      throw std::invalid_argument(description + ": polygon " + std::to_string(k) + " is clockwise");
    if (!(twice > 1e-14 * extent * extent)) continue;  // a sliver of collinear vertices: no area
    kept[k] = 1;
    for (int v = 0; v < n; ++v) edges.push_back({{std::min(poly[v], poly[(v + 1) % n]), std::max(poly[v], poly[(v + 1) % n])}, int(k)});
  }
  std::sort(edges.begin(), edges.end());
  auto uses = [&](int a, int b) {
    const std::pair<int, int> key(std::min(a, b), std::max(a, b));
    const auto lo = std::lower_bound(edges.begin(), edges.end(), std::make_pair(key, -1));
    int count = 0;
    for (auto it = lo; it != edges.end() && it->first == key; ++it) ++count;
    return count;
  };
  std::vector<ConvexPiece<2>> pieces;
  std::vector<BoundaryFace<2>> boundary;
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    if (!kept[k]) continue;
    const std::vector<int>& poly = polygons[k];
    const int n = int(poly.size());
    ConvexPiece<2> piece;
    piece.box = Box<2>{points[poly[0]], points[poly[0]]};
    double twice = 0, extent = 0;
    for (int v = 0; v < n; ++v) {
      const Vec2 &a = points[poly[v]], &b = points[poly[(v + 1) % n]];
      piece.box.lo = piece.box.lo.cwiseMin(a);
      piece.box.hi = piece.box.hi.cwiseMax(a);
      twice += (a.x() - points[poly[0]].x()) * (b.y() - points[poly[0]].y()) -
               (a.y() - points[poly[0]].y()) * (b.x() - points[poly[0]].x());
      extent = std::max(extent, (b - a).norm());
    }
    piece.measure = 0.5 * twice;
    for (int v = 0; v < n; ++v) {
      const Vec2 &a = points[poly[v]], &b = points[poly[(v + 1) % n]];
      const Vec2 edge = b - a;
      if (!(edge.norm() > 0)) continue;  // repeated vertex
      const Vec2 normal = Vec2(edge.y(), -edge.x()) / edge.norm();  // outward (counter-clockwise)
      for (int m = 0; m < n; ++m)
        if (normal.dot(points[poly[m]] - a) > 1e-12 * extent)
          throw std::invalid_argument(description + ": polygon " + std::to_string(k) + " is not convex");
      const int count = uses(poly[v], poly[(v + 1) % n]);
      if (count > 2)
        throw std::invalid_argument(description + ": edge (" + std::to_string(poly[v]) + ", " +
                                    std::to_string(poly[(v + 1) % n]) + ") is shared by " +
                                    std::to_string(count) + " polygons (overlapping polygons)");
      const HalfSpace<2> h{normal, normal.dot(a)};
      add_plane<2>(piece, h, count == 2 ? kInteriorFace : kDomainBoundary);
      if (count == 1) {
        const std::array<int, 2> ends{poly[v], poly[(v + 1) % n]};
        boundary.push_back(BoundaryFace<2>{{a, b}, h, tagger ? tagger(ends) : BoundaryTag{int(boundary.size()), -1}});
      }
    }
    pieces.push_back(std::move(piece));
  }
  return Domain2::from_pieces(std::move(pieces), std::move(boundary), std::move(description));
}

namespace {
// The vertex of triangle (p, q, r) opposite its longest edge: the cross
// product of the two edges leaving it is the best conditioned of the three
// (the same vector, twice the area; the shortest edges, so the largest sine).
// From a needle's far tip instead, the two long edges nearly coincide, and
// the face's plane tilted by 1e-16 times the aspect ratio: a tetrahedron
// 7e5 times longer than thick came out 6e-6 too large.
int face_base_index(const Vec3& p, const Vec3& q, const Vec3& r) {
  const double qr = (r - q).squaredNorm(), rp = (p - r).squaredNorm(), pq = (q - p).squaredNorm();
  return qr >= rp && qr >= pq ? 0 : rp >= pq ? 1 : 2;
}
const Vec3& face_base(const Vec3& p, const Vec3& q, const Vec3& r) {
  const int k = face_base_index(p, q, r);
  return k == 0 ? p : k == 1 ? q : r;
}
// (q - p) x (r - p), computed from the best-conditioned vertex.
Vec3 face_normal(const Vec3& p, const Vec3& q, const Vec3& r) {
  switch (face_base_index(p, q, r)) {
    case 0: return (q - p).cross(r - p);
    case 1: return (r - q).cross(p - q);
    default: return (p - r).cross(q - r);
  }
}
}  // namespace

Domain3 tetrahedra_domain(const std::vector<Vec3>& points, const std::vector<std::array<int, 4>>& tetrahedra,
                          std::string description, TetrahedraMerge merge, const BoundaryTagger<3>& tagger) {
  const int np = int(points.size());
  struct FaceKey {
    std::array<int, 3> key;
    int tet, face;
    bool operator<(const FaceKey& o) const { return key < o.key || (key == o.key && tet < o.tet); }
  };
  // Face f of a tetrahedron is the one opposite its vertex f.
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  std::vector<FaceKey> faces;
  for (std::size_t k = 0; k < tetrahedra.size(); ++k) {
    const auto& t = tetrahedra[k];
    for (int v : t)
      if (v < 0 || v >= np)
        throw std::invalid_argument(description + ": tetrahedron " + std::to_string(k) + " uses vertex " +
                                    std::to_string(v) + " of " + std::to_string(np));
    const Vec3 &a = points[t[0]], &b = points[t[1]], &c = points[t[2]], &d = points[t[3]];
    const double six = (b - a).dot((c - a).cross(d - a));
    const double scale = std::max({(b - a).norm(), (c - a).norm(), (d - a).norm()});
    if (!(six > 1e-14 * scale * scale * scale))
      throw std::invalid_argument(description + ": tetrahedron " + std::to_string(k) +
                                  (six < 0 ? " is inverted (negative volume)" : " is flat (zero volume)"));
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> key{t[kFace[f][0]], t[kFace[f][1]], t[kFace[f][2]]};
      std::sort(key.begin(), key.end());
      faces.push_back({key, int(k), f});
    }
  }
  std::sort(faces.begin(), faces.end());
  // shared[4k + f]: how many tetrahedra use face f of tetrahedron k.
  std::vector<int> shared(4 * tetrahedra.size(), 0);
  for (std::size_t a = 0; a < faces.size();) {
    std::size_t b = a;
    while (b < faces.size() && faces[b].key == faces[a].key) ++b;
    if (b - a > 2)
      throw std::invalid_argument(description + ": a triangle is shared by " + std::to_string(b - a) +
                                  " tetrahedra (overlapping tetrahedra), e.g. tetrahedron " +
                                  std::to_string(faces[a].tet));
    for (std::size_t c = a; c < b; ++c) shared[4 * faces[c].tet + faces[c].face] = int(b - a);
    a = b;
  }
  std::vector<std::pair<int, int>> adjacent;  // tetrahedra sharing a face, in the faces' sorted order
  for (std::size_t a = 0; a + 1 < faces.size(); ++a)
    if (faces[a].key == faces[a + 1].key) adjacent.push_back({faces[a].tet, faces[a + 1].tet});
  std::vector<MeshCell<3>> cells;
  std::vector<BoundaryFace<3>> boundary;
  Box<3> extent{Vec3::Constant(INFINITY), Vec3::Constant(-INFINITY)};  // of the tetrahedra's vertices
  for (std::size_t k = 0; k < tetrahedra.size(); ++k) {
    const auto& t = tetrahedra[k];
    MeshCell<3> cell;
    cell.vertex.assign(t.begin(), t.end());
    std::sort(cell.vertex.begin(), cell.vertex.end());
    const Vec3 &a = points[t[0]], &b = points[t[1]], &c = points[t[2]], &d = points[t[3]];
    cell.measure = (b - a).dot((c - a).cross(d - a)) / 6;
    for (int v : t) {
      extent.lo = extent.lo.cwiseMin(points[v]);
      extent.hi = extent.hi.cwiseMax(points[v]);
    }
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> ids{t[kFace[f][0]], t[kFace[f][1]], t[kFace[f][2]]};
      Vec3 p = points[ids[0]], q = points[ids[1]], r = points[ids[2]];
      const Vec3 base = face_base(p, q, r);
      Vec3 normal = face_normal(p, q, r);
      if (normal.dot(points[t[f]] - base) > 0) {  // point away from the opposite vertex
        normal = -normal;
        std::swap(q, r);
        std::swap(ids[1], ids[2]);
      }
      normal.normalize();
      const HalfSpace<3> h{normal, normal.dot(base)};
      const bool interior = shared[4 * k + f] == 2;
      cell.plane.push_back(h);
      cell.tag.push_back(interior ? kInteriorFace : kDomainBoundary);
      if (!interior)
        boundary.push_back(BoundaryFace<3>{{p, q, r}, h, tagger ? tagger(ids) : BoundaryTag{int(boundary.size()), -1}});
    }
    cells.push_back(std::move(cell));
  }
  if (merge == TetrahedraMerge::convex_pieces)
    cells = merge_convex_cells<3>(std::move(cells), adjacent, points, 1e-12 * (extent.hi - extent.lo).maxCoeff());
  std::vector<ConvexPiece<3>> pieces;
  for (const MeshCell<3>& cell : cells) {
    ConvexPiece<3> piece;
    piece.box = Box<3>{points[cell.vertex[0]], points[cell.vertex[0]]};
    for (int v : cell.vertex) {
      piece.box.lo = piece.box.lo.cwiseMin(points[v]);
      piece.box.hi = piece.box.hi.cwiseMax(points[v]);
    }
    piece.measure = cell.measure;
    for (std::size_t p = 0; p < cell.plane.size(); ++p) add_plane<3>(piece, cell.plane[p], cell.tag[p]);
    pieces.push_back(std::move(piece));
  }
  return Domain3::from_pieces(std::move(pieces), std::move(boundary), std::move(description));
}


template <int D>
Domain<D> linear_image(const Domain<D>& domain, const Eigen::Matrix<double, D, D>& A) {
  const double det = A.determinant();
  if (!A.allFinite() || !(std::abs(det) > 0) || !std::isfinite(det))
    throw std::invalid_argument("linear image of a domain: the map is singular or not finite");
  // n . x <= o with x = A^-1 y  <=>  (A^-T n) . y <= o.
  const Eigen::Matrix<double, D, D> normal_map = A.inverse().transpose();
  const auto image_plane = [&](const HalfSpace<D>& h) {
    const Vec<D> n = normal_map * h.normal;
    return HalfSpace<D>{n / n.norm(), h.offset / n.norm()};
  };
  std::vector<ConvexPiece<D>> pieces;
  for (const ConvexPiece<D>& piece : domain.pieces()) {
    // The piece's planes, box faces included, with their tags.
    std::vector<HalfSpace<D>> plane = piece.halfspaces;
    std::vector<int> tag = piece.halfspace_tag;
    tag.resize(plane.size(), kDomainBoundary);
    for (int a = 0; a < D; ++a) {
      plane.push_back({-Vec<D>::Unit(a), -piece.box.lo[a]});
      tag.push_back(piece.box_tag[2 * a]);
      plane.push_back({Vec<D>::Unit(a), piece.box.hi[a]});
      tag.push_back(piece.box_tag[2 * a + 1]);
    }
    // Keep only the planes the piece has a facet on: the box of a triangle or a
    // tetrahedron touches it at vertices, and its image would be a plane through
    // a vertex, cutting nothing but inviting rounding.
    const ConvexPolytope<D> polytope = intersect_halfspaces<D>(piece.box, piece.halfspaces);
    const CellView<D> cell = polytope.view();
    if (cell.empty || cell.degenerate)
      throw std::invalid_argument("linear image of a domain: a piece could not be clipped consistently");
    const double size = (piece.box.hi - piece.box.lo).maxCoeff();
    std::vector<char> used(plane.size(), 0);
    for (int k = 0; k < cell.facet_count; ++k) {
      if (!(cell.facet[k].measure > 1e-12 * std::pow(size, D - 1))) continue;
      const std::vector<Vec<D>> vertex = facet_vertices<D>(cell, k);
      std::size_t best = 0;
      double best_residual = INFINITY;
      for (std::size_t p = 0; p < plane.size(); ++p) {
        double residual = 0;
        for (const Vec<D>& v : vertex) residual = std::max(residual, std::abs(plane[p].normal.dot(v) - plane[p].offset));
        if (residual < best_residual) best = p, best_residual = residual;
      }
      used[best] = 1;
    }
    ConvexPiece<D> image;
    image.measure = piece.measure * std::abs(det);
    image.box = Box<D>{A * cell.vertex[0], A * cell.vertex[0]};
    for (int v = 1; v < cell.vertex_count; ++v) {
      image.box.lo = image.box.lo.cwiseMin(A * cell.vertex[v]);
      image.box.hi = image.box.hi.cwiseMax(A * cell.vertex[v]);
    }
    std::vector<HalfSpace<D>> mapped;
    for (std::size_t p = 0; p < plane.size(); ++p) {
      mapped.push_back(image_plane(plane[p]));
      // An axis-aligned image is a face of the image's box: make the box exact
      // so that add_plane recognises it.
      const HalfSpace<D>& h = mapped.back();
      const int a = axis_of<D>(h.normal);
      if (used[p] && a >= 0) (h.normal[a] > 0 ? image.box.hi[a] : image.box.lo[a]) = h.normal[a] * h.offset;
    }
    for (std::size_t p = 0; p < plane.size(); ++p)
      if (used[p]) add_plane<D>(image, mapped[p], tag[p]);
    pieces.push_back(std::move(image));
  }
  std::vector<BoundaryFace<D>> boundary;
  for (const BoundaryFace<D>& face : domain.boundary_faces()) {
    BoundaryFace<D> image = face;
    for (Vec<D>& v : image.vertex) v = A * v;
    image.plane = image_plane(face.plane);
    boundary.push_back(image);
  }
  return Domain<D>::from_pieces(std::move(pieces), std::move(boundary), domain.description());
}

template Domain<2> linear_image<2>(const Domain<2>&, const Eigen::Matrix<double, 2, 2>&);
template Domain<3> linear_image<3>(const Domain<3>&, const Eigen::Matrix<double, 3, 3>&);

Domain2 disk_domain(const Vec2& center, double radius, int segments) {
  if (!center.allFinite()) throw std::invalid_argument("disk domain: non-finite centre");
  if (!(radius > 0) || !std::isfinite(radius))
    throw std::invalid_argument("disk domain: radius must be positive, got " + std::to_string(radius));
  require_size_for_distance("disk domain", 2 * radius, center.cwiseAbs().maxCoeff() + radius);
  // Building the polygon costs O(segments^2) (convexity check, then clipping one cell
  // by every edge), and every cell near the boundary tests every edge: 1024 (area
  // within 7e-6 of the circle's, built in 10 ms) is plenty; 1e6, allowed before, hung
  // (found by fuzz_domain_spec).
  if (segments < 3 || segments > kMaxDiskSegments)
    throw std::invalid_argument("disk domain: segments must be in [3, " + std::to_string(kMaxDiskSegments) +
                                "], got " + std::to_string(segments));
  std::vector<Vec2> v;
  const double pi = std::acos(-1.0);
  for (int k = 0; k < segments; ++k) {
    const double a = 2 * pi * k / segments;
    v.push_back(center + radius * Vec2(std::cos(a), std::sin(a)));
  }
  return convex_polygon_domain(v);
}

Domain3 ball_domain(const Vec3& center, double radius, int level) {
  if (!center.allFinite()) throw std::invalid_argument("ball domain: non-finite centre");
  if (!(radius > 0) || !std::isfinite(radius))
    throw std::invalid_argument("ball domain: radius must be positive, got " + std::to_string(radius));
  require_size_for_distance("ball domain", 2 * radius, center.cwiseAbs().maxCoeff() + radius);
  // Level l has 20 * 4^l faces, costs O(faces^2) to build, and every cell near the
  // boundary tests every face: level 3 (1280 faces, volume within 0.9% of the
  // sphere's, 40 ms) is the finest; level 4 took 0.25 s, 6 (allowed before) 70 s
  // (found by fuzz_domain_spec).
  if (level < 0 || level > kMaxBallLevel)
    throw std::invalid_argument("ball domain: level must be in [0, " + std::to_string(kMaxBallLevel) +
                                "], got " + std::to_string(level));
  // Icosahedron: the 12 points (0, ±1, ±phi) cyclically; faces are the triples
  // at mutual distance 2 (the edge length).
  const double phi = 0.5 * (1 + std::sqrt(5.0));
  std::vector<Vec3> p;
  for (double s : {-1.0, 1.0})
    for (double t : {-phi, phi}) {
      p.emplace_back(0, s, t);
      p.emplace_back(s, t, 0);
      p.emplace_back(t, 0, s);
    }
  for (Vec3& q : p) q.normalize();
  std::vector<std::array<int, 3>> faces;
  const double e2 = 4.0 / (1 + phi * phi);  // squared edge length on the unit sphere
  auto adjacent = [&](int a, int b) { return std::abs((p[a] - p[b]).squaredNorm() - e2) < 1e-9; };
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b)
      for (int c = b + 1; c < 12; ++c)
        if (adjacent(a, b) && adjacent(b, c) && adjacent(a, c)) faces.push_back({a, b, c});
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      p.push_back((p[a] + p[b]).normalized());
      return midpoint[key] = int(p.size()) - 1;
    };
    std::vector<std::array<int, 3>> finer;
    for (const auto& f : faces) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      finer.push_back({f[0], ab, ca});
      finer.push_back({ab, f[1], bc});
      finer.push_back({ca, bc, f[2]});
      finer.push_back({ab, bc, ca});
    }
    faces.swap(finer);
  }
  std::vector<HalfSpace<3>> hs;
  for (const auto& f : faces) {
    const Vec3 a = center + radius * p[f[0]], b = center + radius * p[f[1]],
               c = center + radius * p[f[2]];
    Vec3 normal = (b - a).cross(c - a).normalized();
    if (normal.dot(a - center) < 0) normal = -normal;
    hs.push_back({normal, normal.dot(a)});
  }
  return Domain3::convex(hs);
}

template class Domain<2>;
template class Domain<3>;
template Domain<2> make_domain<2>(ConvexPiece<2>, std::string);
template Domain<3> make_domain<3>(ConvexPiece<3>, std::string);

}  // namespace opd
