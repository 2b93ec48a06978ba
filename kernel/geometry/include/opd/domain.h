// Domains the power cells are clipped to.
//
// A domain is a union of convex pieces with disjoint interiors. Boxes, convex
// polygons / polyhedra, disks and balls are a single piece (the cell builder's
// fast path). Non-convex domains (polygons with holes, triangle and tetrahedral
// meshes) are many pieces, found through a spatial index of their boxes, plus
// the list of their boundary faces (edges / triangles), also indexed: a cell
// that meets no boundary face lies wholly inside or wholly outside the domain.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "opd/geometry.h"

namespace opd {

// A bounded convex polytope: its bounding box and the half-spaces that cut it
// out of that box. Planes are stored normalized (|normal| = 1).
template <int D>
struct ConvexPiece {
  ConvexPiece() = default;
  ConvexPiece(const Box<D>& box, std::vector<HalfSpace<D>> halfspaces, double measure)
      : box(box), halfspaces(std::move(halfspaces)), measure(measure) {}

  Box<D> box;
  std::vector<HalfSpace<D>> halfspaces;  // empty for a box piece
  double measure = 0;                    // area / volume
  // What a cell facet on each plane is: kDomainBoundary, or kInteriorFace when
  // another piece lies across it. `halfspace_tag` parallels `halfspaces` (empty:
  // all boundary); box_tag[2a] / [2a+1] tag the lower / upper face of axis a.
  std::vector<int> halfspace_tag;
  std::array<int, 2 * D> box_tag = boundary_tags();

  static constexpr std::array<int, 2 * D> boundary_tags() {
    std::array<int, 2 * D> t{};
    for (int& v : t) v = kDomainBoundary;
    return t;
  }
};

// What a boundary face is in the input, for boundary conditions. `id`: the
// input's boundary element (polygon files: the edge, numbered over the loops
// in file order, edge k of a loop running from its vertex k to k+1; meshes:
// the face's index in the domain's boundary list unless the reader says
// otherwise). `group`: polygon files, the loop (0 outer, then the holes in
// file order); Gmsh files, the first physical tag of the boundary element
// (2D line, 3D triangle) on the same nodes; -1 if none.
struct BoundaryTag {
  int id = -1;
  int group = -1;
};

// A face of a non-convex domain's boundary: a segment (2D) or a triangle (3D),
// with the outward plane it lies on and its tag.
template <int D>
struct BoundaryFace {
  std::array<Vec<D>, D> vertex;
  HalfSpace<D> plane;  // outward normal; the domain is locally on the side <= offset
  BoundaryTag tag;
};

// Called by the union-of-polytopes builders once per boundary face with the
// face's point indices (2D: the edge (a, b) as the counter-clockwise polygon
// runs; 3D: the triangle, outward oriented). Empty: tag.id = the face's
// index in the boundary list, tag.group = -1.
template <int D>
using BoundaryTagger = std::function<BoundaryTag(const std::array<int, D>& points)>;

template <int D>
struct DomainIndex;  // spatial indexes of pieces and boundary faces (internal)

template <int D>
class Domain {
 public:
  static constexpr int dimension = D;
  const std::vector<ConvexPiece<D>>& pieces() const { return pieces_; }
  const Box<D>& bounding_box() const { return box_; }
  double measure() const { return measure_; }
  const std::string& description() const { return description_; }
  bool is_convex() const { return pieces_.size() == 1; }
  bool contains(const Vec<D>& x) const;  // closed domain; indexed, fast for many pieces
  // A convex piece holding the domain, where power cells are first built: the
  // domain itself if convex, else its box cut by the planes normal to the
  // diagonal directions that support the pieces (an L's convex hull).
  const ConvexPiece<D>& convex_superset() const { return superset_; }

  // Empty for a convex domain.
  const std::vector<BoundaryFace<D>>& boundary_faces() const { return boundary_; }
  // Spatial indexes of the pieces' and boundary faces' boxes, for the cell
  // builder (internal: opd/domain_index.h; shared, immutable, between copies).
  const DomainIndex<D>& index() const;

  // Axis-aligned box; throws std::invalid_argument if empty, inverted or not finite.
  static Domain box(const Vec<D>& lo, const Vec<D>& hi);
  // Intersection of half-spaces { normal . x <= offset }; must be bounded and
  // have positive measure.
  static Domain convex(const std::vector<HalfSpace<D>>& halfspaces);
  // Union of convex pieces with disjoint interiors (their tags set), bounded by
  // `boundary`. The callers below build both consistently; throws
  // std::invalid_argument if there is no piece or the measure is not positive.
  static Domain from_pieces(std::vector<ConvexPiece<D>> pieces, std::vector<BoundaryFace<D>> boundary,
                            std::string description);

 private:
  std::vector<ConvexPiece<D>> pieces_;
  ConvexPiece<D> superset_;
  Box<D> box_;
  double measure_ = 0;
  std::string description_;
  std::vector<BoundaryFace<D>> boundary_;
  std::shared_ptr<const DomainIndex<D>> index_;
  template <int E>
  friend Domain<E> make_domain(ConvexPiece<E> piece, std::string description);
};

using Domain2 = Domain<2>;
using Domain3 = Domain<3>;

// Convex polygon from its vertices (either orientation). Throws if fewer than
// three vertices, repeated or collinear vertices, or the loop is not convex.
Domain2 convex_polygon_domain(const std::vector<Vec2>& vertices);
// Regular polygon with `segments` vertices on the circle (the domain *is* that polygon),
// 3 <= segments <= kMaxDiskSegments.
constexpr int kMaxDiskSegments = 1024;
Domain2 disk_domain(const Vec2& center, double radius, int segments = 64);
// Geodesic polyhedron: an icosahedron subdivided `level` times, vertices on the sphere,
// 0 <= level <= kMaxBallLevel (20 * 4^level faces).
constexpr int kMaxBallLevel = 3;
Domain3 ball_domain(const Vec3& center, double radius, int level = 2);

// Union of convex polygons (vertex indices into `points`, counter-clockwise,
// e.g. the triangles of a mesh). An edge shared by two polygons is interior;
// the others form the boundary. Zero-area polygons are dropped. Throws
// std::invalid_argument naming the polygon on a bad index or a non-convex,
// clockwise or self-overlapping polygon.
Domain2 convex_polygons_domain(const std::vector<Vec2>& points, const std::vector<std::vector<int>>& polygons,
                               std::string description, const BoundaryTagger<2>& tagger = {});
// Union of tetrahedra (indices into `points`, positively oriented:
// (b-a).((c-a)x(d-a)) > 0). A triangle shared by two tetrahedra is interior.
// By default adjacent tetrahedra are merged into larger convex pieces (fewer
// clips per restricted cell, fewer parts to integrate); the boundary faces
// stay the mesh's triangles.
enum class TetrahedraMerge { convex_pieces, none };
Domain3 tetrahedra_domain(const std::vector<Vec3>& points, const std::vector<std::array<int, 4>>& tetrahedra,
                          std::string description, TetrahedraMerge merge = TetrahedraMerge::convex_pieces,
                          const BoundaryTagger<3>& tagger = {});

// The image { A x : x in domain } of a domain under an invertible linear map:
// each piece's facets keep their tags, boundary faces are mapped, measures are
// multiplied by |det A|. (Power diagrams commute with linear maps, so the
// optimizer can work in a frame where the optimal cells are round.) Throws
// std::invalid_argument if A is not finite or singular.
template <int D>
Domain<D> linear_image(const Domain<D>& domain, const Eigen::Matrix<double, D, D>& A);

}  // namespace opd
