#include "identify/model/parameters.hpp"

#include <Eigen/Geometry>
#include <algorithm>

namespace identify {

std::vector<ParameterInfo> ListParameters(const ChainModel& model) {
  std::vector<ParameterInfo> out;
  for (int i = 0; i < model.num_dofs(); ++i) {
    const CompliantDof& d = model.dofs[static_cast<size_t>(i)];
    const bool rot = d.kind == DofKind::kRotation;
    out.push_back({"k_" + d.name, ParameterKind::kStiffness, i, d.stiffness, true, rot ? "N m/rad" : "N/m"});
    if (d.damping_model == DampingModel::kHysteretic) {
      out.push_back({"eta_" + d.name, ParameterKind::kLossFactor, i, d.loss_factor, true, "-"});
      if (!(d.damping.fixed && d.damping.start == 0.0))
        out.push_back({"b_" + d.name, ParameterKind::kDamping, i, d.damping, true, rot ? "N m s/rad" : "N s/m"});
    } else {
      out.push_back({"b_" + d.name, ParameterKind::kDamping, i, d.damping, true, rot ? "N m s/rad" : "N s/m"});
    }
    for (int a = 0; a < 3 && rot; ++a)
      if (!d.pivot_spec[a].fixed)
        out.push_back(
            {PivotParameterName(d.name, a), ParameterKind::kDofPivot, 3 * i + a, d.pivot_spec[a], false, "m"});
    if (!d.axis_turn.fixed)
      out.push_back({"turn_" + d.name, ParameterKind::kDofAxisTurn, i, d.axis_turn, false, "rad"});
  }
  for (size_t c = 0; c < model.couplings.size(); ++c) {
    const auto& cp = model.couplings[c];
    out.push_back(
        {"kc_" + model.dofs[static_cast<size_t>(cp.dof_i)].name + "_" + model.dofs[static_cast<size_t>(cp.dof_j)].name,
         ParameterKind::kCoupling, static_cast<int>(c), cp.coefficient, false, "-"});
  }
  for (int b = 0; b < model.num_bodies(); ++b) {
    const RigidBody& body = model.bodies[static_cast<size_t>(b)];
    if (!body.mass_spec.fixed)
      out.push_back({"m_" + body.name, ParameterKind::kBodyMass, b, body.mass_spec, true, "kg"});
    for (int a = 0; a < 3; ++a)
      if (!body.cog_spec[a].fixed)
        out.push_back({std::string("cog_") + "xyz"[a] + "_" + body.name, ParameterKind::kBodyCog, 3 * b + a,
                       body.cog_spec[a], false, "m"});
  }
  if (model.gravity.include_stiffness && !model.gravity.stiffness_scale.fixed)
    out.push_back({"kp_scale", ParameterKind::kGravityScale, 0, model.gravity.stiffness_scale, false, "-"});
  if (model.observation.active) {
    const ParameterSpec* angles[3] = {&model.observation.sensor_angle_x, &model.observation.sensor_angle_y,
                                      &model.observation.sensor_angle_z};
    const char* names[3] = {"sensor_angle_x", "sensor_angle_y", "sensor_angle_z"};
    for (int a = 0; a < 3; ++a)
      if (!(angles[a]->fixed && angles[a]->start == 0.0))
        out.push_back({names[a], ParameterKind::kSensorAngle, a, *angles[a], false, "rad"});
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) {
        const ParameterSpec& spec = model.observation.blow[static_cast<size_t>(b)][static_cast<size_t>(c)];
        if (b != c && !(spec.fixed && spec.start == 0.0))
          out.push_back({BlowParameterName(b, c), ParameterKind::kBlowAngle, 3 * b + c, spec, false, "rad"});
      }
    if (!(model.observation.window_decay.fixed && model.observation.window_decay.start == 0.0))
      out.push_back({"window_decay", ParameterKind::kWindowDecay, 0, model.observation.window_decay, false, "1/s"});
  }
  return out;
}

Eigen::Vector3d TurnedAxis(const CompliantDof& dof, double angle) {
  return (Eigen::AngleAxisd(angle, dof.turn_about) * dof.axis).normalized();
}

std::string BlowParameterName(int nominal, int component) {
  return std::string("blow_") + "xyz"[nominal] + "_" + "xyz"[component];
}

