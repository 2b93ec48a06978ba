// Brute-force power cells, used only by the tests as an oracle for the kernel.
//
// Independent of the kernel on purpose: it shares no code with it and uses the
// plainest primal geometry there is. Every cell starts as the domain polygon /
// polyhedron and is clipped by the power bisector of every other site, O(n^2)
// in all (fine up to a few hundred sites). Speed is not a goal; being obviously
// right is.
//
// Power cell of site i:
//   V_i = { x in Omega : |x - x_i|^2 - w_i <= |x - x_j|^2 - w_j  for all j != i },
// i.e. the intersection of the half-spaces
//   2 (x_j - x_i).x <= |x_j|^2 - |x_i|^2 + w_i - w_j,
// evaluated in coordinates y = x - x_i relative to the site, e = x_j - x_i:
//   e.y <= (|e|^2 + w_i - w_j) / 2.
//
// Conventions the tests may rely on:
// - Exact duplicates (x_j == x_i componentwise): cell i is empty if some such j
//   has w_j > w_i, or w_j == w_i and j < i; otherwise the duplicates impose no
//   constraint on i. A site j dominated that way never clips any other cell
//   either: its constraint is implied by (or identical to) the one of the site
//   that dominates it, and clipping twice by the same plane could only split a
//   facet between the two ids through rounding.
// - A clip plane that leaves no vertex strictly outside changes nothing, even if
//   vertices lie exactly on it (so a box clipped by its own faces stays the box,
//   and no zero-area facet is reported for a plane that merely touches the cell).
//   A plane that leaves no vertex strictly inside empties the cell.
// - An empty cell has empty == true, measure 0, centroid 0 and no facets.
// - Sites may lie outside the domain and outside their own cell.
// - facets: neighbour id -> length (2D) / area (3D) of the shared facet; key -1
//   collects all of the domain boundary. Facets of exactly zero size are left
//   out; facets of tiny size that rounding creates near degenerate (co-circular,
//   co-spherical) configurations are kept: compare with a size threshold.
//
// Arithmetic is long double internally (x87 on x86-64: more accurate than the
// double kernel and never contracted into FMAs); results are rounded to double.
#pragma once

#include <Eigen/Core>

#include <map>
#include <vector>

namespace opd::oracle {

struct OracleCell {
  bool empty = true;
  double measure = 0;  // area (2D) / volume (3D)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // z = 0 in 2D
  // neighbour site id -> edge length (2D) / facet area (3D); key -1 = domain boundary (summed)
  std::map<int, double> facets;
};

// The domain is { x : A x <= b }, one row (a_x, a_y, b) per half-plane in 2D and
// (a_x, a_y, a_z, b) per half-space in 3D. It must be bounded, and bbox_lo/bbox_hi
// must contain it (the oracle starts from the box and clips it by the rows, so an
// unbounded domain is silently cut by the box). Rows need not be normalized.
// Throws std::invalid_argument on mismatched sizes, non-finite input, or an empty box.
std::vector<OracleCell> brute_force_cells_2d(const std::vector<Eigen::Vector2d>& sites,
                                             const std::vector<double>& weights,
                                             const std::vector<Eigen::Vector3d>& domain_halfplanes,
                                             Eigen::Vector2d bbox_lo, Eigen::Vector2d bbox_hi);

std::vector<OracleCell> brute_force_cells_3d(const std::vector<Eigen::Vector3d>& sites,
                                             const std::vector<double>& weights,
                                             const std::vector<Eigen::Vector4d>& domain_halfspaces,
                                             Eigen::Vector3d bbox_lo, Eigen::Vector3d bbox_hi);

// Restricted cells on a union of convex pieces (disjoint interiors), brute
// force: the cell of every site is computed in every piece (no index, no
// boundary shortcut) and the results are summed: measures, centroids (by
// measure), neighbour facets. Key -1 collects the domain boundary and the
// interfaces between pieces alike. Each piece is its half-planes / half-spaces
// and a box containing it.
struct OraclePiece2 {
  std::vector<Eigen::Vector3d> halfplanes;
  Eigen::Vector2d lo, hi;
};
struct OraclePiece3 {
  std::vector<Eigen::Vector4d> halfspaces;
  Eigen::Vector3d lo, hi;
};
std::vector<OracleCell> brute_force_restricted_cells_2d(const std::vector<Eigen::Vector2d>& sites,
                                                        const std::vector<double>& weights,
                                                        const std::vector<OraclePiece2>& pieces);
std::vector<OracleCell> brute_force_restricted_cells_3d(const std::vector<Eigen::Vector3d>& sites,
                                                        const std::vector<double>& weights,
                                                        const std::vector<OraclePiece3>& pieces);

// The four half-planes (a_x, a_y, b) of the box [lo, hi]: -x <= -lo.x, x <= hi.x, -y <= -lo.y, y <= hi.y.
std::vector<Eigen::Vector3d> box_halfplanes_2d(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);

// The six half-spaces (a_x, a_y, a_z, b) of the box [lo, hi], in the order -x, +x, -y, +y, -z, +z.
std::vector<Eigen::Vector4d> box_halfspaces_3d(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

}  // namespace opd::oracle
