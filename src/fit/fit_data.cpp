#include "identify/fit/fit_data.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include <limits>

#include "common/text_numbers.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using measurement_detail::NumberStatus;
using measurement_detail::ParseDouble;
using measurement_detail::ParseInt;
using measurement_detail::Quoted;
using measurement_detail::Trim;

int Direction(char c) { return c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1; }

// Running median of `v` over +-half lines (edges use what is there).
Eigen::VectorXd RunningMedian(const Eigen::VectorXd& v, int half) {
  const Eigen::Index n = v.size();
  Eigen::VectorXd out(n);
  std::vector<double> window;
  for (Eigen::Index i = 0; i < n; ++i) {
    window.clear();
    for (Eigen::Index j = std::max<Eigen::Index>(0, i - half); j <= std::min<Eigen::Index>(n - 1, i + half); ++j)
      window.push_back(v[j]);
    std::nth_element(window.begin(), window.begin() + static_cast<long>(window.size() / 2), window.end());
    out[i] = window[window.size() / 2];
  }
  return out;
}

// The number of averages of the H1 estimate (header `averages`): 1 when the header gives none.
// A value that is not a positive integer is reported and taken as 1.
int HeaderAverages(const FrfData& data, Diagnostics* diagnostics) {
  const std::string text = data.HeaderValue("averages");
  long long n = 0;
  if (text.empty()) return 1;
  if (ParseInt(text, &n) && n >= 1 && n <= std::numeric_limits<int>::max()) return static_cast<int>(n);
  diagnostics->Warning(
      data.file, data.HeaderLine("averages"), "averages",
      fmt::format("averages {} is not a positive integer; the noise estimate takes 1 average", Quoted(text)));
  return 1;
}

// What the analyser did: an exponential window left uncorrected (header exp_window_correction
// "none ...") adds 1/tau to every decay rate, tau the header's exp_window_tau_s. A tau of 0 is no
// window; one that is not a time >= 0 is reported and taken as no window.
void ReadHeaderWindow(const FrfData& data, FitData* fit, Diagnostics* diagnostics) {
  const std::string correction = data.HeaderValue("exp_window_correction");
  const std::string tau = data.HeaderValue("exp_window_tau_s");
  if (correction.rfind("none", 0) != 0 || tau.empty()) return;
  double t = 0;
  if (ParseDouble(Trim(tau), &t) != NumberStatus::kOk || t < 0) {
    diagnostics->Warning(data.file, data.HeaderLine("exp_window_tau_s"), "exp_window_tau_s",
                         fmt::format("exp_window_tau_s {} is not a time >= 0 in s; the data are taken to carry no "
                                     "exponential window",
                                     Quoted(tau)));
    return;
  }
  if (t == 0) return;
  fit->header_window_decay = 1.0 / t;
  fit->notes.push_back(
      fmt::format("the header says the exponential window (tau = {} s) is not corrected: the data "
                  "carry {:.4g} 1/s of extra decay on every pole",
                  tau, 1.0 / t));
}

}  // namespace

double AutomaticBandStart(const FrfData& data) {
  // Driving-point channels carry the most coherent signal; take the best of them per line.
  Eigen::VectorXd best = Eigen::VectorXd::Zero(data.num_lines());
  bool any = false;
  for (const auto& ch : data.channels) {
    if (ch.coherence.size() == 0 || ch.response == 0 || ch.response != ch.excitation) continue;
    best = best.cwiseMax(ch.coherence);
    any = true;
  }
  if (!any || data.num_lines() == 0) return data.num_lines() > 0 ? data.freq_hz[0] : 0.0;
  // First line from which 90 % of the next 16 lines have coherence >= 0.8: a few lines of good
  // coherence inside the noise-dominated start do not start the band.
  constexpr int kWindow = 16;
  constexpr double kHighCoherence = 0.8, kShareHigh = 0.9;
  for (int l = 0; l + kWindow <= data.num_lines(); ++l) {
    int good = 0;
    for (int k = 0; k < kWindow; ++k) good += best[l + k] >= kHighCoherence;
    if (good >= kShareHigh * kWindow) return data.freq_hz[l];
  }
  return data.freq_hz[0];
}

