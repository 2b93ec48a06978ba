// Ctrl-C (SIGINT) and SIGTERM ask a running `opd mesh` to stop: the handler only
// sets an async-signal-safe flag, which the optimizer's progress callback reads
// (returning false cancels it); the command then writes the best result so far.
// A second signal ends the process at once (exit 128 + signal), removing the
// temporaries of the files being written (AtomicFile): each file is then the
// previous run's, this run's whole, or absent.
#pragma once

namespace opd::app {

// Installs the handlers for its lifetime and restores the previous ones after.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// The signal received (SIGINT or SIGTERM) since the guard was installed, or 0.
int interrupt_signal();

}  // namespace opd::app
