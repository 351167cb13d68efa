// A whole case as the engine and the driver consume it: analysis settings, solver settings, the
// model and the output requests, defaults applied and validated (io/case.hpp parses a case
// file into it). Nothing here depends on the case file's JSON form.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/model_config.hpp"
#include "pfem/config/output_config.hpp"
#include "pfem/config/solver_settings.hpp"

#include <memory>
#include <string>
#include <vector>

namespace pfem {

struct RegionsConfig;  // `regions`, `groups`, `layers` (io/regions_config.hpp)
struct CaseDocument;   // the case file's own JSON: `report` section, resolved echo (io/case.hpp)

struct CaseConfig {
  std::string title;
  std::string source_path;                    // the case file, for relative paths
  AnalysisType analysis = AnalysisType::PlaneStrain;
  double thickness = 1.0;                     // mm, plane strain out-of-plane thickness
  // Objective stress rate of the update (docs/theory.md §2): false = push-forward of
  // sigma_n + C:E (Truesdell rate with constant moduli), true = Jaumann rate of the Kirchhoff stress.
  bool jaumann_rate = false;
  Vec2 gravity = Vec2::Zero();                // mm/s^2
  TimeConfig time;
  NewtonConfig newton;
  RemeshConfig remesh;
  std::vector<MaterialConfig> materials;
  std::vector<BodyConfig> bodies;
  std::vector<BoundaryConditionConfig> bcs;
  std::vector<LoadConfig> loads;
  std::vector<InitialConditionConfig> initial_conditions;
  std::vector<ToolConfig> tools;
  std::vector<ContactPairConfig> contacts;
  OutputConfig output;
  std::shared_ptr<const RegionsConfig> regions;  // null when the case has none of the sections
  std::shared_ptr<const CaseDocument> document;  // null for a case built in code
  std::vector<std::string> warnings;          // accepted but suspicious settings (printed by the app)
};

}  // namespace pfem
