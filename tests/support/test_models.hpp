// Small helpers shared by the tests: the shipped model, inline model text, a model with its
// start values assembled.
#pragma once

#include <gtest/gtest.h>
#include <cmath>

#include <filesystem>
#include <string>

#include "identify/dynamics/mbk.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify::testing {

// Correct decimal digits of an estimate: -log10 |estimate - truth| / |truth|.
inline double LogRelativeError(double estimate, double truth) {
  return -std::log10(std::abs(estimate - truth) / std::abs(truth));
}

// Appended rather than concatenated with +: GCC 12 at -O2 reports a false -Warray-bounds for
// std::string's operator+ on a literal (its bug 105651).
inline std::string JoinPath(const char* dir, const std::string& relative) {
  std::string path(dir);
  path += '/';
  path += relative;
  return path;
}
inline std::string SourcePath(const std::string& relative) { return JoinPath(IDENTIFY_SOURCE_DIR, relative); }
inline std::string SharedPath(const std::string& relative) { return JoinPath(IDENTIFY_SHARED_DIR, relative); }
inline bool SharedAvailable() { return std::filesystem::exists(IDENTIFY_SHARED_DIR "/reference-machine.md"); }

inline ChainModel DroopRein() { return LoadChainModelOrThrow(SourcePath("models/droop_rein.json")); }

// A shipped kinematic-chain variant, models/variants/NAME.json.
inline ChainModel Variant(const std::string& name) {
  return LoadChainModelOrThrow(SourcePath("models/variants/" + name + ".json"));
}

// A machine of known truth: the shipped model with its parameters moved away from the start
// values (the true machine is not the model's start).
inline ChainModel KnownTruth() {
  ChainModel t = DroopRein();
  const double k[5] = {1.15e11, 3.7e9, 4.0e8, 1.8e9, 1.16e9};
  const double b[5] = {1.5e7, 2.8e6, 1.07e5, 1.67e5, 2.05e5};
  for (int i = 0; i < 5; ++i) {
    t.dofs[static_cast<size_t>(i)].stiffness.start = k[i];
    t.dofs[static_cast<size_t>(i)].damping.start = b[i];
  }
  return t;
}

// Two bodies and no DOF yet: base (200 kg, COG 1 m up) on the ground, head (50 kg, COG 2 m up)
// on base, the machine the stage tests add their own DOFs and points to and work out by hand.
/// The paper's chain on a rocking mount (name "rocking"): the gantry rocks about a horizontal axis
/// through a pivot to fit (a foundation off the root's joint), its heading fitted too (turned
/// 0.2 rad from x about z), with gravity stiffness: M, Kp and the tip map G depend on the pivot
/// and the axis.
inline ChainModel DroopReinRocking() {
  ChainModel rocking = DroopRein();
  CompliantDof f;
  f.name = "rock";
  f.kind = DofKind::kRotation;
  f.axis = Eigen::Vector3d::UnitX();
  f.pivot = Eigen::Vector3d(0.0, 2.5, 0.4);
  f.body = rocking.FindBody("gantry");
  f.stiffness = {4e11, 1e9, 1e13, false};
  f.damping = {8e7, 1e5, 1e10, false};
  f.pivot_spec[1] = {2.5, -6, 6, false};
  f.pivot_spec[2] = {0.4, -3, 3, false};
  f.axis_turn = {0.2, -0.6, 0.6, false};
  f.axis = TurnedAxis(f, 0.2);
  rocking.dofs.insert(rocking.dofs.begin(), f);
  rocking.gravity.include_stiffness = true;
  rocking.name = "rocking";
  return rocking;
}

/// The paper's chain with a compliant slide in the spindle (name "leaning slide") whose direction
/// is fitted: along x turned 0.2 rad about an oblique axis, with gravity stiffness, so that M, Kp
/// and G depend on the turn of a translation.
inline ChainModel DroopReinLeaningSlide() {
  ChainModel m = DroopRein();
  CompliantDof t;
  t.name = "slide";
  t.kind = DofKind::kTranslation;
  t.axis = Eigen::Vector3d::UnitX();
  t.body = m.FindBody("spindle");
  t.stiffness = {3e9, 1e7, 1e12, false};
  t.damping = {1e5, 1e2, 1e8, false};
  t.turn_about = Eigen::Vector3d(0.0, 0.6, 0.8);
  t.axis_turn = {0.2, -0.6, 0.6, false};
  t.axis = TurnedAxis(t, 0.2);
  m.dofs.push_back(t);
  m.name = "leaning slide";
  return m;
}

inline ChainModel BaseAndHead() {
  ChainModel m;
  RigidBody base;
  base.name = "base";
  base.mass = 200;
  base.cog = Eigen::Vector3d(0, 0, 1);
  base.inertia = Eigen::Vector3d(20, 20, 10).asDiagonal();
  m.bodies.push_back(base);
  RigidBody head;
  head.name = "head";
  head.mass = 50;
  head.cog = Eigen::Vector3d(0, 0, 2);
  head.inertia = Eigen::Vector3d(5, 5, 2).asDiagonal();
  head.parent = 0;
  m.bodies.push_back(head);
  return m;
}

inline Mbk StartMbk(const ChainModel& model) {
  const auto params = ListParameters(model);
  return AssembleMbk(model, params, StartValues(params));
}

/// Parses model text, expecting success.
inline ChainModel ParseOk(const std::string& text) {
  Diagnostics d;
  auto m = ParseChainModel(text, "inline.json", &d);
  EXPECT_TRUE(m.has_value()) << d.ToString();
  return m ? *m : ChainModel{};
}

/// Parses model text, expecting failure; returns all messages.
inline std::string ParseError(const std::string& text) {
  Diagnostics d;
  auto m = ParseChainModel(text, "inline.json", &d);
  EXPECT_FALSE(m.has_value());
  return d.ToString();
}

}  // namespace identify::testing
