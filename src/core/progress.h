// A progress line on stderr for long loops; thread-safe, throttled.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace tressel {

class Progress {
 public:
  /// `enabled` false makes every call a no-op (tests, --quiet).
  Progress(std::string label, long total, bool enabled);
  ~Progress();
  /// Adds `n` finished units and maybe redraws.
  void advance(long n = 1);
  /// Prints the final line.
  void finish();

 private:
  void draw(long done, bool final);
  std::string label_;
  long total_;
  bool enabled_, tty_, finished_ = false;
  std::atomic<long> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_;
  int last_percent_ = -1;
};

}  // namespace tressel