namespace {

// A line within this of a band edge [Hz] is in the band: edges typed as decimals miss the
// frequency grid by a rounding.
constexpr double kBandEdgeTolerance = 1e-9;
// Fewer lines than this (in the measurement or in the band) leave too little to fit.
constexpr int kMinLines = 4;
// The coherence is taken within these bounds in the noise power: a perfect or a zero coherence
// still gives a finite, nonzero sigma.
constexpr double kMinCoherence = 0.02, kMaxCoherence = 0.9999;
// Half-width in lines of the running median that smooths the noise power: it removes the
// scatter of a 5-average coherence estimate (which is biased high where the data are noise).
constexpr int kNoiseSmoothingLines = 8;
// Without coherence, the noise is taken as this share of the channel's RMS level.
constexpr double kNoiseShareWithoutCoherence = 0.01;
// Least noise power, relative to the channel's largest |H|^2: sigma stays > 0 at perfect coherence.
constexpr double kNoiseFloor = 1e-8;
// A channel no DOF can reach is refused while the measurement there is this many times its noise
// (RMS): below, it is noise, as the model predicts.
constexpr double kMaxUnpredictableSnr = 2.0;
// No DOF moves P along a direction whose row of G is below this share of G's largest row.
constexpr double kNoMotion = 1e-9;

// The power of (s / i w) a window decay leaves in the data: 2 if the receptance was converted
// from accelerance (header "conversion"), 1 from mobility, 0 if measured as receptance.
int WindowPower(const FrfData& data) {
  const std::string conversion = data.HeaderValue("conversion");
  if (conversion.find("accelerance") != std::string::npos) return 2;
  if (conversion.find("mobility") != std::string::npos) return 1;
  if (!conversion.empty()) return 0;
  return 2;
}

// The lines of the band (option, else the model file's fit.band_hz, else automatic from the
// coherence), stored in `fit`; nullopt with an error if it holds fewer than kMinLines.
std::optional<std::vector<Eigen::Index>> SelectBand(const FrfData& data, const FitDataOptions& options, FitData* fit,
                                                    Diagnostics* diagnostics) {
  double lo = options.band_lo_hz > 0 ? options.band_lo_hz : options.settings.band_lo_hz;
  double hi = options.band_hi_hz > 0 ? options.band_hi_hz : options.settings.band_hi_hz;
  if (lo <= 0) {
    lo = AutomaticBandStart(data);
    fit->notes.push_back(
        fmt::format("band starts at {:.4g} Hz, where the driving-point coherence becomes high "
                    "(below, the data are noise-dominated)",
                    lo));
  }
  if (hi <= 0) hi = data.freq_hz[data.num_lines() - 1];
  std::vector<Eigen::Index> lines;
  for (Eigen::Index l = 0; l < data.num_lines(); ++l)
    if (data.freq_hz[l] >= lo - kBandEdgeTolerance && data.freq_hz[l] <= hi + kBandEdgeTolerance) lines.push_back(l);
  if (lines.size() < static_cast<size_t>(kMinLines)) {
    diagnostics->Error(data.file, 0, "band",
                       fmt::format("the band {:.4g}-{:.4g} Hz holds {} lines of the measurement ({:.4g}-{:.4g} Hz)", lo,
                                   hi, lines.size(), data.freq_hz[0], data.freq_hz[data.num_lines() - 1]));
    return std::nullopt;
  }
  fit->band_lo_hz = data.freq_hz[lines.front()];
  fit->band_hi_hz = data.freq_hz[lines.back()];
  const Eigen::Index L = static_cast<Eigen::Index>(lines.size());
  fit->f_hz.resize(L);
  for (Eigen::Index i = 0; i < L; ++i) fit->f_hz[i] = data.freq_hz[lines[static_cast<size_t>(i)]];
  fit->omega = 2.0 * M_PI * fit->f_hz;
  return lines;
}

// The channel on the band's lines with its noise level: the noise power per line
// |H|^2 (1 - g^2) / g^2 = S_nn / S_ff, smooth in frequency, over 2 n_averages.
FitChannel MakeFitChannel(const FrfChannel& ch, int response, int excitation, double weight,
                          const std::vector<Eigen::Index>& lines, int averages) {
  const Eigen::Index L = static_cast<Eigen::Index>(lines.size());
  FitChannel fc;
  fc.name = ch.name;
  fc.response = response;
  fc.excitation = excitation;
  fc.weight = weight;
  fc.H.resize(L);
  fc.coherence = Eigen::VectorXd::Ones(L);
  for (Eigen::Index i = 0; i < L; ++i) {
    fc.H[i] = ch.values[lines[static_cast<size_t>(i)]];
    if (ch.coherence.size() > 0) fc.coherence[i] = ch.coherence[lines[static_cast<size_t>(i)]];
  }
  Eigen::VectorXd noise(L);
  for (Eigen::Index i = 0; i < L; ++i) {
    const double g2 = std::clamp(fc.coherence[i], kMinCoherence, kMaxCoherence);
    noise[i] = std::norm(fc.H[i]) * (1.0 - g2) / g2;
  }
  if (ch.coherence.size() == 0) {
    const double rms = std::sqrt(fc.H.cwiseAbs2().mean());
    noise.setConstant(std::pow(kNoiseShareWithoutCoherence * rms, 2) * 2.0 * averages);
  }
  const Eigen::VectorXd smooth = RunningMedian(noise, kNoiseSmoothingLines);
  const double floor = kNoiseFloor * fc.H.cwiseAbs2().maxCoeff();
  fc.sigma = ((smooth.array() + floor) / (2.0 * averages)).sqrt();
  return fc;
}

// The channels to fit, weighted (options first, then the model file's fit.channel_weights;
// weight 0 leaves a channel out with a note). A channel whose directions are not x, y or z is an
// error.
void AddChannels(const FrfData& data, const ChainModel& model, const FitDataOptions& options,
                 const std::vector<Eigen::Index>& lines, FitData* fit, Diagnostics* diagnostics) {
  auto weight_of = [&](const std::string& name) {
    for (const auto& [n, w] : options.channel_weights)
      if (n == name) return w;
    for (const auto& [n, w] : options.settings.channel_weights)
      if (n == name) return w;
    return 1.0;
  };
  for (const auto& ch : data.channels) {
    const double w = weight_of(ch.name);
    if (w == 0.0) {
      fit->notes.push_back("channel " + ch.name + " left out (weight 0)");
      continue;
    }
    const int a = Direction(ch.response), b = Direction(ch.excitation);
    if (a < 0 || b < 0) {
      diagnostics->Error(
          data.file, 0, ch.name,
          "the model cannot predict this channel: its response and excitation directions must be x, y "
          "or z at the model's measurement point '" +
              (model.measurement_point >= 0 ? model.point(model.measurement_point).name : "?") +
              "' (point layout names such as Hyx); give it weight 0 in fit.channel_weights to leave it out");
      continue;
    }
    fit->channels.push_back(MakeFitChannel(ch, a, b, w, lines, fit->averages));
  }
}

// The hammer's scatter of direction leaks the other excitation columns (same response) into
// each channel: sigma^2 += theta^2 |H_a,b'|^2 / (4 n), |H_a,b'|^2 smoothed like the noise.
void AddBlowScatter(double impact_scatter_deg, FitData* fit) {
  if (!(impact_scatter_deg > 0)) return;
  const double theta = impact_scatter_deg * M_PI / 180.0;
  std::vector<FitChannel>& channels = fit->channels;
  std::vector<Eigen::VectorXd> leak(channels.size(), Eigen::VectorXd::Zero(fit->num_lines()));
  for (size_t c = 0; c < channels.size(); ++c)
    for (size_t o = 0; o < channels.size(); ++o)
      if (o != c && channels[o].response == channels[c].response && channels[o].excitation != channels[c].excitation)
        leak[c] += RunningMedian(channels[o].H.cwiseAbs2(), kNoiseSmoothingLines);
  for (size_t c = 0; c < channels.size(); ++c)
    channels[c].sigma =
        (channels[c].sigma.array().square() + theta * theta * leak[c].array() / (4.0 * fit->averages)).sqrt();
}

// A channel whose response or excitation direction no DOF of the model moves P along: the
// model's FRF there is zero at every parameter value (H_ab = (R^T G)_a Z^-1 (G^T)_b), so the
// fit would explain it by nothing and the noise estimate of the whole fit would absorb it.
// Refused while the measurement has a response there (above its noise); kept with a note
// otherwise (it is noise, and it is what the model predicts).
void CheckPredictableChannels(const FrfData& data, const ChainModel& model, FitData* fit, Diagnostics* diagnostics) {
  const auto params = ListParameters(model);
  bool free_sensor = false;
  for (const auto& p : params) free_sensor = free_sensor || (p.kind == ParameterKind::kSensorAngle && !p.spec.fixed);
  const Mbk mbk = AssembleMbk(model, params, StartValues(params));
  const Eigen::MatrixXd observed = mbk.R_sensor.transpose() * mbk.G;
  const double scale = mbk.G.rowwise().norm().maxCoeff();
  const char* axis = "xyz";
  for (const FitChannel& fc : fit->channels) {
    std::string why;
    if (!free_sensor && observed.row(fc.response).norm() <= kNoMotion * scale)
      why = fmt::format("no DOF of the model moves P along the sensor's {} axis", axis[fc.response]);
    else if (mbk.G.row(fc.excitation).norm() <= kNoMotion * scale)
      why = fmt::format("no DOF of the model moves P along {}, so a force along {} excites nothing",
                        axis[fc.excitation], axis[fc.excitation]);
    if (why.empty()) continue;
    const double snr = std::sqrt((fc.H.cwiseAbs2().array() / fc.sigma.array().square()).mean());
    if (snr > kMaxUnpredictableSnr) {
      diagnostics->Error(data.file, 0, fc.name,
                         fmt::format("the model cannot predict this channel: {}, so its {} is zero whatever the "
                                     "parameters, but the measured {} is {:.3g} times its noise (RMS); add the DOF "
                                     "that moves P there, or give the channel weight 0 in fit.channel_weights (or "
                                     "--channel-weight {}=0) to leave it out",
                                     why, fc.name, fc.name, snr, fc.name));
    } else {
      fit->notes.push_back(
          fmt::format("channel {}: the model predicts zero ({}); the measurement is at its noise "
                      "level there ({:.3g} times, RMS)",
                      fc.name, why, snr));
    }
  }
}

}  // namespace