std::string PivotParameterName(const std::string& dof, int axis) {
  return std::string("pivot_") + "xyz"[axis] + "_" + dof;
}

Eigen::VectorXd StartValues(const std::vector<ParameterInfo>& params) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(params.size()));
  for (size_t i = 0; i < params.size(); ++i) v[static_cast<Eigen::Index>(i)] = params[i].spec.start;
  return v;
}

int FindParameter(const std::vector<ParameterInfo>& params, const std::string& name) {
  for (size_t i = 0; i < params.size(); ++i)
    if (params[i].name == name) return static_cast<int>(i);
  return -1;
}

Eigen::VectorXd ValuesByName(const std::vector<ParameterInfo>& from, const Eigen::VectorXd& values,
                             const std::vector<ParameterInfo>& to) {
  Eigen::VectorXd out = StartValues(to);
  for (size_t i = 0; i < to.size(); ++i)
    if (const int j = FindParameter(from, to[i].name); j >= 0) out[static_cast<Eigen::Index>(i)] = values[j];
  return out;
}

ChainModel WithParameterValues(const ChainModel& model, const std::vector<ParameterInfo>& params,
                               const Eigen::VectorXd& values) {
  ChainModel out = model;
  for (size_t i = 0; i < params.size(); ++i) {
    const ParameterInfo& p = params[i];
    ParameterSpec* spec = nullptr;
    switch (p.kind) {
      case ParameterKind::kStiffness: spec = &out.dofs[static_cast<size_t>(p.target)].stiffness; break;
      case ParameterKind::kDamping: spec = &out.dofs[static_cast<size_t>(p.target)].damping; break;
      case ParameterKind::kLossFactor: spec = &out.dofs[static_cast<size_t>(p.target)].loss_factor; break;
      case ParameterKind::kCoupling: spec = &out.couplings[static_cast<size_t>(p.target)].coefficient; break;
      case ParameterKind::kSensorAngle:
        spec = p.target == 0   ? &out.observation.sensor_angle_x
               : p.target == 1 ? &out.observation.sensor_angle_y
                               : &out.observation.sensor_angle_z;
        break;
      case ParameterKind::kWindowDecay: spec = &out.observation.window_decay; break;
      case ParameterKind::kBlowAngle:
        spec = &out.observation.blow[static_cast<size_t>(p.target / 3)][static_cast<size_t>(p.target % 3)];
        break;
      case ParameterKind::kBodyMass: spec = &out.bodies[static_cast<size_t>(p.target)].mass_spec; break;
      case ParameterKind::kBodyCog: spec = &out.bodies[static_cast<size_t>(p.target / 3)].cog_spec[p.target % 3]; break;
      case ParameterKind::kGravityScale: spec = &out.gravity.stiffness_scale; break;
      case ParameterKind::kDofAxisTurn: spec = &out.dofs[static_cast<size_t>(p.target)].axis_turn; break;
      case ParameterKind::kDofPivot:
        spec = &out.dofs[static_cast<size_t>(p.target / 3)].pivot_spec[p.target % 3];
        break;
    }
    const double v = values[static_cast<Eigen::Index>(i)];
    const double before = spec->start;
    spec->start = spec->fixed ? v : std::clamp(v, spec->lower, spec->upper);
    if (p.kind == ParameterKind::kDofAxisTurn) {
      CompliantDof& d = out.dofs[static_cast<size_t>(p.target)];
      d.axis = TurnedAxis(d, spec->start - before);
    }
    if (spec->fixed) spec->lower = spec->upper = v;
    // Keep the body's nominal values in step with its fitted ones.
    if (p.kind == ParameterKind::kBodyMass) {
      RigidBody& b = out.bodies[static_cast<size_t>(p.target)];
      b.inertia *= spec->start / b.mass;
      b.mass = spec->start;
    }
    if (p.kind == ParameterKind::kBodyCog)
      out.bodies[static_cast<size_t>(p.target / 3)].cog[p.target % 3] = spec->start;
    if (p.kind == ParameterKind::kDofPivot)
      out.dofs[static_cast<size_t>(p.target / 3)].pivot[p.target % 3] = spec->start;
  }
  return out;
}

}  // namespace identify
