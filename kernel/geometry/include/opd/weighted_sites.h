// Weighted sites: what power diagrams, energies and the mesher take and return.
//
// Site i is the point positions.col(i) with weight weights[i] (units of
// length squared: the power of x is |x - x_i|^2 - w_i). An empty `weights`
// means every weight is 0 (a Voronoi diagram). A plain value type: copies are
// deep, no invariant is enforced on assignment; check() validates.
#pragma once

#include <string>

#include <Eigen/Core>

#include "opd/geometry.h"

namespace opd {

template <int D>
struct WeightedSites {
  Points<D> positions = Points<D>(D, 0);  // one column per site
  Eigen::VectorXd weights;                // one per site, or empty (all zero)

  WeightedSites() = default;
  explicit WeightedSites(Points<D> p, Eigen::VectorXd w = Eigen::VectorXd())
      : positions(std::move(p)), weights(std::move(w)) {}

  int size() const { return int(positions.cols()); }
  bool weighted() const { return weights.size() != 0; }
  double weight(int i) const { return weighted() ? weights[i] : 0.0; }
  // Throws std::invalid_argument naming `what` and the first bad site (0-based)
  // if a value is not finite or weights has another size than positions.
  void check(const std::string& what = "sites") const;
};

using WeightedSites2 = WeightedSites<2>;
using WeightedSites3 = WeightedSites<3>;

}  // namespace opd
