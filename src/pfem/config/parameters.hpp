// Named model parameters: what a material model or friction law declares it takes (its
// ParameterSpec list, in the model's own file) and the values a case gives it (ParameterValues).
// The case parser validates a model's block against its specs (io/parameter_block.hpp), so
// ranges, defaults, units and meanings live in one place per model.
#pragma once
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pfem {

struct ParameterSpec {
  std::string key;
  std::string unit;       // as written in the case file, e.g. "MPa", "g/cm^3", "-"
  std::string meaning;    // one line, for messages and the docs
  // Admissible range of a number, in the case file's unit.
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::optional<double> default_value;  // none: required (unless `choices` is set)
  double scale = 1;                     // case-file unit -> engine unit (g/cm^3 -> tonne/mm^3)
  // A text parameter when non-empty: its allowed values, the first being the default.
  std::vector<std::string> choices;

  bool is_text() const { return !choices.empty(); }
  bool contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
};

// Shorthands for the usual ranges.
ParameterSpec positive(std::string key, std::string unit, std::string meaning);
ParameterSpec non_negative(std::string key, std::string unit, std::string meaning);
ParameterSpec in_range(std::string key, std::string unit, std::string meaning, double lo,
                       double hi, bool lo_open, bool hi_open);
ParameterSpec choice(std::string key, std::string meaning, std::vector<std::string> choices);
inline ParameterSpec with_default(ParameterSpec s, double value) {
  s.default_value = value;
  return s;
}

// The values of one model's parameters, in engine units, defaults applied.
struct ParameterValues {
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> texts;
  std::vector<std::string> given;  // keys the case file set (not defaulted)

  // The value of a declared parameter; std::out_of_range names a key the parser never filled
  // (a programming error: the model asks for a parameter it did not declare).
  double number(const std::string& key) const;
  const std::string& text(const std::string& key) const;
  bool was_given(const std::string& key) const;
};

}  // namespace pfem