std::optional<FitData> PrepareFitData(const FrfData& data, const ChainModel& model, const FitDataOptions& options,
                                      Diagnostics* diagnostics) {
  if (data.quantity != FrfQuantity::kReceptance) {
    diagnostics->Error(data.file, 0, "quantity", "internal: the fit needs receptance data (convert first)");
    return std::nullopt;
  }
  if (data.num_lines() < kMinLines) {
    diagnostics->Error(data.file, 0, "", fmt::format("{} frequency lines: too few to fit anything", data.num_lines()));
    return std::nullopt;
  }
  FitData fit;
  fit.file = data.file;
  fit.settings = options.settings;
  fit.averages = HeaderAverages(data, diagnostics);
  ReadHeaderWindow(data, &fit, diagnostics);
  fit.window_power = WindowPower(data);
  const auto lines = SelectBand(data, options, &fit, diagnostics);
  if (!lines) return std::nullopt;
  AddChannels(data, model, options, *lines, &fit, diagnostics);
  AddBlowScatter(options.impact_scatter_deg, &fit);
  if (!fit.channels.empty() && !diagnostics->has_errors()) CheckPredictableChannels(data, model, &fit, diagnostics);
  if (diagnostics->has_errors()) return std::nullopt;
  if (fit.channels.empty()) {
    diagnostics->Error(data.file, 0, "", "no channel left to fit");
    return std::nullopt;
  }
  return fit;
}

