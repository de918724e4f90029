#include "identify/compare/data_splits.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <numeric>

namespace identify {
namespace {

const char* kAxis = "xyz";

std::vector<int> Range(int n) {
  std::vector<int> v(static_cast<size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

}  // namespace

std::vector<int> ExcitationDirections(const FitData& data) {
  std::vector<int> excitations;
  for (const FitChannel& ch : data.channels)
    if (std::find(excitations.begin(), excitations.end(), ch.excitation) == excitations.end())
      excitations.push_back(ch.excitation);
  std::sort(excitations.begin(), excitations.end());
  return excitations;
}

std::vector<DataSplit> ExcitationSplits(const FitData& data) {
  const std::vector<int> excitations = ExcitationDirections(data);
  std::vector<DataSplit> out;
  if (excitations.size() < 2) return out;
  for (int b : excitations) {
    DataSplit s;
    s.kind = SplitKind::kExcitation;
    std::string others;
    for (int o : excitations)
      if (o != b) others += std::string(others.empty() ? "" : ", ") + kAxis[o];
    s.name = fmt::format("fit {}-impacts, predict {}-impacts", kAxis[b], others);
    for (int c = 0; c < data.num_channels(); ++c)
      (data.channels[static_cast<size_t>(c)].excitation == b ? s.fit_channels : s.predict_channels).push_back(c);
    s.fit_lines = s.predict_lines = Range(data.num_lines());
    s.fit_modes = Range(static_cast<int>(data.modes.size()));
    s.lo_hz = data.band_lo_hz;
    s.hi_hz = data.band_hi_hz;
    out.push_back(s);
  }
  return out;
}

std::vector<DataSplit> BandFolds(const FitData& data, int max_folds) {
  std::vector<DataSplit> out;
  const int L = data.num_lines();
  if (L < 4 || max_folds < 2) return out;
  const double lo = data.f_hz[0], hi = data.f_hz[L - 1];
  // Mode frequencies inside the band, in order.
  std::vector<double> f;
  for (const MeasuredMode& m : data.modes)
    if (m.f_hz > lo && m.f_hz < hi) f.push_back(m.f_hz);
  std::sort(f.begin(), f.end());
  std::vector<double> edges = {lo};
  if (f.size() >= 2) {
    // Groups of consecutive modes, as even as possible; an edge between two groups at the
    // geometric mean of the last mode of one and the first of the next.
    const int n = static_cast<int>(f.size());
    const int k = std::min(n, max_folds);
    for (int g = 1; g < k; ++g) {
      const int first = (g * n) / k;  // first mode of group g
      edges.push_back(std::sqrt(f[static_cast<size_t>(first - 1)] * f[static_cast<size_t>(first)]));
    }
  } else {
    const int k = std::min(4, max_folds);
    for (int g = 1; g < k; ++g) edges.push_back(lo * std::pow(hi / lo, static_cast<double>(g) / k));
  }
  edges.push_back(std::nextafter(hi, 2 * hi));
  for (size_t b = 0; b + 1 < edges.size(); ++b) {
    DataSplit s;
    s.kind = SplitKind::kBand;
    s.lo_hz = edges[b];
    s.hi_hz = b + 2 == edges.size() ? hi : edges[b + 1];
    for (int l = 0; l < L; ++l)
      (data.f_hz[l] >= edges[b] && data.f_hz[l] < edges[b + 1] ? s.predict_lines : s.fit_lines).push_back(l);
    if (s.predict_lines.empty() || s.fit_lines.empty()) continue;
    s.name = fmt::format("band {:.1f}-{:.1f} Hz", s.lo_hz, s.hi_hz);
    s.fit_channels = s.predict_channels = Range(data.num_channels());
    for (size_t i = 0; i < data.modes.size(); ++i) {
      const double fm = data.modes[i].f_hz;
      if (!(fm >= edges[b] && fm < edges[b + 1])) s.fit_modes.push_back(static_cast<int>(i));
    }
    out.push_back(s);
  }
  return out;
}

FitData TrainingData(const FitData& data, const DataSplit& split) {
  FitData t;
  t.file = data.file;
  t.averages = data.averages;
  t.band_lo_hz = data.band_lo_hz;
  t.band_hi_hz = data.band_hi_hz;
  t.notes = data.notes;
  t.notes.push_back("held out: " + split.name);
  const Eigen::Index L = static_cast<Eigen::Index>(split.fit_lines.size());
  t.f_hz.resize(L);
  t.omega.resize(L);
  for (Eigen::Index i = 0; i < L; ++i) {
    t.f_hz[i] = data.f_hz[split.fit_lines[static_cast<size_t>(i)]];
    t.omega[i] = data.omega[split.fit_lines[static_cast<size_t>(i)]];
  }
  for (int c : split.fit_channels) {
    const FitChannel& ch = data.channels[static_cast<size_t>(c)];
    FitChannel n = ch;
    n.H.resize(L);
    n.sigma.resize(L);
    n.coherence.resize(L);
    for (Eigen::Index i = 0; i < L; ++i) {
      const int l = split.fit_lines[static_cast<size_t>(i)];
      n.H[i] = ch.H[l];
      n.sigma[i] = ch.sigma[l];
      n.coherence[i] = ch.coherence[l];
    }
    t.channels.push_back(std::move(n));
  }
  for (int i : split.fit_modes) {
    const MeasuredMode& m = data.modes[static_cast<size_t>(i)];
    MeasuredMode n = m;
    n.residues.resize(static_cast<Eigen::Index>(split.fit_channels.size()));
    for (size_t k = 0; k < split.fit_channels.size(); ++k)
      n.residues[static_cast<Eigen::Index>(k)] =
          m.residues.size() > split.fit_channels[k] ? m.residues[split.fit_channels[k]] : std::complex<double>(0.0);
    t.modes.push_back(std::move(n));
  }
  return t;
}

}  // namespace identify
