#include "identify/measurement/frf_data.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace identify {

const char* ToString(FrfQuantity q) {
  switch (q) {
    case FrfQuantity::kReceptance: return "receptance";
    case FrfQuantity::kMobility: return "mobility";
    case FrfQuantity::kAccelerance: return "accelerance";
  }
  return "?";
}

std::optional<FrfQuantity> QuantityFromString(std::string_view text) {
  if (text == "receptance") return FrfQuantity::kReceptance;
  if (text == "mobility") return FrfQuantity::kMobility;
  if (text == "accelerance") return FrfQuantity::kAccelerance;
  return std::nullopt;
}

const char* SiUnits(FrfQuantity q) {
  switch (q) {
    case FrfQuantity::kReceptance: return "m/N";
    case FrfQuantity::kMobility: return "(m/s)/N";
    case FrfQuantity::kAccelerance: return "(m/s^2)/N";
  }
  return "?";
}

bool UnitsMatchQuantity(FrfQuantity q, std::string_view units) {
  std::string word;
  size_t i = 0;
  while (i < units.size() && (units[i] == ' ' || units[i] == '\t')) ++i;
  for (; i < units.size() && units[i] != ' ' && units[i] != '\t'; ++i) {
    const unsigned char c = static_cast<unsigned char>(units[i]);
    if (c == 0xC2 && i + 1 < units.size() && static_cast<unsigned char>(units[i + 1]) == 0xB2) {
      word += "^2";  // UTF-8 superscript two
      ++i;
    } else if (c == 0xB2) {
      word += "^2";  // ISO-8859-1 superscript two
    } else if (units[i] == '.') {
      word += '*';
    } else {
      word += units[i];
    }
  }
  static const std::vector<std::string> receptance = {"m/N", "(m)/N", "m/(N)"};
  static const std::vector<std::string> mobility = {"(m/s)/N",  "m/s/N",     "m/(N*s)", "m/(s*N)",
                                                    "m*s^-1/N", "(m/s)/(N)", "m/Ns"};
  static const std::vector<std::string> accelerance = {"(m/s^2)/N", "m/s^2/N",  "m/(N*s^2)", "m/(s^2*N)", "(m/s^2)/(N)",
                                                       "m*s^-2/N",  "(m/s2)/N", "m/s2/N",    "m/Ns^2",    "(m/s**2)/N"};
  const auto& list = q == FrfQuantity::kReceptance ? receptance : q == FrfQuantity::kMobility ? mobility : accelerance;
  for (const auto& u : list)
    if (word == u) return true;
  return false;
}

int FrfData::FindChannel(char response, char excitation) const {
  for (int i = 0; i < num_channels(); ++i)
    if (channels[i].response == response && channels[i].excitation == excitation) return i;
  return -1;
}

int FrfData::FindChannel(const std::string& name) const {
  for (int i = 0; i < num_channels(); ++i)
    if (channels[i].name == name) return i;
  return -1;
}

std::string FrfData::HeaderValue(const std::string& key, const std::string& fallback) const {
  for (const auto& [k, v] : header)
    if (k == key) return v;
  return fallback;
}

int FrfData::HeaderLine(const std::string& key) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i].first == key) return i < header_lines.size() ? header_lines[i] : 0;
  return 0;
}

FrfData ToReceptance(const FrfData& data) {
  FrfData out = data;
  if (data.quantity == FrfQuantity::kReceptance) return out;
  const std::complex<double> i(0.0, 1.0);
  for (auto& ch : out.channels) {
    for (Eigen::Index l = 0; l < ch.values.size(); ++l) {
      const double w = 2.0 * std::numbers::pi * data.freq_hz[l];
      ch.values[l] = data.quantity == FrfQuantity::kMobility ? ch.values[l] / (i * w) : ch.values[l] / (-w * w);
    }
  }
  out.quantity = FrfQuantity::kReceptance;
  out.units = "m/N";
  for (auto& [k, v] : out.header) {
    if (k == "quantity") v = "receptance";
    if (k == "units") v = "m/N";
  }
  return out;
}

}  // namespace identify
