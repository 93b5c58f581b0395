#include "scene/json_reader.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "core/error.h"

namespace tressel::scene {

namespace {

/// A lenient scanner over text that nlohmann::json has already accepted; it only
/// tracks where each value starts. Handles // and /* */ comments.
class PositionScanner {
 public:
  explicit PositionScanner(const std::string& s) : s_(s) {}
  JsonScan run() {
    skip();
    if (i_ < s_.size()) value("", 0);
    return std::move(out_);
  }

 private:
  void advance() {
    if (s_[i_] == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    ++i_;
  }
  void skip() {
    while (i_ < s_.size()) {
      char c = s_[i_];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        advance();
      } else if (c == '/' && i_ + 1 < s_.size() && s_[i_ + 1] == '/') {
        while (i_ < s_.size() && s_[i_] != '\n') advance();
      } else if (c == '/' && i_ + 1 < s_.size() && s_[i_ + 1] == '*') {
        advance(), advance();
        while (i_ + 1 < s_.size() && !(s_[i_] == '*' && s_[i_ + 1] == '/')) advance();
        if (i_ + 1 < s_.size()) advance(), advance();
      } else {
        break;
      }
    }
  }
  std::string read_string() {
    std::string r;
    advance();  // opening quote
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\' && i_ + 1 < s_.size()) {
        advance();
        r += s_[i_] == 'n' ? '\n' : s_[i_] == 't' ? '\t' : s_[i_];
      } else {
        r += s_[i_];
      }
      advance();
    }
    if (i_ < s_.size()) advance();
    return r;
  }
  static std::string escape(const std::string& key) {
    std::string r;
    for (char c : key)
      r += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    return r;
  }
  std::string at(std::pair<int, int> p) const {
    return std::to_string(p.first) + ":" + std::to_string(p.second);
  }
  /// Records the value starting here; returns false once the scan must stop
  /// (nesting too deep: nothing after it is read, so the recursion is bounded).
  bool value(const std::string& path, int depth) {
    const std::pair<int, int> here{line_, col_};
    out_.positions[path] = here;
    if (i_ >= s_.size()) return true;
    char c = s_[i_];
    if ((c == '{' || c == '[') && depth >= kMaxJsonDepth) {
      out_.too_deep = true;
      out_.problems.push_back({path, here,
                               "nesting deeper than " + std::to_string(kMaxJsonDepth) +
                                   " levels (the limit for a scene file)"});
      return false;
    }
    if (c == '{') {
      advance();
      skip();
      std::map<std::string, std::pair<int, int>> keys;  // this object's keys, where each starts
      while (i_ < s_.size() && s_[i_] != '}') {
        if (s_[i_] != '"') return true;
        const std::pair<int, int> key_at{line_, col_};
        std::string key = read_string();
        const std::string child = path + "/" + escape(key);
        auto [it, fresh] = keys.emplace(key, key_at);
        if (!fresh)
          out_.problems.push_back({child, key_at,
                                   "duplicate key (also at " + at(it->second) +
                                       "; a key may be given once)"});
        skip();
        if (i_ < s_.size() && s_[i_] == ':') advance();
        skip();
        if (!value(child, depth + 1)) return false;
        skip();
        if (i_ < s_.size() && s_[i_] == ',') advance(), skip();
      }
      if (i_ < s_.size()) advance();
    } else if (c == '[') {
      advance();
      skip();
      int idx = 0;
      while (i_ < s_.size() && s_[i_] != ']') {
        if (!value(path + "/" + std::to_string(idx++), depth + 1)) return false;
        skip();
        if (i_ < s_.size() && s_[i_] == ',') advance(), skip();
      }
      if (i_ < s_.size()) advance();
    } else if (c == '"') {
      read_string();
    } else {
      const size_t b = i_;
      while (i_ < s_.size() && !std::strchr(",}] \t\r\n/", s_[i_])) advance();
      // Nothing read: this is not JSON (the scan now runs before the parser,
      // which reports it); stopping here keeps the loops above from spinning.
      if (i_ == b) return false;
      const std::string tok = s_.substr(b, i_ - b);
      if (!tok.empty() && (tok[0] == '-' || std::isdigit((unsigned char)tok[0]))) {
        // nlohmann::json rejects these with a bare "number overflow": locate them.
        double x = std::strtod(tok.c_str(), nullptr);
        if (std::isinf(x))
          out_.problems.push_back(
              {path, here, "must be a finite number, within the range of a double (got " + tok +
                               ")"});
      }
    }
    return true;
  }

  const std::string& s_;
  size_t i_ = 0;
  int line_ = 1, col_ = 1;
  JsonScan out_;
};

std::string fmt_range(float lo, float hi, bool open_lo) {
  std::ostringstream ss;
  ss << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
  return ss.str();
}

}  // namespace

JsonScan scan_json(const std::string& text) {
  return PositionScanner(text).run();
}

std::map<std::string, std::pair<int, int>> json_value_positions(const std::string& text) {
  return scan_json(text).positions;
}

