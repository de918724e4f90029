#include "identify/cli/cli.hpp"

#include <unistd.h>

#include <exception>
#include <functional>

#include "cli/command.hpp"
#include "identify/common/diagnostics.hpp"

namespace identify {
namespace {

using cli::Command;

struct Subcommand {
  const char* name;
  const char* summary;  ///< its line in `identify --help`
  std::unique_ptr<Command> (*make)();
};

// Every subcommand, in the order `identify --help` lists them. The first is the main job: the
// fit, also run when the first argument is not a subcommand.
const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> subcommands = {
      {"fit", "fit joint stiffness and damping to measured FRFs (the main job)", &cli::MakeFitCommand},
      {"check", "print the model as understood: bodies, DOFs, M, B, K, Kp, G, modes", &cli::MakeCheckCommand},
      {"modal", "modes of measured FRFs: pLSCF stabilisation, f, zeta, residues, fit quality, CMIF",
       &cli::MakeModalCommand},
      {"diagnose", "the sim-to-real gap: where the misfit lies, which unmodelled effect explains it",
       &cli::MakeDiagnoseCommand},
      {"simulate", "virtual hammer test of a model (FRFs as measured), or its response to a force history",
       &cli::MakeSimulateCommand},
      {"stability", "chatter stability lobes of a model (and of measured FRFs) for a milling cut",
       &cli::MakeStabilityCommand},
      {"export", "write the model as a state space, modal data, UFF or MBDyn file", &cli::MakeExportCommand},
      {"compare", "fit several kinematic chains to one measurement and rank them", &cli::MakeCompareCommand},
      {"blindtest", "the diagnosis checked on simulated data whose effect is withheld from it",
       &cli::MakeBlindtestCommand},
  };
  return subcommands;
}

nlohmann::json ErrorJson(const Diagnostic& d) {
  nlohmann::json e;
  e["file"] = d.file.empty() ? nlohmann::json(nullptr) : nlohmann::json(d.file);
  e["line"] = d.line > 0 ? nlohmann::json(d.line) : nlohmann::json(nullptr);
  e["field"] = d.field.empty() ? nlohmann::json(nullptr) : nlohmann::json(d.field);
  e["message"] = d.message;
  return {{"error", e}};
}

std::string Usage() {
  std::string s =
      "identify: joint stiffness and damping of a machine tool from hammer-test FRFs\n\n"
      "usage: identify MODEL.json FRF_FILE [options]     fit the model to the measurement (main job)\n"
      "       identify <command> [options]\n\ncommands:\n";
  for (const Subcommand& c : Subcommands()) {
    const std::string name = c.name;
    s += "  " + name + std::string(12 - std::min<size_t>(11, name.size()), ' ') + c.summary + "\n";
  }
  s += "\nRun 'identify <command> --help' for the options of a command.\n";
  return s;
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  bool json = false;
  for (const auto& a : args) json = json || a == "--json";
  cli::CliIo io{out, err, json, !json && ::isatty(STDERR_FILENO)};

  auto report = [&](const Diagnostics& diagnostics, int status) {
    if (json) {
      // One JSON document on stdout whatever went wrong (a finding without an error is a bug
      // of a reader, still reported as an error object).
      Diagnostic fallback;
      fallback.message = status == kExitBadInput ? "invalid input" : "failure";
      io.PrintJson(ErrorJson(diagnostics.has_errors() ? diagnostics.first_error() : fallback));
    } else {
      err << diagnostics.ToString();
    }
    return status;
  };

  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      (args.empty() ? err : out) << Usage();
      return args.empty() ? kExitBadInput : kExitSuccess;
    }
    if (args[0] == "--version") {
      out << "identify " << IDENTIFY_VERSION << "\n";
      return kExitSuccess;
    }
    const Subcommand* chosen = &Subcommands().front();  // the main job: identify MODEL FRF
    std::vector<std::string> rest = args;
    for (const Subcommand& c : Subcommands()) {
      if (c.name == args[0]) {
        chosen = &c;
        rest.erase(rest.begin());
        break;
      }
    }
    const std::string name = chosen->name;
    const std::unique_ptr<Command> command = chosen->make();

    CLI::App app{chosen->summary, "identify " + (name == "fit" ? std::string() : name)};
    app.set_help_flag("-h,--help", "Print this help and exit");
    app.add_flag("--json", io.json, "Print one JSON document on stdout (for scripts), no progress");
    command->AddOptions(app);
    try {
      std::vector<std::string> reversed(rest.rbegin(), rest.rend());
      app.parse(reversed);
    } catch (const CLI::CallForHelp&) {
      out << app.help();
      return kExitSuccess;
    } catch (const CLI::ParseError& e) {
      Diagnostics d;
      d.Error("", 0, "", std::string(e.what()) + " (see 'identify " + name + " --help')");
      return report(d, kExitBadInput);
    }
    io.interactive = !io.json && ::isatty(STDERR_FILENO);
    return command->Run(io);
  } catch (const InputError& e) {
    return report(e.diagnostics(), kExitBadInput);
  } catch (const IoError& e) {
    return report(e.diagnostics(), kExitIoFailure);
  } catch (const NumericalError& e) {
    Diagnostics d;
    d.Error("", 0, "", std::string("numerical failure: ") + e.what());
    return report(d, kExitNumericalFailure);
  } catch (const std::bad_alloc&) {
    Diagnostics d;
    d.Error("", 0, "", "out of memory");
    return report(d, kExitNumericalFailure);
  } catch (const std::exception& e) {
    // A bug in this program: say so plainly rather than crash.
    Diagnostics d;
    d.Error("", 0, "", std::string("internal error: ") + e.what() + " (please report this)");
    return report(d, kExitNumericalFailure);
  }
}

}  // namespace identify
