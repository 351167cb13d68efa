// Unit tests of the model registries (material/material_registry.hpp,
// contact/friction_registry.hpp): what each model declares, how the case parser applies the
// declarations (defaults in the resolved case, ranges), and the friction laws' responses against
// the Coulomb law written out by hand.
#include "pfem/contact/friction_registry.hpp"
#include "pfem/io/case.hpp"
#include "pfem/material/material_registry.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace pfem;
using nlohmann::json;

TEST(MaterialRegistry, EveryModelDeclaresTheElasticParametersFirstAndBuilds) {
  EXPECT_EQ(MaterialModels::names(),
            (std::vector<std::string>{"linear_elastic", "powder_flow", "powder_cap"}));
  for (const MaterialModel& m : MaterialModels::all()) {
    ASSERT_GE(m.parameters.size(), 3u) << m.name;
    EXPECT_EQ(m.parameters[0].key, "E") << m.name;
    EXPECT_EQ(m.parameters[1].key, "nu") << m.name;
    EXPECT_EQ(m.parameters[2].key, "density") << m.name;
    EXPECT_TRUE(bool(m.make)) << m.name;
    for (const ParameterSpec& p : m.parameters) EXPECT_FALSE(p.meaning.empty()) << p.key;
  }
  EXPECT_EQ(MaterialModels::find("drucker_prager"), nullptr);
}

// The resolved case writes out every parameter of a model, the declared defaults included, and
// converts the case-file units once (density in g/cm^3 -> tonne/mm^3).
TEST(MaterialRegistry, ResolvedCaseShowsEveryDefault) {
  const json j = json::parse(R"({
    "time": {"dt": 0.1, "end_time": 1.0},
    "materials": {"iron": {"type": "powder_cap", "E": 20000, "nu": 0.3, "density": 3.4,
                           "reference_density": 7.85, "b1": 2.2, "b2": 1e-5,
                           "s1_coefficient": 0.0075, "s1_exponent": 5.2, "s2": 1.0}},
    "bodies": [{"name": "part", "material": "iron",
                "geometry": {"rectangle": [0, 0, 4, 4], "spacing": 1}}]
  })");
  const CaseConfig c = parse_case(j);
  const json& r = resolved_case(c)["materials"]["iron"];
  EXPECT_EQ(r["gamma"], 0.9);
  EXPECT_EQ(r["xi"], 0.9);
  EXPECT_EQ(r["integration"], "implicit");
  EXPECT_EQ(r["relaxation_time"], 0.0);
  EXPECT_EQ(r["reference_density"], 7.85);
  const MaterialConfig& m = c.materials[0];
  EXPECT_DOUBLE_EQ(m.parameters.number("reference_density"), 7.85 * units::g_per_cm3);
  EXPECT_DOUBLE_EQ(m.density, 3.4 * units::g_per_cm3);
  EXPECT_TRUE(m.parameters.was_given("b1"));
  EXPECT_FALSE(m.parameters.was_given("gamma"));
  // The resolved case is itself a case: it parses to the same resolved case.
  EXPECT_EQ(resolved_case(parse_case(resolved_case(c))), resolved_case(c));
}

TEST(FrictionRegistry, LawsDeclareTheirParameters) {
  EXPECT_EQ(FrictionLaws::names(),
            (std::vector<std::string>{"frictionless", "coulomb", "norton_hoff"}));
  const FrictionConfig nh = make_friction("norton_hoff", {{"mu_static", 0.2}, {"mu_dynamic", 0.4}});
  EXPECT_DOUBLE_EQ(nh.parameters.number("velocity_scale"), 1.0);  // declared default
  EXPECT_DOUBLE_EQ(nh.parameters.number("exponent"), 0.0);
  EXPECT_THROW(make_friction("coulomb"), std::invalid_argument);                   // mu required
  EXPECT_THROW(make_friction("coulomb", {{"muu", 0.1}}), std::invalid_argument);   // undeclared
  EXPECT_THROW(make_friction("colomb", {{"mu", 0.1}}), std::invalid_argument);     // unknown law
}

// Coulomb (Cuadros 3.5-3.6) at one closed element: the trial stress sigma_t_n + K_T eps_t sticks
// up to mu |sigma_n|, beyond it the stress is the limit with the trial's sign.
TEST(FrictionRegistry, CoulombSticksThenSlipsAtTheLimit) {
  const FrictionConfig f = make_friction("coulomb", {{"mu", 0.3}});
  Vec6 bN = Vec6::Zero(), bT = Vec6::Zero();
  bN[1] = 1, bT[0] = 0.5;
  FrictionPoint p;
  p.sigma_n = -10, p.normal_penalty = 1e4, p.tangent_penalty = 100, p.bN = &bN, p.bT = &bT;
  p.eps_t = 0.02;  // trial 2 < mu |sigma_n| = 3
  FrictionResponse r = f.model->respond(p);
  EXPECT_EQ(r.mode, ContactMode::kStick);
  EXPECT_DOUBLE_EQ(r.sigma_t, 2.0);
  EXPECT_FALSE(r.sliding);
  p.eps_t = -0.05;  // trial -5: slips at -3
  r = f.model->respond(p);
  EXPECT_EQ(r.mode, ContactMode::kSlipMinus);
  EXPECT_DOUBLE_EQ(r.sigma_t, -3.0);
  EXPECT_TRUE(r.sliding);
  EXPECT_FALSE(r.symmetric);
  // d sigma_t / d du on the slip branch: -s mu K_N bN (s = -1).
  EXPECT_DOUBLE_EQ(r.dsigma_t[1], 0.3 * 1e4);
  // Frictionless: no tangential stress, closed elements stick.
  const FrictionConfig none = make_friction("frictionless");
  r = none.model->respond(p);
  EXPECT_EQ(r.sigma_t, 0.0);
  EXPECT_EQ(r.mode, ContactMode::kStick);
}