json parse_json(const std::string& text, ReadContext& ctx) {
  JsonScan scan = scan_json(text);
  auto located = [&]() {
    std::vector<std::string> problems;
    for (const auto& p : scan.problems)
      problems.push_back(ctx.name + ":" + std::to_string(p.at.first) + ":" +
                         std::to_string(p.at.second) + ": " + (p.path.empty() ? "/" : p.path) +
                         ": " + p.what);
    return InputError(problems);
  };
  // The scan stopped at the first value nested too deep; the JSON parser is
  // not asked to build (and later destroy, recursively) such a tree.
  if (scan.too_deep) throw located();
  json root;
  try {
    root = json::parse(text, nullptr, true, /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line L, column C: ..."
    std::string msg = e.what();
    auto pos = msg.find("] ");
    throw InputError(ctx.name + ": " + (pos == std::string::npos ? msg : msg.substr(pos + 2)));
  } catch (const json::exception& e) {
    if (!scan.problems.empty()) throw located();
    std::string msg = e.what();
    auto pos = msg.find("] ");
    throw InputError(ctx.name + ": " + (pos == std::string::npos ? msg : msg.substr(pos + 2)));
  }
  if (!scan.problems.empty()) throw located();
  ctx.positions = std::move(scan.positions);
  return root;
}

std::string ReadContext::where(const std::string& path) const {
  // A missing key has no position of its own: point at the nearest enclosing value.
  std::string p = path;
  auto it = positions.find(p);
  while (it == positions.end() && !p.empty()) {
    p = p.substr(0, p.find_last_of('/'));
    it = positions.find(p);
  }
  if (it == positions.end()) return name;
  return name + ":" + std::to_string(it->second.first) + ":" + std::to_string(it->second.second);
}

ObjectReader::ObjectReader(ReadContext& ctx, const json* j, std::string path)
    : ctx_(ctx), obj_(j), path_(std::move(path)) {
  if (obj_ && !obj_->is_object()) {
    ctx_.problem(path_, "must be an object (got " + std::string(obj_->type_name()) + ")");
    obj_ = nullptr;
  }
}

const json* ObjectReader::take(const char* key) {
  known_.push_back(key);
  if (!obj_) return nullptr;
  auto it = obj_->find(key);
  if (it == obj_->end()) return nullptr;
  used_.insert(key);
  return &*it;
}

void ObjectReader::finish() {
  if (finished_ || !obj_) return;
  finished_ = true;
  for (auto it = obj_->begin(); it != obj_->end(); ++it) {
    if (used_.count(it.key())) continue;
    std::string list;
    for (size_t i = 0; i < known_.size(); ++i) list += (i ? ", " : "") + known_[i];
    ctx_.problem(child_path(it.key()), "unknown key (valid keys here: " + list + ")");
  }
}

void ObjectReader::number(const char* key, float& out, float lo, float hi, bool open_lo) {
  const json* v = take(key);
  if (!v) return;
  if (!v->is_number()) {
    ctx_.problem(child_path(key), "must be a number (got " + v->dump() + ")");
    return;
  }
  double x = v->get<double>();
  if (!std::isfinite(x) || x < lo || x > hi || (open_lo && x == lo)) {
    ctx_.problem(child_path(key),
                 "must be in " + fmt_range(lo, hi, open_lo) + " (got " + v->dump() + ")");
    return;
  }
  out = float(x);
}

void ObjectReader::integer(const char* key, int& out, int lo, int hi) {
  const json* v = take(key);
  if (!v) return;
  if (v->is_number_float() && std::isfinite(v->get<double>()) &&
      std::fabs(v->get<double>()) >= 9.2e18) {
    // An integer too large for 64 bits (2^64) reaches here as a double.
    ctx_.problem(child_path(key), "must be an integer in [" + std::to_string(lo) + ", " +
                                      std::to_string(hi) + "] (got " + v->dump() + ")");
    return;
  }
  if (!v->is_number_integer()) {
    ctx_.problem(child_path(key), "must be an integer (got " + v->dump() + ")");
    return;
  }
  long long x = v->get<long long>();
  if (x < lo || x > hi) {
    ctx_.problem(child_path(key), "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                      "] (got " + v->dump() + ")");
    return;
  }
  out = int(x);
}

void ObjectReader::seed(const char* key, uint64_t& out) {
  const json* v = take(key);
  if (!v) return;
  if (!v->is_number_unsigned()) {
    ctx_.problem(child_path(key), "must be a non-negative integer (got " + v->dump() + ")");
    return;
  }
  out = v->get<uint64_t>();
}

void ObjectReader::boolean(const char* key, bool& out) {
  const json* v = take(key);
  if (!v) return;
  if (!v->is_boolean()) {
    ctx_.problem(child_path(key), "must be true or false (got " + v->dump() + ")");
    return;
  }
  out = v->get<bool>();
}

void ObjectReader::vec3(const char* key, Vec3& out, float lo, float hi) {
  const json* v = take(key);
  if (!v) return;
  bool ok = v->is_array() && v->size() == 3;
  if (ok)
    for (const auto& e : *v) ok = ok && e.is_number() && std::isfinite(e.get<double>());
  if (!ok) {
    ctx_.problem(child_path(key), "must be an array of 3 numbers (got " + v->dump() + ")");
    return;
  }
  Vec3 r((*v)[0].get<float>(), (*v)[1].get<float>(), (*v)[2].get<float>());
  for (int i = 0; i < 3; ++i)
    if (r[i] < lo || r[i] > hi) {
      ctx_.problem(child_path(key) + "/" + std::to_string(i),
                   "must be in " + fmt_range(lo, hi, false) + " (got " + (*v)[i].dump() + ")");
      return;
    }
  out = r;
}

void ObjectReader::string(const char* key, std::string& out) {
  const json* v = take(key);
  if (!v) return;
  if (!v->is_string()) {
    ctx_.problem(child_path(key), "must be a string (got " + v->dump() + ")");
    return;
  }
  out = v->get<std::string>();
}

}  // namespace tressel::scene
