// Watching a few files for changes (`tressel render --watch`). What counts is
// each file's state as stat() sees it through links (device, inode, size,
// modification and status-change times, or that it is missing), compared with
// the state last seen: an editor that writes in place, one that renames a new
// file over the old one, a file that appears or goes, all change it. inotify on
// the files' directories only wakes the wait early; where it cannot watch (no
// inotify, a directory that does not exist yet) the states are polled every
// 100 ms, so a change is never missed, only seen later.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace tressel {

class FileWatcher {
 public:
  /// Watches nothing until watch() is called.
  FileWatcher();
  ~FileWatcher();
  FileWatcher(const FileWatcher&) = delete;
  FileWatcher& operator=(const FileWatcher&) = delete;

  /// Watches exactly `paths` from now on. A path already watched keeps the state
  /// last seen (so a change made since is still reported); a new one is recorded
  /// as it is now.
  void watch(const std::vector<std::string>& paths);
  const std::vector<std::string>& paths() const { return paths_; }

  /// Waits up to `timeout_ms` for any watched file to change. Returns true as
  /// soon as one differs from the state last seen (and records the new states),
  /// false if none did within the time.
  bool wait(int timeout_ms);

  /// After a change: waits until no file has changed for `quiet_ms` (one save
  /// that writes, renames and touches is one change), at most `max_ms`.
  void settle(int quiet_ms, int max_ms);

  /// Whether inotify is in use (else every wait polls).
  bool notified() const { return fd_ >= 0; }

 private:
  struct State {
    bool exists = false;
    dev_t dev = 0;
    ino_t ino = 0;
    off_t size = 0;
    int64_t mtime_ns = 0, ctime_ns = 0;
    bool operator==(const State& o) const {
      return exists == o.exists && dev == o.dev && ino == o.ino && size == o.size &&
             mtime_ns == o.mtime_ns && ctime_ns == o.ctime_ns;
    }
  };
  static State state_of(const std::string& path);
  /// Records the current states; true if any differs from the last seen.
  bool refresh();
  /// Sets up inotify watches on the directories of the watched files (and of
  /// their link targets).
  void add_directory_watches();
  /// Reads and discards every pending inotify event.
  void drain();

  std::vector<std::string> paths_;
  std::vector<State> states_;
  int fd_ = -1;
};

}  // namespace tressel
