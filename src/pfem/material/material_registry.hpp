// Every material model the case file can name, in the order material/CMakeLists.txt lists them.
// Each model's file defines `MaterialModel <name>_material()`: its name, its parameters (range,
// default, unit, meaning; the case parser validates a material block against them and echoes
// every default into case.resolved.json) and its factory.
#pragma once
#include "pfem/common/registry.hpp"
#include "pfem/config/model_config.hpp"
#include "pfem/material/material.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pfem {

struct MaterialModel {
  std::string name;
  std::string summary;                   // one line
  std::vector<ParameterSpec> parameters; // E, nu and density first (every model has them)
  // Builds the model from a validated config; throws InputError (naming the JSON path) for
  // conditions between parameters that no single range expresses.
  std::function<std::unique_ptr<Material>(const MaterialConfig&)> make;
};

// MaterialModels::all(), ::find(name) (null if unknown), ::names().
using MaterialModels = Registry<MaterialModel>;
template <>
std::vector<MaterialModel> Registry<MaterialModel>::build();

// E, nu and density: the parameters every model declares first.
std::vector<ParameterSpec> elastic_parameters();

// The material of a config (its model's factory); InputError for an unknown type.
std::unique_ptr<Material> make_material(const MaterialConfig& config);

}  // namespace pfem
