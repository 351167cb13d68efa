// The model: particles (struct of arrays) that carry all state, the bodies they form, and the
// resolved boundary conditions and loads. Built once from the case; particles never change
// number or identity (SPEC §2).
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/case_config.hpp"
#include "pfem/material/material.hpp"

#include <memory>
#include <string>
#include <vector>

namespace pfem {

struct Particles {
  std::vector<Vec2> x;       // current position
  std::vector<Vec2> x0;      // position at t = 0
  std::vector<Vec2> v, a;    // velocity, acceleration
  std::vector<double> mass;  // constant, set at t = 0
  std::vector<double> h;     // local spacing from the last remesh
  std::vector<int32_t> body;        // contact entity: body index, or n_bodies + tool index
  std::vector<Vec2> contact_traction;  // traction on the particle's entity from the interface
  std::vector<double> contact_pressure;  // mean normal contact pressure of its interface elements
  std::vector<StateVec> state;       // smoothed Gauss-point state (stress, density, internals)
  std::vector<uint8_t> on_boundary;  // from the last remesh
  std::vector<uint8_t> is_free;      // in no triangle at the last remesh
  std::vector<Vec2> normal;          // outward boundary normal from the last remesh
  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
};

struct Body {
  std::string name;
  int material = -1;
  std::vector<int32_t> particles;     // global particle ids, in generation order
  // Current mesh in global particle ids (rebuilt by the remesher).
  std::vector<Triangle> triangles;
  std::vector<std::array<int32_t, 2>> boundary_edges;  // body on the left of a->b
  std::vector<std::vector<int32_t>> boundary_loops;
  int n_components = 0;
  ElementFormulation formulation = ElementFormulation::Standard;  // from bodies[k].formulation
};

// A Dirichlet constraint on one component of a set of particles.
struct DirichletCondition {
  std::string json_path;
  std::vector<int32_t> particles;
  BcType type = BcType::Fixed;
  std::array<bool, 2> components;
  std::vector<double> value;   // per prescribed component
  TimeTable table;
  bool rotation = false;
  Vec2 center = Vec2::Zero();
};

struct SurfaceLoad {
  std::string json_path;
  LoadType type = LoadType::Pressure;
  std::vector<uint8_t> selected;  // per particle flag (edges with both ends selected)
  std::vector<int32_t> particles;
  std::vector<double> value;
  TimeTable ramp;
  double factor(double t) const { return ramp.empty() ? 1.0 : ramp.at(t)[0]; }
};

// A rigid tool: nodes along its outline (particles with prescribed motion and no mass) and the
// oriented boundary edges between them (tool material on the left).
struct Tool {
  std::string name;
  int32_t entity = -1;                            // contact-entity index (after the bodies)
  std::vector<int32_t> nodes;                     // global particle ids
  std::vector<std::array<int32_t, 2>> edges;
  ToolMotion motion = ToolMotion::Fixed;
  TimeTable table;
  bool rotates = false;
  Vec2 rotation_center = Vec2::Zero();
  TimeTable rotation;
};

struct Probe {
  std::string name, quantity;
  std::vector<int32_t> particles;
};

struct Model {
  AnalysisType analysis = AnalysisType::PlaneStrain;
  double thickness = 1;
  Vec2 gravity = Vec2::Zero();
  Particles particles;
  std::vector<Body> bodies;
  std::vector<Tool> tools;
  std::vector<ContactPairConfig> contacts;
  std::vector<std::unique_ptr<Material>> materials;
  std::vector<DirichletCondition> dirichlet;
  std::vector<SurfaceLoad> loads;
  std::vector<Probe> probes;
  double model_size = 1;       // bounding-box diagonal at t = 0
  double initial_spacing = 1;  // smallest body spacing (for messages and defaults)
  bool is_tool_node(int32_t i) const { return particles.body[i] >= int32_t(bodies.size()); }
  const Material& material_of_particle(int32_t i) const {
    return *materials[bodies[particles.body[i]].material];
  }
};

// Generate particles, resolve selections, apply initial conditions. Masses are set later by the
// simulation from the first mesh (density x nodal volume). Throws InputError.
Model build_model(const CaseConfig& config);

// Particle ids matched by a selection (evaluated on x0).
std::vector<int32_t> select_particles(const Model& model, const Selection& sel,
                                      const std::vector<std::string>& body_names);

}  // namespace pfem
