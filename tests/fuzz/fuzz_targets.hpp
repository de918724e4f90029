// The bodies of the libFuzzer targets (tests/fuzz/*_fuzzer.cpp), shared with the unit test that
// replays the kept corpus and the regression inputs (tests/cli/fuzz_replay_test.cpp), so that both
// run exactly the same checks.
//
// Each target feeds arbitrary bytes to one reader and checks the reader's contract, beyond "does
// not crash, leak or hang" (which the sanitizers and libFuzzer see):
//   * the result is empty iff an error was reported, and every finding names the file and says
//     something;
//   * a result obeys the invariants its header promises (frequencies strictly increasing and
//     positive, every value finite, one value per line, bodies stored parents first, unit axes,
//     ...);
//   * what the tool writes from a result reads back to the same result (frf-csv/1 and UFF 58b
//     writers, the model's JSON), since a file the tool writes and cannot read is lost work;
//   * a model that loads goes through the rest of `identify check` (M, B, K, the physical
//     checks, the poles and the modal table) without crashing.
// A target returns an empty string when the contract held for this input, else what broke.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>

#include "identify/common/diagnostics.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/measurement/frf_csv.hpp"
#include "identify/measurement/frf_file.hpp"
#include "identify/measurement/uff58.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/model_io.hpp"
#include "identify/model/parameters.hpp"

