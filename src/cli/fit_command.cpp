// identify MODEL.json FRF_FILE: the main job. (Placeholder until the fit stage lands.)
#include "cli/command.hpp"
#include "identify/common/diagnostics.hpp"

namespace identify::cli {
namespace {
class FitCommand : public Command {
 public:
  std::string name() const override { return "fit"; }
  std::string summary() const override { return "fit joint stiffness and damping to measured FRFs (main job)"; }
  void AddOptions(CLI::App& app) override {
    app.add_option("MODEL", model_path_, "Model file")->required();
    app.add_option("FRF_FILE", frf_path_, "Measured FRFs (frf-csv/1 or UFF 58)")->required();
  }
  int Run(CliIo& io) override {
    io.err << "the fit is not built yet\n";
    return 1;
  }

 private:
  std::string model_path_, frf_path_;
};
}  // namespace
std::unique_ptr<Command> MakeFitCommand() { return std::make_unique<FitCommand>(); }
}  // namespace identify::cli
