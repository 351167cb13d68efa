// Every friction law the case file can name, in the order contact/CMakeLists.txt lists them
// (each law's file defines `FrictionLawModel <name>_friction_law()`).
#pragma once
#include "pfem/common/registry.hpp"
#include "pfem/config/model_config.hpp"
#include "pfem/contact/friction_law.hpp"

#include <string>
#include <vector>

namespace pfem {

// FrictionLaws::all(), ::find(name) (null if unknown), ::names().
using FrictionLaws = Registry<FrictionLawModel>;
template <>
std::vector<FrictionLawModel> Registry<FrictionLawModel>::build();

// A friction configuration built in code (tests, benchmarks): the law's declared parameters
// from `numbers`, defaults for the others. Throws std::invalid_argument for an unknown law, an
// undeclared key or a missing required parameter.
FrictionConfig make_friction(const std::string& law, const std::map<std::string, double>& numbers = {});

}  // namespace pfem
