// The score of a diagnosis JSON against a trial's truth (trial.hpp). Both layouts of the
// diagnosis are read: today's (`effects` the ranked candidates, `best_two` the best pair) and the
// one being added (`effects` the effects added in order, the ranking in `candidates`,
// `disturbances`, `equivalent` names on an effect); a missing field is absent.
#include <cmath>
#include <set>

#include "blind/trial.hpp"

namespace identify::blind {
namespace {

using nlohmann::json;

/// Tolerance of a forced line's frequency [Hz].
constexpr double kLineToleranceHz = 1.0;

/// An effect's kind and the kinds it is named equivalent to (the same model under another name,
/// "kind (location)" or "kind"). The candidates the data cannot tell from it (`indistinguishable`)
/// are other physics, and do not count.
std::set<std::string> Names(const json& e) {
  std::set<std::string> out;
  if (!e.is_object()) return out;
  if (e.contains("effect") && e["effect"].is_string()) out.insert(e["effect"].get<std::string>());
  if (e.contains("equivalent") && e["equivalent"].is_array())
    for (const auto& n : e["equivalent"])
      if (n.is_string()) out.insert(n.get<std::string>().substr(0, n.get<std::string>().find(" (")));
  return out;
}

bool Significant(const json& e) { return e.is_object() && e.value("significant", false); }

/// The effects the diagnosis adds: the new layout's `effects` with significant true; in today's
/// layout its best candidate and, when it has one, the best pair's second effect.
std::vector<json> AddedEffects(const json& d) {
  std::vector<json> out;
  const json effects = d.value("effects", json::array());
  if (!effects.is_array()) return out;
  if (d.contains("candidates")) {
    for (const auto& e : effects)
      if (Significant(e)) out.push_back(e);
  } else {
    if (!effects.empty() && Significant(effects[0])) out.push_back(effects[0]);
    if (d.contains("best_two") && Significant(d["best_two"])) out.push_back(d["best_two"]);
  }
  return out;
}

/// Both kinds named, each by an effect of its own (one effect's equivalent names do not stand for
/// a second effect).
bool BothNamed(const std::vector<json>& effects, const std::string& a, const std::string& b) {
  for (size_t i = 0; i < effects.size(); ++i)
    for (size_t j = 0; j < effects.size(); ++j)
      if (i != j && Names(effects[i]).count(a) && Names(effects[j]).count(b)) return true;
  return false;
}

bool DisturbanceFound(const json& d, const json& truth) {
  const std::string kind = truth.value("kind", "");
  for (const auto& z : d.value("disturbances", json::array())) {
    if (!z.is_object() || z.value("kind", "") != kind) continue;
    if (kind != "forced_line") return true;
    if (z.contains("f_hz") && z["f_hz"].is_number() &&
        std::abs(z["f_hz"].get<double>() - truth.value("f_hz", 0.0)) <= kLineToleranceHz)
      return true;
  }
  return false;
}

/// An amplitude-dependent joint: a mode named `amplitude_dependence` within kLineToleranceHz of a
/// line where the joint's noise-free test has at least a quarter of its largest incoherent share
/// in a driving point (truth `lines`: the blows' spread of the modes it moves, there alone).
bool AmplitudeDependenceFound(const json& d, const json& truth) {
  for (const auto& z : d.value("disturbances", json::array())) {
    if (!z.is_object() || z.value("kind", "") != "amplitude_dependence" || !z.contains("f_hz") ||
        !z["f_hz"].is_number())
      continue;
    for (const auto& l : truth.value("lines", json::array()))
      if (std::abs(z["f_hz"].get<double>() - l.value("f_hz", 0.0)) <= kLineToleranceHz) return true;
  }
  return false;
}

/// What the diagnosis names, for the confusion table: its first effect's kind, its first
/// disturbance's kind, or its verdict.
std::string AnsweredKind(const json& d, const std::string& verdict) {
  const json effects = d.value("effects", json::array());
  if (verdict == "effect" && effects.is_array() && !effects.empty() && effects[0].is_object())
    return effects[0].value("effect", "effect");
  const json z = d.value("disturbances", json::array());
  if (verdict == "disturbance" && z.is_array() && !z.empty() && z[0].is_object())
    return z[0].value("kind", "disturbance");
  return verdict;
}

}  // namespace

void ScoreTrial(const json& d, TrialResult* t) {
  t->verdict = d.contains("verdict") && d["verdict"].is_string() ? d["verdict"].get<std::string>() : "error";
  t->answered = AnsweredKind(d, t->verdict);
  const std::vector<json> added = AddedEffects(d);
  json kinds = json::array();
  for (const auto& e : added) kinds.push_back(e.value("effect", "?"));
  const json effects = d.value("effects", json::array());
  t->answer = {{"verdict", t->verdict},
               {"answered", t->answered},
               {"added", kinds},
               {"top", effects.is_array() && !effects.empty() ? effects[0].value("effect", "") : ""},
               {"disturbances", d.value("disturbances", json::array())},
               {"sentence", d.value("sentence", "")}};
  const std::string& cls = t->cls;
  if (cls == "none") {
    t->correct = t->verdict == "none";
  } else if (cls == "pair") {
    const json& k = t->truth.at("kinds");
    t->correct = t->verdict == "effect" && BothNamed(added, k[0], k[1]);
  } else if (cls == "amplitude_dependent_joint") {
    t->correct = t->verdict == "disturbance" && AmplitudeDependenceFound(d, t->truth);
  } else if (cls == "forced_line" || cls == "double_hit" || cls == "clipping") {
    t->correct = t->verdict == "disturbance" && DisturbanceFound(d, t->truth);
  } else {
    t->correct = t->verdict == "effect" && effects.is_array() && !effects.empty() && Names(effects[0]).count(cls);
  }
}

}  // namespace identify::blind
