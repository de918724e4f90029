// identify simulate MODEL.json -o frf.csv [options]: the virtual hammer test of the model
// (simulate/hammer_test.hpp), written as frf-csv/1 (or UFF 58 for a .uff/.unv output);
// identify simulate MODEL.json --force force.csv -o response.csv: the response at the
// measurement point to a force history (simulate/force_history.hpp), by exact discretisation.
#include <fmt/format.h>

#include <chrono>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/measurement/frf_csv.hpp"
#include "identify/measurement/uff58.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"
#include "identify/simulate/force_history.hpp"
#include "identify/simulate/hammer_test.hpp"
#include "identify/simulate/time_response.hpp"

namespace identify::cli {
namespace {

/// --exp-tau agrees with the model's window decay when tau * decay is 1 within this.
constexpr double kSameWindow = 1e-9;

class SimulateCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    AddModelArgument(app, &model_path_);
    app.add_option("-o,--output", output_,
                   "Output: frf-csv/1 (.uff or .unv: universal file 58), or with --force "
                   "the response history CSV")
        ->required();
    app.add_option("--force", force_path_, "Force history CSV (time_s,F_x,F_y,F_z): simulate the response to it");
    app.add_option("--impacts", impacts_, "Impact directions, comma separated (x,y,z)")->delimiter(',');
    app.add_option("--averages", options_.averages, "Impacts per direction")->capture_default_str();
    app.add_option("--seed", options_.seed, "Random seed (same seed, same data)")->capture_default_str();
    app.add_option("--noise", noise_scale_, "Scale of the default sensor noise (1: as the shipped data, 0: noise-free)")
        ->capture_default_str();
    app.add_option("--accel-noise", accel_noise_, "Acceleration noise per sample [m/s^2 RMS] (default 0.022)");
    app.add_option("--force-noise", force_noise_, "Force noise per sample [N RMS] (default 1)");
    app.add_option("--blow-deviation", options_.blow_deviation_deg, "RMS deviation of the blow [deg]")
        ->capture_default_str();
    app.add_option("--peak-force", options_.peak_force_n, "Nominal peak force [N]")->capture_default_str();
    app.add_option("--pulse", options_.pulse_duration_s, "Nominal half-sine duration [s]")->capture_default_str();
    app.add_option("--force-window", force_window_,
                   "Force window: flat from PRE_S before to POST_S after the trigger [s] (default 0.01,0.0324)")
        ->delimiter(',')
        ->expected(2);
    exp_tau_option_ =
        app.add_option("--exp-tau", options_.exp_window_tau_s, "Exponential window time constant [s] (0: none)")
            ->capture_default_str();
    app.add_flag("--no-exp-correction", no_correction_, "Leave the exponential window's damping in the data");
    app.add_option("--sample-rate", options_.sample_rate_hz, "Analyser sample rate [Hz]")->capture_default_str();
    app.add_option("--block-size", options_.block_size, "Samples per record")->capture_default_str();
    app.add_option("--lines", options_.lines, "Lines kept")->capture_default_str();
    app.add_option("--hysteresis-band", band_, "Band of the hysteretic joints' flat loss factor LO,HI [Hz]")
        ->delimiter(',')
        ->expected(2);
    app.add_option("--hysteresis-reference", options_.hysteresis.reference_hz,
                   "Frequency where a hysteretic joint's storage stiffness is k [Hz] (0: the mode straining it most)");
    TestDisturbance& z = options_.disturbance;
    app.add_option("--forced-line", forced_, "Forced vibration uncorrelated with the hammer: F_HZ,AX,AY,AZ [Hz, m/s^2]")
        ->delimiter(',')
        ->expected(4);
    app.add_option("--forced-harmonic", z.harmonic_ratio, "Its harmonic at 2 F_HZ, relative to F_HZ");
    app.add_option("--double-hit", double_hit_, "A second blow in one impact: AVERAGE,DELAY_S,RATIO (AVERAGE from 0)")
        ->delimiter(',')
        ->expected(3);
    app.add_option("--clip", clip_, "An overloaded response channel: AXIS,LEVEL (x|y|z, of its peak, 0..1)")
        ->delimiter(',')
        ->expected(2);
    app.add_option("--amplitude-dependent", amplitude_,
                   "A joint softer and more damped the harder the blow: DOF,EXPONENT (k s^-EXPONENT, b s^EXPONENT "
                   "for a blow of s times the nominal peak force)")
        ->delimiter(',')
        ->expected(2);
  }

