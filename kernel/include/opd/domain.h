// Domains the power cells are clipped to.
//
// A domain is a union of convex pieces; today every domain kind is a single
// convex piece (box, convex polygon / polyhedron, disk, ball). The cell builder
// only consults `pieces()`, so non-convex domains (polygons with holes,
// tetrahedral meshes) can come as many pieces without touching the clipper.
#pragma once

#include <string>
#include <vector>

#include "opd/geometry.h"

namespace opd {

// A bounded convex polytope: its bounding box and the half-spaces that cut it
// out of that box. Planes are stored normalized (|normal| = 1).
template <int D>
struct ConvexPiece {
  Box<D> box;
  std::vector<HalfSpace<D>> halfspaces;  // empty for a box piece
  double measure = 0;                    // area / volume
};

template <int D>
class Domain {
 public:
  static constexpr int dimension = D;
  const std::vector<ConvexPiece<D>>& pieces() const { return pieces_; }
  const Box<D>& bounding_box() const { return box_; }
  double measure() const { return measure_; }
  const std::string& description() const { return description_; }
  bool is_convex() const { return pieces_.size() == 1; }
  bool contains(const Vec<D>& x) const;  // closed domain

  // Axis-aligned box; throws std::invalid_argument if empty, inverted or not finite.
  static Domain box(const Vec<D>& lo, const Vec<D>& hi);
  // Intersection of half-spaces { normal . x <= offset }; must be bounded and
  // have positive measure.
  static Domain convex(const std::vector<HalfSpace<D>>& halfspaces);

 private:
  std::vector<ConvexPiece<D>> pieces_;
  Box<D> box_;
  double measure_ = 0;
  std::string description_;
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

// Parses a domain spec: 2D `box:x0,x1,y0,y1`, `disk:cx,cy,r[,segments]`;
// 3D `box:x0,x1,y0,y1,z0,z1`, `ball:cx,cy,cz,r[,level]`. Throws
// std::invalid_argument naming the spec and what is wrong.
int domain_spec_dimension(const std::string& spec);
Domain2 parse_domain2(const std::string& spec);
Domain3 parse_domain3(const std::string& spec);

}  // namespace opd
