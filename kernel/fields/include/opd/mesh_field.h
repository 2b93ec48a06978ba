// A target function (or density) given by values at the nodes of a triangle
// (D = 2) or tetrahedral (D = 3) mesh: the P1 (piecewise-linear) interpolant
// of the nodal values, with recovered first and second derivatives.
//
// Values: at a point x, the element containing x (found through a uniform
// grid of the elements' bounding boxes) and its barycentric coordinates
// lambda give f(x) = sum_k lambda_k v_k. A point on a shared edge or face
// takes the first (lowest-index) element that contains it, which gives the
// same value as any other (the interpolant is continuous). A point outside
// the mesh (no element contains it within 1e-10 in barycentric coordinates)
// yields NaN, which the integrator reports as "f = nan at (x, y) (cell k)".
//
// Derivatives: the P1 interpolant's own gradient is piecewise constant and its
// Hessian zero, which would leave the metric frame, `--init metric` and the
// hessian_variation measure without information. Instead, at every node a
// quadratic q(x) = c + g.(x - x_n) + (x - x_n)^T H (x - x_n) / 2 is fitted by
// least squares to the values of the node and of its neighbours (the nodes
// sharing an element with it, widened ring by ring until there are at least
// two more nodes than coefficients: 6 in 2D, 10 in 3D; a node whose patch
// never gets enough falls back to an affine fit, H = 0). gradients() and
// hessians() are the P1 interpolants of these nodal g and H: continuous,
// exact for a quadratic f (up to rounding), first order in the mesh size for
// H and second order for g on smooth f. They are not the derivatives of
// values(): they are the recovered derivatives of the data.
//
// 2D field: a 3D batch ignores z. A 3D field on a 2D batch reads z = 0.
// Thread safety: immutable after construction; every member is const.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "opd/geometry.h"
#include "opd/scalar_field.h"

namespace opd {

template <int D>
class MeshField : public ScalarField {
 public:
  static_assert(D == 2 || D == 3, "triangles or tetrahedra");
  using Element = std::array<int, D + 1>;

  // `nodes` D x N, `elements` 0-based node indices, `values` one per node.
  // Throws std::invalid_argument naming the element or node when there are no
  // elements, a node index is out of range, an element has no area / volume
  // (relative to its size), a coordinate or value is not finite, or
  // values.size() != N. `description` is what description() returns.
  MeshField(Points<D> nodes, std::vector<Element> elements, std::vector<double> values, std::string description);
  ~MeshField() override;

  void values(const PointBatch& batch, double* out) const override;
  void gradients(const PointBatch& batch, double* out) const override;
  void hessians(const PointBatch& batch, double* out) const override;
  // Closed forms (of the recovered derivative fields), no finite differences.
  bool has_analytic_derivatives() const override { return true; }
  double feature_size() const override;  // the median element diameter
  std::string description() const override { return description_; }

  int node_count() const;
  int element_count() const;
  const Points<D>& nodes() const;
  const std::vector<Element>& elements() const;
  const std::vector<double>& node_values() const;
  // The recovered gradient (D entries) and Hessian (D x D) at node n.
  Vec<D> node_gradient(int n) const;
  Eigen::Matrix<double, D, D> node_hessian(int n) const;
  // The element containing x and its barycentric coordinates, or -1 outside.
  int locate(const Vec<D>& x, double* lambda) const;

 private:
  struct Data;
  template <int Order>
  void evaluate(const PointBatch& batch, double* out) const;
  std::unique_ptr<const Data> data_;
  std::string description_;
};

using MeshField2 = MeshField<2>;
using MeshField3 = MeshField<3>;

}  // namespace opd
