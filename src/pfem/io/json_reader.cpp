// JSON reading helpers shared by the input parsers (see json_reader.hpp).
#include "pfem/io/json_reader.hpp"

#include "pfem/common/text_file.hpp"

#include <fmt/format.h>

#include <cctype>
#include <cmath>

namespace pfem::json_reader {

// ---------------------------------------------------------------- messages and small helpers

std::string label(const std::string& path) { return path.empty() ? "(top level)" : path; }
std::string join(const std::string& base, const std::string& key) {
  return base.empty() ? key : base + "." + key;
}
std::string index(const std::string& base, size_t i) { return base + "[" + std::to_string(i) + "]"; }

[[noreturn]] void fail(const std::string& path, const std::string& msg) {
  throw InputError(label(path) + ": " + msg);
}

std::string num(double x) { return fmt::format("{}", x); }

std::string list(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& it : items) s += (s.empty() ? "" : ", ") + it;
  return s;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// ---------------------------------------------------------------- scalar conversions

std::string got(const json& v) { return std::string("got ") + v.type_name(); }

double as_number(const json& v, const std::string& path) {
  if (!v.is_number()) fail(path, "expected a number, " + got(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(path, "expected a finite number, got " + v.dump());
  return x;
}

long long as_integer(const json& v, const std::string& path) {
  if (v.is_number_integer()) {
    if (v.is_number_unsigned() && v.get<unsigned long long>() > (unsigned long long)LLONG_MAX)
      fail(path, "integer too large: " + v.dump());
    return v.get<long long>();
  }
  if (v.is_number_float()) {
    const double x = v.get<double>();
    if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 9e15) return (long long)x;
    fail(path, "expected an integer, got " + v.dump());
  }
  fail(path, "expected an integer, " + got(v));
}

std::string as_string(const json& v, const std::string& path) {
  if (!v.is_string()) fail(path, "expected a string, " + got(v));
  return v.get<std::string>();
}

bool as_bool(const json& v, const std::string& path) {
  if (!v.is_boolean()) fail(path, "expected true or false, " + got(v));
  return v.get<bool>();
}

std::vector<double> as_numbers(const json& v, const std::string& path, size_t n,
                               const std::string& what) {
  const std::string expect =
      "expected an array of " + std::to_string(n) + " number" + (n == 1 ? "" : "s") +
      (what.empty() ? "" : " " + what);
  if (!v.is_array()) fail(path, expect + ", " + got(v));
  if (v.size() != n) fail(path, expect + ", got " + std::to_string(v.size()));
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = as_number(v[i], index(path, i));
  return out;
}

Vec2 as_point(const json& v, const std::string& path) {
  const auto x = as_numbers(v, path, 2, "[x, y]");
  return Vec2(x[0], x[1]);
}

// ---------------------------------------------------------------- ranges

std::string Range::describe() const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!text.empty()) return text;
  if (hi == kInf) return (lo_open ? "> " : ">= ") + num(lo);
  if (lo == -kInf) return (hi_open ? "< " : "<= ") + num(hi);
  return std::string("in ") + (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) +
         (hi_open ? ")" : "]");
}

Range any() { return {}; }
Range gt(double a) { return {a, std::numeric_limits<double>::infinity(), true, false, ""}; }
Range ge(double a) { return {a, std::numeric_limits<double>::infinity(), false, false, ""}; }
Range interval(double a, double b, bool lo_open, bool hi_open) { return {a, b, lo_open, hi_open, ""}; }

void check_range(double x, const Range& r, const std::string& path, const json* raw) {
  if (!r.contains(x)) fail(path, "must be " + r.describe() + ", got " + (raw ? raw->dump() : num(x)));
}

// ---------------------------------------------------------------- Node

const json& empty_object() {
  static const json e = json::object();
  return e;
}

Node::Node(const json& j, std::string path, json& out) : j_(&j), path_(std::move(path)), out_(&out) {
  if (!j.is_object()) fail(path_, "expected an object, " + got(j));
  if (!out_->is_object()) *out_ = json::object();
}

const json* Node::find(const std::string& key) {
  known_.insert(key);
  const auto it = j_->find(key);
  return it == j_->end() ? nullptr : &*it;
}

const json& Node::need(const std::string& key) {
  if (const json* v = find(key)) return *v;
  std::string hint;
  for (const auto& item : j_->items())
    if (!known_.count(item.key()) && edit_distance(item.key(), key) <= 2)
      hint = " (is '" + item.key() + "' a misspelling?)";
  fail(at(key), "required value is missing" + hint);
}

double Node::number(const std::string& key, const Range& r) {
  const json& v = need(key);
  const double x = as_number(v, at(key));
  check_range(x, r, at(key), &v);
  echo(key, v);
  return x;
}

double Node::number_or(const std::string& key, double def, const Range& r) {
  return has(key) ? number(key, r) : (echo(key, def), def);
}

std::optional<double> Node::opt_number(const std::string& key, const Range& r) {
  if (!has(key)) return std::nullopt;
  return number(key, r);
}

