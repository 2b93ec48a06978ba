// Progress of `opd mesh` on stderr. On a terminal: a live line (stage,
// iteration, sites, energy, elapsed, estimated time left) rewritten in place,
// plus a permanent line when a stage ends. Otherwise (a log, a pipe) only the
// line per stage. Nothing when quiet.
#pragma once

#include <string>
#include <vector>

#include "opd/mesher.h"

namespace opd::app {

class ProgressDisplay {
 public:
  enum class Mode { quiet, lines, live };
  static Mode choose(bool quiet);  // live if stderr is a terminal

  ProgressDisplay(Mode mode, const MesherOptions& plan);
  // The optimizer's progress callback: shows p, returns false once Ctrl-C or
  // SIGTERM arrived (which cancels the optimization).
  bool update(const MeshProgress& p);
  // Ends the display: the last stage's line.
  void finish();

  // Estimated seconds left, from the work done so far: a batch round of the
  // initialization costs in proportion to its sites, a Monte-Carlo iteration
  // like a full local search; stages that stop early make it an over-estimate.
  // Negative when unknown.
  double estimate_left(const MeshProgress& p) const;

 private:
  void stage_line(const MeshProgress& p);
  Mode mode_;
  MesherOptions plan_;
  MeshProgress last_;
  bool from_start_ = false;  // the run began with a "start" stage: no initialization to count
  bool started_ = false;
};

}  // namespace opd::app
