// Writing files so that a failure never leaves a partial one: each is written
// to a temporary name beside it, flushed to disk, then renamed. The files of
// one run are renamed together (all or nothing), and an interrupt (SIGINT,
// SIGTERM) removes every temporary file before the process exits.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace tressel {

/// The temporary name used for `path` ("dir/.name.tmp<pid>").
std::string temporary_name(const std::string& path);

/// The outputs of one run. add() names the temporary file to write for each
/// output; commit() flushes each to disk (fsync) and renames them all. If
/// anything fails, or commit() is never reached, no output of the set is left:
/// the temporary files are removed, and files already renamed by a failed
/// commit are removed too.
class AtomicOutputs {
 public:
  AtomicOutputs() = default;
  AtomicOutputs(const AtomicOutputs&) = delete;
  AtomicOutputs& operator=(const AtomicOutputs&) = delete;
  ~AtomicOutputs();

  /// Registers `path` as an output; returns the temporary name to write it to.
  std::string add(const std::string& path);
  /// fsyncs and renames every output. Throws ExternalError on failure.
  void commit();

 private:
  struct Entry {
    std::string path, tmp;
  };
  std::vector<Entry> entries_;
  bool committed_ = false;
};

/// Calls `write` on a stream to a temporary file, then flushes and renames it
/// to `path`; with `outputs`, the rename waits for outputs->commit().
/// Throws ExternalError (and removes the temporary file) on any failure, and
/// rethrows whatever `write` throws.
void write_file_atomically(const std::string& path, bool binary,
                           const std::function<void(std::ostream&)>& write,
                           AtomicOutputs* outputs = nullptr);

/// Installs SIGINT and SIGTERM handlers that remove every temporary file of
/// an AtomicOutputs still pending and exit with 128 + the signal (130, 143).
void remove_temporaries_on_interrupt();

/// The whole content of a file the user named, read as bytes. Throws
/// InputError "<path>: cannot open <what>" when it cannot be opened and
/// "<path>: cannot open <what>: it is a directory" for a directory.
std::string read_input_file(const std::string& path, const std::string& what);

}  // namespace tressel
