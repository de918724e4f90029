#include "identify/diagnose/disturbance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include <unsupported/Eigen/FFT>

namespace identify {
namespace {

constexpr int kLevelHalfWidth = 12;  // lines each side that set the local level of N
constexpr int kPeakHalfWidth = 3;    // lines each side left out of it: the line's own leakage
constexpr double kMinCoherence = 1e-6;

bool HasCoherence(const FitData& d) {
  for (const FitChannel& ch : d.channels)
    if ((ch.coherence.array() < 1.0).any()) return true;
  return false;
}

// log N per line (rows) and channel (columns): the incoherent acceleration power per unit force
// power, |w^2 H|^2 (1 - gamma^2) / gamma^2.
Eigen::MatrixXd LogIncoherentPower(const FitData& d) {
  Eigen::MatrixXd logn(d.num_lines(), d.num_channels());
  for (int c = 0; c < d.num_channels(); ++c) {
    const FitChannel& ch = d.channels[static_cast<size_t>(c)];
    for (int l = 0; l < d.num_lines(); ++l) {
      const double g = std::clamp(ch.coherence[l], kMinCoherence, 1.0 - 1e-12);
      const double w2 = d.omega[l] * d.omega[l];
      logn(l, c) = std::log(w2 * w2 * std::norm(ch.H[l]) + std::numeric_limits<double>::min()) + std::log((1 - g) / g);
    }
  }
  return logn;
}

// The median of `values` (which it reorders); NaN where empty.
double MedianOf(std::vector<double>* values) {
  if (values->empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = values->begin() + static_cast<std::ptrdiff_t>(values->size() / 2);
  std::nth_element(values->begin(), mid, values->end());
  return *mid;
}

// The median of value(k) over the level's lines around l (kLevelHalfWidth each side, the line's own
// neighbourhood of kPeakHalfWidth left out); NaN with fewer than 4 of them.
template <typename Value>
double MedianAround(int lines, int l, const Value& value) {
  thread_local std::vector<double> around;
  around.clear();
  for (int k = std::max(0, l - kLevelHalfWidth); k <= std::min(lines - 1, l + kLevelHalfWidth); ++k)
    if (std::abs(k - l) > kPeakHalfWidth) around.push_back(value(k));
  if (around.size() < 4) return std::numeric_limits<double>::quiet_NaN();
  return MedianOf(&around);
}

// log N minus its local level (the median around the line): how far each line stands out of its
// channel's incoherent power.
Eigen::MatrixXd Excess(const Eigen::MatrixXd& logn) {
  const int L = static_cast<int>(logn.rows());
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(L, logn.cols());
  for (Eigen::Index c = 0; c < logn.cols(); ++c)
    for (int l = 0; l < L; ++l) {
      const double level = MedianAround(L, l, [&](int k) { return logn(k, c); });
      if (std::isfinite(level)) q(l, c) = logn(l, c) - level;
    }
  return q;
}

// Whether channel c can show a line at l: its coherence around l (the median over the level's
// lines) is at least kMinLevelCoherence. Where the coherence is low already, the estimate of
// (1 - gamma^2) / gamma^2 from a few averages has an exponential tail (gamma^2 near 0 is as
// likely as any small value) that makes lines out of nothing, and a disturbance adds little to
// what the noise does there anyway.
constexpr double kMinLevelCoherence = 0.5;

Eigen::MatrixXi Usable(const FitData& d) {
  const int L = d.num_lines();
  Eigen::MatrixXi use = Eigen::MatrixXi::Zero(L, d.num_channels());
  for (int c = 0; c < d.num_channels(); ++c) {
    const Eigen::VectorXd& coherence = d.channels[static_cast<size_t>(c)].coherence;
    for (int l = 0; l < L; ++l)
      use(l, c) = MedianAround(L, l, [&](int k) { return coherence[k]; }) >= kMinLevelCoherence;
  }
  return use;
}

// Each channel's excess in units of its own scatter where it is usable: 1.4826 times its median
// absolute excess over those lines (robust to the lines themselves).
Eigen::MatrixXd Standardised(const Eigen::MatrixXd& q, const Eigen::MatrixXi& use) {
  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(q.rows(), q.cols());
  std::vector<double> a;
  for (Eigen::Index c = 0; c < q.cols(); ++c) {
    a.clear();
    for (Eigen::Index l = 0; l < q.rows(); ++l)
      if (use(l, c)) a.push_back(std::abs(q(l, c)));
    if (a.size() < 8) continue;
    const double spread = std::max(1.4826 * MedianOf(&a), 1e-3);
    for (Eigen::Index l = 0; l < q.rows(); ++l)
      if (use(l, c)) z(l, c) = q(l, c) / spread;
  }
  return z;
}

// Per line, the evidence of a line over the usable channels: their standardised excesses
// combined (Stouffer: sum / sqrt(n)), and their largest excess. The scatter of the blows also
// raises the incoherent power, but at the modes, as broad as they are: their neighbourhoods are
// searched only for lines narrower than the modes (NearMode, NarrowerThanTheModes).
struct LineEvidence {
  Eigen::MatrixXd channel_z;  // standardised excess per line and channel (0 where not usable)
  Eigen::VectorXd z;          // combined standardised excess
  Eigen::VectorXd excess;     // largest log excess of a usable channel
};

LineEvidence Evidence(const FitData& d, const Eigen::MatrixXd& q) {
  const Eigen::MatrixXi use = Usable(d);
  const Eigen::MatrixXd zc = Standardised(q, use);
  LineEvidence e{zc, Eigen::VectorXd::Zero(d.num_lines()), Eigen::VectorXd::Zero(d.num_lines())};
  for (int l = 0; l < d.num_lines(); ++l) {
    const int n = use.row(l).sum();
    if (n == 0) continue;
    e.z[l] = zc.row(l).sum() / std::sqrt(static_cast<double>(n));
    double x = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < d.num_channels(); ++c)
      if (use(l, c)) x = std::max(x, q(l, c));
    e.excess[l] = x;
  }
  return e;
}

// The largest excess of channel c within a line of l (a line between two analyser lines shares
// its power between them).
double PeakExcess(const Eigen::MatrixXd& q, int l, int c) {
  double m = q(l, c);
  if (l > 0) m = std::max(m, q(l - 1, c));
  if (l + 1 < q.rows()) m = std::max(m, q(l + 1, c));
  return m;
}

// Whether `pass` holds for every record (channel) of one sensor axis: a vibration the hammer does
// not cause is in that sensor's response to every blow, and chance raises one channel at a time.
template <typename Pass>
bool EveryRecordOfAnAxis(const FitData& d, Pass pass) {
  for (int axis = 0; axis < 3; ++axis) {
    int records = 0, passed = 0;
    for (int c = 0; c < d.num_channels(); ++c) {
      if (d.channels[static_cast<size_t>(c)].response != axis) continue;
      ++records;
      passed += pass(c);
    }
    if (records > 0 && passed == records) return true;
  }
  return false;
}

// Whether the line at l stands out, by the factor that finds it, in every record of one sensor
// axis: it shows in a channel too incoherent to search for lines in as well. Two channels of
// different sensors and blows standing out at one line are not a vibration (a channel of low
// coherence may still stand out a few times by chance).
bool InEveryRecordOfAnAxis(const FitData& d, const Eigen::MatrixXd& q, int l, const DisturbanceOptions& o) {
  return EveryRecordOfAnAxis(d, [&](int c) { return PeakExcess(q, l, c) > std::log(o.factor); });
}

bool NearMode(const FitData& d, double f, double guard) {
  const double df = d.num_lines() > 1 ? d.f_hz[1] - d.f_hz[0] : 1.0;
  for (const MeasuredMode& m : d.modes)
    if (std::abs(f - m.f_hz) < std::max(guard * m.zeta * m.f_hz, 2 * df)) return true;
  return false;
}

// Whether the line at l, within a mode's band, is narrower in every record of one sensor axis than
// the modes there can make it: its peak (within a line of l) stands `factor` above both lines
// kPeakHalfWidth away, beyond the fall the broadest incoherence of a mode has over that distance.
// The blows' scatter (and a joint not linear in them) adds |dH|^2 ~ |H|^2 (1 - gamma^2), both
// following the mode's 1 / (1 + x^2) (x in half-widths zeta f): log N falls by at most
// 2 ln(1 + x^2); a vibration's line falls as the window's leakage does, within a line or two.
bool NarrowerThanTheModes(const FitData& d, const Eigen::MatrixXd& logn, int l, const DisturbanceOptions& o) {
  const int L = d.num_lines();
  if (l - kPeakHalfWidth < 0 || l + kPeakHalfWidth >= L) return false;
  const double distance = d.f_hz[l + kPeakHalfWidth] - d.f_hz[l];
  double fall = 0;  // the most the modes near l fall over that distance
  for (const MeasuredMode& m : d.modes) {
    const double half_width = m.zeta * m.f_hz;
    if (std::abs(d.f_hz[l] - m.f_hz) >= std::max(o.mode_guard * half_width, 2 * distance)) continue;
    if (!(half_width > 0)) return false;  // a mode of no width: nothing to be narrower than
    fall = std::max(fall, 2 * std::log1p(std::pow(distance / half_width, 2)));
  }
  return EveryRecordOfAnAxis(d, [&](int c) {
    const double peak = logn.col(c).segment(l - 1, 3).maxCoeff();
    const double sides = std::max(logn(l - kPeakHalfWidth, c), logn(l + kPeakHalfWidth, c));
    return peak - sides > std::log(o.factor) + fall;
  });
}

// The line's frequency between analyser lines: the vertex of the parabola through the summed
// excess of the channels at l - 1, l, l + 1.
double Interpolate(const FitData& d, const Eigen::MatrixXd& q, int l) {
  if (l <= 0 || l + 1 >= d.num_lines()) return d.f_hz[l];
  const double a = q.row(l - 1).sum(), b = q.row(l).sum(), c = q.row(l + 1).sum();
  const double den = a - 2 * b + c;
  const double delta = den < 0 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0;
  return d.f_hz[l] + delta * (d.f_hz[l + 1] - d.f_hz[l]);
}

int NearestLine(const FitData& d, double f) {
  const auto it = std::lower_bound(d.f_hz.data(), d.f_hz.data() + d.num_lines(), f);
  int l = static_cast<int>(it - d.f_hz.data());
  if (l >= d.num_lines()) l = d.num_lines() - 1;
  if (l > 0 && std::abs(d.f_hz[l - 1] - f) < std::abs(d.f_hz[l] - f)) --l;
  return l;
}

// The line's harmonics (2f, 3f, ... within the band) that stand out by harmonic_factor.
void FindHarmonics(const FitData& d, const Eigen::MatrixXd& q, const LineEvidence& e, const DisturbanceOptions& o,
                   Disturbance* line) {
  for (int k = 2; k * line->f_hz <= d.f_hz[d.num_lines() - 1]; ++k) {
    const int l = NearestLine(d, k * line->f_hz);
    if (e.z[l] > o.harmonic_evidence && e.excess[l] > std::log(o.harmonic_factor))
      line->harmonics_hz.push_back(Interpolate(d, q, l));
  }
}

// The line at analyser line l, in the channels where it stands out beyond their scatter.
Disturbance MakeLine(const FitData& d, const Eigen::MatrixXd& q, const LineEvidence& e, int l,
                     const DisturbanceOptions& o) {
  Disturbance line;
  line.kind = DisturbanceKind::kForcedLine;
  line.f_hz = Interpolate(d, q, l);
  std::vector<double> excess;
  for (int c = 0; c < d.num_channels(); ++c)
    if (PeakExcess(e.channel_z, l, c) > o.harmonic_evidence && PeakExcess(q, l, c) > std::log(o.factor)) {
      line.channels.push_back(d.channels[static_cast<size_t>(c)].name);
      excess.push_back(std::exp(PeakExcess(q, l, c)));
    }
  std::sort(excess.begin(), excess.end());
  line.excess = excess.empty() ? 0.0 : excess[excess.size() / 2];
  return line;
}

// A line found where no mode hides it may be the harmonic of one that a mode does hide (a pump at
// 60 Hz under a 60 Hz mode, seen at 120 Hz): its fundamental f / k (k = 2, 3) counts at the
// harmonics' lower factor, its frequency being known, and even within a mode's band, if it
// stands out of its neighbourhood there (the blows' scatter raises a mode's whole band, not one
// line). The lowest such fundamental, else the line as found.
void FindFundamental(const FitData& d, const Eigen::MatrixXd& q, const LineEvidence& e, const DisturbanceOptions& o,
                     Disturbance* line) {
  for (int k = 3; k >= 2; --k) {
    const double f = line->f_hz / k;
    if (f < d.f_hz[0]) continue;
    const int l = NearestLine(d, f);
    bool local_max = true;  // the strongest line within the peak's leakage: a line, not a slope
    for (int j = std::max(0, l - kPeakHalfWidth); j <= std::min(d.num_lines() - 1, l + kPeakHalfWidth); ++j)
      if (std::abs(j - l) > 1 && e.z[j] >= e.z[l]) local_max = false;
    if (!local_max || !(e.z[l] > o.harmonic_evidence && e.excess[l] > std::log(o.harmonic_factor))) continue;
    line->f_hz = Interpolate(d, q, l);
    return;
  }
}

bool IsHarmonicOf(const Disturbance& fundamental, double f, double df) {
  const double k = std::round(f / fundamental.f_hz);
  return k >= 2 && std::abs(f - k * fundamental.f_hz) < 1.5 * df;
}

constexpr int kMinLowLines = 4;  // lines below half the first mode needed to judge a slope
// Share of those lines that must be coherent: a channel that sensor noise dominates there (the
// cross channels, mostly) has a few coherent lines by chance, and no slope to speak of.
constexpr double kCoherentShare = 0.75;

// Standard errors above its estimate that a slope's bound lies: a few noisy lines' slope is not
// taken for a trend (a dozen lines at coherence 0.6 scatter |H| by a factor of two).
constexpr double kSlopeSigmas = 3.0;

// The log-log slope of |H| (by least squares) over the lines below f_max whose coherence is
// kMinLevelCoherence or more, where they are at least kCoherentShare of the lines there, plus
// kSlopeSigmas of its standard error (from the scatter about the line); and the ratio of |H| at
// the lowest of them to the highest; NaN otherwise. The incoherent lines do not count: the sensor
// noise, divided by w^2 into a receptance, rises toward 0 Hz as clipping does.
std::pair<double, double> LowFrequencySlopeBound(const FitData& d, const FitChannel& ch, double f_max) {
  std::vector<double> x, y;
  int lines = 0;
  for (int l = 0; l < d.num_lines() && d.f_hz[l] < f_max; ++l) {
    ++lines;
    if (ch.coherence[l] < kMinLevelCoherence) continue;
    x.push_back(std::log(d.f_hz[l]));
    y.push_back(std::log(std::abs(ch.H[l]) + std::numeric_limits<double>::min()));
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double n = static_cast<double>(x.size());
  if (static_cast<int>(x.size()) < kMinLowLines || n < kCoherentShare * lines) return {nan, nan};
  double mx = 0, my = 0;
  for (size_t i = 0; i < x.size(); ++i) mx += x[i] / n, my += y[i] / n;
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  if (!(sxx > 0)) return {nan, nan};
  const double slope = sxy / sxx;
  double scatter = 0;
  for (size_t i = 0; i < x.size(); ++i) scatter += std::pow(y[i] - my - slope * (x[i] - mx), 2);
  const double se = std::sqrt(scatter / (n - 2) / sxx);
  return {slope + kSlopeSigmas * se, std::exp(y.front() - y.back())};
}

// Whether the channels of one response axis show a clipped sensor (`slopes`: their slopes' bounds,
// LowFrequencySlopeBound): its driving-point channel (the response along the blow) falls toward
// its first mode, which no linear passive structure's can
// (its poles and zeros alternate, a pole first: below the first mode it only rises); an axis
// without one (z, struck along x and y only) needs every channel judged to fall, at least two (a
// cross channel falls into an antiresonance now and then).
bool AxisClipped(const std::vector<const FitChannel*>& channels, const std::vector<double>& slopes, double limit) {
  int judged = 0, falling = 0;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (std::isnan(slopes[i])) continue;
    if (channels[i]->response == channels[i]->excitation) return slopes[i] < limit;
    ++judged, falling += slopes[i] < limit;
  }
  return judged >= 2 && falling == judged;
}

// A channel's response to a blow, in time: its accelerance -w^2 H on the analyser's grid of lines
// (the fitted lines; those left out are zero), tapered to zero at the top line by a half Hann
// window (a band-limited pulse that rings little), and transformed back. The first three
// quarters of the block: the causal lags. Empty where the lines are not on one grid from 0 Hz.
std::vector<double> BlowResponse(const FitData& d, const FitChannel& ch) {
  const int L = d.num_lines();
  if (L < 2) return {};
  const double df = (d.f_hz.tail(L - 1) - d.f_hz.head(L - 1)).minCoeff();
  if (!(df > 0)) return {};
  std::vector<long> bin(static_cast<size_t>(L));
  for (int l = 0; l < L; ++l) {
    bin[static_cast<size_t>(l)] = std::lround(d.f_hz[l] / df);
    if (std::abs(d.f_hz[l] - bin[static_cast<size_t>(l)] * df) > 1e-3 * df) return {};
  }
  constexpr size_t kMaxSamples = size_t{1} << 20;  // a grid this fine is no hammer test's
  size_t n = 2;
  while (n < 2 * static_cast<size_t>(bin.back() + 1)) n *= 2;
  if (n > kMaxSamples) return {};
  std::vector<std::complex<double>> spectrum(n / 2 + 1, 0.0);
  const double top = d.f_hz[L - 1];
  for (int l = 0; l < L; ++l) {
    const double taper = 0.5 * (1 + std::cos(std::numbers::pi * d.f_hz[l] / top));
    spectrum[static_cast<size_t>(bin[static_cast<size_t>(l)])] = -d.omega[l] * d.omega[l] * ch.H[l] * taper;
  }
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<double> a;
  fft.inv(a, spectrum, static_cast<Eigen::Index>(n));
  a.resize(3 * n / 4);
  return a;
}

// Peaks of |a| (local maxima) within `within` of the largest: the half-cycles a clipped sensor
// cuts to its limit.
int FlatTopPeaks(const std::vector<double>& a, double within) {
  std::vector<double> peaks;
  for (size_t i = 1; i + 1 < a.size(); ++i)
    if (std::abs(a[i]) >= std::abs(a[i - 1]) && std::abs(a[i]) > std::abs(a[i + 1])) peaks.push_back(std::abs(a[i]));
  if (peaks.empty()) return 0;
  const double top = *std::max_element(peaks.begin(), peaks.end());
  return static_cast<int>(std::count_if(peaks.begin(), peaks.end(), [&](double p) { return p >= (1 - within) * top; }));
}

// The flat-topped half-cycles that a channel's response to a blow may have at the most without a
// sensor's limit: two per half-cycle of the slowest-decaying measured mode whose peak is within
// `within` of the one before it (its envelope falls by exp(-pi zeta) per half-cycle, a second
// mode's beat may bring it back once), and never below `floor`. Unbounded without measured modes.
double FlatTopAllowed(const FitData& d, double within, int floor) {
  double zeta = std::numeric_limits<double>::infinity();
  for (const MeasuredMode& m : d.modes)
    if (m.zeta > 0) zeta = std::min(zeta, m.zeta);
  if (!std::isfinite(zeta)) return std::numeric_limits<double>::infinity();
  return std::max<double>(floor, 2.0 * (1.0 + std::log(1.0 / (1.0 - within)) / (std::numbers::pi * zeta)));
}

// The response axes whose receptance rises toward 0 Hz with high coherence (AxisClipped), or one
// of whose channels' response to a blow is cut flat at its peaks (FlatTopPeaks beyond what the
// measured modes' decay allows), as one disturbance naming every channel of those axes: an
// overloaded sensor spoils all it measures.
std::optional<Disturbance> FindClipping(const FitData& d, const DisturbanceOptions& o, const FitData& record) {
  if (d.modes.empty()) return std::nullopt;
  double first = std::numeric_limits<double>::infinity();
  for (const MeasuredMode& m : d.modes) first = std::min(first, m.f_hz);
  Disturbance clip;
  clip.kind = DisturbanceKind::kClipping;
  std::vector<double> ratios;
  const double allowed = FlatTopAllowed(d, o.flat_top_within, o.flat_top_peaks);
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<const FitChannel*> channels;
    std::vector<double> slopes, axis_ratios;
    double flat_top = 0;  // the most flat-topped peaks of a channel, over those allowed
    for (const FitChannel& ch : d.channels) {
      if (ch.response != axis) continue;
      const auto [slope, ratio] = LowFrequencySlopeBound(d, ch, 0.5 * first);
      channels.push_back(&ch), slopes.push_back(slope), axis_ratios.push_back(ratio);
      for (const FitChannel& whole : record.channels)
        if (whole.name == ch.name)
          flat_top = std::max(flat_top, FlatTopPeaks(BlowResponse(record, whole), o.flat_top_within) / allowed);
    }
    const bool falling = AxisClipped(channels, slopes, o.clipping_slope);
    if (!falling && flat_top < 1) continue;
    for (size_t i = 0; i < channels.size(); ++i) {
      clip.channels.push_back(channels[i]->name);
      if (falling && slopes[i] < o.clipping_slope) ratios.push_back(axis_ratios[i]);
    }
    if (!falling) ratios.push_back(flat_top);
  }
  if (clip.channels.empty()) return std::nullopt;
  std::sort(ratios.begin(), ratios.end());
  clip.excess = ratios[ratios.size() / 2];
  return clip;
}

// The median incoherent share 1 - gamma^2 of driving-point channel `driving` over mode m's
// half-power band (|w - w_r| <= sigma_r), outside the lines already set aside (`free`), where it
// marks the mode not linear in the force (FindAmplitudeDependence in the header); NaN elsewhere.
// `floor` is the channel's median log N over those lines.
double AmplitudeDependentShare(const FitData& d, const MeasuredMode& m, int driving, const std::vector<int>& free,
                               const Eigen::MatrixXd& logn, double floor, const DisturbanceOptions& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const FitChannel& dp = d.channels[static_cast<size_t>(driving)];
  if (std::abs(m.residues[driving]) == 0) return nan;
  // The blow's scatter mixes in the other directions' response, |phi_c / phi_b|^2 = |R_cb / R_bb|^2
  // as much of it per unit variance of the blow's angle: the bound scales with the largest.
  double shape = 1.0;
  for (int c = 0; c < d.num_channels(); ++c)
    if (d.channels[static_cast<size_t>(c)].excitation == dp.excitation)
      shape = std::max(shape, std::norm(m.residues[c] / m.residues[driving]));
  // The half-power band and its flanks (2 to 4 sigma_r away).
  std::vector<double> incoherent, flanks, power;
  std::vector<int> band;
  const double sigma = -m.pole.real();
  for (int l : free) {
    const double x = std::abs(d.omega[l] - m.pole.imag()) / sigma;
    const double share = 1.0 - std::clamp(dp.coherence[l], 0.0, 1.0);
    if (x >= 2 && x <= 4) flanks.push_back(share);
    if (x > 1) continue;
    incoherent.push_back(share);
    power.push_back(logn(l, driving));
    band.push_back(l);
  }
  if (static_cast<int>(incoherent.size()) < o.amplitude_min_lines ||
      static_cast<int>(flanks.size()) < o.amplitude_min_lines)
    return nan;
  const double fraction = MedianOf(&incoherent), level = MedianOf(&power);
  // Beyond the blow's scatter, well above the sensor noise (the channel's median level), and
  // peaked at the resonance as |dH / H|^2 = 1 / (zeta w_r)^2 / (1 + x^2) is (x = 3: a tenth),
  // where what scatters a blow's whole FRF alike (a rebound cut off in one average) is as large at
  // the flanks as at the resonance.
  if (!(fraction > o.amplitude_incoherence * shape && level - floor > std::log(o.factor) &&
        fraction > o.amplitude_peaking * MedianOf(&flanks)))
    return nan;
  // And the blows' own: what each blow's machine adds, dH, grows with the channel's |H|^2, in the
  // same sensor's records under the other directions' blows as well (the same share, where the
  // mode dominates them); what the sensor adds to each record alike (the leakage of a vibration a
  // few hertz off, its noise) does not. Where the driving point's |H|^2 is `factor` times a
  // record's or more, its incoherent power must be nearer that many times the record's than equal
  // to it (in logs); below, the two records cannot tell.
  for (int c = 0; c < d.num_channels(); ++c) {
    const FitChannel& other = d.channels[static_cast<size_t>(c)];
    if (other.response != dp.response || other.excitation == dp.excitation) continue;
    std::vector<double> sensor, ratio;
    for (int l : band) {
      sensor.push_back(logn(l, c));
      if (std::norm(other.H[l]) > 0) ratio.push_back(std::log(std::norm(dp.H[l]) / std::norm(other.H[l])));
    }
    const double h = ratio.empty() ? 0.0 : MedianOf(&ratio);
    if (h >= std::log(o.factor) && !(level - MedianOf(&sensor) > 0.5 * h)) return nan;
  }
  return fraction;
}

// The measured modes whose resonance is not linear in the force, in either driving point (the
// direction whose blows the mode dominates, or the other, where the blow's scatter allows more);
// `logn` is LogIncoherentPower(d).
std::vector<Disturbance> FindAmplitudeDependence(const FitData& d, const Eigen::MatrixXd& logn,
                                                 const DisturbanceOptions& o, const std::vector<Disturbance>& found) {
  std::vector<Disturbance> modes;
  const std::vector<int> free = UndisturbedLines(d, found);
  std::vector<double> floor(static_cast<size_t>(d.num_channels()));  // each channel's median log N
  for (int c = 0; c < d.num_channels(); ++c) {
    std::vector<double> level;
    for (int l : free) level.push_back(logn(l, c));
    floor[static_cast<size_t>(c)] = MedianOf(&level);
  }
  for (const MeasuredMode& m : d.modes) {
    if (m.residues.size() != d.num_channels() || !(m.pole.real() < 0)) continue;
    Disturbance z;
    z.kind = DisturbanceKind::kAmplitudeDependence;
    z.f_hz = m.f_hz;
    for (int c = 0; c < d.num_channels(); ++c) {
      const FitChannel& ch = d.channels[static_cast<size_t>(c)];
      if (ch.response != ch.excitation) continue;
      const double fraction = AmplitudeDependentShare(d, m, c, free, logn, floor[static_cast<size_t>(c)], o);
      if (std::isnan(fraction)) continue;
      z.channels.push_back(ch.name);
      if (fraction <= z.excess) continue;
      z.excess = fraction;
      z.excitation = ch.excitation;
    }
    if (z.channels.empty()) continue;
    // At resonance dH / H = -i dw_r / (zeta w_r): the incoherent share is var(dw_r / w_r) / zeta^2,
    // the coherent one 1 - that.
    z.frequency_scatter = m.zeta * std::sqrt(z.excess / std::max(1.0 - z.excess, 1e-12));
    modes.push_back(std::move(z));
  }
  return modes;
}

// One excitation direction's residuals against the modal estimate, weighted for the ripple's
// least-squares fit: for H = ref (1 + a exp(-i w tau)) + noise of standard deviation sigma, the
// estimate of a at tau is A(tau) / W with A(tau) = sum z exp(+i w tau), z = conj(ref) (H - ref) /
// sigma^2, W = sum |ref|^2 / sigma^2, and it removes |A|^2 / W of the chi^2.
struct RippleResiduals {
  std::vector<int> line;                // per residual: its line,
  std::vector<int> channel;             // its channel (index into names),
  std::vector<std::complex<double>> z;  // and its z
  std::vector<double> w;
  std::vector<std::string> names;
};

RippleResiduals RippleResidualsOf(const FitData& d, const ModalEstimate& estimate, int excitation,
                                  const std::vector<int>& lines) {
  RippleResiduals r;
  for (const FitChannel& ch : d.channels) {
    if (ch.excitation != excitation) continue;
    const auto it = std::find(estimate.channel_names.begin(), estimate.channel_names.end(), ch.name);
    if (it == estimate.channel_names.end()) continue;
    const Eigen::VectorXcd ref = estimate.Synthesise(static_cast<int>(it - estimate.channel_names.begin()), d.omega);
    const int c = static_cast<int>(r.names.size());
    r.names.push_back(ch.name);
    for (const int l : lines) {
      if (ch.coherence[l] < kMinLevelCoherence || !(ch.sigma[l] > 0)) continue;
      const double s2 = ch.sigma[l] * ch.sigma[l];
      const std::complex<double> z = std::conj(ref[l]) * (ch.H[l] - ref[l]) / s2;
      if (!std::isfinite(z.real()) || !std::isfinite(z.imag())) continue;
      r.line.push_back(l), r.channel.push_back(c), r.z.push_back(z), r.w.push_back(std::norm(ref[l]) / s2);
    }
  }
  return r;
}

// A(tau) and W over the residuals that `take` accepts.
template <typename Take>
std::pair<std::complex<double>, double> RippleSum(const FitData& d, const RippleResiduals& r, double tau,
                                                  const Take& take) {
  std::complex<double> a = 0;
  double w = 0;
  for (size_t k = 0; k < r.z.size(); ++k) {
    if (!take(k)) continue;
    a += r.z[k] * std::polar(1.0, d.omega[r.line[k]] * tau);
    w += r.w[k];
  }
  return {a, w};
}

// The lags searched: at least a ripple's period in each half of the band (else the halves cannot
// both show it), at most a quarter of the record (1 / df) for the second blow to lie in it, in
// steps of an eighth of the lags' resolution 1 / (f_hi - f_lo).
struct Lags {
  double lo = 0, hi = 0, step = 0;
};

Lags LagsOf(const FitData& d) {
  const double band = d.f_hz[d.num_lines() - 1] - d.f_hz[0];
  const double df = (d.f_hz.tail(d.num_lines() - 1) - d.f_hz.head(d.num_lines() - 1)).minCoeff();
  return {2.0 / band, 0.25 / df, 0.125 / band};
}

// |A(tau)|^2 / W on the lags from `from` to `to` (the sum over channels per line, one a for all,
// rotated step by step through the lags).
std::vector<double> LagPower(const FitData& d, const RippleResiduals& r, double from, double to, double step) {
  Eigen::VectorXcd Z = Eigen::VectorXcd::Zero(d.num_lines()), turn(d.num_lines()), at(d.num_lines());
  double W = 0;
  for (size_t k = 0; k < r.z.size(); ++k) Z[r.line[k]] += r.z[k], W += r.w[k];
  for (int l = 0; l < d.num_lines(); ++l)
    turn[l] = std::polar(1.0, d.omega[l] * step), at[l] = std::polar(1.0, d.omega[l] * from);
  std::vector<double> power;
  for (double tau = from; tau <= to; tau += step) {
    power.push_back(std::norm(Z.dot(at.conjugate())) / W);  // dot conjugates its first argument
    at = at.cwiseProduct(turn);
  }
  return power;
}

// The lag of the largest power, between grid points (the parabola's vertex through its neighbours).
double PeakLag(const std::vector<double>& power, double from, double step) {
  const auto peak = static_cast<int>(std::max_element(power.begin(), power.end()) - power.begin());
  double tau = from + peak * step;
  if (peak > 0 && peak + 1 < static_cast<int>(power.size())) {
    const double a = power[static_cast<size_t>(peak - 1)], b = power[static_cast<size_t>(peak)],
                 c = power[static_cast<size_t>(peak + 1)];
    if (a - 2 * b + c < 0) tau += std::clamp(0.5 * (a - c) / (a - 2 * b + c), -0.5, 0.5) * step;
  }
  return tau;
}

// The noise of the lags' spectrum: its median over ln 2 (the mean of the exponential variate that
// |A|^2 / W is for noise alone).
double LagNoise(std::vector<double> power) {
  if (power.empty()) return 0;
  return MedianOf(&power) / std::log(2.0);
}

Disturbance DoubleHit(int excitation, double tau, std::complex<double> ripple, const RippleResiduals& r) {
  Disturbance hit;
  hit.kind = DisturbanceKind::kDoubleHit;
  hit.delay_s = tau;
  hit.f_hz = 1.0 / tau;
  hit.ripple = ripple;
  hit.excitation = excitation;
  hit.channels = r.names;
  hit.excess = std::abs(ripple);
  return hit;
}

// The strongest ripple of one excitation direction, if it stands out of the lags' noise.
std::optional<Disturbance> RippleCandidate(const FitData& d, const RippleResiduals& r, int excitation,
                                           const DisturbanceOptions& o) {
  const Lags lags = LagsOf(d);
  if (r.z.size() < 2 * kLevelHalfWidth || !(lags.hi > lags.lo)) return std::nullopt;
  const std::vector<double> power = LagPower(d, r, lags.lo, lags.hi, lags.step);
  const double noise = LagNoise(power), top = *std::max_element(power.begin(), power.end());
  if (!(noise > 0) || top < o.ripple_evidence * noise) return std::nullopt;
  const double tau = PeakLag(power, lags.lo, lags.step);
  const auto [A, W] = RippleSum(d, r, tau, [](size_t) { return true; });
  return DoubleHit(excitation, tau, A / W, r);
}

// The largest |A|^2 / W over the lags once the ripple a at tau is taken out of the residuals (z
// less a w exp(-i w tau): H less ref (1 + a exp(-i w tau))). A rebound leaves noise; a misfit that
// no modes make (an exponential window left uncorrected: the factor ((i w + sigma) / (i w))^2 on
// the receptance) spreads over many lags, and its strongest lag, taken out, leaves others as
// strong (eval15-18's false double hits, every one on such a test: 18 to 350 times the lags' noise
// left where the rebounds left 4 to 18).
double OtherLagPower(const FitData& d, const RippleResiduals& r, double tau, std::complex<double> a, const Lags& lags) {
  RippleResiduals rest = r;
  for (size_t k = 0; k < rest.z.size(); ++k) rest.z[k] -= a * rest.w[k] * std::polar(1.0, -d.omega[rest.line[k]] * tau);
  const std::vector<double> power = LagPower(d, rest, lags.lo, lags.hi, lags.step);
  return power.empty() ? 0.0 : *std::max_element(power.begin(), power.end());
}

// The ripple of the data as measured against an estimate made without it, at its lag (sought
// again within two resolutions of it), if it still stands out; and whether it is the same in both
// halves of the band. (Not per channel: a cross channel's ripple is that blow's share of its
// response, which the blow's scatter off its nominal direction changes far more than the driving
// point's; the driving-point channels, whose ripple is the blow's share of the force, hold most
// of the evidence.)
std::optional<Disturbance> RippleAgainst(const FitData& d, const RippleResiduals& r, const Disturbance& prior,
                                         const DisturbanceOptions& o) {
  const Lags lags = LagsOf(d);
  if (r.z.size() < 2 * kLevelHalfWidth || !(lags.hi > lags.lo)) return std::nullopt;
  const double noise = LagNoise(LagPower(d, r, lags.lo, lags.hi, 4 * lags.step));
  const double from = std::max(lags.lo, prior.delay_s - 16 * lags.step);
  const std::vector<double> power = LagPower(d, r, from, std::min(lags.hi, prior.delay_s + 16 * lags.step), lags.step);
  if (power.empty() || !(noise > 0)) return std::nullopt;
  const double top = *std::max_element(power.begin(), power.end());
  if (top < o.ripple_evidence * noise) return std::nullopt;
  const double tau = PeakLag(power, from, lags.step);
  const auto [A, W] = RippleSum(d, r, tau, [](size_t) { return true; });
  Disturbance hit = DoubleHit(prior.excitation, tau, A / W, r);
  const double mid = 0.5 * (d.f_hz[0] + d.f_hz[d.num_lines() - 1]);
  std::complex<double> half[2];
  for (int h = 0; h < 2; ++h) {
    const auto [a, w] = RippleSum(d, r, tau, [&](size_t k) { return (d.f_hz[r.line[k]] >= mid) == (h == 1); });
    if (!(w > 0) || std::norm(a) / w < o.ripple_half_evidence * noise) return hit;
    half[h] = a / w;
  }
  if (std::abs(half[0] - half[1]) > o.ripple_agreement * std::abs(hit.ripple)) return hit;
  // A rebound weaker than the blow, in one of the averages: |a| < 1 (dividing out a larger one
  // would divide by zero where 1 + a exp(-i w tau) vanishes); and one lag: with its ripple taken
  // out, no other lag stands out as a ripple must.
  hit.consistent = std::abs(hit.ripple) < 1 && OtherLagPower(d, r, tau, hit.ripple, lags) < o.ripple_evidence * noise;
  return hit;
}

bool IsAmplitudeDependence(const Disturbance& z) { return z.kind == DisturbanceKind::kAmplitudeDependence; }

}  // namespace

