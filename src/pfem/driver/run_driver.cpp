#include "pfem/driver/run_driver.hpp"

#include "pfem/analysis/regions.hpp"
#include "pfem/common/text_file.hpp"
#include "pfem/driver/step_controller.hpp"
#include "pfem/fem/triangle_kernel.hpp"
#include "pfem/io/case.hpp"
#include "pfem/io/output_fields.hpp"
#include "pfem/io/png_snapshot.hpp"
#include "pfem/io/vtk_writer.hpp"
#include "pfem/model/model.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

namespace pfem {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double nodal_quantity(const Simulation& sim, const std::string& q, int32_t i) {
  const Particles& P = sim.model().particles;
  const Voigt s = stress_of(P.state[i]);
  if (q == "ux") return P.x[i].x() - P.x0[i].x();
  if (q == "uy") return P.x[i].y() - P.x0[i].y();
  if (q == "vx") return P.v[i].x();
  if (q == "vy") return P.v[i].y();
  if (q == "x") return P.x[i].x();
  if (q == "y") return P.x[i].y();
  if (q == "sxx") return s[0];
  if (q == "syy") return s[1];
  if (q == "szz") return s[2];
  if (q == "sxy") return s[3];
  if (q == "von_mises") return von_mises(s);
  if (q == "pressure") return (s[0] + s[1] + s[2]) / 3.0;
  if (q == "density") return P.state[i][kDensityOffset] / units::g_per_cm3;
  if (q == "body") return P.body[i];
  if (q == "boundary") return P.on_boundary[i];
  if (q == "mass") return P.mass[i];
  if (q == "h") return P.h[i];
  if (q == "contact_pressure") return P.contact_pressure[i];
  return std::nan("");
}

class RunWriter {
 public:
  RunWriter(const CaseConfig& config, const RunOptions& options, const Simulation& sim)
      : config_(config), dir_(options.out_dir), regions_(config, sim.model()) {
    if (dir_.empty()) return;
    fs::create_directories(dir_ / "vtu");
    if (config.output.png) fs::create_directories(dir_ / "png");
    // Remove the products of an earlier run so nothing stale is mixed into this one.
    for (const char* f : {"history.csv", "summary.json", "run.pvd"}) fs::remove(dir_ / f);
    for (const char* sub : {"vtu", "png"})
      if (fs::exists(dir_ / sub))
        for (auto& entry : fs::directory_iterator(dir_ / sub)) fs::remove(entry.path());
    write_text_atomic((dir_ / "case.resolved.json").string(), resolved_case(config).dump(2) + "\n");
    pvd_ = std::make_unique<PvdCollection>((dir_ / "run.pvd").string());
    history_.open(dir_ / "history.csv");
    if (!history_) throw std::runtime_error("cannot write " + (dir_ / "history.csv").string());
    // Header from the shared list; history_row writes the values in the same order.
    const char* sep = "";
    for (const OutputName& c : kHistoryColumns) history_ << sep << c.name, sep = ",";
    merging_ = config.remesh.merge_distance > 0;
    if (merging_) history_ << "," << kMergedParticlesColumn.name;
    for (std::size_t k = 0; k < sim.model().dirichlet.size(); ++k)
      history_ << fmt::format(",bc{}_fx,bc{}_fy", k, k);
    for (const Tool& t : sim.model().tools)
      history_ << fmt::format(",{}_fx,{}_fy", t.name, t.name);
    for (const Tool& t : sim.model().tools) history_ << fmt::format(",{}_work", t.name);
    for (const Probe& p : sim.model().probes) history_ << "," << p.name;
    history_ << regions_.csv_header() << "\n";
    summary_status("running", "", RunResult{}, sim);
  }

