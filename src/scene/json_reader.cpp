#include "scene/json_reader.h"

#include <cmath>
#include <sstream>

namespace tressel::scene {

namespace {

/// A lenient scanner over text that nlohmann::json has already accepted; it only
/// tracks where each value starts. Handles // and /* */ comments.
class PositionScanner {
 public:
  explicit PositionScanner(const std::string& s) : s_(s) {}
  std::map<std::string, std::pair<int, int>> run() {
    skip();
    if (i_ < s_.size()) value("");
    return out_;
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
  void value(const std::string& path) {
    out_[path] = {line_, col_};
    if (i_ >= s_.size()) return;
    char c = s_[i_];
    if (c == '{') {
      advance();
      skip();
      while (i_ < s_.size() && s_[i_] != '}') {
        if (s_[i_] != '"') return;
        std::string key = read_string();
        skip();
        if (i_ < s_.size() && s_[i_] == ':') advance();
        skip();
        value(path + "/" + escape(key));
        skip();
        if (i_ < s_.size() && s_[i_] == ',') advance(), skip();
      }
      if (i_ < s_.size()) advance();
    } else if (c == '[') {
      advance();
      skip();
      int idx = 0;
      while (i_ < s_.size() && s_[i_] != ']') {
        value(path + "/" + std::to_string(idx++));
        skip();
        if (i_ < s_.size() && s_[i_] == ',') advance(), skip();
      }
      if (i_ < s_.size()) advance();
    } else if (c == '"') {
      read_string();
    } else {
      while (i_ < s_.size() && !std::strchr(",}] \t\r\n/", s_[i_])) advance();
    }
  }

  const std::string& s_;
  size_t i_ = 0;
  int line_ = 1, col_ = 1;
  std::map<std::string, std::pair<int, int>> out_;
};

std::string fmt_range(float lo, float hi, bool open_lo) {
  std::ostringstream ss;
  ss << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
  return ss.str();
}

}  // namespace

std::map<std::string, std::pair<int, int>> json_value_positions(const std::string& text) {
  return PositionScanner(text).run();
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
