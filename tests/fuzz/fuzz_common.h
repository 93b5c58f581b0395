// Shared by the libFuzzer targets: a private temporary file for readers that
// take a path, and the rule that only InputError may come out of a reader.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace tressel::fuzz {

/// Writes the input to a file of this process (under $TMPDIR or /tmp) and
/// returns its path; the extension matters to no reader, but helps a reader of
/// a crash report.
inline std::string input_file(const uint8_t* data, size_t size, const char* ext) {
  static const std::string path = [&] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/tressel-fuzz-" +
           std::to_string(getpid()) + ext;
  }();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path;
}

}  // namespace tressel::fuzz