  void history_row(const Simulation& sim, double dt, const StepReport& r) {
    if (dir_.empty()) return;
    const Energies E = sim.energies();
    history_ << fmt::format("{},{:.10g},{:.6g},{},{:.3e},{},{},{},{:.15g},{:.15g},{:.10g},{:.10g},"
                            "{:.10g},{:.10g}",
                            sim.increment(), sim.time(), dt, r.iterations, r.residual,
                            int(r.remeshed), sim.triangles().size(), sim.free_particle_count(),
                            E.mass, E.mesh_mass, E.kinetic, E.strain, E.gravity_potential,
                            E.external_work);
    const ContactStats& c = sim.contact_stats();
    history_ << fmt::format(",{},{},{},{:.6g},{:.6g},{}", c.elements, c.active, c.sliding,
                            c.max_penetration, c.max_penetration_ratio, c.overlaps);
    if (merging_) history_ << "," << sim.merged_particle_count();
    for (const Vec2& f : sim.reactions()) history_ << fmt::format(",{:.10g},{:.10g}", f.x(), f.y());
    for (const Vec2& f : sim.tool_forces()) history_ << fmt::format(",{:.10g},{:.10g}", f.x(), f.y());
    for (double w : sim.tool_work()) history_ << fmt::format(",{:.10g}", w);
    for (const Probe& p : sim.model().probes)
      history_ << fmt::format(",{:.12g}", probe_value(sim, p));
    history_ << regions_.csv_values(sim.model(), sim.triangles(), sim.gauss_state(),
                                    &sim.moving_masses())
             << "\n";
    history_.flush();
  }

