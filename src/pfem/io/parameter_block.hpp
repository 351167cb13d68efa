// Internal: reads a model's parameters (config/parameters.hpp) from its block of the case file:
// each declared key as a number in its range or a text among its choices, defaults applied and
// echoed into the resolved case, values scaled to engine units.
#pragma once
#include "pfem/config/parameters.hpp"
#include "pfem/io/json_reader.hpp"

#include <vector>

namespace pfem {

// `inherited` (optional) replaces the specs' defaults (and makes required keys optional), e.g.
// the contact defaults' friction for a pair of the same law. Unknown keys are left to
// Node::finish of the caller.
ParameterValues parse_parameters(json_reader::Node& n, const std::vector<ParameterSpec>& specs,
                                 const ParameterValues* inherited = nullptr);

}  // namespace pfem
