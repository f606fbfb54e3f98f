#pragma once
// A one-line progress bar with rate and ETA, for a terminal. The library never draws it by
// itself: the command line owns one and feeds it from the campaign's progress callback.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace ftstune::campaign {

/// True when file descriptor 2 is a terminal.
bool stderr_is_terminal();

class ProgressBar {
 public:
  /// `total` items of which `already` were done before this run (a resume); draws to `out`
  /// (stderr by default, never stdout) only when `enabled`. Redraws at most every
  /// `min_interval_s` seconds.
  ProgressBar(std::uint64_t total, std::uint64_t already, bool enabled, std::FILE* out = stderr,
              double min_interval_s = 0.2);
  ~ProgressBar();
  /// `done` items of this run are complete (monotone).
  void update(std::uint64_t done);
  /// Draws the final state and ends the line.
  void finish();
  /// The text of the line for `done` items after `elapsed_s` seconds (no '\r'; for tests).
  std::string line(std::uint64_t done, double elapsed_s) const;

 private:
  std::uint64_t total_, already_, last_done_ = 0;
  bool enabled_, finished_ = false;
  std::FILE* out_;
  double min_interval_s_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

/// "1:02:03", "4:05" or "--:--" (negative or not finite).
std::string format_duration(double seconds);

}  // namespace ftstune::campaign
