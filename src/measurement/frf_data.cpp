#include "identify/measurement/frf_data.hpp"

#include <cmath>
#include <numbers>

namespace identify {

const char* ToString(FrfQuantity q) {
  switch (q) {
    case FrfQuantity::kReceptance: return "receptance";
    case FrfQuantity::kMobility: return "mobility";
    case FrfQuantity::kAccelerance: return "accelerance";
  }
  return "?";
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
