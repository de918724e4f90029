// The withheld effects of the independent blind test, as plain edits of an identify-model/1 JSON
// file (models/README.md): the base machine's joints perturbed, then one effect (or two) added:
// a new compliant joint, a point mass, a tool mode, foundation mounts, a rotated accelerometer,
// a hysteretic joint, a joint coupling. Each class draws its own placement and size; nothing is
// taken from the diagnosis (src/diagnose), which this test treats as a black box.
#pragma once

#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

namespace identify::blind {

/// The classes a trial withholds, in the order the trials cycle through them.
const std::vector<std::string>& AllClasses();
/// The classes that edit the model (the ones a pair draws from).
const std::vector<std::string>& StructuralClasses();
/// True for the disturbances outside any model (forced_line, double_hit, clipping,
/// amplitude_dependent_joint: no linear model holds it).
bool IsDisturbance(const std::string& cls);

/// An amplitude-dependent joint: one of the model's joints, its exponent log-uniform over two
/// decades (0.03 to 3: k s^-a and b s^a for a blow of s times the nominal force); sets the simulate
/// options in *sim and returns the truth (kind, dof, exponent).
nlohmann::json AmplitudeDependentJoint(const nlohmann::json& model, std::mt19937_64* rng,
                                       std::vector<std::string>* sim);

/// Every joint stiffness and damping start value times 10^U(-0.3, 0.3), each its own draw.
void PerturbBase(nlohmann::json* model, std::mt19937_64* rng);

/// Adds the structural effect `cls` to the model; returns what was added (kind, where, size).
/// Throws std::invalid_argument for a class that is not structural.
nlohmann::json AddStructuralEffect(const std::string& cls, nlohmann::json* model, std::mt19937_64* rng);

/// The simulate options of a non-structural class (window_bias and the disturbances), with what
/// they are in *truth; empty for the structural classes and none.
std::vector<std::string> SimulateOptions(const std::string& cls, std::mt19937_64* rng, nlohmann::json* truth);

}  // namespace identify::blind
