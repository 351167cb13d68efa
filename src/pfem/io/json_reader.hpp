// Internal: the JSON reading helpers shared by the input parsers (io/case.cpp, the case file;
// analysis/material_point.cpp, the material-point case). Not part of the public API.
//
// Every JSON object is read through a `Node`, which knows its dotted path (e.g.
// "bodies[1].geometry"), hands out typed values (required, or optional with a default), records
// which keys were asked for, and mirrors every value it hands out (default or given) into a
// `resolved` tree. `finish()` then rejects whatever key nobody asked for, suggesting the nearest
// known key. Every failure is an InputError "<path>: <message>".
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/enum_names.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <climits>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace pfem::json_reader {

using json = nlohmann::json;

// ---------------------------------------------------------------- messages and small helpers

// "(top level)" for the root's empty path.
std::string label(const std::string& path);
// "base.key" (just "key" at the top level).
std::string join(const std::string& base, const std::string& key);
// "base[i]".
std::string index(const std::string& base, size_t i);
// Throws InputError("<label(path)>: <msg>").
[[noreturn]] void fail(const std::string& path, const std::string& msg);
// Shortest round-trip text of a number (fmt "{}").
std::string num(double x);
// "a, b, c".
std::string list(const std::vector<std::string>& items);
// Levenshtein distance, case-insensitive.
size_t edit_distance(const std::string& a, const std::string& b);

// " (did you mean 'x'?)" for the closest candidate within edit distance 2, else "".
template <class Container>
std::string suggestion(const std::string& word, const Container& candidates) {
  size_t best = 3;
  std::string pick;
  for (const std::string& c : candidates) {
    const size_t d = edit_distance(word, c);
    if (d < best && d < std::max(word.size(), c.size())) best = d, pick = c;
  }
  return pick.empty() ? "" : " (did you mean '" + pick + "'?)";
}

// ---------------------------------------------------------------- scalar conversions

// "got <type name>".
std::string got(const json& v);
double as_number(const json& v, const std::string& path);  // finite
long long as_integer(const json& v, const std::string& path);  // integral floats accepted
std::string as_string(const json& v, const std::string& path);
bool as_bool(const json& v, const std::string& path);

// An array of exactly n numbers (`what` names the expected layout in the message).
std::vector<double> as_numbers(const json& v, const std::string& path, size_t n,
                               const std::string& what = "");

template <size_t N>
std::array<double, N> as_fixed(const json& v, const std::string& path, const std::string& what) {
  const auto x = as_numbers(v, path, N, what);
  std::array<double, N> out{};
  std::copy(x.begin(), x.end(), out.begin());
  return out;
}

Vec2 as_point(const json& v, const std::string& path);

// ---------------------------------------------------------------- ranges

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::string text;  // overrides the generated description
  bool contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  std::string describe() const;  // "> 0", ">= 1", "<= 2", "in (-1, 0.5)", ...
};
Range any();
Range gt(double a);
Range ge(double a);
Range interval(double a, double b, bool lo_open, bool hi_open);

// "<path>: must be <range>, got <raw value as given (or x)>" unless r contains x.
void check_range(double x, const Range& r, const std::string& path, const json* raw);

// ---------------------------------------------------------------- Node: one JSON object

const json& empty_object();

class Node {
 public:
  // `out` receives the resolved values (it must outlive the Node and its children).
  Node(const json& j, std::string path, json& out);

  const std::string& path() const { return path_; }
  std::string at(const std::string& key) const { return join(path_, key); }
  json& out() { return *out_; }
  void echo(const std::string& key, json v) { (*out_)[key] = std::move(v); }

  // Registers `key` as allowed here; the value or nullptr.
  const json* find(const std::string& key);
  bool has(const std::string& key) { return find(key) != nullptr; }
  // Whether `key` is present, without registering it as allowed.
  bool given(const std::string& key) const { return j_->find(key) != j_->end(); }
  const json& need(const std::string& key);

  // ---- numbers
  double number(const std::string& key, const Range& r = any());
  double number_or(const std::string& key, double def, const Range& r = any());
  std::optional<double> opt_number(const std::string& key, const Range& r = any());
  long long integer_or(const std::string& key, long long def, long long lo,
                       long long hi = INT_MAX);

  // ---- booleans and strings
  bool flag_or(const std::string& key, bool def);
  std::string text(const std::string& key, bool allow_empty = false);
  std::string text_or(const std::string& key, const std::string& def, bool allow_empty = true);
  std::optional<std::string> opt_text(const std::string& key);
  std::string choice(const std::string& key, const std::vector<std::string>& options);
  std::string choice_or(const std::string& key, const std::string& def,
                        const std::vector<std::string>& options);
  // A choice read into an option enum through its names (config/enum_names.hpp).
  template <class E>
  E enum_or(const std::string& key, E def) {
    const auto& table = enum_table(def);
    const std::string name = choice_or(key, name_of(def, table), names_of(table));
    for (const auto& entry : table)
      if (name == entry.name) return entry.value;
    return def;
  }

  // ---- small arrays
  Vec2 point(const std::string& key);
  Vec2 point_or(const std::string& key, const Vec2& def);
  std::optional<Vec2> opt_point(const std::string& key);
  template <size_t N>
  std::optional<std::array<double, N>> opt_fixed(const std::string& key, const std::string& what) {
    const json* v = find(key);
    if (!v) return std::nullopt;
    const auto a = as_fixed<N>(*v, at(key), what);
    echo(key, a);
    return a;
  }

  // ---- nested objects and arrays of objects
  Node child(const std::string& key);  // optional: a missing section reads as {}
  Node need_child(const std::string& key);
  std::vector<Node> items(const std::string& key, bool required);

  // Rejects keys that no getter asked for.
  void finish() const;
  // The keys no getter asked for (parameters of models validated elsewhere); echoed as given.
  json leftovers();

 private:
  const json* j_;
  std::string path_;
  json* out_;
  std::set<std::string> known_;
};

// ---------------------------------------------------------------- JSON text

// Parses JSON text (comments allowed); rejects syntax errors ("<file>: not valid JSON: ...") and
// duplicate keys ("<file>: <path>: duplicate key 'k'"), which nlohmann would silently resolve to
// the last one. A duplicate empty key at the top level has the path "(top level)" when
// `label_top_level`, else "" (the material-point loader's historical message).
json parse_json_text(const std::string& text, const std::string& file, bool label_top_level = true);
// Reads and parses the file `path` as above; "<path>: cannot open <what>" / "cannot read <what>".
json load_json_file(const std::string& path, const std::string& what, bool label_top_level = true);

}  // namespace pfem::json_reader
