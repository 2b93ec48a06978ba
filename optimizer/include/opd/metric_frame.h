// The mean metric frame of a problem: the volume-preserving linear change of
// coordinates x = B y in which the optimal cells of f are, on average, round.
//
// Why: power diagrams are invariant under linear maps (a cell is where one
// affine function -2 p_i.x + c_i is lowest, and composing with x = B y gives
// affine functions of y again, with sites B^T p_i), and the energy is too:
// the integral of (f - fit)^2 over a cell is the integral of (f o B - fit o B)^2
// over its preimage, times det B = 1. So minimizing over y-space diagrams of
// g = f o B on the preimage of the domain is the same problem. What changes is
// how the optimizer's heuristics see it: random starts, cell splits, local
// perturbations and the neighbour grid all assume sites near round cells. For
// f = 100x^2 + y^2 the best cells are 10:1 hexagons whose power sites are
// squashed 100:1 across them; in the frame they are regular hexagons with
// sites at their centres, which the paper's pipeline finds (and the grid
// handles) well.
//
// The frame is the average of the local optimal cell shapes: a cell of the L2
// best fit is round in the metric |H| (Hessian with absolute eigenvalues), and
// the sites' density is proportional to rho^(D/4) sqrt(det |H|), so the mean
// is the log-Euclidean average of |H| / det(|H|)^(1/D), weighted by that
// density, over a regular sampling of the domain. One code path for every f:
// where the shapes average to round (x^2 + y^2, x^4 + y^4, x y) B is the
// identity and nothing changes.
#pragma once


#include <Eigen/Core>

#include "opd/domain.h"
#include "opd/scalar_field.h"

namespace opd {

template <int D>
struct MetricFrame {
  Eigen::Matrix<double, D, D> B = Eigen::Matrix<double, D, D>::Identity();  // x = B y, det B = 1
  double stretch = 1;  // aspect ratio of the mean optimal cell (>= 1)
};

// The mean metric frame of f (and rho, may be null) on `domain`, with the
// stretch capped at `max_stretch`. Identity if f has no curvature anywhere.
template <int D>
MetricFrame<D> mean_metric_frame(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                 double max_stretch = 100);

// {y : B y in domain}, pieces and boundary faces included (linear_image).
template <int D>
Domain<D> domain_in_frame(const Domain<D>& domain, const MetricFrame<D>& frame);

// Sites and weights of the y-space diagram (sites, weights) rewritten as the
// same diagram in x-space: p = B^-T q and the same affine functions.
template <int D>
void diagram_from_frame(const MetricFrame<D>& frame, Points<D>& sites, Eigen::VectorXd& weights);

// The inverse: an x-space diagram as the same diagram in y-space, q = B^T p.
template <int D>
void diagram_to_frame(const MetricFrame<D>& frame, Points<D>& sites, Eigen::VectorXd& weights);

// g(y) = field(B y), with gradients B^T grad and Hessians B^T H B. Keeps a
// reference to `field`.
template <int D>
class FieldInFrame final : public ScalarField {
 public:
  FieldInFrame(const ScalarField& field, const MetricFrame<D>& frame) : field_(field), frame_(frame) {}
  void values(const PointBatch& batch, double* out) const override;
  void gradients(const PointBatch& batch, double* out) const override;
  void hessians(const PointBatch& batch, double* out) const override;
  bool has_analytic_derivatives() const override { return field_.has_analytic_derivatives(); }
  bool prefers_whole_passes() const override { return field_.prefers_whole_passes(); }
  const ScalarField* linear_preimage(Eigen::Matrix3d& map) const override;
  std::string description() const override { return field_.description(); }

 private:
  PointBatch to_x(const PointBatch& batch) const;  // per-thread buffers
  const ScalarField& field_;
  MetricFrame<D> frame_;
};

}  // namespace opd
