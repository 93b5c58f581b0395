#include "core/error.h"

namespace tressel {

static std::string join_lines(const std::vector<std::string>& problems) {
  std::string s;
  for (size_t i = 0; i < problems.size(); ++i) s += (i ? "\n" : "") + problems[i];
  return s;
}

InputError::InputError(const std::vector<std::string>& problems)
    : std::runtime_error(join_lines(problems)) {}

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
  std::ostringstream ss;
  ss << "internal error: " << file << ":" << line << ": CHECK(" << expr << ") failed";
  if (!msg.empty()) ss << ": " << msg;
  throw std::logic_error(ss.str());
}

}  // namespace tressel
