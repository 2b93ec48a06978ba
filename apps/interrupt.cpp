#include "interrupt.h"

#include <csignal>
#include <unistd.h>

namespace opd::app {
namespace {

volatile std::sig_atomic_t g_signal = 0;
struct sigaction g_previous_int, g_previous_term;

extern "C" void on_signal(int signal) {
  if (g_signal != 0 && signal == SIGINT) _exit(130);  // second Ctrl-C: quit now
  g_signal = signal;
  // write() is async-signal-safe; stdio is not.
  static const char message[] =
      "\nopd: interrupted: finishing the current step, then writing the best result so far"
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
