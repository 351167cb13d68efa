#include "pfem/config/parameters.hpp"

#include <algorithm>
#include <stdexcept>

namespace pfem {

ParameterSpec positive(std::string key, std::string unit, std::string meaning) {
  return in_range(std::move(key), std::move(unit), std::move(meaning), 0,
                  std::numeric_limits<double>::infinity(), true, true);
}

ParameterSpec non_negative(std::string key, std::string unit, std::string meaning) {
  return in_range(std::move(key), std::move(unit), std::move(meaning), 0,
                  std::numeric_limits<double>::infinity(), false, true);
}

ParameterSpec in_range(std::string key, std::string unit, std::string meaning, double lo,
                       double hi, bool lo_open, bool hi_open) {
  ParameterSpec s;
  s.key = std::move(key);
  s.unit = std::move(unit);
  s.meaning = std::move(meaning);
  s.lo = lo, s.hi = hi, s.lo_open = lo_open, s.hi_open = hi_open;
  return s;
}

ParameterSpec choice(std::string key, std::string meaning, std::vector<std::string> choices) {
  ParameterSpec s;
  s.key = std::move(key);
  s.meaning = std::move(meaning);
  s.choices = std::move(choices);
  return s;
}

double ParameterValues::number(const std::string& key) const {
  const auto it = numbers.find(key);
  if (it == numbers.end()) throw std::out_of_range("model parameter '" + key + "' was not parsed");
  return it->second;
}

const std::string& ParameterValues::text(const std::string& key) const {
  const auto it = texts.find(key);
  if (it == texts.end()) throw std::out_of_range("model parameter '" + key + "' was not parsed");
  return it->second;
}

bool ParameterValues::was_given(const std::string& key) const {
  return std::find(given.begin(), given.end(), key) != given.end();
}

}  // namespace pfem
