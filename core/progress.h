// Progress reporting for long work: count, rate and ETA on one line.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace gf {

// Thread-safe progress bar on stderr. On a terminal it redraws one line at most 5 times a second;
// otherwise (logs, CI, Slurm) it prints a plain line every 10 % or 30 s, so log files stay
// readable.
class ProgressBar {
 public:
  ProgressBar(std::string label, size_t total, bool enabled = true);
  ~ProgressBar();

  void Advance(size_t count = 1);
  // Prints the final line (called by the destructor when not called before).
  void Finish();
  double ElapsedSeconds() const;

 private:
  void Print(size_t done, bool final);

  std::string label_;
  size_t total_;
  bool enabled_;
  bool tty_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::mutex print_mutex_;
  std::chrono::steady_clock::time_point last_print_;
  size_t last_printed_decile_ = 0;
  bool finished_ = false;
};

// "1:02:03", "4:05" or "12.3s".
std::string FormatDuration(double seconds);

// Wall-clock seconds from `start` to now (steady clock).
double SecondsSince(std::chrono::steady_clock::time_point start);

}  // namespace gf
