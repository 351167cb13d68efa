#include "pfem/io/parameter_block.hpp"

namespace pfem {

using json_reader::Node;

namespace {

json_reader::Range range_of(const ParameterSpec& s) {
  return json_reader::interval(s.lo, s.hi, s.lo_open, s.hi_open);
}

// "(meaning, unit; must be <range>)" for the message of a missing parameter.
std::string hint(const ParameterSpec& s) {
  const std::string unit = s.unit.empty() || s.unit == "-" ? "" : ", " + s.unit;
  return " (" + s.meaning + unit + "; must be " + range_of(s).describe() + ")";
}

}  // namespace

ParameterValues parse_parameters(Node& n, const std::vector<ParameterSpec>& specs,
                                 const ParameterValues* inherited) {
  ParameterValues out;
  for (const ParameterSpec& s : specs) {
    if (n.given(s.key)) out.given.push_back(s.key);
    if (s.is_text()) {
      const std::string def = inherited ? inherited->text(s.key) : s.choices.front();
      out.texts[s.key] = n.choice_or(s.key, def, s.choices);
      continue;
    }
    if (inherited) {
      out.numbers[s.key] = n.number_or(s.key, inherited->number(s.key) / s.scale, range_of(s)) *
                           s.scale;
    } else if (s.default_value) {
      out.numbers[s.key] = n.number_or(s.key, *s.default_value, range_of(s)) * s.scale;
    } else {
      if (!n.given(s.key)) json_reader::fail(n.at(s.key), "required value is missing" + hint(s));
      out.numbers[s.key] = n.number(s.key, range_of(s)) * s.scale;
    }
  }
  return out;
}

}  // namespace pfem