std::vector<Disturbance> FindCutDoubleHits(const FitData& data, const ModalEstimate& estimate,
                                           const EstimateWithout& estimate_without,
                                           const std::vector<Disturbance>& found, const DisturbanceOptions& o) {
  std::vector<Disturbance> hits;
  if (!estimate.ok() || data.num_lines() < 2 * kLevelHalfWidth + 1 || !HasCoherence(data)) return hits;
  const std::vector<int> lines = UndisturbedLines(data, found);
  for (int b = 0; b < 3; ++b)
    if (std::optional<Disturbance> hit = RippleCandidate(data, RippleResidualsOf(data, estimate, b, lines), b, o))
      hits.push_back(std::move(*hit));
  // The modal estimate takes a ripple near a mode into that mode's residue: the ripple is divided
  // out, the modes estimated again, and the ripple of the data as measured sought against them,
  // until it settles (each round leaves of the ripple what the residues took of it: a fifth at
  // first on the simulated rebounds of tests/diagnose, under 1 % after three).
  for (int round = 0; round < o.ripple_rounds && !hits.empty(); ++round) {
    const ModalEstimate without = estimate_without(hits);
    if (!without.ok()) return {};
    std::vector<Disturbance> next;
    for (const Disturbance& prior : hits)
      if (std::optional<Disturbance> hit =
              RippleAgainst(data, RippleResidualsOf(data, without, prior.excitation, lines), prior, o))
        next.push_back(std::move(*hit));
    hits = std::move(next);
  }
  std::erase_if(hits, [](const Disturbance& h) { return !h.consistent; });
  return hits;
}

