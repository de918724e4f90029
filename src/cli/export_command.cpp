// identify export MODEL.json --format F -o PATH: the model in a format other tools read
// (export/*.hpp): statespace (.json, or .mat for MATLAB / Octave / scipy), modal (.csv or .json),
// uff (one universal file: 151, 164, 15, 82, 55 and 58), mbdyn (an MBDyn input file).
#include <fmt/format.h>

#include "cli/command.hpp"
#include "cli/command_inputs.hpp"
#include "cli/options.hpp"
#include "identify/cli/cli.hpp"
#include "identify/common/atomic_file.hpp"
#include "identify/export/mbdyn_export.hpp"
#include "identify/export/modal_export.hpp"
#include "identify/export/state_space_export.hpp"
#include "identify/export/uff_export.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify::cli {
namespace {

class ExportCommand : public Command {
 public:
  void AddOptions(CLI::App& app) override {
    AddModelArgument(app, &model_path_, "Model file (identify-model/1 JSON), fitted or not");
    app.add_option("--format", format_, "statespace | modal | uff | mbdyn")
        ->required()
        ->check(CLI::IsMember({"statespace", "modal", "uff", "mbdyn"}));
    app.add_option("-o,--output", output_,
                   "Output file (statespace: .json or .mat; modal: .csv or .json; uff: .uff/.unv; mbdyn: .mbd)")
        ->required();
    app.add_option("--lines", lines_, "uff: FRF lines")->capture_default_str();
    app.add_option("--df", df_, "uff: line spacing [Hz]")->capture_default_str();
    app.add_option("--hysteresis-band", band_, "Band of the hysteretic joints' flat loss factor LO,HI [Hz]")
        ->delimiter(',')
        ->expected(2);
    app.add_option("--hysteresis-reference", hysteresis_.reference_hz,
                   "Frequency where a hysteretic joint's storage stiffness is k [Hz] (0: the mode straining it most)");
    app.add_flag("--mbdyn-eigenanalysis", mbdyn_.eigenanalysis,
                 "mbdyn: run MBDyn's eigenanalysis at t = 0 (modes in the .m output; written commented otherwise)");
  }

  int Run(CliIo& io) override {
    RefuseOverwritingInputs(output_, {model_path_}, "--output");
    Diagnostics diagnostics;
    const ChainModel model = LoadModel(model_path_, &diagnostics);
    PrintFindings(io, diagnostics);
    if (band_.size() == 2) hysteresis_.band_lo_hz = band_[0], hysteresis_.band_hi_hz = band_[1];
    if (std::string e = hysteresis_.Validate(); !e.empty()) throw InputError("", 0, "--hysteresis-*", e);
    if (lines_ < 1 || !(df_ > 0)) throw InputError("", 0, "--lines", "expected --lines >= 1 and --df > 0");
    const Mbk mbk = CheckedStartMbk(model, model_path_);
    nlohmann::json summary{{"model", model_path_}, {"format", format_}, {"output", output_}};
    std::string what;

    if (format_ == "statespace") {
      const StateSpaceModel ss = RealiseStateSpace(model, mbk, hysteresis_);
      if (EndsWith(output_, ".mat")) {
        WriteStateSpaceMat(output_, model, ss);
        what = "MATLAB v5 .mat";
      } else {
        WriteFileAtomically(output_, StateSpaceToJson(model, ss).dump(1) + "\n");
        what = "JSON";
      }
      summary["states"] = ss.num_states();
      summary["exact"] = ss.exact();
      what = fmt::format("state space ({} states, 3 inputs, 9 outputs{}) as {}", ss.num_states(),
                         ss.exact() ? "" : ", hysteretic joints as Maxwell ladders", what);
    } else if (format_ == "modal") {
      const ModalSolution sol = ComputePoles(mbk);
      if (!sol.ok()) throw NumericalError("no modal expansion for this model: " + std::string(ToString(sol.status)));
      const auto poles = ExportedPoles(sol);
      if (EndsWith(output_, ".json"))
        WriteFileAtomically(output_, ModalToJson(model, poles).dump(1) + "\n");
      else
        WriteFileAtomically(output_, FormatModalCsv(model, poles));
      summary["poles"] = poles.size();
      what =
          fmt::format("{} poles with residue matrices at {}", poles.size(), model.point(model.measurement_point).name);
    } else if (format_ == "uff") {
      const ModalSolution sol = ComputePoles(mbk);
      if (!sol.ok()) throw NumericalError("no modal solution for this model: " + std::string(ToString(sol.status)));
      const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(lines_, df_, df_ * lines_);
      WriteFileAtomically(output_, FormatModelUff(model, mbk, sol, f));
      summary["nodes"] = model.points.size();
      summary["modes"] = ModeShapesAtPoints(model, sol).s.size();
      what = fmt::format("universal file: {} nodes, {} mode shapes, 9 FRFs on {} lines", model.points.size(),
                         summary["modes"].get<int>(), lines_);
    } else {
      const StateSpaceModel ss = RealiseStateSpace(model, mbk, hysteresis_);
      Diagnostics d;
      const auto text = FormatMbdyn(model, mbk, ss, &d, mbdyn_);
      if (!text) throw InputError(d);
      WriteFileAtomically(output_, *text);
      summary["bodies"] = model.num_bodies();
      what = fmt::format("MBDyn input file: {} bodies, {} compliant DOFs", model.num_bodies(), model.num_dofs());
    }
    summary["warnings"] = WarningTexts(diagnostics);
    if (io.json)
      io.PrintJson(summary);
    else
      io.out << output_ << ": " << what << " of " << model.name << "\n";
    return kExitSuccess;
  }

 private:
  std::string model_path_, format_, output_;
  int lines_ = 800;
  double df_ = 0.625;
  std::vector<double> band_;
  HysteresisOptions hysteresis_;
  MbdynOptions mbdyn_;
};

}  // namespace

std::unique_ptr<Command> MakeExportCommand() { return std::make_unique<ExportCommand>(); }

}  // namespace identify::cli
