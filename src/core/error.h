// Errors: user-input problems carry a location; invariants use TRESSEL_CHECK.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace tressel {

/// Bad user input (scene, OBJ, CLI). what() is the full, user-facing report,
/// one problem per line, each starting with its location.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& msg) : std::runtime_error(msg) {}
  InputError(const std::vector<std::string>& problems);
};

/// Failure of an external library (Embree, OpenImageIO, the file system).
class ExternalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void check_failed(const char* expr, const char* file, int line,
                               const std::string& msg);

}  // namespace tressel

#define TRESSEL_CHECK(cond, msg)                                                   \
  do {                                                                             \
    if (!(cond)) {                                                                 \
      std::ostringstream tressel_check_ss_;                                        \
      tressel_check_ss_ << msg;                                                    \
      ::tressel::check_failed(#cond, __FILE__, __LINE__, tressel_check_ss_.str()); \
    }                                                                              \
  } while (0)
