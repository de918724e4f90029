#include "cli/options.hpp"

#include <fmt/format.h>

#include <sstream>

#include "common/text_numbers.hpp"
#include "identify/common/diagnostics.hpp"

namespace identify::cli {
namespace {

bool Number(std::string_view text, double* out) {
  using measurement_detail::NumberStatus;
  return measurement_detail::ParseDouble(measurement_detail::Trim(text), out) == NumberStatus::kOk;
}

}  // namespace

std::pair<double, double> ParseBand(const std::string& text, const std::string& option) {
  const size_t colon = text.find(':');
  double lo = 0, hi = 0;
  if (colon == std::string::npos || !Number(std::string_view(text).substr(0, colon), &lo) ||
      !Number(std::string_view(text).substr(colon + 1), &hi) || lo < 0.0 || !(hi > lo))
    throw InputError("", 0, option,
                     fmt::format("\"{}\" is not LO:HI in Hz with 0 <= LO < HI (for example 20:200)", text));
  return {lo, hi};
}

std::vector<double> ParseWeights(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double v = 0;
    if (!Number(item, &v) || v < 0.0)
      throw InputError("", 0, option, fmt::format("\"{}\": each weight must be a number >= 0", item));
    out.push_back(v);
  }
  if (out.size() != 4)
    throw InputError(
        "", 0, option,
        fmt::format("\"{}\": expected four weights a1,a2,a3,a4 (frequency, damping, receptance, residue)", text));
  return out;
}

std::pair<std::string, double> ParseNamedValue(const std::string& text, const std::string& option) {
  const size_t eq = text.find('=');
  double v = 0;
  if (eq == std::string::npos || eq == 0 || !Number(std::string_view(text).substr(eq + 1), &v) || v < 0.0)
    throw InputError("", 0, option, fmt::format("\"{}\" is not NAME=VALUE with VALUE >= 0 (for example Hzx=0)", text));
  return {text.substr(0, eq), v};
}

std::vector<EffectKind> ParseEffectKinds(const std::string& text, const std::string& option) {
  std::vector<EffectKind> kinds;
  std::string item;
  std::stringstream ss(text);
  while (std::getline(ss, item, ',')) {
    EffectKind k;
    if (!EffectFromName(item, &k)) {
      std::string names;
      for (EffectKind e : AllEffectKinds()) names += std::string(" ") + EffectName(e);
      throw InputError("", 0, option, "unknown effect \"" + item + "\"; expected one of:" + names);
    }
    kinds.push_back(k);
  }
  return kinds;
}

}  // namespace identify::cli
