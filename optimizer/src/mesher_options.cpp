// MesherOptions: validation, the per-dimension defaults, Init names.
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "opd/mesher.h"

namespace opd {

namespace {

template <class T>
[[noreturn]] void bad(const char* field, const T& value, const char* rule) {
  std::ostringstream s;
  s << "mesher option " << field << " = " << value << ": " << rule;
  throw std::invalid_argument(s.str());
}

}  // namespace

void MesherOptions::check() const {
  if (n_sites < 1) bad("n_sites", n_sites, "must be >= 1");
  if (threads < 0) bad("threads", threads, "must be >= 0 (0: OpenMP's default)");
  if (lloyd_iterations < 0) bad("lloyd_iterations", lloyd_iterations, "must be >= 0");
  if (batches < 1) bad("batches", batches, "must be >= 1");
  if (batch_lbfgs_iterations < 0) bad("batch_lbfgs_iterations", batch_lbfgs_iterations, "must be >= 0");
  if (!(lambda >= 0) || !std::isfinite(lambda)) bad("lambda", lambda, "must be finite and >= 0");
  if (!(beta >= 0) || !std::isfinite(beta)) bad("beta", beta, "must be finite and >= 0");
  if (!(global_fraction >= 0 && global_fraction < 0.5)) bad("global_fraction", global_fraction, "must be in [0, 0.5)");
  if (!(max_frame_stretch >= 1)) bad("max_frame_stretch", max_frame_stretch, "must be >= 1");
  if (mcm.position_iterations && *mcm.position_iterations < 0)
    bad("mcm.position_iterations", *mcm.position_iterations, "must be >= 0");
  if (mcm.weight_iterations && *mcm.weight_iterations < 0)
    bad("mcm.weight_iterations", *mcm.weight_iterations, "must be >= 0");
  if (mcm.max_rejections < 1) bad("mcm.max_rejections", mcm.max_rejections, "must be >= 1");
  if (mcm.trials < 1) bad("mcm.trials", mcm.trials, "must be >= 1");
  if (!(mcm.rejection_shrink > 0 && mcm.rejection_shrink <= 1))
    bad("mcm.rejection_shrink", mcm.rejection_shrink, "must be in (0, 1]");
  if (mcm.lbfgs_iterations < 0) bad("mcm.lbfgs_iterations", mcm.lbfgs_iterations, "must be >= 0");
  if (!(mcm.relative_decrease >= 0)) bad("mcm.relative_decrease", mcm.relative_decrease, "must be >= 0");
  if (mcm.decrease_window < 1) bad("mcm.decrease_window", mcm.decrease_window, "must be >= 1");
  if (mcm.remaining_fraction && !(*mcm.remaining_fraction >= 0))
    bad("mcm.remaining_fraction", *mcm.remaining_fraction, "must be >= 0");
  if (local.energy.threads != 0)
    bad("local.energy.threads", local.energy.threads, "must stay 0: the run's thread count is MesherOptions::threads");
  local.check();
}

MesherOptions MesherOptions::resolved(int dimension) const {
  MesherOptions o = *this;
  const bool plane = dimension == 2;
  if (!o.mcm.position_iterations) o.mcm.position_iterations = plane ? 10 : 0;
  if (!o.mcm.weight_iterations) o.mcm.weight_iterations = plane ? 10 : 5;
  if (!o.mcm.remaining_fraction) o.mcm.remaining_fraction = plane ? 3e-4 : 1e-3;
  return o;
}

const char* init_name(Init init) {
  switch (init) {
    case Init::paper: return "paper";
    case Init::metric: return "metric";
    case Init::random: return "random";
  }
  return "?";
}

Init parse_init(const std::string& name) {
  if (name == "paper") return Init::paper;
  if (name == "metric") return Init::metric;
  if (name == "random") return Init::random;
  throw std::invalid_argument("unknown initialization \"" + name + "\" (known: paper, metric, random)");
}

}  // namespace opd
