// validation.contact_patch — SPEC §5 table, monograph §3.5.1: two elastic blocks pressed together
// by a uniform pressure q through a frictionless ACIM interface. The exact solution is the
// uniform state sigma_yy = -q in both blocks, so the contact pressure must equal q at every
// contact node: to 0.5 % with coincident nodes (the interface elements all carry the same
// stress; the 0.5 % only absorbs the penalty compliance q/K_N and round-off) and to 2 % with
// non-coincident nodes (elements of unequal bases share the load unevenly).
#include "pfem/model/model.hpp"
#include "validation_support.hpp"

using namespace pfem;
using nlohmann::json;

namespace {

struct PatchResult {
  std::vector<std::pair<double, double>> pressure;  // (x, p) at the contact nodes of each body
  double max_penetration = 0;
  bool converged = false;
};

PatchResult run_patch(int c1, int c2) {
  const double W = 2.0, q = 0.04;  // mm, MPa (40 kPa)
  const double s1 = W / (c1 - 1), s2 = W / (c2 - 1);
  json j = json::parse(R"({
    "title": "contact patch test",
    "time": {"scheme": "quasi_static", "dt": 1.0, "end_time": 1.0},
    "newton": {"residual_tolerance": 1e-10},
    "materials": {"m": {"type": "linear_elastic", "E": 100.0, "nu": 0.3, "density": 1.0}},
    "output": {"progress": false}
  })");
  j["bodies"] = json::array(
      {{{"name", "upper"}, {"material", "m"},
        {"geometry", {{"rectangle", {0.0, 1.0, W, 2.0}}, {"spacing", s1}, {"fill", "regular"}}}},
       {{"name", "lower"}, {"material", "m"},
        {"geometry", {{"rectangle", {0.0, 0.0, W, 1.0}}, {"spacing", s2}, {"fill", "regular"}}}}});
  j["boundary_conditions"] = json::array(
      {{{"select", {{"segment", {0.0, 0.0, W, 0.0}}}}, {"type", "fixed"}, {"components", {"y"}}},
       {{"select", {{"body", "lower"}, {"nearest", {W / 2, 0.0}}}}, {"type", "fixed"},
        {"components", {"x"}}},
       // The upper block's lateral rigid mode: fix the top centre horizontally (u_x = 0 there in
       // the exact, symmetric solution).
       {{"select", {{"body", "upper"}, {"nearest", {W / 2, 2.0}}}}, {"type", "fixed"},
        {"components", {"x"}}}});
  j["loads"] = json::array({{{"type", "pressure"},
                             {"select", {{"body", "upper"}, {"segment", {0.0, 2.0, W, 2.0}}}},
                             {"value", q}}});
  CaseConfig cfg = validation::case_from_json(j);
  ContactPairConfig pair;
  pair.a = "upper", pair.b = "lower";
  pair.a_index = 0, pair.b_index = 1;
  pair.normal_penalty = 1e6;
  pair.shrink_factor = 0.1;
  cfg.contacts.push_back(pair);
  Simulation sim(cfg, build_model(cfg));
  PatchResult res;
  const StepReport rep = sim.advance(1.0);
  res.converged = rep.converged;
  if (!rep.converged) fmt::print("mesh {}-{}: {} (interface elements {})\n", c1, c2, rep.message, sim.interface_elements().size());
  const Particles& P = sim.model().particles;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (std::abs(P.x0[i].y() - 1.0) > 1e-9) continue;  // nodes on the contact line
    const double p = P.contact_pressure[i];
    res.pressure.emplace_back(P.x0[i].x(), p);
  }
  res.max_penetration = sim.contact_stats().max_penetration;
  return res;
}

}  // namespace

TEST(Validation, ContactPatch) {
  validation::ResultTable table;
  std::ofstream csv(validation::output_dir() / "contact_pressure.csv");
  csv << "mesh,x,pressure_MPa\n";
  const double q = 0.04;
  struct Mesh {
    int c1, c2;
    double tol;
  };
  const Mesh meshes[] = {{3, 3, 0.005}, {5, 5, 0.005}, {9, 9, 0.005},
                         {3, 5, 0.02},  {3, 7, 0.02},  {3, 9, 0.02}};
  for (const Mesh& m : meshes) {
    const std::string name = fmt::format("{}-{}", m.c1, m.c2);
    const PatchResult r = run_patch(m.c1, m.c2);
    ASSERT_TRUE(r.converged) << name;
    ASSERT_EQ(r.pressure.size(), std::size_t(m.c1 + m.c2)) << name;
    double worst = 0;
    for (const auto& [x, p] : r.pressure) {
      csv << name << "," << x << "," << p << "\n";
      worst = std::max(worst, std::abs(p - q) / q);
      EXPECT_TRUE(table.check_rel(fmt::format("mesh {}: contact pressure at x = {:.3f} [MPa]", name,
                                              x),
                                  p, q, m.tol));
    }
    table.note(fmt::format("mesh {}: worst relative pressure error", name), worst);
    table.note(fmt::format("mesh {}: max penetration [mm]", name), r.max_penetration);
  }
}