FitData SelectLines(const FitData& data, const std::vector<int>& lines, bool keep_modes) {
  FitData out = data;
  const Eigen::Index L = static_cast<Eigen::Index>(lines.size());
  out.f_hz.resize(L);
  out.omega.resize(L);
  for (Eigen::Index i = 0; i < L; ++i) {
    out.f_hz[i] = data.f_hz[lines[static_cast<size_t>(i)]];
    out.omega[i] = data.omega[lines[static_cast<size_t>(i)]];
  }
  for (size_t c = 0; c < data.channels.size(); ++c) {
    FitChannel& ch = out.channels[c];
    ch.H.resize(L);
    ch.sigma.resize(L);
    ch.coherence.resize(L);
    for (Eigen::Index i = 0; i < L; ++i) {
      const int l = lines[static_cast<size_t>(i)];
      ch.H[i] = data.channels[c].H[l];
      ch.sigma[i] = data.channels[c].sigma[l];
      ch.coherence[i] = data.channels[c].coherence[l];
    }
  }
  if (!keep_modes) out.modes.clear();
  return out;
}

void AttachMeasuredModes(const ModalEstimate& estimate, FitData* data) {
  data->modes.clear();
  for (const EstimatedMode& em : estimate.modes) {
    if (em.f_hz < data->band_lo_hz || em.f_hz > data->band_hi_hz) continue;
    MeasuredMode m;
    m.pole = em.pole;
    m.f_hz = em.f_hz;
    m.zeta = em.zeta;
    m.f_hz_std = em.f_hz_std;
    m.zeta_std = em.zeta_std;
    m.residues = Eigen::VectorXcd::Zero(data->num_channels());
    for (int c = 0; c < data->num_channels(); ++c)
      for (size_t e = 0; e < estimate.channel_names.size(); ++e)
        if (estimate.channel_names[e] == data->channels[static_cast<size_t>(c)].name)
          m.residues[c] = em.residues[static_cast<Eigen::Index>(e)];
    data->modes.push_back(m);
  }
}

ModalEstimate EstimateAndAttachModes(const FrfData& measured, FitData* data, Progress* progress, int threads) {
  ModalEstimationOptions estimation;
  estimation.threads = threads;
  estimation.band_lo_hz = data->band_lo_hz;
  estimation.band_hi_hz = data->band_hi_hz;
  int last = 0;
  if (progress)
    estimation.progress = [&](int done, int total) {
      if (last == 0) progress->Start("modal estimation", total);
      progress->Step(done - last);
      last = done;
    };
  ModalEstimate estimate = EstimateModes(measured, estimation);
  if (progress) progress->Finish();
  if (!estimate.ok())
    data->notes.push_back("modal estimation: " + estimate.message + "; the fit uses the receptances alone");
  else
    AttachMeasuredModes(estimate, data);
  return estimate;
}

}  // namespace identify
