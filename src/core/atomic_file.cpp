#include "core/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include "core/error.h"

namespace tressel {

namespace {

// Temporary files a signal handler must remove. A handler may only call
// async-signal-safe functions, so the names live in fixed buffers and each
// slot's state is a lock-free atomic: 0 free, 1 being filled, 2 holds a name.
constexpr int kSlots = 32;
constexpr size_t kNameMax = 4096;
std::atomic<int> slot_state[kSlots];
char slot_name[kSlots][kNameMax];
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

int register_temporary(const std::string& tmp) {
  if (tmp.size() >= kNameMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (slot_state[i].compare_exchange_strong(expected, 1)) {
      std::memcpy(slot_name[i], tmp.c_str(), tmp.size() + 1);
      slot_state[i].store(2);
      return i;
    }
  }
  return -1;  // more pending files than slots: those are only removed on ordinary failures
}

void unregister_temporary(const std::string& tmp) {
  for (int i = 0; i < kSlots; ++i)
    if (slot_state[i].load() == 2 && tmp == slot_name[i]) {
      slot_state[i].store(0);
      return;
    }
}

extern "C" void on_interrupt(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (slot_state[i].load() == 2) unlink(slot_name[i]);
  _exit(128 + sig);
}

/// Flushes a written file to disk, so that a crash of the machine after the
/// rename never leaves an empty file under the final name.
bool sync_file(const std::string& path) {
  int fd = open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  bool ok = fsync(fd) == 0;
  return close(fd) == 0 && ok;
}

/// Makes the renames themselves durable (best effort: not every file system
/// can fsync a directory).
void sync_directory_of(const std::string& path) {
  auto slash = path.find_last_of('/');
  std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  fsync(fd);
  close(fd);
}

}  // namespace

std::string temporary_name(const std::string& path) {
  auto slash = path.find_last_of('/');
  std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  return dir + "." + base + ".tmp" + std::to_string(getpid());
}

AtomicOutputs::~AtomicOutputs() {
  if (committed_) return;
  for (const Entry& e : entries_) {
    std::remove(e.tmp.c_str());
    unregister_temporary(e.tmp);
  }
}

std::string AtomicOutputs::add(const std::string& path) {
  Entry e{path, temporary_name(path)};
  register_temporary(e.tmp);
  entries_.push_back(e);
  return e.tmp;
}

void AtomicOutputs::commit() {
  for (const Entry& e : entries_)
    if (!sync_file(e.tmp))
      throw ExternalError("cannot write " + e.path + " (fsync of " + e.tmp + " failed)");
  for (size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    if (std::rename(e.tmp.c_str(), e.path.c_str()) != 0) {
      std::string why = std::strerror(errno);
      // All or nothing: the outputs renamed so far are this run's too.
      for (size_t k = 0; k < i; ++k) std::remove(entries_[k].path.c_str());
      throw ExternalError("cannot rename " + e.tmp + " to " + e.path + ": " + why);
    }
    unregister_temporary(e.tmp);
  }
  committed_ = true;
  for (const Entry& e : entries_) sync_directory_of(e.path);
}

void write_file_atomically(const std::string& path, bool binary,
                           const std::function<void(std::ostream&)>& write,
                           AtomicOutputs* outputs) {
  AtomicOutputs own;
  AtomicOutputs& set = outputs ? *outputs : own;
  const std::string tmp = set.add(path);
  {
    std::ofstream out(tmp, binary ? std::ios::binary : std::ios::out);
    if (!out) throw ExternalError("cannot write " + path + " (cannot create " + tmp + ")");
    write(out);
    out.close();
    if (!out) throw ExternalError("cannot write " + path);
  }
  if (!outputs) own.commit();
}

void remove_temporaries_on_interrupt() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

std::string read_input_file(const std::string& path, const std::string& what) {
  struct stat st;
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError(path + ": cannot open " + what + ": it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open " + what);
  std::string data((std::istreambuf_iterator<char>(in)), {});
  if (in.bad()) throw InputError(path + ": cannot read " + what);
  return data;
}

}  // namespace tressel