  void snapshot(const Simulation& sim) {
    if (dir_.empty()) return;
    const Particles& P = sim.model().particles;
    const std::size_t n = P.size();
    VtuSnapshot snap;
    snap.points = &P.x;
    snap.triangles = &sim.triangles();
    snap.time = sim.time();
    // Free particles and tool nodes are shown as vertex cells.
    for (std::size_t i = 0; i < n; ++i)
      if (P.is_free[i] || sim.model().is_tool_node(int32_t(i)))
        snap.vertex_cells.push_back(static_cast<int32_t>(i));
    auto vec_field = [&](const char* name, auto get) {
      FieldData f{name, 2, std::vector<double>(2 * n)};
      for (std::size_t i = 0; i < n; ++i) {
        const Vec2 v = get(i);
        f.values[2 * i] = v.x();
        f.values[2 * i + 1] = v.y();
      }
      snap.point_fields.push_back(std::move(f));
    };
    vec_field("displacement", [&](std::size_t i) { return Vec2(P.x[i] - P.x0[i]); });
    vec_field("velocity", [&](std::size_t i) { return P.v[i]; });
    vec_field("acceleration", [&](std::size_t i) { return P.a[i]; });
    vec_field("normal", [&](std::size_t i) { return P.normal[i]; });
    vec_field("contact_traction", [&](std::size_t i) { return P.contact_traction[i]; });
    FieldData stress{"stress", 9, std::vector<double>(9 * n, 0.0)};
    for (std::size_t i = 0; i < n; ++i) {
      const Voigt s = stress_of(P.state[i]);
      const double t[9] = {s[0], s[3], 0, s[3], s[1], 0, 0, 0, s[2]};
      std::copy(t, t + 9, stress.values.begin() + 9 * i);
    }
    snap.point_fields.push_back(std::move(stress));
    for (const std::string& name : vtu_scalar_fields()) {
      FieldData f{name, 1, {}};
      nodal_scalar_field(sim, name, f.values);
      snap.point_fields.push_back(std::move(f));
    }
    FieldData free_flag{"free", 1, std::vector<double>(n)};
    for (std::size_t i = 0; i < n; ++i) free_flag.values[i] = P.is_free[i];
    snap.point_fields.push_back(std::move(free_flag));
    if (regions_.has_groups())
      snap.point_fields.push_back({kGroupField.name, 1, regions_.group_field()});
    // Relative density eta = rho / rho_ref and the internal variables the materials name (e.g.
    // eta_bar and the active zone of the powder models); 0 where a particle's material does not
    // have that variable, and at tool nodes.
    const Model& M = sim.model();
    FieldData eta{"relative_density", 1, std::vector<double>(n, 0.0)};
    std::vector<std::string> names;
    for (const auto& m : M.materials)
      for (const std::string& name : m->internal_names())
        if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    std::vector<FieldData> internals;
    for (const std::string& name : names) internals.push_back({name, 1, std::vector<double>(n, 0.0)});
    // field_of[m][k]: output field of internal slot k of material m.
    std::vector<std::vector<std::size_t>> field_of(M.materials.size());
    for (std::size_t m = 0; m < M.materials.size(); ++m)
      for (const std::string& name : M.materials[m]->internal_names())
        field_of[m].push_back(std::find(names.begin(), names.end(), name) - names.begin());
    for (std::size_t i = 0; i < n; ++i) {
      if (M.is_tool_node(int32_t(i))) continue;
      const std::size_t m = M.bodies[P.body[i]].material;
      if (M.materials[m]->reference_density > 0)
        eta.values[i] = P.state[i][kDensityOffset] / M.materials[m]->reference_density;
      for (std::size_t k = 0; k < field_of[m].size() && kInternalOffset + int(k) < kStateSize; ++k)
        internals[field_of[m][k]].values[i] = P.state[i][kInternalOffset + int(k)];
    }
    snap.point_fields.push_back(std::move(eta));
    for (FieldData& f : internals) snap.point_fields.push_back(std::move(f));
    // Cell data: triangles first, then the vertex cells.
    const auto& tris = sim.triangles();
    const std::size_t nc = tris.size() + snap.vertex_cells.size();
    FieldData cbody{"cell_body", 1, std::vector<double>(nc)}, cvm{"cell_von_mises", 1,
                                                                   std::vector<double>(nc)};
    FieldData cdens{"cell_density", 1, std::vector<double>(nc)};
    for (std::size_t e = 0; e < tris.size(); ++e) {
      cbody.values[e] = sim.triangle_body()[e];
      cvm.values[e] = von_mises(stress_of(sim.gauss_state()[e]));
      cdens.values[e] = sim.gauss_state()[e][kDensityOffset] / units::g_per_cm3;
    }
    for (std::size_t k = 0; k < snap.vertex_cells.size(); ++k) {
      const int32_t i = snap.vertex_cells[k];
      cbody.values[tris.size() + k] = P.body[i];
      cvm.values[tris.size() + k] = von_mises(stress_of(P.state[i]));
      cdens.values[tris.size() + k] = P.state[i][kDensityOffset] / units::g_per_cm3;
    }
    snap.cell_fields = {std::move(cbody), std::move(cvm), std::move(cdens)};
    const std::string name = fmt::format("vtu/step_{:06d}.vtu", sim.increment());
    if (config_.output.vtu) {
      write_vtu((dir_ / name).string(), snap);
      pvd_->add(sim.time(), name);
    }
    if (config_.output.png) {
      const PngConfig& pc = config_.output.png_options;
      std::vector<double> field;
      if (pc.field == kGroupField.name)
        field = regions_.has_groups() ? regions_.group_field()
                                      : std::vector<double>(P.size(), -1.0);
      else
        nodal_scalar_field(sim, pc.field, field);
      PngOptions opt;
      opt.width = pc.width;
      opt.height = pc.height;
      opt.range = pc.range;
      if (!opt.range) {
        // Colour range over the bodies' particles only: tool nodes carry no material state
        // (density 0, ...) and would otherwise stretch the scale.
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (std::size_t i = 0; i < P.size(); ++i)
          if (!sim.model().is_tool_node(static_cast<int32_t>(i)) && std::isfinite(field[i]))
            lo = std::min(lo, field[i]), hi = std::max(hi, field[i]);
        if (lo <= hi) opt.range = std::array<double, 2>{lo, hi > lo ? hi : lo + 1};
      }
      opt.show_mesh = pc.show_mesh;
      opt.title = fmt::format("{}   t = {:.4g} s   increment {}", config_.title, sim.time(),
                              sim.increment());
      opt.field_label = pc.field;
      for (const Tool& t : sim.model().tools) {
        std::vector<Vec2> line;
        for (int32_t i : t.nodes) line.push_back(P.x[i]);
        if (!t.edges.empty() && t.edges.back()[1] == t.nodes.front()) line.push_back(line.front());
        opt.outlines.push_back(std::move(line));
      }
      write_field_png((dir_ / fmt::format("png/{}_{:06d}.png", pc.field, sim.increment())).string(),
                      P.x, sim.triangles(), field, snap.vertex_cells, opt);
    }
    ++snapshots_;
  }

