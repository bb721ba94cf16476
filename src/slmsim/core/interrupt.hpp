#pragma once
// SIGINT/SIGTERM turn into a flag that long loops poll; the run then writes a checkpoint
// and exits cleanly, saying how to resume.
#include <csignal>

namespace slmsim {

/// Installs the handlers (idempotent).
void install_interrupt_handlers();
/// 0 if none, else the signal number received.
int interrupt_signal();
/// For tests: raise the flag as if a signal had arrived.
void request_interrupt(int signal_number);

}  // namespace slmsim
