#include "progress.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <unistd.h>

#include "interrupt.h"

namespace opd::app {
namespace {

std::string seconds_text(double s) {
  char text[32];
  if (s < 60)
    std::snprintf(text, sizeof text, "%.1f s", s);
  else
    std::snprintf(text, sizeof text, "%dm%02ds", int(s) / 60, int(s) % 60);
  return text;
}

}  // namespace

ProgressDisplay::Mode ProgressDisplay::choose(bool quiet) {
  if (quiet) return Mode::quiet;
  return isatty(STDERR_FILENO) ? Mode::live : Mode::lines;
}

ProgressDisplay::ProgressDisplay(Mode mode, const MesherOptions& plan) : mode_(mode), plan_(plan) {}

double ProgressDisplay::estimate_left(const MeshProgress& p) const {
  const double m = plan_.batches;
  const double init_units = from_start_ ? 0 : plan_.init == Init::paper ? (m + 1) / 2 : 1;
  const double total = init_units + *plan_.mcm.position_iterations + *plan_.mcm.weight_iterations;
  double done = 0;
  if (p.stage == "init") {
    const double rounds = p.iteration + 1;
    done = plan_.init == Init::paper ? rounds * (rounds + 1) / (2 * m) : 1;
  } else if (p.stage == "positions") {
    done = init_units + p.iteration;
  } else if (p.stage == "positions+weights") {
    done = init_units + *plan_.mcm.position_iterations + p.iteration;
  } else {
    return -1;
  }
  if (!(done > 0) || !(p.elapsed > 0)) return -1;
  return std::max(0.0, p.elapsed * (total - done) / done);
}

void ProgressDisplay::stage_line(const MeshProgress& p) {
  if (mode_ == Mode::live) std::cerr << "\r\033[K";
  std::fprintf(stderr, "opd mesh: %-17s done: %d sites, E = %.6g, %s\n", p.stage.c_str(), p.n_sites, p.energy,
               seconds_text(p.elapsed).c_str());
}

bool ProgressDisplay::update(const MeshProgress& p) {
  if (p.stage == "start") from_start_ = true;
  if (mode_ != Mode::quiet) {
    if (started_ && p.stage != last_.stage) stage_line(last_);
    if (mode_ == Mode::live) {
      const double left = estimate_left(p);
      std::fprintf(stderr, "\r\033[Kopd mesh: %s, iteration %d, %d sites, E = %.6g, %s elapsed%s%s", p.stage.c_str(),
                   p.iteration, p.n_sites, p.energy, seconds_text(p.elapsed).c_str(), left >= 0 ? ", about " : "",
                   left >= 0 ? (seconds_text(left) + " left").c_str() : "");
      std::fflush(stderr);
    }
  }
  last_ = p;
  started_ = true;
  return interrupt_signal() == 0;
}

void ProgressDisplay::finish() {
  if (mode_ != Mode::quiet && started_) stage_line(last_);
  started_ = false;
}

}  // namespace opd::app
