#include "core/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace gf {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.1fs", seconds);
    return buffer;
  }
  const long total = std::lround(seconds);
  char buffer[32];
  if (total >= 3600) {
    std::snprintf(
        buffer, sizeof(buffer), "%ld:%02ld:%02ld", total / 3600, total / 60 % 60, total % 60);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%ld:%02ld", total / 60, total % 60);
  }
  return buffer;
}

ProgressBar::ProgressBar(std::string label, size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

ProgressBar::~ProgressBar() { Finish(); }

double ProgressBar::ElapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressBar::Advance(size_t count) {
  const size_t done = done_.fetch_add(count) + count;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(print_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is printing; skip rather than wait
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  const size_t decile = total_ > 0 ? done * 10 / total_ : 0;
  // Plain logs get a line per 10 % only for work that takes a while; short runs print just the end.
  const bool due =
      tty_ ? since_print > 0.2
           : (since_print > 30.0 || (decile > last_printed_decile_ && ElapsedSeconds() > 5.0));
  if (!due || done >= total_) return;
  last_print_ = now;
  last_printed_decile_ = decile;
  Print(done, false);
}

void ProgressBar::Finish() {
  std::lock_guard<std::mutex> lock(print_mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_) Print(done_.load(), true);
}

void ProgressBar::Print(size_t done, bool final) {
  const double elapsed = ElapsedSeconds();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 && total_ > done ? (total_ - done) / rate : 0.0;
  const double percent = total_ > 0 ? 100.0 * done / total_ : 100.0;
  std::fprintf(stderr,
               "%s%s %zu/%zu (%.0f%%) %.1f/s elapsed %s%s%s",
               tty_ ? "\r" : "",
               label_.c_str(),
               done,
               total_,
               percent,
               rate,
               FormatDuration(elapsed).c_str(),
               final ? "" : (" ETA " + FormatDuration(eta)).c_str(),
               tty_ && !final ? "   " : "\n");
  std::fflush(stderr);
}

}  // namespace gf
