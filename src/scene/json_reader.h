// Validated reading of JSON into structs: every value is checked against its
// range, every problem is reported with file:line:col and its key path, and a
// key that nothing reads is an error (a typo never silently becomes a default).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/math.h"

namespace tressel::scene {

using nlohmann::json;

/// The deepest nesting of arrays and objects a scene file may have (a scene
/// needs about 6); deeper input is an error, not a stack overflow.
constexpr int kMaxJsonDepth = 64;

/// What a scan of a JSON text finds besides the values: problems nlohmann::json
/// does not report, or reports without a location.
struct JsonScan {
  struct Problem {
    std::string path;
    std::pair<int, int> at;  ///< line, column (1-based)
    std::string what;
  };
  std::map<std::string, std::pair<int, int>> positions;  ///< of every value, by JSON pointer
  std::vector<Problem> problems;  ///< nesting too deep, duplicate keys, numbers beyond a double
  bool too_deep = false;          ///< the scan stopped there
};

/// Scans a JSON text (with // and /* */ comments) without building it. Its
/// recursion is bounded by kMaxJsonDepth.
JsonScan scan_json(const std::string& text);

/// Line and column (1-based) of every value in a JSON text, by JSON pointer.
std::map<std::string, std::pair<int, int>> json_value_positions(const std::string& text);

struct ReadContext;

/// Parses a JSON text with comments, after scan_json: nesting deeper than
/// kMaxJsonDepth, a duplicate key (naming both places) and a number beyond a
/// double are errors with file:line:col and key path; a syntax error names
/// its line and column. Fills ctx.positions. Throws InputError.
json parse_json(const std::string& text, ReadContext& ctx);

struct ReadContext {
  std::string name;
  std::map<std::string, std::pair<int, int>> positions;
  std::vector<std::string> problems;

  std::string where(const std::string& path) const;
  void problem(const std::string& path, const std::string& what) {
    problems.push_back(where(path) + ": " + (path.empty() ? "/" : path) + ": " + what);
  }
};

/// One JSON object being read. Call finish() (or let the destructor) to report unknown keys.
class ObjectReader {
 public:
  ObjectReader(ReadContext& ctx, const json* j, std::string path);
  ~ObjectReader() { finish(); }
  ObjectReader(const ObjectReader&) = delete;

  void number(const char* key, float& out, float lo, float hi, bool open_lo = false);
  void integer(const char* key, int& out, int lo, int hi);
  void seed(const char* key, uint64_t& out);
  void boolean(const char* key, bool& out);
  /// Positions and directions default to the coordinate bound (kMaxCoordinate).
  void vec3(const char* key, Vec3& out, float lo = -kMaxCoordinate, float hi = kMaxCoordinate);
  void string(const char* key, std::string& out);
  template <class E>
  void enumeration(const char* key, E& out, const std::vector<std::string>& names) {
    const json* v = take(key);
    if (!v) return;
    if (v->is_string()) {
      for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == v->get<std::string>()) {
          out = E(i);
          return;
        }
    }
    std::string list;
    for (size_t i = 0; i < names.size(); ++i) list += (i ? ", " : "") + ("\"" + names[i] + "\"");
    ctx_.problem(child_path(key), "must be one of " + list + " (got " + v->dump() + ")");
  }
  /// The value at key if present (marks it used), else nullptr.
  const json* take(const char* key);
  std::string child_path(const std::string& key) const { return path_ + "/" + key; }
  bool ok() const { return obj_ != nullptr; }
  void finish();

 private:
  ReadContext& ctx_;
  const json* obj_;
  std::string path_;
  std::set<std::string> used_;
  std::vector<std::string> known_;
  bool finished_ = false;
};

}  // namespace tressel::scene
