// Material-point driver (`pfem matpoint CASE.json`): one Material driven through a prescribed
// homogeneous deformation path, with each Voigt component [xx yy zz xy] either strain- or
// stress-controlled per leg, as in a laboratory test (triaxial, oedometer, simple shear).
// Kinematics as in the engine: each increment is a total-Lagrangian step relative to t_n with a
// symmetric step gradient F = I + de (de[xy] = engineering shear / 2 on both off-diagonals),
// E = (F^T F - I) / 2, J = det F, sigma_{n+1} = F S F^T / J (fem/triangle_kernel push_forward),
// density_{n+1} = density_n / J.
// Stress-controlled components: the step-strain components they leave free are found by Newton
// on sigma_{n+1}(de) = target, with the exact derivative of the push-forward built from the
// material tangent dS/dE. Case format and CSV columns: docs/matpoint.md.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/io/case.hpp"
#include "pfem/material/material.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <string>
#include <vector>

namespace pfem {

struct MaterialPointLeg {
  std::string name;                      // optional, for messages (default "legs[i]")
  int increments = 1;
  double duration = 1;                   // s (rate-dependent models see dt = duration / increments)
  // Per component: 'e' = strain controlled (value = total strain increment of the leg,
  // engineering shear for xy, spread evenly over the increments), 's' = stress controlled
  // (value = Cauchy stress at the end of the leg, MPa, reached linearly from the leg's start).
  std::array<char, 4> control{{'e', 'e', 'e', 'e'}};
  Voigt value = Voigt::Zero();
};

struct MaterialPointCase {
  std::string title;
  std::string source_path;
  MaterialConfig material;               // as in a case file's "materials" entry
  Voigt initial_stress = Voigt::Zero();  // MPa
  double initial_density = 0;            // tonne/mm^3; 0 = the material's density
  std::vector<MaterialPointLeg> legs;
  double stress_tolerance = 1e-10;       // relative, for stress-controlled components
  int max_iterations = 25;
};

struct MaterialPointRow {
  int increment = 0;
  double time = 0;
  Voigt strain = Voigt::Zero();          // accumulated logarithmic-like sum of the step strains
  Voigt stress = Voigt::Zero();          // Cauchy, MPa
  double p = 0, q = 0;                   // tr(stress)/3 (tension +), ||dev stress|| (Frobenius)
  double density = 0;                    // tonne/mm^3
  StateVec state = StateVec::Zero();     // full state after the increment
  int iterations = 0;                    // mixed-control Newton iterations
  int leg = -1;                          // index of the leg (-1 for row 0)
};

// Parses a material-point case (JSON); errors are InputError with the JSON path (unknown keys are
// rejected with a suggestion). The file loader also rejects duplicate keys.
MaterialPointCase parse_material_point_case(const nlohmann::json& j, const std::string& source = "");
MaterialPointCase load_material_point_case(const std::string& path);

// Runs the path; row 0 is the initial state. Throws NumericalFailure when a stress-controlled
// increment does not converge (the rows computed so far are kept in *partial if given).
std::vector<MaterialPointRow> run_material_point(const Material& material,
                                                 const MaterialPointCase& c,
                                                 std::vector<MaterialPointRow>* partial = nullptr);
// Same, with the material built from c.material (make_material; InputError for bad parameters).
std::vector<MaterialPointRow> run_material_point(const MaterialPointCase& c,
                                                 std::vector<MaterialPointRow>* partial = nullptr);

// CSV: increment,time,exx,eyy,ezz,gxy,sxx,syy,szz,sxy,p,q,density_gcc,<internal names>,leg,
// iterations (full precision). Throws std::runtime_error if the file cannot be written.
void write_material_point_csv(const std::string& path, const Material& material,
                              const std::vector<MaterialPointRow>& rows);

}  // namespace pfem
