// The site moves of the paper's driver (section 5): cell principal axes, site
// insertion along a cell's short axis, local perturbation, random sampling.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "opd/domain.h"
#include "opd/power_diagram.h"

namespace opd {

// A small, portable, seeded generator (same stream on every platform).
class Random {
 public:
  // The seed is hashed into the state: splitmix64 walks its state in steps of
  // one constant, so seeding with a multiple of that step made seed s + 2 the
  // stream of seed s shifted by two draws (one rejected sample apart).
  explicit Random(std::uint64_t seed);
  std::uint64_t next();                  // splitmix64
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  template <int D>
  Vec<D> in_unit_ball();                 // uniform in the unit disk / ball
 private:
  std::uint64_t state_;
};

// Principal axes of a cell from its exact second moments.
template <int D>
struct CellShape {
  Vec<D> centroid = Vec<D>::Zero();
  Vec<D> short_axis = Vec<D>::Unit(0);   // unit eigenvector of the smallest variance
  double short_length = 0;               // sqrt(12 * smallest variance): the side of the equivalent box
  Vec<D> long_axis = Vec<D>::Unit(D - 1);  // unit eigenvector of the largest variance
  double long_length = 0;
  Eigen::Matrix<double, D, D> covariance = Eigen::Matrix<double, D, D>::Zero();  // second moments / measure
  // Where the cell is longest measured in f's metric (see metric_long_axis);
  // zero until the caller sets it.
  Vec<D> metric_axis = Vec<D>::Zero();
};
template <int D>
CellShape<D> cell_shape(const CellView<D>& cell);

// The direction along which the cell is longest in the metric |H| of f at its
// centroid (H's eigenvalues made absolute, plus 1% of the largest so that a
// flat direction of f stays finite): the largest eigenvector of S C S, with C
// the cell's covariance and S = |H|^(1/2), mapped back by S^-1. The long axis
// if H is zero or not finite.
template <int D>
Vec<D> metric_long_axis(const CellShape<D>& shape, const Eigen::Matrix<double, D, D>& hessian);

// Splits a cell in two with two sites at centroid -/+ a quarter of its short
// side along one axis: the short axis (the paper's insertion, section 5.2:
// the new cells are thinner across it), the long axis (the new cells are
// rounder), or the metric's long axis (the new cells are rounder in f's
// metric, the shape a quadratic model of f asks for; shape.metric_axis, the
// long axis where it is not set).
enum class SplitAxis { short_axis, long_axis, metric_axis };
template <int D>
void split_cell(const CellShape<D>& shape, SplitAxis axis, Vec<D>& site, Vec<D>& new_site);

// The same split for the weighted site `host` of a diagram, in any gauge of
// the diagram (positions and weights that give the same cells, e.g. the OVT
// one, whose sites lie far from their cells): the host stays, and the new site
// x_h + d gets the weight whose bisector with the host is the plane through
// the host cell's centroid c across d: w_h + d.(2 (x_h - c) + d). The new power
// distance is then below the host's exactly where d.(y - c) > 0, so the host
// keeps its cell's part below that plane and the new cell holds the part
// above it: positive measure (a plane through a centroid leaves mass on both
// sides), which split_cell's move (both sites into the cell, equal weights)
// only gives when sites sit in their cells. d runs along split_cell's axis
// (the long axis for SplitAxis::metric_axis: no metric here); its length is
// half of split_cell's step times the gauge's scale (site over centroid
// distances to the neighbours), capped at a tenth of the distance to the
// nearest other site and kept above 1e-3 of that step (why: see the .cpp).
template <int D>
void split_weighted(const PowerDiagram<D>& diagram, const Points<D>& sites, const Eigen::VectorXd& weights, int host,
                    SplitAxis axis, Vec<D>& new_site, double& new_weight);

// Moves every site by lambda * short_length * (random vector in the unit ball),
// clamped to the domain's bounding box.
template <int D>
void perturb_positions(Points<D>& sites, const std::vector<CellShape<D>>& shapes, double lambda,
                       const Box<D>& box, Random& random);

// A uniform random point of the domain (rejection from its bounding box).
template <int D>
Vec<D> random_point(const Domain<D>& domain, Random& random);

}  // namespace opd