  int Run(CliIo& io) override {
    const auto started = std::chrono::steady_clock::now();
    std::vector<std::filesystem::path> inputs = {model_path_};
    if (!force_path_.empty()) inputs.push_back(force_path_);
    RefuseOverwritingInputs(output_, inputs, "--output");
    Diagnostics diagnostics;
    const ChainModel model = LoadModel(model_path_, &diagnostics);
    PrintFindings(io, diagnostics);
    if (band_.size() == 2) options_.hysteresis.band_lo_hz = band_[0], options_.hysteresis.band_hi_hz = band_[1];
    if (std::string e = options_.hysteresis.Validate(); !e.empty()) throw InputError("", 0, "--hysteresis-*", e);
    ReadDisturbance(model);
    if (force_window_.size() == 2)
      options_.force_window_pre_s = force_window_[0], options_.force_window_post_s = force_window_[1];
    const Mbk mbk = CheckedStartMbk(model, model_path_);
    nlohmann::json summary{{"model", model_path_}, {"output", output_}};
    const bool force_history = !force_path_.empty();
    if (force_history) {
      RespondToForce(model, mbk, &summary);
    } else {
      CheckHammerTestOptions(mbk);
      HammerTest(model, mbk, &summary);
    }
    summary["elapsed_ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    summary["warnings"] = WarningTexts(diagnostics);
    if (io.json) {
      io.PrintJson(summary);
    } else if (!force_history) {
      const std::string window = summary["exp_window_correction"].get<std::string>();
      io.out << fmt::format("{}: virtual hammer test of {} ({} impacts x {} directions, seed {}), {} lines, {}\n",
                            output_, model.name, options_.averages, options_.impacts.size(), options_.seed,
                            summary["lines"].get<int>(),
                            window.rfind("applied", 0) == 0 ? "exponential window corrected"
                            : window.rfind("none", 0) == 0  ? "exponential window left in the data"
                                                            : "no exponential window");
    } else {
      io.out << fmt::format("{}: response of {} to {} force samples (dt {} s)\n", output_, model.name,
                            summary["samples"].get<int>(), summary["dt_s"].get<double>());
    }
    return kExitSuccess;
  }

 private:
  // --forced-line, --double-hit, --clip and --amplitude-dependent into options_.disturbance;
  // InputError where malformed.
  void ReadDisturbance(const ChainModel& model) {
    TestDisturbance& z = options_.disturbance;
    if (forced_.size() == 4) {
      z.forced_hz = forced_[0];
      z.forced_amplitude = {forced_[1], forced_[2], forced_[3]};
    }
    if (double_hit_.size() == 3) {
      z.double_hit_average = static_cast<int>(double_hit_[0]);
      if (z.double_hit_average != double_hit_[0])
        throw InputError("", 0, "--double-hit", fmt::format("average {}: expected a whole number", double_hit_[0]));
      z.double_hit_delay_s = double_hit_[1];
      z.double_hit_ratio = double_hit_[2];
    }
    if (clip_.size() == 2) {
      const std::string axis = clip_[0];
      if (axis != "x" && axis != "y" && axis != "z")
        throw InputError("", 0, "--clip", fmt::format("axis '{}': expected x, y or z", axis));
      z.clip_channel = axis[0] - 'x';
      char* end = nullptr;
      z.clip_level = std::strtod(clip_[1].c_str(), &end);
      if (end == clip_[1].c_str() || *end != '\0')
        throw InputError("", 0, "--clip", fmt::format("level '{}': expected a number", clip_[1]));
    }
    if (amplitude_.size() == 2) {
      z.amplitude_dof = model.FindDof(amplitude_[0]);
      if (z.amplitude_dof < 0)
        throw InputError(model_path_, 0, "--amplitude-dependent",
                         fmt::format("DOF '{}': expected the name of one of the model's DOFs", amplitude_[0]));
      char* end = nullptr;
      z.amplitude_exponent = std::strtod(amplitude_[1].c_str(), &end);
      if (end == amplitude_[1].c_str() || *end != '\0')
        throw InputError("", 0, "--amplitude-dependent",
                         fmt::format("exponent '{}': expected a number", amplitude_[1]));
    }
  }

  // The response at the measurement point to the force history, written as CSV.
  void RespondToForce(const ChainModel& model, const Mbk& mbk, nlohmann::json* summary) const {
    Diagnostics d;
    const ForceHistory force = ValueOrThrow(ParseForceHistory(ReadFileToString(force_path_), force_path_, &d), d);
    const StateSpaceModel ss = RealiseStateSpace(model, mbk, options_.hysteresis);
    const Eigen::MatrixXd y = SimulateForceHistory(ss, force.force, force.dt);
    WriteFileAtomically(output_, FormatResponseHistory(model, ss, force, y));
    (*summary)["mode"] = "force history";
    (*summary)["samples"] = y.rows();
    (*summary)["dt_s"] = force.dt;
    (*summary)["states"] = ss.num_states();
    (*summary)["peak_displacement_m"] = y.leftCols(3).cwiseAbs().maxCoeff();
  }

  // The hammer test's options from the command line; InputError where they are invalid or
  // contradict the model.
  void CheckHammerTestOptions(const Mbk& mbk) {
    if (!impacts_.empty()) {
      options_.impacts.clear();
      for (const auto& s : impacts_) {
        if (s.size() != 1) throw InputError("", 0, "--impacts", "expected directions x, y or z, found \"" + s + "\"");
        options_.impacts.push_back(s[0]);
      }
    }
    const HammerTestOptions defaults;
    options_.accel_noise = accel_noise_.value_or(defaults.accel_noise * noise_scale_);
    options_.force_noise_n = force_noise_.value_or(defaults.force_noise_n * noise_scale_);
    if (!(noise_scale_ >= 0))
      throw InputError("", 0, "--noise", fmt::format("--noise = {} violates >= 0", noise_scale_));
    options_.exp_window_correction = !no_correction_;
    if (std::string e = options_.Validate(); !e.empty()) throw InputError("", 0, "options", e);
    if (mbk.window_decay > 0 && exp_tau_option_->count() > 0 &&
        std::abs(options_.exp_window_tau_s * mbk.window_decay - 1.0) > kSameWindow)
      throw InputError(model_path_, 0, "observation.window_decay",
                       fmt::format("the model's window decay {} 1/s already sets the exponential window (tau = {} "
                                   "s, not corrected); --exp-tau {} contradicts it",
                                   mbk.window_decay, 1.0 / mbk.window_decay, options_.exp_window_tau_s));
  }

  // The virtual hammer test, written as frf-csv/1 (UFF 58 for .uff and .unv).
  void HammerTest(const ChainModel& model, const Mbk& mbk, nlohmann::json* summary) const {
    const FrfData data = SimulateHammerTest(model, mbk, options_);
    if (EndsWith(output_, ".uff") || EndsWith(output_, ".unv"))
      WriteUff58(output_, data, Uff58Encoding::kAscii);
    else
      WriteFrfCsv(output_, data);
    (*summary)["mode"] = "hammer test";
    (*summary)["lines"] = data.num_lines();
    (*summary)["channels"] = nlohmann::json::array();
    for (const auto& ch : data.channels) (*summary)["channels"].push_back(ch.name);
    (*summary)["seed"] = options_.seed;
    (*summary)["averages"] = options_.averages;
    (*summary)["accel_noise_m_s2"] = options_.accel_noise;
    (*summary)["force_noise_n"] = options_.force_noise_n;
    (*summary)["exp_window_correction"] = data.HeaderValue("exp_window_correction", "no exponential window");
  }

  std::string model_path_, output_, force_path_;
  std::vector<std::string> impacts_;
  std::vector<double> band_, forced_, double_hit_, force_window_;
  std::vector<std::string> clip_, amplitude_;
  double noise_scale_ = 1.0;
  std::optional<double> accel_noise_, force_noise_;
  bool no_correction_ = false;
  CLI::Option* exp_tau_option_ = nullptr;
  HammerTestOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeSimulateCommand() { return std::make_unique<SimulateCommand>(); }

}  // namespace identify::cli