FrfData WithoutRipples(const FrfData& data, const std::vector<Disturbance>& disturbances) {
  FrfData out = data;
  for (const Disturbance& z : disturbances) {
    if (z.kind != DisturbanceKind::kDoubleHit || z.excitation < 0 || z.excitation > 2) continue;
    for (FrfChannel& ch : out.channels) {
      if (ch.excitation != "xyz"[z.excitation]) continue;
      for (int l = 0; l < out.num_lines(); ++l)
        ch.values[l] /= 1.0 + z.ripple * std::polar(1.0, -2 * std::numbers::pi * out.freq_hz[l] * z.delay_s);
    }
  }
  return out;
}

std::vector<std::string> SpoiltChannels(const std::vector<Disturbance>& disturbances) {
  std::vector<std::string> names;
  for (const Disturbance& z : disturbances)
    if (z.kind == DisturbanceKind::kClipping) names.insert(names.end(), z.channels.begin(), z.channels.end());
  return names;
}

bool AnyAmplitudeDependence(const std::vector<Disturbance>& disturbances) {
  return std::any_of(disturbances.begin(), disturbances.end(), IsAmplitudeDependence);
}

bool OnlyAmplitudeDependence(const std::vector<Disturbance>& disturbances) {
  return !disturbances.empty() && std::all_of(disturbances.begin(), disturbances.end(), IsAmplitudeDependence);
}

