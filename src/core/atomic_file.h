// Writing a file so that a failure never leaves a partial one: write to a
// temporary name beside it, then rename.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace tressel {

/// The temporary name used for `path` ("dir/.name.tmp<pid>").
std::string temporary_name(const std::string& path);

/// Calls `write` on a stream to a temporary file, then renames it to `path`.
/// Throws ExternalError (and removes the temporary file) on any failure, and
/// rethrows whatever `write` throws.
void write_file_atomically(const std::string& path, bool binary,
                           const std::function<void(std::ostream&)>& write);

}  // namespace tressel