namespace identify::fuzz {

inline constexpr const char* kFuzzFile = "fuzz.in";

/// The reader's result and its findings agree, and every finding is well formed.
inline std::string CheckFindings(const Diagnostics& d, bool has_value, const char* reader) {
  if (has_value == d.has_errors())
    return fmt::format("{}: {} but {} error(s) reported:\n{}", reader, has_value ? "a result" : "no result",
                       d.num_errors(), d.ToString());
  for (const Diagnostic& item : d.items()) {
    if (item.message.empty()) return fmt::format("{}: a finding without a message: {}", reader, item.ToString());
    if (item.file != kFuzzFile)
      return fmt::format("{}: a finding that does not name the file: {}", reader, item.ToString());
    if (item.line < 0) return fmt::format("{}: a negative line number: {}", reader, item.ToString());
  }
  return {};
}

/// What measurement/frf_data.hpp promises of a reader's FrfData.
inline std::string CheckFrfData(const FrfData& data) {
  if (data.num_lines() < 1) return "no line";
  if (data.num_channels() < 1) return "no channel";
  for (int l = 0; l < data.num_lines(); ++l) {
    if (!std::isfinite(data.freq_hz[l]) || !(data.freq_hz[l] > 0.0))
      return fmt::format("line {}: frequency {} is not finite and > 0", l, data.freq_hz[l]);
    if (l > 0 && !(data.freq_hz[l] > data.freq_hz[l - 1]))
      return fmt::format("line {}: frequency {} does not increase", l, data.freq_hz[l]);
  }
  std::set<std::string> names;
  for (const FrfChannel& ch : data.channels) {
    if (ch.name.empty() || !names.insert(ch.name).second)
      return fmt::format("empty or repeated channel name '{}'", ch.name);
    if (ch.values.size() != data.num_lines())
      return fmt::format("channel {}: {} values for {} lines", ch.name, ch.values.size(), data.num_lines());
    if (!ch.values.allFinite()) return fmt::format("channel {}: a value is not finite", ch.name);
    if (ch.values.cwiseAbs().maxCoeff() == 0.0) return fmt::format("channel {}: zero on every line", ch.name);
    if (ch.coherence.size() != 0 && ch.coherence.size() != data.num_lines())
      return fmt::format("channel {}: {} coherence values for {} lines", ch.name, ch.coherence.size(),
                         data.num_lines());
    for (Eigen::Index l = 0; l < ch.coherence.size(); ++l)
      if (!(ch.coherence[l] >= 0.0 && ch.coherence[l] <= 1.0 + 1e-9))
        return fmt::format("channel {}: coherence {} outside 0 to 1", ch.name, ch.coherence[l]);
  }
  return {};
}

/// The same lines and values (bit for bit: both writers checked here are exact).
inline std::string SameFrfValues(const FrfData& a, const FrfData& b, const char* what) {
  if (a.num_lines() != b.num_lines() || a.num_channels() != b.num_channels())
    return fmt::format("{}: {} lines x {} channels read back as {} x {}", what, a.num_lines(), a.num_channels(),
                       b.num_lines(), b.num_channels());
  if (a.quantity != b.quantity) return fmt::format("{}: the quantity changed", what);
  if (a.freq_hz != b.freq_hz) return fmt::format("{}: the frequencies changed", what);
  for (int c = 0; c < a.num_channels(); ++c) {
    const FrfChannel &x = a.channels[static_cast<size_t>(c)], &y = b.channels[static_cast<size_t>(c)];
    if (x.values != y.values) return fmt::format("{}: the values of channel {} changed", what, x.name);
    if (x.coherence.size() != y.coherence.size() || x.coherence != y.coherence)
      return fmt::format("{}: the coherence of channel {} changed", what, x.name);
  }
  return {};
}

/// A reader's FrfData written as frf-csv/1 reads back to the same data.
inline std::string CheckCsvRoundTrip(const FrfData& data) {
  Diagnostics d;
  const auto again = ParseFrfCsv(FormatFrfCsv(data), kFuzzFile, &d);
  if (!again) return "FormatFrfCsv wrote a file ParseFrfCsv rejects:\n" + d.ToString();
  return SameFrfValues(data, *again, "frf-csv/1 round trip");
}

/// A reader's FrfData written as UFF 58b (exact doubles) reads back to the same data.
inline std::string CheckUffRoundTrip(const FrfData& data) {
  Diagnostics d;
  const auto again = ParseUff58(FormatUff58(data, Uff58Encoding::kBinary), kFuzzFile, &d);
  if (!again) return "FormatUff58 wrote a file ParseUff58 rejects:\n" + d.ToString();
  return SameFrfValues(data, *again, "UFF 58b round trip");
}

/// Runs `body`, turning an exception (readers never throw) into a broken contract.
template <typename Body>
std::string NoThrow(const char* what, Body body) {
  try {
    return body();
  } catch (const std::exception& e) {
    return fmt::format("{} threw: {}", what, e.what());
  } catch (...) {
    return fmt::format("{} threw a non-standard exception", what);
  }
}

/// frf-csv/1 reader (ParseFrfCsv, through ParseFrfFile's format detection).
inline std::string FrfCsvTarget(std::string_view bytes) {
  return NoThrow("frf-csv/1 reader", [&]() -> std::string {
    Diagnostics d;
    const auto data = ParseFrfCsv(bytes, kFuzzFile, &d);
    if (auto problem = CheckFindings(d, data.has_value(), "ParseFrfCsv"); !problem.empty()) return problem;
    // Format detection must not crash on anything either, and a detected CSV reads the same.
    Diagnostics dd;
    const auto detected = ParseFrfFile(bytes, kFuzzFile, &dd);
    if (auto problem = CheckFindings(dd, detected.has_value(), "ParseFrfFile"); !problem.empty()) return problem;
    if (!data) return {};
    if (auto problem = CheckFrfData(*data); !problem.empty()) return "ParseFrfCsv: " + problem;
    if (auto problem = CheckCsvRoundTrip(*data); !problem.empty()) return problem;
    if (auto problem = CheckUffRoundTrip(*data); !problem.empty()) return problem;
    return {};
  });
}

/// UFF 58 / 58b reader.
inline std::string Uff58Target(std::string_view bytes) {
  return NoThrow("UFF 58 reader", [&]() -> std::string {
    Diagnostics d;
    const auto data = ParseUff58(bytes, kFuzzFile, &d);
    if (auto problem = CheckFindings(d, data.has_value(), "ParseUff58"); !problem.empty()) return problem;
    if (!data) return {};
    if (auto problem = CheckFrfData(*data); !problem.empty()) return "ParseUff58: " + problem;
    if (auto problem = CheckUffRoundTrip(*data); !problem.empty()) return problem;
    if (auto problem = CheckCsvRoundTrip(*data); !problem.empty()) return problem;
    return {};
  });
}

/// Numbers equal to a relative 1e-12 (an axis normalised again may move by an ulp), the rest
/// exactly.
inline bool JsonNear(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::abs(x - y) <= 1e-12 * std::max(std::abs(x), std::abs(y));
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i)
      if (!JsonNear(a[i], b[i])) return false;
    return true;
  }
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      if (!b.contains(it.key()) || !JsonNear(it.value(), b[it.key()])) return false;
    return true;
  }
  return a == b;
}

