// The case file: JSON -> the validated CaseConfig (config/case_config.hpp), defaults applied.
// Units (SPEC §8): lengths mm, forces N, time s, stresses MPa; densities are given in g/cm^3 in the
// case file and stored in tonne/mm^3; gravity in mm/s^2. docs/case-file.md documents every key.
#pragma once
#include "pfem/config/case_config.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace pfem {

// What of the case file is kept as JSON: the `report` section (analysis/report.hpp reads it)
// and the whole case with every default filled in (written as case.resolved.json).
struct CaseDocument {
  nlohmann::json report;
  nlohmann::json resolved;
};

// The case's `report` section and resolved echo (null JSON for a case built in code).
const nlohmann::json& report_section(const CaseConfig& config);
const nlohmann::json& resolved_case(const CaseConfig& config);

// Parse and validate. Throws InputError whose message starts with the JSON path of the offending
// entry, e.g. "bodies[1].material.E: must be > 0, got -3". Unknown keys are rejected.
CaseConfig parse_case(const nlohmann::json& j, const std::string& source_path = "");
CaseConfig load_case_file(const std::string& path);

// One material object, validated exactly like an entry of a case file's "materials" (its model's
// parameters, material/material_registry.hpp). `json_path` prefixes the messages (e.g.
// "material"); the config's name is its last dotted component.
MaterialConfig parse_material_config(const nlohmann::json& j, const std::string& json_path);

}  // namespace pfem
