// One trial of the independent blind test: the perturbed machine with a withheld effect, its
// virtual hammer test, the effect's size, the diagnosis (run as a separate program, a black box)
// and its score. The answer stays in the trial's truth (answers.json), never in the FRF file.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace identify::blind {

struct BlindOptions {
  std::string set = "dev";
  int trials = 28;
  int jobs = 2;
  std::string identify = "build/release/bin/identify";
  std::string model = "models/droop_rein.json";
  std::string keep;
  std::string out = "identify_blind_out";
  std::vector<std::string> classes;  ///< cycled through by the trials (default: AllClasses())
  int diagnose_starts = 0;           ///< 0: the diagnosis's default
  bool json = false;
};

struct TrialResult {
  int index = 0;
  std::string cls;
  std::uint64_t sim_seed = 0;
  nlohmann::json truth;
  double effect_size = 0;  ///< relative RMS change of the noise-free receptance the effect causes
  /// The part of it the model without the effect cannot take up: the relative RMS misfit of the
  /// model (refitted by `identify`, nominal blows) to a near noise-free test of the machine with
  /// the effect. An effect the joints' k and b absorb changes the receptance but is not there to
  /// find. Negative when not measured (no-effect and disturbance trials).
  double identifiable_size = -1;
  std::vector<double> part_sizes;  ///< pairs: the identifiable size of each part alone
  std::string verdict = "error";
  std::string answered = "error";  ///< the kind the diagnosis names (or its verdict)
  nlohmann::json answer;           ///< the diagnosis's verdict, effects and disturbances
  bool correct = false;
  double seconds = 0;  ///< wall time of the diagnosis
  std::string error;
};

/// The seed base of a seed set ("dev" or "eval"); throws std::invalid_argument otherwise.
std::uint64_t SeedBase(const std::string& set);

/// Runs trial `index` in folder `dir` (created); `header` is the neutral frf-csv header that
/// replaces the simulated one.
TrialResult RunTrial(const BlindOptions& o, int index, const std::string& dir, const std::string& header);

/// Scores a diagnosis JSON against the truth of a trial (class `cls`), filling verdict, answered,
/// answer and correct.
void ScoreTrial(const nlohmann::json& diagnosis, TrialResult* t);

/// The '#' header lines of a frf-csv file; the data part (from the column row on) into *rest.
std::string SplitHeader(const std::string& csv, std::string* rest);

/// Relative RMS difference of the receptances of two frf-csv texts of the same lines and channels:
/// sqrt(sum |Hb - Ha|^2 / sum |Ha|^2) over every channel and line.
double RelativeRmsChange(const std::string& a_csv, const std::string& b_csv);

/// Relative RMS misfit of a fit (an `identify` frf_fit.csv: <name>_fit_re/_im) to the receptances
/// of an frf-csv text, over the fit's lines and channels: sqrt(sum |Hfit - H|^2 / sum |H|^2).
double RelativeRmsMisfit(const std::string& truth_csv, const std::string& fit_csv);

/// Runs a command; its exit status (-1 when it could not run).
int RunCommand(const std::vector<std::string>& args, const std::string& stdout_path, const std::string& stderr_path);

}  // namespace identify::blind
