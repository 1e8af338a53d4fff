#pragma once
// The clean-stop request: SIGINT and SIGTERM set it (the handlers are
// installed by app/run.hpp), the run loop checks it between steps, and the
// long loops inside a step (explicit thermal sub-cycling, CVODE, the random
// placement of the sample) poll it too, throwing Interrupted, so that a stop
// takes effect within a fraction of a second.
#include <csignal>
#include <string>

#include "granheat/core/error.hpp"

namespace granheat {

// The signal that asked to stop, 0 while none did.
inline volatile std::sig_atomic_t g_stop_signal = 0;

[[nodiscard]] inline bool stop_signalled() { return g_stop_signal != 0; }

// Throws Interrupted, naming `where`, when a stop was signalled.
inline void throw_if_stop_signalled(const char* where) {
  if (stop_signalled())
    throw Interrupted(std::string("stopped by signal ") + std::to_string(g_stop_signal) + " " + where);
}

}  // namespace granheat
