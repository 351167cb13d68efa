// Material-point driver (analysis/material_point): kinematics, mixed control, density, parsing,
// CSV and the `pfem matpoint` exit codes, all checked against linear elasticity.
#include "pfem/analysis/material_point.hpp"
#include "pfem/material/linear_elastic.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>

#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace pfem;
using nlohmann::json;

namespace {

constexpr double kE = 200e3, kNu = 0.3;  // MPa, steel-like
const double kLambda = kE * kNu / ((1 + kNu) * (1 - 2 * kNu));
const double kMu = kE / (2 * (1 + kNu));

json elastic_material() {
  return {{"type", "linear_elastic"}, {"E", kE}, {"nu", kNu}, {"density", 7.8}};
}

json leg(int n, json strain, json stress) {
  json l = {{"increments", n}, {"duration", 1.0}};
  if (!strain.is_null()) l["strain"] = strain;
  if (!stress.is_null()) l["stress"] = stress;
  return l;
}

json case_with(json legs) {
  return {{"title", "t"}, {"material", elastic_material()}, {"legs", legs}};
}

std::vector<MaterialPointRow> run(const json& j) {
  return run_material_point(parse_material_point_case(j));
}

std::string input_error(const json& j) {
  try {
    parse_material_point_case(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Volume ratio of one step of the driver from its step strain de = [dxx, dyy, dzz, gxy].
double step_J(const Voigt& de) {
  return ((1 + de[0]) * (1 + de[1]) - 0.25 * de[3] * de[3]) * (1 + de[2]);
}

}  // namespace

// Oedometer (uniaxial strain) at small strain: sigma_xx = (lambda + 2 mu) e, sigma_yy = sigma_zz
// = lambda e. The step kinematics add relative corrections O(e), so with |e| = 1e-6 a relative
// tolerance of 1e-5 bounds them by a factor 10 while a wrong modulus (>= 1e-2 off) would fail.
TEST(MaterialPoint, OedometerSmallStrainMatchesLinearElasticity) {
  const double e = -1e-6;
  const auto rows = run(case_with({leg(10, {e, 0, 0, 0}, nullptr)}));
  ASSERT_EQ(rows.size(), 11u);
  const Voigt s = rows.back().stress;
  EXPECT_NEAR(s[0], (kLambda + 2 * kMu) * e, 1e-5 * std::fabs((kLambda + 2 * kMu) * e));
  EXPECT_NEAR(s[1], kLambda * e, 1e-5 * std::fabs(kLambda * e));
  EXPECT_NEAR(s[2], kLambda * e, 1e-5 * std::fabs(kLambda * e));
  EXPECT_NEAR(s[3], 0, 1e-12);
  EXPECT_NEAR(rows.back().strain[0], e, 1e-18);
  EXPECT_EQ(rows.back().iterations, 0);  // fully strain-controlled: no Newton
}

// At finite strain the driver must reproduce its documented kinematics exactly: per step
// F = diag(1 + d, 1, 1), E = d + d^2/2, S = sigma_n + C E, sigma = F S F^T / J with J = 1 + d.
// The scalar recurrence below is independent of the driver code; only round-off separates
// them (40 steps of a few flops: 1e-12 relative is ~1e4 ulps).
TEST(MaterialPoint, OedometerFiniteStrainFollowsStepKinematics) {
  const double e = -0.2;
  const int n = 40;
  const auto rows = run(case_with({leg(n, {e, 0, 0, 0}, nullptr)}));
  double sxx = 0, syy = 0, rho = 7.8e-9;
  const double d = e / n, Exx = d + 0.5 * d * d;
  for (int k = 0; k < n; ++k) {
    sxx = (1 + d) * (sxx + (kLambda + 2 * kMu) * Exx);
    syy = (syy + kLambda * Exx) / (1 + d);
    rho /= 1 + d;
  }
  EXPECT_NEAR(rows.back().stress[0], sxx, 1e-12 * std::fabs(sxx));
  EXPECT_NEAR(rows.back().stress[1], syy, 1e-12 * std::fabs(syy));
  EXPECT_NEAR(rows.back().stress[2], syy, 1e-12 * std::fabs(syy));
  EXPECT_NEAR(rows.back().density, rho, 1e-13 * rho);
}

// Uniaxial stress: xx strain-controlled, yy and zz stress-controlled to zero. Small strain:
// sigma_xx = E e, eyy = ezz = -nu e (same O(e) argument and tolerance as the oedometer).
TEST(MaterialPoint, UniaxialStressGivesYoungModulusAndPoissonContraction) {
  const double e = 1e-6;
  const auto rows = run(case_with({leg(10, {e, nullptr, nullptr, 0}, {nullptr, 0, 0, nullptr})}));
  const auto& r = rows.back();
  EXPECT_NEAR(r.stress[0], kE * e, 1e-5 * kE * e);
  EXPECT_NEAR(r.strain[1], -kNu * e, 1e-5 * kNu * e);
  EXPECT_NEAR(r.strain[2], -kNu * e, 1e-5 * kNu * e);
  // Stress-controlled components are met to the solver tolerance (1e-10 of the stress level).
  EXPECT_LE(std::fabs(r.stress[1]), 1e-10 * kE * e);
  EXPECT_LE(std::fabs(r.stress[2]), 1e-10 * kE * e);
  EXPECT_GE(rows[1].iterations, 1);
}

// Finite-strain uniaxial compression (-10 %): the targets must still be met to the tolerance,
// and Newton with the exact derivative of the push-forward converges quadratically (at most 3
// corrections per step from the previous step's strain as the guess).
TEST(MaterialPoint, StressControlConvergesQuadraticallyAtFiniteStrain) {
  const auto rows = run(case_with({leg(20, {-0.1, nullptr, nullptr, 0}, {nullptr, 0, 0, nullptr})}));
  for (size_t k = 1; k < rows.size(); ++k) {
    const double level = std::fabs(rows[k].stress[0]);
    EXPECT_LE(std::fabs(rows[k].stress[1]), 1e-10 * level) << "increment " << k;
    EXPECT_LE(std::fabs(rows[k].stress[2]), 1e-10 * level) << "increment " << k;
    EXPECT_LE(rows[k].iterations, 3) << "increment " << k;
  }
  // Lateral expansion under compression; of the order of nu * 10 % (finite strain shifts it).
  EXPECT_GT(rows.back().strain[1], 0.8 * kNu * 0.1);
  EXPECT_LT(rows.back().strain[1], 1.2 * kNu * 0.1);
}

// Shear: strain-controlled engineering shear gives sigma_xy = mu gamma; a stress-controlled
// shear target tau gives gamma = tau / mu (small-strain limit, tolerance as above).
TEST(MaterialPoint, ShearModulusInStrainAndStressControl) {
  const double g = 2e-6;
  auto rows = run(case_with({leg(5, {0, 0, 0, g}, nullptr)}));
  EXPECT_NEAR(rows.back().stress[3], kMu * g, 1e-5 * kMu * g);
  // Normal stresses are second order in gamma.
  EXPECT_LE(rows.back().stress.head<3>().cwiseAbs().maxCoeff(), 1e-4 * kMu * g);

  const double tau = 0.5;  // MPa
  rows = run(case_with({leg(5, {0, 0, 0, nullptr}, {nullptr, nullptr, nullptr, tau})}));
  EXPECT_NEAR(rows.back().strain[3], tau / kMu, 1e-5 * tau / kMu);
  EXPECT_NEAR(rows.back().stress[3], tau, 1e-10 * tau);
}

// density_{n+1} = density_n / J for every step of a general mixed path (three legs, with an
// initial stress and an initial density): density_N * prod(J_k) = rho0 to round-off.
TEST(MaterialPoint, DensityIsInitialDensityOverVolumeRatio) {
  json j = case_with({leg(7, {-0.05, nullptr, 0.01, 0.02}, {nullptr, -5, nullptr, nullptr}),
                      leg(5, {nullptr, nullptr, nullptr, nullptr}, {-50, -20, -20, 3}),
                      leg(4, {0.02, 0, nullptr, 0}, {nullptr, nullptr, 0, nullptr})});
  j["initial"] = {{"stress", {-1, -1, -1, 0}}, {"density", 5.0}};
  const auto rows = run(j);
  ASSERT_EQ(rows.size(), 17u);
  EXPECT_DOUBLE_EQ(rows[0].density, 5.0 * units::g_per_cm3);
  EXPECT_DOUBLE_EQ(rows[0].stress[0], -1.0);
  double prodJ = 1;
  for (size_t k = 1; k < rows.size(); ++k) {
    const double Jk = step_J(rows[k].strain - rows[k - 1].strain);
    prodJ *= Jk;
    // Each step's density: differencing the accumulated strains costs a few ulps of the strain.
    EXPECT_NEAR(rows[k].density * Jk, rows[k - 1].density, 1e-13 * rows[k - 1].density);
    EXPECT_EQ(rows[k].state[kDensityOffset], rows[k].density);
  }
  EXPECT_NEAR(rows.back().density * prodJ, 5.0 * units::g_per_cm3, 1e-12 * 5.0 * units::g_per_cm3);
  // Leg 2 is fully stress-controlled: its end stress is the target.
  const Voigt target(-50, -20, -20, 3);
  EXPECT_LE((rows[12].stress - target).cwiseAbs().maxCoeff(), 1e-10 * 50);
  EXPECT_EQ(rows[12].leg, 1);
  EXPECT_DOUBLE_EQ(rows.back().time, 3.0);
}

// Stress targets are reached linearly from the leg's start: halfway through a stress-controlled
// leg the stress is halfway between the start and the target.
TEST(MaterialPoint, StressTargetIsReachedLinearly) {
  const auto rows = run(case_with({leg(4, {nullptr, 0, 0, 0}, {-100, nullptr, nullptr, nullptr}),
                                   leg(4, {nullptr, 0, 0, 0}, {-20, nullptr, nullptr, nullptr})}));
  EXPECT_NEAR(rows[2].stress[0], -50, 1e-8);
  EXPECT_NEAR(rows[4].stress[0], -100, 1e-8);
  EXPECT_NEAR(rows[6].stress[0], -60, 1e-8);
  EXPECT_NEAR(rows[8].stress[0], -20, 1e-8);
}

// A material that carries no stress change: a stress-controlled step cannot be met (singular
// tangent). The driver throws NumericalFailure naming the leg and increment and keeps the rows.
namespace {
class NoStiffness final : public Material {
 public:
  std::string type() const override { return "no_stiffness"; }
  void update(const MaterialPointInput& in, MaterialPointOutput& out) const override {
    out.S = Voigt::Zero();
    out.tangent.setZero();
    out.state = *in.state_n;
  }
};
}  // namespace

TEST(MaterialPoint, NonConvergenceThrowsAndKeepsRows) {
  json j = case_with({leg(3, {-0.01, 0, 0, 0}, nullptr),
                      leg(3, {nullptr, 0, 0, 0}, {-10, nullptr, nullptr, nullptr})});
  const MaterialPointCase c = parse_material_point_case(j);
  NoStiffness m;
  std::vector<MaterialPointRow> partial;
  try {
    run_material_point(m, c, &partial);
    ADD_FAILURE() << "expected NumericalFailure";
  } catch (const NumericalFailure& e) {
    EXPECT_NE(std::string(e.what()).find("legs[1], increment 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(partial.size(), 4u);  // row 0 + the 3 strain-controlled increments

  // Too few iterations for a finite step with linear elasticity: the iteration-limit message.
  j["legs"][1] = leg(1, {nullptr, 0, 0, 0}, {-20000, nullptr, nullptr, nullptr});
  j["solver"] = {{"max_iterations", 1}};
  partial.clear();
  try {
    run_material_point(parse_material_point_case(j), &partial);
    ADD_FAILURE() << "expected NumericalFailure";
  } catch (const NumericalFailure& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge in 1 iterations"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(partial.size(), 4u);
}

TEST(MaterialPoint, ParseErrorsNameTheJsonPath) {
  const json good = case_with({leg(2, {-0.01, 0, 0, 0}, nullptr)});
  EXPECT_NO_THROW(parse_material_point_case(good));

  auto with = [&](const std::function<void(json&)>& edit) {
    json j = good;
    edit(j);
    return input_error(j);
  };
  auto has = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };
  std::string m;
  m = with([](json& j) { j["legz"] = 1; });
  EXPECT_TRUE(has(m, "(top level): unknown key 'legz' (did you mean 'legs'?)")) << m;
  m = with([](json& j) { j.erase("legs"); });
  EXPECT_TRUE(has(m, "legs: required value is missing")) << m;
  m = with([](json& j) { j["legs"][0]["incremnts"] = 3; });
  EXPECT_TRUE(has(m, "legs[0]: unknown key 'incremnts' (did you mean 'increments'?)")) << m;
  m = with([](json& j) { j["legs"][0]["increments"] = 0; });
  EXPECT_TRUE(has(m, "legs[0].increments: must be in [1,")) << m;
  m = with([](json& j) { j["legs"][0]["duration"] = -1; });
  EXPECT_TRUE(has(m, "legs[0].duration: must be > 0")) << m;
  m = with([](json& j) { j["legs"][0]["strain"] = {0, 0, 0}; });
  EXPECT_TRUE(has(m, "legs[0].strain: expected an array of 4")) << m;
  m = with([](json& j) { j["legs"][0]["strain"][2] = "x"; });
  EXPECT_TRUE(has(m, "legs[0].strain[2]: expected a number or null")) << m;
  m = with([](json& j) { j["legs"][0]["stress"] = {nullptr, 0, nullptr, nullptr}; });
  EXPECT_TRUE(has(m, "legs[0].stress[1]: component yy is already strain-controlled")) << m;
  m = with([](json& j) { j["legs"][0]["strain"][3] = nullptr; });
  EXPECT_TRUE(has(m, "legs[0]: component xy is neither strain- nor stress-controlled")) << m;
  m = with([](json& j) { j["material"]["poisson"] = 0.3; });
  EXPECT_TRUE(has(m, "material: unknown key 'poisson'")) << m;
  m = with([](json& j) { j["material"]["nu"] = 0.5; });
  EXPECT_TRUE(has(m, "material.nu: must be in (-1, 0.5)")) << m;
  m = with([](json& j) { j["material"]["type"] = "linear_elastc"; });
  EXPECT_TRUE(has(m, "material.type: unknown material type 'linear_elastc'")) << m;
  EXPECT_TRUE(has(m, "did you mean 'linear_elastic'?")) << m;
  m = with([](json& j) { j["initial"] = {{"stres", {0, 0, 0, 0}}}; });
  EXPECT_TRUE(has(m, "initial: unknown key 'stres' (did you mean 'stress'?)")) << m;
  m = with([](json& j) { j["initial"] = {{"stress", {0, 0, nullptr, 0}}}; });
  EXPECT_TRUE(has(m, "initial.stress[2]: expected a number")) << m;
  m = with([](json& j) { j["initial"] = {{"density", 0}}; });
  EXPECT_TRUE(has(m, "initial.density: must be > 0")) << m;
  m = with([](json& j) { j["solver"] = {{"tolerance", 0}}; });
  EXPECT_TRUE(has(m, "solver.tolerance: must be > 0")) << m;
  m = with([](json& j) { j["solver"] = {{"max_iter", 3}}; });
  EXPECT_TRUE(has(m, "solver: unknown key 'max_iter'")) << m;
  m = with([](json& j) { j["legs"] = json::array(); });
  EXPECT_TRUE(has(m, "legs: needs at least one leg")) << m;

  // A model's parameters are validated with the case (material/material_registry.hpp): a
  // partial powder block names its first missing parameter; a complete one keeps every value
  // and fills the declared defaults.
  m = with([](json& j) {
    j["material"]["type"] = "powder_cap";
    j["material"]["b1"] = 0.3;
  });
  EXPECT_TRUE(has(m, "material.reference_density: required value is missing")) << m;
  json powder = good;
  powder["material"].update({{"type", "powder_cap"}, {"reference_density", 7.85}, {"b1", 0.3},
                             {"b2", 1e-5}, {"s1_coefficient", 0.0075}, {"s1_exponent", 5.2},
                             {"s2", 1.0}});
  const MaterialPointCase c = parse_material_point_case(powder);
  EXPECT_EQ(c.material.type, "powder_cap");
  EXPECT_EQ(c.material.parameters.number("b1"), 0.3);
  EXPECT_EQ(c.material.parameters.number("gamma"), 0.9);
  EXPECT_EQ(c.material.parameters.text("integration"), "implicit");
  EXPECT_EQ(c.material.json_path, "material");
}

TEST(MaterialPoint, LoaderRejectsDuplicateKeysAndBadJson) {
  const fs::path dir = fs::temp_directory_path() / "pfem_test_material_point";
  fs::create_directories(dir);
  const fs::path f = dir / "dup.json";
  std::ofstream(f) << R"({"material": {"E": 1, "nu": 0.2, "density": 1, "E": 2},
                          "legs": [{"strain": [0, 0, 0, 0]}]})";
  try {
    load_material_point_case(f.string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("material.E: duplicate key 'E'"), std::string::npos)
        << e.what();
  }
  std::ofstream(f) << "{ // comments are allowed\n \"legs\": [ }";
  EXPECT_THROW(load_material_point_case(f.string()), InputError);
  EXPECT_THROW(load_material_point_case((dir / "missing.json").string()), InputError);
}

TEST(MaterialPoint, CsvHasDocumentedColumnsAndFullPrecision) {
  const json j = case_with({leg(3, {-0.003, nullptr, nullptr, 0}, {nullptr, 0, 0, nullptr})});
  const MaterialPointCase c = parse_material_point_case(j);
  const auto m = make_material(c.material);
  const auto rows = run_material_point(*m, c);
  const fs::path f = fs::temp_directory_path() / "pfem_test_material_point" / "out.csv";
  write_material_point_csv(f.string(), *m, rows);
  std::ifstream in(f);
  std::string header, line, last;
  std::getline(in, header);
  EXPECT_EQ(header, "increment,time,exx,eyy,ezz,gxy,sxx,syy,szz,sxy,p,q,density_gcc,leg,iterations");
  int n = 0;
  while (std::getline(in, line)) last = line, ++n;
  EXPECT_EQ(n, 4);
  std::vector<double> v;
  std::stringstream ss(last);
  for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
  ASSERT_EQ(v.size(), 15u);
  EXPECT_EQ(v[6], rows.back().stress[0]);  // %.17g round-trips exactly
  EXPECT_EQ(v[10], rows.back().p);
  EXPECT_EQ(v[11], rows.back().q);
  const Voigt s = rows.back().stress;
  const double p = (s[0] + s[1] + s[2]) / 3;
  EXPECT_DOUBLE_EQ(rows.back().p, p);
  EXPECT_DOUBLE_EQ(rows.back().q, std::sqrt((s[0] - p) * (s[0] - p) + (s[1] - p) * (s[1] - p) +
                                            (s[2] - p) * (s[2] - p) + 2 * s[3] * s[3]));
  EXPECT_DOUBLE_EQ(v[12], rows.back().density / units::g_per_cm3);
  // Uniaxial stress: q = sqrt(2/3) |sigma_xx|, p = sigma_xx / 3 (up to the 1e-10 residual).
  EXPECT_NEAR(v[11], std::sqrt(2.0 / 3.0) * std::fabs(v[6]), 1e-9 * std::fabs(v[6]));
  EXPECT_NEAR(v[10], v[6] / 3, 1e-9 * std::fabs(v[6]));
}

// ---------------------------------------------------------------- the pfem binary

namespace {
// build/tests/unit/test_material_point -> build/app/pfem (the test does not depend on the CLI
// target: if the binary is missing the CLI tests are skipped).
fs::path pfem_binary() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path p = self.parent_path().parent_path().parent_path() / "app" / "pfem";
  return fs::exists(p) ? p : fs::path();
}
fs::path examples_dir() { return fs::path(__FILE__).parent_path().parent_path().parent_path() / "examples" / "matpoint"; }

int run_cli(const std::string& args) {
  const int status = std::system((pfem_binary().string() + " " + args + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

TEST(MaterialPointCli, ExitCodes) {
  if (pfem_binary().empty()) GTEST_SKIP() << "pfem binary not built (target pfem_cli)";
  const fs::path dir = fs::temp_directory_path() / "pfem_test_material_point" / "cli";
  fs::remove_all(dir);
  fs::create_directories(dir);

  // 0: the elastic example runs and writes its CSV with one row per increment plus row 0.
  const fs::path example = examples_dir() / "elastic_oedometer.json";
  ASSERT_TRUE(fs::exists(example)) << example;
  const fs::path csv = dir / "oedo.csv";
  EXPECT_EQ(run_cli("matpoint " + example.string() + " --out " + csv.string() + " --quiet"), 0);
  EXPECT_TRUE(fs::exists(csv));
  const MaterialPointCase ex = load_material_point_case(example.string());
  int expected_rows = 1;
  for (const auto& l : ex.legs) expected_rows += l.increments;
  std::ifstream in(csv);
  int lines = 0;
  for (std::string s; std::getline(in, s);) ++lines;
  EXPECT_EQ(lines, expected_rows + 1);  // + header

  // 2: bad input, nothing written.
  const fs::path bad = dir / "bad.json";
  std::ofstream(bad) << R"({"material": {"E": 1, "nu": 0.2, "density": 1}, "legs": [{"strian": 1}]})";
  EXPECT_EQ(run_cli("matpoint " + bad.string() + " --out " + (dir / "bad.csv").string()), 2);
  EXPECT_FALSE(fs::exists(dir / "bad.csv"));
  EXPECT_EQ(run_cli("matpoint " + (dir / "missing.json").string()), 2);

  // 3: a stress-controlled step that cannot converge in 1 iteration; the partial CSV is kept.
  json j = case_with({leg(3, {-0.01, 0, 0, 0}, nullptr),
                      leg(1, {nullptr, 0, 0, 0}, {-20000, nullptr, nullptr, nullptr})});
  j["solver"] = {{"max_iterations", 1}};
  const fs::path fail = dir / "fail.json";
  std::ofstream(fail) << j.dump(2);
  const fs::path fail_csv = dir / "fail.csv";
  EXPECT_EQ(run_cli("matpoint " + fail.string() + " --out " + fail_csv.string()), 3);
  std::ifstream fin(fail_csv);
  lines = 0;
  for (std::string s; std::getline(fin, s);) ++lines;
  EXPECT_EQ(lines, 1 + 4);  // header + row 0 + 3 converged increments
}

