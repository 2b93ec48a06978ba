// The short schedule of bench_soak's runs, shared with the regression tests
// that replay its findings (tests/optimizer/test_soak_regressions.cpp).
#pragma once

#include "opd/mesher.h"

namespace opd::soak {

// A few cheap iterations everywhere: the soak looks for failures, not energies.
inline void apply_short_schedule(MesherOptions& o, int batches, int position_iterations, int weight_iterations) {
  o.batches = batches;
  o.mcm.position_iterations = position_iterations;
  o.mcm.weight_iterations = weight_iterations;
  o.mcm.max_rejections = 1;
  o.local.max_iterations = 12;
  o.mcm.lbfgs_iterations = 6;
  o.lloyd_iterations = 5;
}

}  // namespace opd::soak