FitData WithoutChannels(const FitData& data, const std::vector<std::string>& names) {
  FitData out = data;
  out.channels.clear();
  std::vector<Eigen::Index> kept;
  for (int c = 0; c < data.num_channels(); ++c)
    if (std::find(names.begin(), names.end(), data.channels[static_cast<size_t>(c)].name) == names.end()) {
      out.channels.push_back(data.channels[static_cast<size_t>(c)]);
      kept.push_back(c);
    }
  for (MeasuredMode& m : out.modes) {
    Eigen::VectorXcd r(static_cast<Eigen::Index>(kept.size()));
    for (size_t i = 0; i < kept.size(); ++i) r[static_cast<Eigen::Index>(i)] = m.residues[kept[i]];
    m.residues = r;
  }
  return out;
}

const char* ToString(DisturbanceKind k) {
  switch (k) {
    case DisturbanceKind::kForcedLine: return "forced_line";
    case DisturbanceKind::kClipping: return "clipping";
    case DisturbanceKind::kDoubleHit: return "double_hit";
    case DisturbanceKind::kAmplitudeDependence: return "amplitude_dependence";
  }
  return "?";
}

std::vector<Disturbance> FindDisturbances(const FitData& measured, const DisturbanceOptions& o, const FitData* record) {
  std::vector<Disturbance> found;
  if (measured.num_lines() < 2 * kLevelHalfWidth + 1 || !HasCoherence(measured)) return found;
  // Clipped channels first: the lines are looked for in the others, in the fit's band, with every
  // line of the file around them: a vibration below the band lowers the coherence where the band
  // would start, and so moves that start above it; its harmonic in the band then has its
  // fundamental outside, where FindFundamental looks for it (at the harmonics' lower factor, its
  // frequency being known). Lines below the band are not searched on their own: noise dominates
  // there, and chance raises a channel of each blow beyond the factor now and then (a foundation
  // trial of eval10 had Hxx and Hxy at 11 times at 13 Hz, the band starting at 18.75 Hz).
  const std::optional<Disturbance> clip = FindClipping(measured, o, record ? *record : measured);
  const FitData& searched = record && HasCoherence(*record) ? *record : measured;
  FitData d = clip ? WithoutChannels(searched, clip->channels) : searched;
  d.modes = measured.modes;
  if (d.num_channels() == 0) {  // every channel clipped: none left to look for lines in
    if (clip) found.push_back(*clip);
    return found;
  }
  const Eigen::MatrixXd logn = LogIncoherentPower(d);
  const Eigen::MatrixXd q = Excess(logn);
  const LineEvidence e = Evidence(d, q);
  const Eigen::VectorXd& s = e.z;
  const double df = d.f_hz[1] - d.f_hz[0];
  const double band_lo = measured.f_hz[0];
  for (int l = 0; l < d.num_lines(); ++l) {
    if (d.f_hz[l] < band_lo || !(s[l] > o.evidence && e.excess[l] > std::log(o.factor))) continue;
    bool local_max = true;  // the strongest line within the peak's leakage
    for (int k = std::max(0, l - kPeakHalfWidth); k <= std::min(d.num_lines() - 1, l + kPeakHalfWidth); ++k)
      if (s[k] > s[l] || (s[k] == s[l] && k < l)) local_max = false;
    // Within a mode's band only a line narrower than the mode (a vibration under a resonance).
    if (!local_max || (NearMode(d, d.f_hz[l], o.mode_guard) && !NarrowerThanTheModes(d, logn, l, o))) continue;
    Disturbance line = MakeLine(d, q, e, l, o);
    // A vibration shows in both excitations' channels of an axis.
    if (line.channels.size() < 2 || !InEveryRecordOfAnAxis(d, q, l, o)) continue;
    const auto fundamental =
        std::find_if(found.begin(), found.end(), [&](const Disturbance& f) { return IsHarmonicOf(f, line.f_hz, df); });
    if (fundamental != found.end()) continue;  // its harmonics are collected below
    found.push_back(line);
  }
  for (Disturbance& line : found) FindFundamental(d, q, e, o, &line);
  // Lines that turn out the same fundamental or its harmonics are collected with it.
  std::sort(found.begin(), found.end(), [](const Disturbance& a, const Disturbance& b) { return a.f_hz < b.f_hz; });
  std::vector<Disturbance> merged;
  for (const Disturbance& line : found)
    if (std::none_of(merged.begin(), merged.end(), [&](const Disturbance& f) {
          return std::abs(f.f_hz - line.f_hz) < 1.5 * df || IsHarmonicOf(f, line.f_hz, df);
        }))
      merged.push_back(line);
  found = std::move(merged);
  for (Disturbance& line : found) {
    FindHarmonics(d, q, e, o, &line);
    line.bands_hz.emplace_back(line.f_hz - o.set_aside_hz, line.f_hz + o.set_aside_hz);
    for (double h : line.harmonics_hz) line.bands_hz.emplace_back(h - o.set_aside_hz, h + o.set_aside_hz);
  }
  if (clip) found.push_back(*clip);
  for (Disturbance& z : FindAmplitudeDependence(d, logn, o, found)) found.push_back(std::move(z));
  return found;
}

std::vector<int> UndisturbedLines(const FitData& data, const std::vector<Disturbance>& disturbances) {
  std::vector<int> lines;
  for (int l = 0; l < data.num_lines(); ++l) {
    bool spoilt = false;
    for (const Disturbance& dist : disturbances)
      for (const auto& [lo, hi] : dist.bands_hz) spoilt = spoilt || (data.f_hz[l] >= lo && data.f_hz[l] <= hi);
    if (!spoilt) lines.push_back(l);
  }
  return lines;
}

}  // namespace identify
