// identify stability MODEL.json --teeth N --kt KT --kr KR --entry-deg A --exit-deg B --speeds LO:HI
// [--points K] [--frf FRF_FILE] [--method zoa|sd] [-o DIR] [--report PAGE.html]: the stability
// lobes of the model for one milling operation (stability/stability.hpp), with the fit's 95 % band
// and, given the measured FRFs, the measured lobes beside them.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "common/text_numbers.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/model/model_io.hpp"
#include "identify/report/html_report.hpp"
#include "identify/report/stability_report.hpp"
#include "identify/stability/stability.hpp"

namespace identify::cli {
namespace {

namespace fs = std::filesystem;

const char* const kConventions =
    "Conventions: feed along machine x, the cut in the x-y plane; the immersion angle phi of a tooth is measured "
    "from +y, clockwise (entry/exit in degrees: slotting 0:180, down-milling half immersion 90:180, up-milling "
    "half immersion 0:90). Chip h = f_z sin(phi); tangential force F_t = Kt a h, radial F_r = Kr F_t (KT in N/m^2, "
    "KR dimensionless). Tip receptance G_ab = u_a / F_b at the model's point P (the x, y block of its receptance). "
    "Speeds in rpm, depths in mm. zoa: zero-order solution (Altintas & Budak 1995); sd: first-order "
    "semi-discretization (Insperger & Stepan 2004) of the model's state space. The 95 % band (when the model "
    "carries the fit's covariance) is a linearisation: central differences of the critical depth in each machine "
    "parameter, depth +- 1.96 sqrt(J Sigma J^T).";

/// "LO:HI" in rpm with 0 < LO < HI.
std::pair<double, double> ParseSpeeds(const std::string& text) {
  const size_t colon = text.find(':');
  double lo = 0, hi = 0;
  using measurement_detail::NumberStatus;
  auto number = [](std::string_view s, double* v) {
    return measurement_detail::ParseDouble(measurement_detail::Trim(s), v) == NumberStatus::kOk;
  };
  if (colon == std::string::npos || !number(std::string_view(text).substr(0, colon), &lo) ||
      !number(std::string_view(text).substr(colon + 1), &hi) || !(lo > 0) || !(hi > lo) || !std::isfinite(hi))
    throw InputError(
        "", 0, "--speeds",
        fmt::format("\"{}\" is not LO:HI in rpm with 0 < LO < HI (speeds increasing, for example 1000:6000)", text));
  return {lo, hi};
}

std::string Millimetres(double m) { return std::isfinite(m) ? fmt::format("{:.4g} mm", 1e3 * m) : "none"; }

class StabilityCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    app.footer(kConventions);
    AddModelArgument(app, &model_path_, "Model file (identify-model/1 JSON; a fitted_model.json carries the band)");
    app.add_option("--teeth", cut_.teeth, "Teeth of the cutter N (>= 1)")->required();
    app.add_option("--kt", cut_.kt, "Tangential cutting-force coefficient Kt [N/m^2] (> 0)")->required();
    app.add_option("--kr", cut_.kr, "Radial to tangential force ratio Kr [-] (>= 0)")->required();
    app.add_option("--entry-deg", cut_.entry_deg, "Entry angle [deg from +y, clockwise], 0 <= entry < exit")
        ->required();
    app.add_option("--exit-deg", cut_.exit_deg, "Exit angle [deg from +y, clockwise], exit <= 180")->required();
    app.add_option("--speeds", speeds_, "Spindle speeds LO:HI [rpm], 0 < LO < HI")->required();
    app.add_option("--points", points_, "Speeds in LO:HI (>= 2)")->capture_default_str();
    app.add_option("--frf", frf_path_,
                   "Measured FRFs (Hxx, Hxy, Hyx, Hyy at the tip): their zero-order lobes beside the model's");
    app.add_option("--method", method_, "zoa (zero-order, frequency domain) or sd (semi-discretization, time domain)")
        ->check(CLI::IsMember({"zoa", "sd"}))
        ->capture_default_str();
    app.add_option("--intervals", options_.sd.intervals, "sd: intervals per tooth period (>= 2)")
        ->capture_default_str();
    app.add_option("--max-chatter-hz", options_.f_max_hz,
                   "Highest chatter frequency considered [Hz] (0: twice the highest mode)")
        ->capture_default_str();
    app.add_flag("--no-band", no_band_, "Skip the 95 % band (faster)");
    app.add_option("-o,--out", out_dir_, "Output folder: lobes.csv and report.html");
    app.add_option("--report", report_path_, "HTML report path (default OUT_DIR/report.html with -o)");
  }

