#include "interrupt.h"

#include "opd/atomic_file.h"

#include <csignal>
#include <unistd.h>

namespace opd::app {
namespace {

volatile std::sig_atomic_t g_signal = 0;
struct sigaction g_previous_int, g_previous_term;

extern "C" void on_signal(int signal) {
  if (g_signal != 0) {  // a second Ctrl-C (or SIGTERM): quit now, no file half-written
    opd::AtomicFile::remove_temporaries_now();
    _exit(128 + signal);
  }
  g_signal = signal;
  // write() is async-signal-safe; stdio is not.
  static const char message[] =
      "\nopd: interrupted: writing the best result so far"
      " (Ctrl-C again quits at once)\n";
  const ssize_t ignored = write(STDERR_FILENO, message, sizeof message - 1);
  (void)ignored;
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_signal = 0;
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &g_previous_int);
  sigaction(SIGTERM, &action, &g_previous_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
}

int interrupt_signal() { return g_signal; }

}  // namespace opd::app