/// What model/chain_model.hpp promises of a loaded model.
inline std::string CheckChainModel(const ChainModel& m) {
  if (m.bodies.empty() || m.dofs.empty()) return "no body or no DOF";
  for (int b = 0; b < m.num_bodies(); ++b)
    if (m.bodies[static_cast<size_t>(b)].parent >= b || m.bodies[static_cast<size_t>(b)].parent < -1)
      return fmt::format("body {} is stored before its parent", b);
  for (const CompliantDof& dof : m.dofs) {
    if (dof.body < 0 || dof.body >= m.num_bodies()) return fmt::format("DOF {} moves no body", dof.name);
    if (std::abs(dof.axis.norm() - 1.0) > 1e-12) return fmt::format("DOF {}: the axis is not a unit vector", dof.name);
  }
  for (const NamedPoint& p : m.points)
    if (p.body < -1 || p.body >= m.num_bodies()) return fmt::format("point {} is on no body", p.name);
  if (m.measurement_point < 0 || m.measurement_point >= static_cast<int>(m.points.size()))
    return "no measurement point";
  for (const StiffnessCoupling& c : m.couplings)
    if (c.dof_i < 0 || c.dof_j < 0 || c.dof_i >= m.num_dofs() || c.dof_j >= m.num_dofs())
      return "a coupling names no DOF";
  return {};
}

/// Model JSON reader, then what `identify check` does with a model that loads.
inline std::string ModelJsonTarget(std::string_view bytes) {
  return NoThrow("model reader", [&]() -> std::string {
    Diagnostics d;
    FitRecord record;
    const auto model = ParseChainModel(std::string(bytes), kFuzzFile, &d, &record);
    if (auto problem = CheckFindings(d, model.has_value(), "ParseChainModel"); !problem.empty()) return problem;
    if (!model) return {};
    if (auto problem = CheckChainModel(*model); !problem.empty()) return "ParseChainModel: " + problem;

    // The model and its fit record as the tool writes them (a fitted model is passed on) read
    // back to the same model and record.
    const nlohmann::json written = ChainModelToJson(*model, record);
    Diagnostics d2;
    FitRecord record_again;
    const auto again = ParseChainModel(written.dump(), kFuzzFile, &d2, &record_again);
    if (!again) return "ChainModelToJson wrote a model ParseChainModel rejects:\n" + d2.ToString();
    if (!JsonNear(written, ChainModelToJson(*again, record_again)))
      return "the model's JSON round trip changed the model";

    // identify check: M, B, K at the start values, the physical checks, the poles.
    const auto params = ListParameters(*model);
    const Mbk mbk = AssembleMbk(*model, params, StartValues(params));
    if (!CheckMbk(*model, mbk).empty()) return {};  // reported as bad input: fine
    const ModalSolution solution = ComputePoles(mbk);
    if (solution.ok()) {
      if (!solution.s.allFinite()) return "ComputePoles: success with a pole that is not finite";
      for (const ModeSummary& mode : ModalTable(solution))
        if (!std::isfinite(mode.f_hz) || !std::isfinite(mode.zeta)) return "ModalTable: a mode that is not finite";
    }
    return {};
  });
}

}  // namespace identify::fuzz
