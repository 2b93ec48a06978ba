// A convex polyhedron clipped by half-spaces, in the dual representation of
// geogram's ConvexCell: the cell is a set of planes, and each cell vertex is a
// triangle (a, b, c) of plane indices. Around every vertex the three planes are
// ordered so that det(n_a, n_b, n_c) > 0; with that orientation the dual
// triangles form a closed, consistently oriented surface.
//
// Clipping by a plane marks the triangles whose vertex violates it (the
// conflict zone, connected for a convex cell), and replaces them by a fan of
// new triangles around the new plane, one per boundary edge of the zone. Facet
// polygons are recovered by walking the triangles around each plane.
#pragma once

#include <cstdint>
#include <vector>

#include "opd/geometry.h"

namespace opd {

class PowerCell3 {
 public:
  // A plane of the cell: { y : normal . y <= offset }, tagged by the neighbour
  // site that induced it or kDomainBoundary.
  struct Plane {
    Vec3 normal;
    double offset;
    int tag;
  };

  // Starts from the box [lo, hi] (local coordinates). Plane tags are
  // face_tag[2 * axis + side] (side 0: lower, 1: upper), or kDomainBoundary.
  void reset(const Vec3& lo, const Vec3& hi, const int* face_tag = nullptr);
  bool has_tag(int tag) const;  // some facet lies on a plane tagged `tag`

  // Keeps { y : normal . y <= offset }. Vertices exactly on the plane are kept.
  // Returns true if the cell changed.
  bool clip(const Vec3& normal, double offset, int tag);
  // The same for { y : direction . y <= level } with |direction|^2 = scale2
  // (> 0): clip(direction / |direction|, level / |direction|), with the square
  // root and the division only when the plane cuts.
  bool clip_scaled(const Vec3& direction, double level, double scale2, int tag);
  void make_empty() {
    size_ = 0;
    radius2_ = 0;
  }

  bool empty() const { return size_ == 0; }
  int vertex_count() const { return size_; }
  const Vec3& vertex(int t) const { return point_[t]; }
  const int* vertex_planes(int t) const { return triangle_[t].plane; }  // the 3 planes through vertex t
  const std::vector<Plane>& planes() const { return planes_; }

  double max_squared_radius() const { return radius2_; }  // max |v|^2 over the vertices
  // The vertices' coordinates along `axis` (0, 1, 2) as one array, vertex t
  // at [t]: the same values as vertex(t)[axis], for loops that vectorize.
  const double* coordinates(int axis) const { return axis == 0 ? px_.data() : axis == 1 ? py_.data() : pz_.data(); }
  // Clips whose conflict zone stayed inconsistent even with a tolerance band:
  // the cell's topology may be wrong. Zero on any input we know of.
  int degenerate_clips() const { return degenerate_clips_; }

  // Facet loops, outward oriented (counter-clockwise seen from outside).
  // `loop_vertex` gets, facet after facet, indices into vertex(); `facet_plane`
  // the plane index of each facet; `facet_size` its vertex count. Planes that
  // no longer touch the cell produce no facet. Reuses the vectors' storage.
  // Returns false if some facet loop does not close (the dual triangulation is
  // inconsistent after a rounding-ambiguous clip): the loops are then partial
  // and the cell's geometry is wrong; PowerDiagram flags such a cell degenerate.
  bool facets(std::vector<int>& facet_plane, std::vector<int>& facet_size,
              std::vector<int>& loop_vertex) const;

 private:
  struct Triangle {
    int plane[3];
  };
  Vec3 intersect(int a, int b, int c) const;
  // clip once some vertex is known to be outside by more than the band.
  // `length`: |direction| of the clip_scaled call (1 for clip); side_ holds
  // length times the vertices' distances to the plane.
  bool cut(const Vec3& normal, double offset, int tag, double length);
  struct BoundaryEdge {
    int a, b, t;  // directed edge (a, b) of conflict triangle t
  };
  Vec3 edge_point(int a, int b, int t) const;
  Vec3 edge_point_along(int a, int b, int t) const;  // edge_point when the planes nearly share a line
  bool find_zone_boundary();  // fills boundary_ (boundary_count_); false if the zone is not a disk

  std::vector<Plane> planes_;
  int degenerate_clips_ = 0;
  double radius2_ = 0;  // max |v|^2, kept up to date by reset and clip
  // Buffers that only grow (at least size_ long): the first size_ entries
  // are the cell's vertices, each a triangle and its point.
  int size_ = 0;
  std::vector<Triangle> triangle_;   // one per cell vertex
  std::vector<Vec3> point_;          // the vertex of each triangle
  void reserve(int vertices);  // capacity for that many vertices
  // point_ as three coordinate arrays (at least vertex_count() long), for
  // the plane tests' vectorized loops: written by reset, then slot by slot
  // as cut writes point_.
  std::vector<double> px_, py_, pz_;
  void update_radius_and_coordinates();
  void update_radius();  // radius2_ from px_, py_, pz_
  // Writes side_[t] = direction . v_t - level for every vertex; returns the largest.
  double highest_side(const Vec3& direction, double level);
  std::vector<double> side_;
  // Scratch, kept to avoid allocation in the clipping loop.
  // Buffers written in place (longer than what they hold): the first
  // conflict_count_ entries of conflict_ are the triangles whose vertex
  // violates the new plane, ascending; the first boundary_count_ of boundary_
  // the boundary of that conflict zone.
  std::vector<int> conflict_;
  int conflict_count_ = 0;
  std::vector<BoundaryEdge> boundary_;
  int boundary_count_ = 0;
  std::vector<Vec3> new_point_;
  std::vector<Vec3> cross_new_;          // per plane, its normal x the new plane's (see edge_point)
  std::vector<std::uint64_t> out_mask_;  // per plane, the conflict edges leaving it (<= 64 planes)
  std::vector<int> next_plane_;          // per plane, the next plane along the zone boundary, or -1
  struct Corner {
    int t, q, r;  // triangle t = (p, q, r) in orientation order, in plane p's bucket
  };
  mutable std::vector<int> plane_first_, plane_count_, successor_, successor_owner_;
  mutable std::vector<Corner> around_;
};

}  // namespace opd
