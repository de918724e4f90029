#include "identify/estimation/frf_matrix.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <set>

namespace identify {
namespace {

constexpr int kSmoothLines = 2;  // noise variance averaged over 2 kSmoothLines + 1 lines
// The coherence g^2 kept off 0 and 1, so that the noise variance stays finite and positive.
constexpr double kMinCoherence = 1e-6, kMaxCoherence = 1.0 - 1e-9;
// The noise variance at least this fraction of the channel's mean square (sigma >= 1e-3 RMS).
constexpr double kVarianceFloor = 1e-6;
// CoherentBand: the coherence averaged over this many lines on each side.
constexpr int kBandSmoothLines = 5;

std::string ResponseKey(const FrfChannel& ch) {
  if (!ch.response_dof.empty()) return ch.response_dof;
  return ch.response ? std::string(1, ch.response) : std::string();
}
std::string ExcitationKey(const FrfChannel& ch) {
  if (!ch.excitation_dof.empty()) return ch.excitation_dof;
  return ch.excitation ? std::string(1, ch.excitation) : std::string();
}

int IndexOf(std::vector<std::string>* list, const std::string& key) {
  const auto it = std::find(list->begin(), list->end(), key);
  if (it != list->end()) return static_cast<int>(it - list->begin());
  list->push_back(key);
  return static_cast<int>(list->size()) - 1;
}

// Receptance = native * factor: 1, 1/(i w), -1/w^2.
Eigen::VectorXcd ReceptanceFactor(FrfQuantity quantity, const Eigen::VectorXd& omega) {
  Eigen::VectorXcd factor(omega.size());
  for (Eigen::Index k = 0; k < omega.size(); ++k) {
    const double w = omega[k];
    switch (quantity) {
      case FrfQuantity::kReceptance: factor[k] = 1.0; break;
      case FrfQuantity::kMobility: factor[k] = 1.0 / std::complex<double>(0.0, w); break;
      case FrfQuantity::kAccelerance: factor[k] = -1.0 / (w * w); break;
    }
  }
  return factor;
}

// The weight 1 / sigma of every line of channel `ch` (receptance h on the band `lines`): from the
// coherence where it has one and `use_coherence`, else uniform in the file's own quantity.
Eigen::VectorXd ChannelWeights(const FrfChannel& ch, const std::vector<int>& lines, const Eigen::VectorXcd& h,
                               const Eigen::VectorXcd& native, const Eigen::VectorXcd& factor, bool use_coherence) {
  const auto n = static_cast<int>(h.size());
  Eigen::VectorXd w(n);
  if (use_coherence) {
    // sigma^2 = |H|^2 (1 - g^2) / g^2, the variance of the H1 estimate up to the number of
    // averages, averaged over kSmoothLines lines on each side: weights computed line by line
    // from the noisy |H| and coherence are correlated with the noise itself and bias the fit
    // (the damping ratios come out low); the neighbours' mean is not.
    const double rms = std::sqrt(h.squaredNorm() / n);
    Eigen::VectorXd var(n);
    for (int k = 0; k < n; ++k) {
      const double g2 = std::clamp(ch.coherence[lines[static_cast<size_t>(k)]], kMinCoherence, kMaxCoherence);
      var[k] = std::norm(h[k]) * (1.0 - g2) / g2;
    }
    for (int k = 0; k < n; ++k) {
      const int a = std::max(0, k - kSmoothLines), b = std::min(n - 1, k + kSmoothLines);
      const double mean = var.segment(a, b - a + 1).mean();
      w[k] = 1.0 / std::sqrt(mean + kVarianceFloor * rms * rms);
    }
  } else {
    const double rms = std::sqrt(native.squaredNorm() / n);
    for (int k = 0; k < n; ++k) w[k] = 1.0 / (rms * std::abs(factor[k]));
  }
  return w;
}

// The grid of DOFs: channel(o, r), the labels and whether the matrix is transposed (see
// FrfMatrix::channel); each channel an output of one common reference if they form no grid.
void ArrangeGrid(const FrfData& data, FrfMatrix* m) {
  std::vector<std::string> outputs, references;
  bool known = true;
  std::set<std::pair<int, int>> cells;
  std::vector<std::pair<int, int>> where;
  for (const auto& ch : data.channels) {
    const std::string r = ResponseKey(ch), e = ExcitationKey(ch);
    if (r.empty() || e.empty()) {
      known = false;
      break;
    }
    where.emplace_back(IndexOf(&outputs, r), IndexOf(&references, e));
    if (!cells.insert(where.back()).second) known = false;
  }
  const size_t channels = data.channels.size();
  if (known && outputs.size() * references.size() == channels) {
    m->transposed = references.size() > outputs.size();
    const int rows = static_cast<int>(m->transposed ? references.size() : outputs.size());
    const int cols = static_cast<int>(m->transposed ? outputs.size() : references.size());
    m->channel = Eigen::MatrixXi::Constant(rows, cols, -1);
    for (size_t c = 0; c < channels; ++c) {
      const auto [o, e] = where[c];
      if (m->transposed) {
        m->channel(e, o) = static_cast<int>(c);
      } else {
        m->channel(o, e) = static_cast<int>(c);
      }
    }
    m->output_labels = m->transposed ? references : outputs;
    m->reference_labels = m->transposed ? outputs : references;
  } else {
    m->channel.resize(static_cast<Eigen::Index>(channels), 1);
    for (size_t c = 0; c < channels; ++c) {
      m->channel(static_cast<Eigen::Index>(c), 0) = static_cast<int>(c);
      m->output_labels.push_back(data.channels[c].name);
    }
    m->reference_labels = {"common"};
  }
}

}  // namespace

FrfMatrix BuildFrfMatrix(const FrfData& data, double lo_hz, double hi_hz, bool use_coherence) {
  FrfMatrix m;
  m.measured_quantity = data.quantity;
  const bool all = lo_hz == 0.0 && hi_hz == 0.0;
  for (int l = 0; l < data.num_lines(); ++l)
    if (all || (data.freq_hz[l] >= lo_hz && data.freq_hz[l] <= hi_hz)) m.lines.push_back(l);
  const int n = static_cast<int>(m.lines.size());
  assert(n > 0);
  m.freq_hz.resize(n);
  for (int k = 0; k < n; ++k) m.freq_hz[k] = data.freq_hz[m.lines[static_cast<size_t>(k)]];
  m.omega = 2.0 * std::numbers::pi * m.freq_hz;

  const Eigen::VectorXcd factor = ReceptanceFactor(data.quantity, m.omega);
  for (const auto& ch : data.channels) {
    m.channel_names.push_back(ch.name);
    Eigen::VectorXcd native(n);
    for (int k = 0; k < n; ++k) native[k] = ch.values[m.lines[static_cast<size_t>(k)]];
    Eigen::VectorXcd h = native.cwiseProduct(factor);
    const bool coherence = use_coherence && ch.coherence.size() == data.num_lines();
    m.weight.push_back(ChannelWeights(ch, m.lines, h, native, factor, coherence));
    m.H.push_back(std::move(h));
  }
  ArrangeGrid(data, &m);
  return m;
}

std::pair<double, double> CoherentBand(const FrfData& data, double min_coherence) {
  const int n = data.num_lines();
  std::pair<double, double> band{data.freq_hz[0], data.freq_hz[n - 1]};
  Eigen::VectorXd best = Eigen::VectorXd::Constant(n, -1.0);
  for (const auto& ch : data.channels) {
    if (ch.coherence.size() != n) continue;
    for (int l = 0; l < n; ++l) {
      const int a = std::max(0, l - kBandSmoothLines), b = std::min(n - 1, l + kBandSmoothLines);
      best[l] = std::max(best[l], ch.coherence.segment(a, b - a + 1).mean());
    }
  }
  int first = -1, last = -1;
  for (int l = 0; l < n; ++l)
    if (best[l] >= min_coherence) {
      if (first < 0) first = l;
      last = l;
    }
  if (first >= 0 && last > first) band = {data.freq_hz[first], data.freq_hz[last]};
  return band;
}

FrfMatrix SubBand(const FrfMatrix& H, double lo_hz, double hi_hz) {
  FrfMatrix s = H;
  std::vector<int> keep;
  for (int k = 0; k < H.num_lines(); ++k)
    if (H.freq_hz[k] >= lo_hz && H.freq_hz[k] <= hi_hz) keep.push_back(k);
  const auto n = static_cast<Eigen::Index>(keep.size());
  s.freq_hz.resize(n);
  s.omega.resize(n);
  s.lines.resize(keep.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    const int k = keep[static_cast<size_t>(i)];
    s.freq_hz[i] = H.freq_hz[k];
    s.omega[i] = H.omega[k];
    s.lines[static_cast<size_t>(i)] = H.lines[static_cast<size_t>(k)];
  }
  for (int c = 0; c < H.num_channels(); ++c) {
    s.H[static_cast<size_t>(c)].resize(n);
    s.weight[static_cast<size_t>(c)].resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      s.H[static_cast<size_t>(c)][i] = H.H[static_cast<size_t>(c)][keep[static_cast<size_t>(i)]];
      s.weight[static_cast<size_t>(c)][i] = H.weight[static_cast<size_t>(c)][keep[static_cast<size_t>(i)]];
    }
  }
  return s;
}

}  // namespace identify
