#pragma once
// Interrupts (SIGINT, SIGTERM): the command line's handler sets a flag; long computations
// poll it between rollouts and stop with Interrupted, which the command line turns into
// exit 130 and a line saying what is complete. No exception crosses a C callback: NLopt
// and Ceres are stopped through their own stop mechanisms and the error is raised after.

#include <atomic>
#include <stdexcept>
#include <string>

namespace ftstune {

inline std::atomic<int>& interrupt_signal() {
  static std::atomic<int> signal{0};
  return signal;
}
inline bool interrupted() { return interrupt_signal().load(std::memory_order_relaxed) != 0; }

class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws Interrupted when a signal arrived; `during` says what was being done.
inline void throw_if_interrupted(const char* during) {
  if (interrupted()) throw Interrupted(std::string("interrupted during ") + during);
}

}  // namespace ftstune
