#include "core/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "core/error.h"

namespace tressel {

std::string temporary_name(const std::string& path) {
  auto slash = path.find_last_of('/');
  std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  return dir + "." + base + ".tmp" + std::to_string(getpid());
}

void write_file_atomically(const std::string& path, bool binary,
                           const std::function<void(std::ostream&)>& write) {
  const std::string tmp = temporary_name(path);
  try {
    std::ofstream out(tmp, binary ? std::ios::binary : std::ios::out);
    if (!out) throw ExternalError("cannot write " + path + " (cannot create " + tmp + ")");
    write(out);
    out.close();
    if (!out) throw ExternalError("cannot write " + path);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw ExternalError("cannot rename " + tmp + " to " + path);
  }
}

}  // namespace tressel
