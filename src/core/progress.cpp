#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace tressel {

Progress::Progress(std::string label, long total, bool enabled)
    : label_(std::move(label)), total_(total > 0 ? total : 1), enabled_(enabled), tty_(isatty(2)) {
  start_ = last_ = std::chrono::steady_clock::now();
}

Progress::~Progress() {
  finish();
}

void Progress::advance(long n) {
  long done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  int percent = int(100 * done / total_);
  // On a terminal redraw at most 10 times a second; in a log, one line per 10%.
  if (tty_ ? now - last_ < std::chrono::milliseconds(100) : percent / 10 == last_percent_ / 10)
    return;
  last_ = now;
  last_percent_ = percent;
  draw(done, false);
}

void Progress::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  if (!tty_ && last_percent_ >= 100) return;  // the 100% line is already in the log
  draw(done_.load(), true);
}

void Progress::draw(long done, bool final) {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double frac = double(done) / double(total_);
  double eta = frac > 0 ? elapsed * (1 - frac) / frac : 0;
  std::fprintf(stderr, "%s%s: %3d%% (%ld/%ld) %.1fs elapsed", tty_ ? "\r" : "", label_.c_str(),
               int(100 * frac), done, total_, elapsed);
  if (!final) std::fprintf(stderr, ", %.1fs left", eta);
  std::fprintf(stderr, tty_ && !final ? "   " : "\n");
  std::fflush(stderr);
}

}  // namespace tressel