  int Run(CliIo& io) override {
    if (std::string e = cut_.Validate(); !e.empty()) throw InputError("", 0, e.substr(0, e.find(' ')), e);
    const auto [lo, hi] = ParseSpeeds(speeds_);
    if (points_ < 2) throw InputError("", 0, "--points", fmt::format("--points = {} violates points >= 2", points_));
    if (options_.sd.intervals < 2)
      throw InputError("", 0, "--intervals",
                       fmt::format("--intervals = {} violates intervals >= 2", options_.sd.intervals));
    if (!(options_.f_max_hz >= 0)) throw InputError("", 0, "--max-chatter-hz", "--max-chatter-hz must be >= 0");
    std::vector<fs::path> inputs = {model_path_};
    if (!frf_path_.empty()) inputs.push_back(frf_path_);
    const fs::path csv_path = out_dir_.empty() ? fs::path() : fs::path(out_dir_) / "lobes.csv";
    const fs::path report_path = !report_path_.empty() ? fs::path(report_path_)
                                 : out_dir_.empty()    ? fs::path()
                                                       : fs::path(out_dir_) / "report.html";
    if (!csv_path.empty()) RefuseOverwritingInputs(csv_path, inputs, "-o");
    if (!report_path.empty()) {
      RefuseOverwritingInputs(report_path, inputs, report_path_.empty() ? "-o" : "--report");
      RequireHtmlReport();
    }

    Diagnostics diagnostics;
    FitRecord record;
    const ChainModel model = LoadModel(model_path_, &diagnostics, &record);
    std::vector<std::string> warnings = WarningTexts(diagnostics);
    std::optional<FrfData> data;
    if (!frf_path_.empty()) {
      Diagnostics d;
      data = ValueOrThrow(ReadFrfFile(frf_path_, &d), d);
      for (auto& w : WarningTexts(d)) warnings.push_back(std::move(w));
    }
    if (!io.json)
      for (const auto& w : warnings) io.err << w << "\n";

    options_.cut = cut_;
    options_.rpm = SpeedGrid(lo, hi, points_);
    options_.method = method_ == "sd" ? StabilityMethod::kSemiDiscretization : StabilityMethod::kZeroOrder;
    options_.band = !no_band_;
    const auto started = std::chrono::steady_clock::now();
    const StabilityResult result = ModelStability(model, options_, record.covariance);
    std::optional<StabilityResult> measured;
    if (data) measured = MeasuredStability(MeasuredTipReceptance(*data), options_);

    StabilityRun run;
    run.model_path = model_path_, run.frf_path = frf_path_, run.model = &model, run.options = &options_;
    run.command = CommandLine();
    run.result = &result;
    run.measured = measured ? &*measured : nullptr;
    if (measured) run.disagreements = LobeDisagreements(result, *measured);

    std::vector<std::string> written;
    AtomicWriteBatch outputs;
    if (!csv_path.empty()) outputs.Add(csv_path, StabilityCsv(run)), written.push_back(csv_path.string());
    if (!report_path.empty())
      outputs.Add(report_path, RenderHtmlReport(StabilityReportDocument(run))), written.push_back(report_path.string());
    outputs.Commit();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (io.json) {
      nlohmann::json j = StabilityJson(run);
      j["elapsed_s"] = seconds;
      j["warnings"] = warnings;
      j["written"] = written;
      io.PrintJson(j);
    } else {
      PrintText(io, run, written, seconds);
    }
    return kExitSuccess;
  }

 private:
  std::string CommandLine() const {
    std::string c = fmt::format(
        "identify stability {} --teeth {} --kt {} --kr {} --entry-deg {} --exit-deg {} --speeds {} "
        "--points {} --method {}",
        model_path_, cut_.teeth, cut_.kt, cut_.kr, cut_.entry_deg, cut_.exit_deg, speeds_, points_, method_);
    if (!frf_path_.empty()) c += " --frf " + frf_path_;
    return c;
  }

  void PrintText(CliIo& io, const StabilityRun& run, const std::vector<std::string>& written, double seconds) const {
    const StabilityResult& r = *run.result;
    io.out << fmt::format(
        "identify stability: {} ({}), {} teeth, Kt {:.4g} N/m^2, Kr {:.4g}, immersion {:.4g}..{:.4g} deg, "
        "{} speeds {:.6g}..{:.6g} rpm, method {}\n",
        run.model->name, model_path_, cut_.teeth, cut_.kt, cut_.kr, cut_.entry_deg, cut_.exit_deg, r.boundary.size(),
        r.boundary.rpm.front(), r.boundary.rpm.back(), ToString(r.method));
    io.out << fmt::format("lowest critical depth: {} (chatter at {:.4g} Hz)\n", Millimetres(r.min_depth_m),
                          r.min_depth_chatter_hz);
    io.out << "band: " << r.band_method << "\n";
    io.out << "stable pockets (deepest first):\n";
    for (int i : r.pockets) {
      const size_t k = static_cast<size_t>(i);
      std::string band;
      if (!r.depth_lo_m.empty() && std::isfinite(r.depth_lo_m[k]))
        band = fmt::format("  [{:.4g}, {:.4g}] mm", 1e3 * r.depth_lo_m[k], 1e3 * r.depth_hi_m[k]);
      std::string meas;
      if (run.measured) meas = "  measured " + Millimetres(run.measured->boundary.depth_m[k]);
      io.out << fmt::format("  {:8.0f} rpm  {}{}{}\n", r.boundary.rpm[k], Millimetres(r.boundary.depth_m[k]), band,
                            meas);
    }
    if (run.measured) {
      io.out << fmt::format("measured FRFs ({}): lowest critical depth {} (chatter at {:.4g} Hz)\n", frf_path_,
                            Millimetres(run.measured->min_depth_m), run.measured->min_depth_chatter_hz);
      io.out << fmt::format("speed ranges where the measured lobes leave the model's band: {}\n",
                            run.disagreements.size());
      for (const auto& g : run.disagreements)
        io.out << fmt::format("  {:.6g}..{:.6g} rpm (largest difference measured - model {:+.4g} mm)\n", g.lo_rpm,
                              g.hi_rpm, 1e3 * g.largest_difference_m);
    }
    io.out << fmt::format("({:.2f} s)\n", seconds);
    if (!written.empty()) {
      io.out << "wrote:";
      for (const auto& w : written) io.out << " " << w;
      io.out << "\n";
    }
  }

  std::string model_path_, frf_path_, speeds_, method_ = "zoa", out_dir_, report_path_;
  int points_ = 400;
  bool no_band_ = false;
  MillingConditions cut_;
  StabilityOptions options_;
};

}  // namespace

std::unique_ptr<Command> MakeStabilityCommand() { return std::make_unique<StabilityCommand>(); }

}  // namespace identify::cli