  void summary_status(const std::string& status, const std::string& message, const RunResult& r,
                      const Simulation& sim) {
    if (dir_.empty()) return;
    const PhaseTimes& t = sim.times();
    nlohmann::json j;
    j["status"] = status;
    j["message"] = message;
    j["title"] = config_.title;
    j["case"] = config_.source_path;
    j["particles"] = sim.model().particles.size();
    j["bodies"] = sim.model().bodies.size();
    j["triangles"] = sim.triangles().size();
    j["free_particles"] = sim.free_particle_count();
    j["merged_particles"] = sim.merged_particle_count();
    const Simulation::MeshingCorrections& mc = sim.meshing_corrections();
    j["meshing_corrections"] = {{"tool_covering_triangles_removed", mc.tool_covering_triangles},
                                {"interface_builds", mc.interface_builds},
                                {"gap_elements_rejected_outside", mc.gap_rejected_outside},
                                {"gap_elements_capped_extended", mc.gap_capped_extended},
                                {"penetrated_nodes", mc.penetrated_nodes}};
    j["increments"] = r.increments;
    j["cutbacks"] = r.cutbacks;
    j["cutback_reasons"] = nlohmann::json::object();
    for (const auto& [reason, count] : r.cutback_reasons) j["cutback_reasons"][reason] = count;
    j["newton_iterations"] = r.newton_iterations;
    j["stalled_increments"] = r.stalled_increments;
    j["largest_stalled_residual"] = r.largest_stalled_residual;
    j["final_time"] = sim.time();
    j["end_time"] = config_.time.end_time;
    j["initial_mass"] = r.initial_mass;
    j["final_mass"] = sim.energies().mass;
    j["relative_mass_change"] =
        r.initial_mass > 0 ? (sim.energies().mass - r.initial_mass) / r.initial_mass : 0.0;
    j["snapshots"] = snapshots_;
    // Case-file warnings (accepted but suspicious settings) first, then those of the run.
    std::vector<std::string> warnings = config_.warnings;
    warnings.insert(warnings.end(), sim.warnings().begin(), sim.warnings().end());
    j["warnings"] = warnings;
    j["wall_time_s"] = r.wall_time;
    j["phase_times_s"] = {{"remesh", t.remesh},     {"contact", t.contact},
                          {"assemble", t.assemble},
                          {"solve", t.solve},       {"transfer", t.transfer},
                          {"output", t.output}};
    regions_.add_summary(j, sim.model(), sim.triangles(), sim.gauss_state(), &sim.moving_masses());
    write_text_atomic((dir_ / "summary.json").string(), j.dump(2) + "\n");
  }

 private:
  const CaseConfig& config_;
  fs::path dir_;
  std::unique_ptr<PvdCollection> pvd_;
  std::ofstream history_;
  bool merging_ = false;  // remeshing.merge_distance > 0: history has merged_particles
  int snapshots_ = 0;
  RegionMonitor regions_;  // region and group metrics (analysis/regions.hpp)
};

class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), tty_(isatty(2)) {}
  void update(const Simulation& sim, double end_time, double dt, const StepReport& r,
              bool force = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.5 : 10.0)) return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - start_).count();
    const double frac = end_time > 0 ? sim.time() / end_time : 1;
    const double eta = frac > 0 ? wall * (1 - frac) / frac : 0;
    const double rate = wall > 0 ? sim.increment() / wall : 0;
    std::fprintf(stderr, "%sincrement %zu  t = %.5g / %.5g s  dt = %.3g  newton %d  | %.1f inc/s  ETA %.0f s%s",
                 tty_ ? "\r" : "", sim.increment(), sim.time(), end_time, dt, r.iterations, rate,
                 eta, tty_ ? "   " : "\n");
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_, tty_;
  Clock::time_point start_ = Clock::now(), last_ = Clock::now();
};

}  // namespace