long long Node::integer_or(const std::string& key, long long def, long long lo, long long hi) {
  const json* v = find(key);
  if (!v) return echo(key, def), def;
  const long long x = as_integer(*v, at(key));
  if (x < lo || x > hi) {
    const bool open_top = hi >= INT_MAX && x >= lo;  // only "too large for an int" left
    const std::string need = hi >= INT_MAX ? (open_top ? "<= " + std::to_string(hi)
                                                       : ">= " + std::to_string(lo))
                                           : "in [" + std::to_string(lo) + ", " +
                                                 std::to_string(hi) + "]";
    fail(at(key), "must be " + need + ", got " + v->dump());
  }
  echo(key, x);
  return x;
}

bool Node::flag_or(const std::string& key, bool def) {
  const json* v = find(key);
  const bool b = v ? as_bool(*v, at(key)) : def;
  echo(key, b);
  return b;
}

std::string Node::text(const std::string& key, bool allow_empty) {
  std::string s = as_string(need(key), at(key));
  if (s.empty() && !allow_empty) fail(at(key), "must not be empty");
  echo(key, s);
  return s;
}

std::string Node::text_or(const std::string& key, const std::string& def, bool allow_empty) {
  return has(key) ? text(key, allow_empty) : (echo(key, def), def);
}

std::optional<std::string> Node::opt_text(const std::string& key) {
  if (!has(key)) return std::nullopt;
  return text(key);
}

std::string Node::choice(const std::string& key, const std::vector<std::string>& options) {
  (void)need(key);
  return choice_or(key, "", options);
}

std::string Node::choice_or(const std::string& key, const std::string& def,
                            const std::vector<std::string>& options) {
  const std::string s = text_or(key, def);
  if (std::find(options.begin(), options.end(), s) == options.end())
    fail(at(key), "must be one of " + list(options) + "; got '" + s + "'" + suggestion(s, options));
  return s;
}

Vec2 Node::point(const std::string& key) {
  (void)need(key);
  return point_or(key, Vec2::Zero());
}

Vec2 Node::point_or(const std::string& key, const Vec2& def) {
  const json* v = find(key);
  const Vec2 p = v ? as_point(*v, at(key)) : def;
  echo(key, {p.x(), p.y()});
  return p;
}

std::optional<Vec2> Node::opt_point(const std::string& key) {
  if (!has(key)) return std::nullopt;
  return point_or(key, Vec2::Zero());
}

Node Node::child(const std::string& key) {
  const json* v = find(key);
  return Node(v ? *v : empty_object(), at(key), (*out_)[key]);
}

Node Node::need_child(const std::string& key) { return Node(need(key), at(key), (*out_)[key]); }

std::vector<Node> Node::items(const std::string& key, bool required) {
  const json* v = required ? &need(key) : find(key);
  json& out = (*out_)[key] = json::array();
  if (!v) return {};
  if (!v->is_array()) fail(at(key), "expected an array, " + got(*v));
  if (required && v->empty()) fail(at(key), "needs at least one entry");
  for (size_t i = 0; i < v->size(); ++i) out.push_back(json::object());  // no reallocation later
  std::vector<Node> nodes;
  for (size_t i = 0; i < v->size(); ++i) nodes.emplace_back((*v)[i], index(at(key), i), out[i]);
  return nodes;
}

void Node::finish() const {
  for (const auto& item : j_->items())
    if (!known_.count(item.key()))
      fail(path_, "unknown key '" + item.key() + "'" + suggestion(item.key(), known_));
}

json Node::leftovers() {
  json extra = json::object();
  for (const auto& item : j_->items())
    if (!known_.count(item.key())) extra[item.key()] = item.value(), echo(item.key(), item.value());
  return extra;
}

// ---------------------------------------------------------------- JSON text

json parse_json_text(const std::string& text, const std::string& file, bool label_top_level) {
  struct Frame {
    bool array = false;
    size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  std::vector<Frame> stack;
  std::string duplicate;
  auto element_done = [&] {
    if (!stack.empty() && stack.back().array) ++stack.back().index;
  };
  json::parser_callback_t cb = [&](int, json::parse_event_t ev, json& parsed) {
    switch (ev) {
      case json::parse_event_t::object_start: stack.emplace_back(); break;
      case json::parse_event_t::array_start: stack.emplace_back().array = true; break;
      case json::parse_event_t::key: {
        const std::string k = parsed.get<std::string>();
        if (!stack.back().keys.insert(k).second && duplicate.empty()) {
          std::string path;
          for (size_t i = 0; i + 1 < stack.size(); ++i)
            path = stack[i].array ? index(path, stack[i].index) : join(path, stack[i].key);
          path = join(path, k);
          duplicate = (label_top_level ? label(path) : path) + ": duplicate key '" + k + "'";
        }
        stack.back().key = k;
        break;
      }
      case json::parse_event_t::value: element_done(); break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end: stack.pop_back(); element_done(); break;
    }
    return true;
  };
  json j;
  try {
    j = json::parse(text, cb, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    throw InputError(file + ": not valid JSON: " + e.what());
  }
  if (!duplicate.empty()) throw InputError(file + ": " + duplicate);
  return j;
}

json load_json_file(const std::string& path, const std::string& what, bool label_top_level) {
  return parse_json_text(read_text_file(path, what), path, label_top_level);
}

}  // namespace pfem::json_reader
