#include "campaign/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace ftstune::campaign {

bool stderr_is_terminal() { return ::isatty(2) == 1; }

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

ProgressBar::ProgressBar(std::uint64_t total, std::uint64_t already, bool enabled, std::FILE* out, double min_interval_s)
    : total_(total), already_(already), enabled_(enabled), out_(out), min_interval_s_(min_interval_s),
      start_(std::chrono::steady_clock::now()), last_draw_(start_ - std::chrono::hours(1)) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && !finished_ && last_done_ > 0) std::fputc('\n', out_);
}

std::string ProgressBar::line(std::uint64_t done, double elapsed_s) const {
  const std::uint64_t all = already_ + done;
  const double frac = total_ ? static_cast<double>(all) / static_cast<double>(total_) : 1.0;
  const int width = 30, filled = static_cast<int>(frac * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, '.');
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  const double remaining = static_cast<double>(total_ > all ? total_ - all : 0);
  const double eta = rate > 0 ? remaining / rate : (remaining == 0 ? 0.0 : -1.0);
  char buf[256];
  std::snprintf(buf, sizeof buf, "[%s] %5.1f%% %llu/%llu  %.1f/s  elapsed %s  ETA %s", bar.c_str(), 100.0 * frac,
                static_cast<unsigned long long>(all), static_cast<unsigned long long>(total_), rate,
                format_duration(elapsed_s).c_str(), format_duration(eta).c_str());
  return buf;
}

void ProgressBar::update(std::uint64_t done) {
  last_done_ = done;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_draw_).count() < min_interval_s_) return;
  last_draw_ = now;
  std::fprintf(out_, "\r%s\x1b[K", line(done, std::chrono::duration<double>(now - start_).count()).c_str());
  std::fflush(out_);
}

void ProgressBar::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  const auto now = std::chrono::steady_clock::now();
  std::fprintf(out_, "\r%s\x1b[K\n", line(last_done_, std::chrono::duration<double>(now - start_).count()).c_str());
  std::fflush(out_);
}

}  // namespace ftstune::campaign