bool nodal_scalar_field(const Simulation& sim, const std::string& name, std::vector<double>& out) {
  const std::size_t n = sim.model().particles.size();
  out.resize(n);
  if (std::isnan(nodal_quantity(sim, name, 0))) return false;
  for (std::size_t i = 0; i < n; ++i) out[i] = nodal_quantity(sim, name, static_cast<int32_t>(i));
  return true;
}

double probe_value(const Simulation& sim, const Probe& probe) {
  double sum = 0;
  for (int32_t i : probe.particles) sum += nodal_quantity(sim, probe.quantity, i);
  return sum / double(probe.particles.size());
}

RunResult run_simulation(const CaseConfig& config, const RunOptions& options,
                         const IncrementObserver& observer) {
  const auto wall0 = Clock::now();
  Simulation sim(config, build_model(config));
  RunResult result;
  result.initial_mass = sim.energies().mass;
  RunWriter writer(config, options, sim);
  auto timed_snapshot = [&] {
    const auto t0 = Clock::now();
    writer.snapshot(sim);
    sim.times().output += std::chrono::duration<double>(Clock::now() - t0).count();
  };
  timed_snapshot();
  Progress progress(options.progress && config.output.progress);

  // Step control (driver/step_controller.hpp): stage steps, cut-back and growth.
  StepController control(config.time);
  const double end = config.time.end_time;
  std::size_t since_output = 0;
  std::size_t warnings_shown = 0;
  while (sim.time() < end * (1 - 1e-12)) {
    StepReport r;
    const bool ok = control.step(sim, end, r);
    if (control.cutbacks() != result.cutbacks) {  // also for the "running" summary.json
      result.cutbacks = control.cutbacks();
      result.cutback_reasons = control.cutback_reasons();
    }
    if (!ok) {
      result.message = control.failure();
      break;
    }
    const double step = control.last_step();
    result.newton_iterations += r.iterations;
    if (r.stalled) {
      if (result.stalled_increments++ == 0)
        std::fprintf(stderr,
                     "%swarning: increment %zu (t = %.6g s): Newton stalled at a relative residual "
                     "of %.3e, accepted (newton.accept_residual %.3g); summary.json counts such "
                     "increments (stalled_increments)\n",
                     isatty(2) ? "\n" : "", sim.increment(), sim.time(), r.residual,
                     config.newton.accept_residual);
      result.largest_stalled_residual = std::max(result.largest_stalled_residual, r.residual);
    }
    writer.history_row(sim, step, r);
    for (; warnings_shown < sim.warnings().size(); ++warnings_shown)
      std::fprintf(stderr, "%swarning: %s\n", isatty(2) ? "\n" : "",
                   sim.warnings()[warnings_shown].c_str());
    if (observer) observer(sim, r);
    const bool at_end = sim.time() >= end * (1 - 1e-12);
    if (++since_output >= static_cast<std::size_t>(config.output.every) || at_end) {
      timed_snapshot();
      since_output = 0;
      if (!at_end) {
        // Keep summary.json current while the run goes on (a long run can be watched, and a
        // killed one leaves its last state described): status "running", figures so far.
        RunResult so_far = result;
        so_far.increments = sim.increment();
        so_far.wall_time = std::chrono::duration<double>(Clock::now() - wall0).count();
        writer.summary_status("running", "", so_far, sim);
      }
    }
    progress.update(sim, end, step, r, at_end);
  }
  progress.finish();
  result.completed = result.message.empty();
  result.increments = sim.increment();
  result.final_time = sim.time();
  result.final_mass = sim.energies().mass;
  result.wall_time = std::chrono::duration<double>(Clock::now() - wall0).count();
  if (!result.completed && since_output > 0) timed_snapshot();  // keep the last good state
  writer.summary_status(result.completed ? "completed" : "failed", result.message, result, sim);
  return result;
}

}  // namespace pfem
