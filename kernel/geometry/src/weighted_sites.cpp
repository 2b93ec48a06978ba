#include "opd/weighted_sites.h"

#include <cmath>
#include <stdexcept>

namespace opd {

template <int D>
void WeightedSites<D>::check(const std::string& what) const {
  if (weights.size() != 0 && weights.size() != positions.cols())
    throw std::invalid_argument(what + ": " + std::to_string(weights.size()) + " weights for " +
                                std::to_string(positions.cols()) + " sites");
  for (long i = 0; i < positions.cols(); ++i) {
    if (!positions.col(i).allFinite())
      throw std::invalid_argument(what + ": site " + std::to_string(i) + " has a non-finite coordinate");
    if (weights.size() && !std::isfinite(weights[i]))
      throw std::invalid_argument(what + ": site " + std::to_string(i) + " has a non-finite weight");
  }
}

template struct WeightedSites<2>;
template struct WeightedSites<3>;

}  // namespace opd
