#include "core/file_watch.h"

#include <poll.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdlib>

namespace tressel {

namespace {

using Clock = std::chrono::steady_clock;

/// How often the states are compared when no inotify event comes.
constexpr int kPollMs = 100;

std::string directory_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

int ms_until(Clock::time_point t) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t - Clock::now()).count();
  return int(std::clamp<long long>(ms, 0, INT_MAX));
}

}  // namespace

FileWatcher::FileWatcher() = default;

FileWatcher::~FileWatcher() {
  if (fd_ >= 0) close(fd_);
}

FileWatcher::State FileWatcher::state_of(const std::string& path) {
  State s;
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return s;
  s.exists = true;
  s.dev = st.st_dev;
  s.ino = st.st_ino;
  s.size = st.st_size;
  s.mtime_ns = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  s.ctime_ns = int64_t(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec;
  return s;
}

void FileWatcher::watch(const std::vector<std::string>& paths) {
  std::vector<State> states;
  for (const std::string& p : paths) {
    auto it = std::find(paths_.begin(), paths_.end(), p);
    states.push_back(it != paths_.end() ? states_[size_t(it - paths_.begin())] : state_of(p));
  }
  paths_ = paths;
  states_ = std::move(states);
  add_directory_watches();
}

void FileWatcher::add_directory_watches() {
  if (fd_ >= 0) close(fd_);
  fd_ = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (fd_ < 0) return;  // polling only
  const uint32_t mask = IN_CLOSE_WRITE | IN_MODIFY | IN_ATTRIB | IN_CREATE | IN_DELETE |
                        IN_MOVED_FROM | IN_MOVED_TO | IN_DELETE_SELF | IN_MOVE_SELF;
  for (const std::string& p : paths_) {
    // The directory named, and the one a link leads to: a change to either shows.
    // One that cannot be watched (missing, not permitted) is left to polling.
    inotify_add_watch(fd_, directory_of(p).c_str(), mask);
    if (char* real = realpath(p.c_str(), nullptr)) {
      inotify_add_watch(fd_, directory_of(real).c_str(), mask);
      std::free(real);
    }
  }
}

void FileWatcher::drain() {
  if (fd_ < 0) return;
  alignas(struct inotify_event) char buf[4096];
  while (read(fd_, buf, sizeof buf) > 0) {
  }
}

bool FileWatcher::refresh() {
  bool changed = false;
  for (size_t i = 0; i < paths_.size(); ++i) {
    State now = state_of(paths_[i]);
    if (!(now == states_[i])) {
      states_[i] = now;
      changed = true;
    }
  }
  return changed;
}

bool FileWatcher::wait(int timeout_ms) {
  const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (true) {
    const int ms = std::min(ms_until(deadline), kPollMs);
    if (fd_ >= 0) {
      struct pollfd p = {fd_, POLLIN, 0};
      if (poll(&p, 1, ms) > 0) drain();
    } else if (ms > 0) {
      poll(nullptr, 0, ms);
    }
    if (refresh()) return true;
    if (Clock::now() >= deadline) return false;
  }
}

void FileWatcher::settle(int quiet_ms, int max_ms) {
  const Clock::time_point end = Clock::now() + std::chrono::milliseconds(max_ms);
  while (Clock::now() < end)
    if (!wait(std::min(quiet_ms, ms_until(end)))) return;
}

}  // namespace tressel
