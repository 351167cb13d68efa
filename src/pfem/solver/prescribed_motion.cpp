#include "pfem/solver/prescribed_motion.hpp"

#include <Eigen/Geometry>

namespace pfem {

double integrate_table(const TimeTable& table, int col, double t0, double t1) {
  // Split at the breakpoints: the trapezoidal rule is exact on each linear piece.
  std::vector<double> cuts{t0};
  for (double tk : table.t)
    if (tk > t0 && tk < t1) cuts.push_back(tk);
  cuts.push_back(t1);
  double sum = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
    sum += 0.5 * (cuts[k + 1] - cuts[k]) * (table.at(cuts[k])[col] + table.at(cuts[k + 1])[col]);
  return sum;
}

namespace {

// x0 rotated rigidly by `angle` (rad) about `center`.
Vec2 rotated(const Vec2& x0, const Vec2& center, double angle) {
  const Eigen::Rotation2D<double> R(angle);
  return center + R * (x0 - center);
}

// t_new = t_n + dt, the end of the increment.
void prescribe_conditions(const Model& model, double t_n, double dt, double t_new,
                          PrescribedMotion& m) {
  const Particles& P = model.particles;
  for (const DirichletCondition& d : model.dirichlet) {
    for (int32_t i : d.particles) {
      Vec2 target = m.du[i];
      if (d.rotation) {
        const double th = d.table.empty() ? d.value.at(0) : d.table.at(t_new)[0];
        target = rotated(P.x0[i], d.center, th) - P.x[i];
      }
      int col = 0;
      for (int c = 0; c < 2; ++c) {
        if (!d.components[c]) continue;
        m.prescribed[i][c] = 1;
        if (d.rotation) {
          m.du[i][c] = target[c];
        } else if (d.type == BcType::Fixed) {
          m.du[i][c] = 0;
        } else if (d.type == BcType::Displacement) {
          const double value = d.table.empty() ? d.value.at(col) : d.table.at(t_new)[col];
          m.du[i][c] = (P.x0[i][c] + value) - P.x[i][c];
        } else {  // velocity
          m.du[i][c] = d.table.empty() ? d.value.at(col) * dt
                                       : integrate_table(d.table, col, t_n, t_new);
        }
        ++col;
      }
    }
  }
}

void prescribe_tools(const Model& model, double t_n, double t_new, PrescribedMotion& m) {
  const Particles& P = model.particles;
  for (const Tool& tool : model.tools) {
    for (int32_t i : tool.nodes) {
      Vec2 target = P.x0[i];
      if (tool.rotates) target = rotated(P.x0[i], tool.rotation_center, tool.rotation.at(t_new)[0]);
      Vec2 step = target - P.x[i];
      if (tool.motion == ToolMotion::Displacement) {
        const auto u = tool.table.at(t_new);
        step += Vec2(u[0], u[1]);
      } else if (tool.motion == ToolMotion::Velocity) {
        // Translation so far is x - (rotated x0); add this step's integral of the velocity.
        Vec2 moved = P.x[i] - target;
        step += moved + Vec2(integrate_table(tool.table, 0, t_n, t_new),
                             integrate_table(tool.table, 1, t_n, t_new));
      }
      m.du[i] = step;
      m.prescribed[i] = {1, 1};
    }
  }
}

}  // namespace

PrescribedMotion prescribe_motion(const Model& model, double t_n, double dt) {
  const std::size_t n = model.particles.size();
  PrescribedMotion m;
  m.du.assign(n, Vec2::Zero());
  m.prescribed.assign(n, {0, 0});
  const double t_new = t_n + dt;
  prescribe_conditions(model, t_n, dt, t_new, m);
  prescribe_tools(model, t_n, t_new, m);
  return m;
}

DofMap number_equations(const std::vector<uint8_t>& in_mesh,
                        const std::vector<std::array<uint8_t, 2>>& prescribed) {
  const std::size_t n = in_mesh.size();
  DofMap dofs;
  dofs.eq.assign(2 * n, -1);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c)
      if (in_mesh[i] && !prescribed[i][c]) dofs.eq[2 * i + c] = dofs.n_free++;
  return dofs;
}

}  // namespace pfem
