// The OPD energy E(X, W) = sum_i  integral over V_i of rho (f - P_i*)^2 and its
// exact gradient with respect to every site position and weight.
//
// Per cell: quadrature points of a fan (cell_quadrature.h); f and rho in one
// batch; the normal equations of the best fit P_i* in centred coordinates
// (best_fit.h); then E_i from the cached samples, never as
// integral(rho f^2) - b^T M^-1 b, which cancels catastrophically on small cells.
// Gradient (paper eq. 3 and 4, with rho), with e_k = rho (f - P_k*)^2 on the
// facet V_ij shared by cells i and j:
//   dE/dx_i = sum_j  integral over V_ij of (e_i - e_j) (x - x_i) / |x_j - x_i|
//   dE/dw_i = sum_j  integral over V_ij of (e_i - e_j) / (2 |x_j - x_i|)
// Domain-boundary facets contribute nothing. Energy and gradient use the same
// cells and fits, so a line search sees a consistent function.
//
// A field that is g(B y) (ScalarField::linear_preimage; the mesher's metric
// frame) is sampled as g at points placed by B, fits taken in x = B y (the
// same affine functions), so no point is mapped one by one.
//
// Cells are processed in parallel; every per-cell value lands in its own slot
// and sums run in index order, so the result does not depend on the thread count.
#pragma once

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <vector>

#include "opd/linear_fit.h"
#include "opd/power_diagram.h"
#include "opd/scalar_field.h"

namespace opd {

struct EnergyOptions {
  // Degree of the cell rule; 4 makes E exact for quadratic f with constant
  // rho. Facets use facet_degree(): on a facet (f - P_i)^2 - (f - P_j)^2 =
  // (P_j - P_i)(2f - P_i - P_j) loses f^2, so with the factor x - x_i its
  // degree is that of f plus 2, at most the cell rule's wherever that is exact
  // for f (degree <= quadrature_degree / 2).
  int quadrature_degree = 4;
  // Cell rule refinements (subdivided_rule in quadrature.h): each simplex of
  // a cell's fan is split into 4^s triangles (8^s tetrahedra), the rule
  // applied on each. For fields smooth only below a scale (feature_size():
  // images, data on a mesh). Facet rules (the gradient) are not refined.
  int subdivision = 0;
  int threads = 0;        // 0: OpenMP's default, at most one per kCellsPerThread cells (thread_count.h)
  bool gradient = true;   // also compute dE/dx and dE/dw
  void check() const;     // throws std::invalid_argument
  int facet_degree() const { return std::max(quadrature_degree, quadrature_degree / 2 + 2); }
};

template <int D>
struct EnergyResult {
  double energy = 0;
  int n_cells = 0, n_empty = 0;
  Eigen::VectorXd cell_energy;     // E_i (0 for empty cells)
  std::vector<LinearFit<D>> fit;   // P_i* (zero for empty cells)
  Points<D> position_gradient;     // dE/dx_i, a column per site
  Eigen::VectorXd weight_gradient; // dE/dw_i
  double gradient_norm() const;    // Euclidean norm over positions and weights
};

// f or rho is not finite, or rho is negative, at a quadrature point. what()
// reads "<problem> at (x, y[, z]) (<location>)".
class FieldError : public std::runtime_error {
 public:
  FieldError(std::string problem, const Vec3& point, int dimension, std::string location);
  // The same error at another point: a pipeline that evaluated f in other
  // coordinates (the mesher's metric frame) reports the user's.
  FieldError at(const Vec3& other) const { return FieldError(problem, other, dimension, location); }
  std::string problem;   // e.g. "f = nan", "rho = -1 (negative)"
  Vec3 point;            // z = 0 in 2D
  int dimension;         // 2 or 3: the coordinates in what()
  std::string location;  // e.g. "cell 6", "on a facet of cell 6"
};

template <int D>
class EnergyEvaluator {
 public:
  EnergyEvaluator();
  ~EnergyEvaluator();
  EnergyEvaluator(EnergyEvaluator&&) noexcept;
  EnergyEvaluator& operator=(EnergyEvaluator&&) noexcept;

  // Energy (and gradient) of `diagram`, computed from `sites`. rho == nullptr
  // means rho = 1. Throws FieldError naming the first bad point (lowest cell
  // index), std::invalid_argument on bad options.
  void evaluate(const PowerDiagram<D>& diagram, const Points<D>& sites, const ScalarField& f,
                const ScalarField* rho, const EnergyOptions& options, EnergyResult<D>& result);

 private:
  struct Scratch;
  void throw_first_bad(const char* where) const;
  template <class Body>
  void for_each_cell(const PowerDiagram<D>& diagram, int threads, Body&& body);
  struct WholePass;
  template <class CellPoints>
  void sample_whole_pass(int n, const PowerDiagram<D>& diagram, int threads, CellPoints&& cell_points,
                         const ScalarField& f, const ScalarField* rho);
  std::vector<std::unique_ptr<Scratch>> scratch_;  // one per thread, reused
  // The samples of a whole pass, for fields that prefer them
  // (ScalarField::prefers_whole_passes).
  std::unique_ptr<WholePass> whole_;
  // Gradient terms per facet, facet_start_[i] + k for facet k of cell i (see evaluate).
  std::vector<int> facet_start_;
  std::vector<Vec<D>> facet_dx_;
  std::vector<double> facet_dw_;
  // For a field g(B y) (ScalarField::linear_preimage): the fits as functions
  // of x = B y, in which the samples are taken.
  std::vector<LinearFit<D>> mapped_fit_;
};

// Convenience: the diagram of `sites` in `domain`, then its energy.
template <int D>
EnergyResult<D> opd_energy(const WeightedSites<D>& sites, const Domain<D>& domain, const ScalarField& f,
                           const ScalarField* rho, const EnergyOptions& options = {});

using EnergyEvaluator2 = EnergyEvaluator<2>;
using EnergyEvaluator3 = EnergyEvaluator<3>;

}  // namespace opd
