#include "identify/simulate/hammer_test.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <random>
#include <unsupported/Eigen/FFT>
#include <unsupported/Eigen/MatrixFunctions>

#include "identify/common/diagnostics.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
// Seeds of the impacts: direction * kDirectionStride + average, a prime stride so that no two
// (direction, average) pairs share one.
constexpr std::uint64_t kDirectionStride = 1000003;
// A blow keeps at least this fraction of the nominal peak force, and a pulse at least this
// fraction of the nominal duration, whatever their random spread draws.
constexpr double kMinPeakFactor = 0.1, kMinPulseFactor = 0.2;
// An amplitude-dependent joint's exponent at most: a blow 10 % harder then softens it by a quarter.
constexpr double kMaxAmplitudeExponent = 3.0;

// SplitMix64 (Steele, Lea, Flood 2014): turns (seed, direction, average) into independent seeds.
std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Standard normal deviates by Box-Muller on std::mt19937_64 (whose output the standard fixes;
// std::normal_distribution's is implementation-defined, which would break determinism across
// platforms).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(Uniform())), phi = 2.0 * kPi * Uniform();
    spare_ = r * std::sin(phi);
    has_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

double BesselI0(double x) {  // power series; converges fast for the Kaiser betas used here
  double sum = 1.0, term = 1.0;
  for (int k = 1; k < 200; ++k) {
    term *= (x / (2.0 * k)) * (x / (2.0 * k));
    sum += term;
    if (term < 1e-17 * sum) break;
  }
  return sum;
}

int DirectionIndex(char c) { return c == 'x' ? 0 : c == 'y' ? 1 : 2; }

// Everything that depends on the model and the options but not on the impact. The "analog"
// world is the model's state plus the analog anti-aliasing pre-filters of the four channels
// (load cell, accelerometer x, y, z): Butterworth of order 4 at a quarter of the fine grid's
// Nyquist frequency, the same on every channel, so that the fine grid's samples carry no alias
// of the pulse's kinks; the linear-phase FIR then decimates to the analyser rate.
struct Rig {
  StateSpaceModel ss;
  int ns = 0;              // model states
  int nz = 0;              // model + 16 filter states
  Eigen::MatrixXd A_free;  // nz x nz, force zero
  Eigen::MatrixXd Ca, Da;  // accelerometer rows (sensor axes) of C and D
  Eigen::Vector4d e_in;    // filter input vector
  Eigen::MatrixXd C_meas;  // 4 x nz: the filtered channels (force, a_1, a_2, a_3)
  Eigen::MatrixXd Cf;      // C_meas through the FIR window of a free response
  Eigen::MatrixXd Phi_fine, Phi_coarse;
  Eigen::VectorXd taps;  // 2H + 1
  int H = 0, q = 0, N = 0;
  double dt = 0, delta = 0;
  double state_scale = 1.0;  // the model's states are carried as state_scale x
};

// Fourth-order Butterworth low-pass at w [rad/s] as two biquads, in states scaled so that every
// entry is of order w (the matrix exponential's scaling and squaring stays accurate):
// s1' = w r1, r1' = w (u - s1) - (w / Q1) r1, then the same with (s3, r2) driven by s1; unit gain
// at DC; the output is s3. The input vector is (0, w, 0, 0).
Eigen::Matrix4d PreFilter(double w) {
  const double Q1 = 0.54119610014619701, Q2 = 1.3065629648763766;  // 1 / (2 cos(k pi / 8)), k = 1, 3
  Eigen::Matrix4d F = Eigen::Matrix4d::Zero();
  F(0, 1) = w;
  F(1, 0) = -w;
  F(1, 1) = -w / Q1;
  F(2, 3) = w;
  F(3, 2) = -w;
  F(3, 3) = -w / Q2;
  F(3, 0) = w;
  return F;
}

Rig MakeRig(const ChainModel& model, const Mbk& mbk, const HammerTestOptions& o, double pass, double stop,
            double attenuation_db) {
  Rig rig;
  rig.ss = RealiseStateSpace(model, mbk, o.hysteresis);
  rig.ns = rig.ss.num_states();
  rig.nz = rig.ns + 16;
  rig.q = o.oversampling;
  rig.N = o.block_size;
  rig.dt = 1.0 / o.sample_rate_hz;
  rig.delta = rig.dt / rig.q;
  rig.taps = AntiAliasingFilter(o.sample_rate_hz * rig.q, pass, stop, attenuation_db);
  rig.H = static_cast<int>(rig.taps.size() - 1) / 2;
  const Eigen::Matrix3d Rt = mbk.R_sensor.transpose();
  rig.Ca = Rt * rig.ss.C.middleRows(kAccelerationRow, 3);
  rig.Da = Rt * rig.ss.D.middleRows(kAccelerationRow, 3);
  const double w_filter = 2.0 * kPi * o.sample_rate_hz * rig.q / 8.0;
  const Eigen::Matrix4d F = PreFilter(w_filter);
  rig.e_in = Eigen::Vector4d(0, w_filter, 0, 0);
  const int ns = rig.ns;
  // The model's states enter the analog world scaled by c (x' = c x), so that the accelerometer
  // filters' coupling Ca / c is of order one like everything else in the block matrix.
  rig.state_scale = std::max(1e-300, rig.Ca.cwiseAbs().maxCoeff());
  rig.A_free = Eigen::MatrixXd::Zero(rig.nz, rig.nz);
  rig.A_free.topLeftCorner(ns, ns) = rig.ss.A;
  rig.C_meas = Eigen::MatrixXd::Zero(4, rig.nz);
  for (int c = 0; c < 4; ++c) {  // channel 0: load cell (input p, zero here), 1-3: accelerometer
    const int at = ns + 4 * c;
    rig.A_free.block(at, at, 4, 4) = F;
    if (c > 0) rig.A_free.block(at, 0, 4, ns) = rig.e_in * rig.Ca.row(c - 1) / rig.state_scale;
    rig.C_meas(c, at + 2) = 1.0;
  }
  rig.Phi_fine = (rig.A_free * rig.delta).exp();
  rig.Phi_coarse = (rig.A_free * rig.dt).exp();
  rig.Cf = Eigen::MatrixXd::Zero(4, rig.nz);
  Eigen::MatrixXd CP = rig.C_meas;
  for (int j = 0; j <= 2 * rig.H; ++j) {  // z(t_k) = sum_j h_j C Phi^j z(t_k - H delta), h symmetric
    rig.Cf += rig.taps[j] * CP;
    CP = CP * rig.Phi_fine;
  }
  return rig;
}

// One impact, noise-free: analyser samples of the load cell and the accelerometer.
void SimulateImpact(const Rig& rig, double t0, double T, double P, const Eigen::Vector3d& d, Eigen::VectorXd* force,
                    Eigen::MatrixXd* response) {
  const int ns = rig.ns, nz = rig.nz, q = rig.q, H = rig.H, N = rig.N;
  const double delta = rig.delta;
  const double omega = kPi / T;
  // The analog world plus a harmonic oscillator (w1, w2) = (sin, cos) of the pulse: the force
  // at P is P w1 d, the load cell reads P w1.
  Eigen::MatrixXd Aaug = Eigen::MatrixXd::Zero(nz + 2, nz + 2);
  Aaug.topLeftCorner(nz, nz) = rig.A_free;
  Aaug.block(0, nz, ns, 1) = rig.ss.B * (P * rig.state_scale * d);
  Aaug.block(ns, nz, 4, 1) = rig.e_in * P;
  const Eigen::Vector3d direct = rig.Da * (P * d);
  for (int c = 1; c < 4; ++c) Aaug.block(ns + 4 * c, nz, 4, 1) = rig.e_in * direct[c - 1];
  Aaug(nz, nz + 1) = omega;
  Aaug(nz + 1, nz) = -omega;
  const double te = t0 + T;
  const int ia = static_cast<int>(std::ceil(t0 / delta - 1e-9));
  const int ib = static_cast<int>(std::floor(te / delta + 1e-9));
  const int kstar = (ib + 1 + H + q - 1) / q;  // first coarse sample whose FIR window follows the pulse
  const int ihi = std::max((kstar - 1) * q + H, kstar * q - H);
  const int nf = ihi - ia + 1;
  Eigen::MatrixXd y(4, nf);
  Eigen::VectorXd zs = Eigen::VectorXd::Zero(nz);  // state at fine index kstar q - H

  Eigen::VectorXd z = Eigen::VectorXd::Zero(nz + 2);
  z[nz + 1] = 1.0;
  z = (Aaug * (ia * delta - t0)).exp() * z;
  const Eigen::MatrixXd Eaug = (Aaug * delta).exp();
  Eigen::VectorXd x;  // the analog world after the pulse
  for (int i = ia; i <= ihi; ++i) {
    if (i <= ib) x = z.head(nz);
    y.col(i - ia) = rig.C_meas * x;
    if (i == kstar * q - H) zs = x;
    if (i < ib) {
      z = Eaug * z;
    } else if (i == ib) {  // to the pulse's end exactly, where the oscillator stops, then free
      const Eigen::VectorXd ze = (Aaug * (te - ib * delta)).exp() * z;
      x = (rig.A_free * ((ib + 1) * delta - te)).exp() * ze.head(nz);
    } else {
      x = rig.Phi_fine * x;
    }
  }

  force->setZero(N);
  response->setZero(N, 3);
  for (int k = 0; k < std::min(kstar, N); ++k) {
    const int c = k * q;  // fine index of the sample
    if (c + H < ia) continue;
    Eigen::Vector4d acc = Eigen::Vector4d::Zero();
    for (int m = -H; m <= H; ++m) {
      const int i = c - m;
      if (i < ia || i > ihi) continue;
      acc += rig.taps[m + H] * y.col(i - ia);
    }
    (*force)[k] = acc[0];
    response->row(k) = acc.tail(3).transpose();
  }
  for (int k = kstar; k < N; ++k) {
    const Eigen::Vector4d v = rig.Cf * zs;
    (*force)[k] = v[0];
    response->row(k) = v.tail(3).transpose();
    zs = rig.Phi_coarse * zs;
  }
}

}  // namespace

std::string HammerTestOptions::Validate() const {
  auto bad = [](const char* field, double v, const char* rule) {
    return fmt::format("{} = {} violates {}", field, v, rule);
  };
  if (impacts.empty()) return "impacts is empty; expected one or more of x, y, z";
  for (size_t i = 0; i < impacts.size(); ++i) {
    if (impacts[i] != 'x' && impacts[i] != 'y' && impacts[i] != 'z')
      return fmt::format("impacts[{}] = '{}' violates impacts in {{x, y, z}}", i, impacts[i]);
    for (size_t j = 0; j < i; ++j)
      if (impacts[j] == impacts[i]) return fmt::format("impacts lists '{}' twice", impacts[i]);
  }
  if (averages < 1 || averages > 10000) return bad("averages", averages, "1 <= averages <= 10000");
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz))
    return bad("sample_rate_hz", sample_rate_hz, "sample_rate_hz > 0");
  if (block_size < 16 || block_size % 2 != 0 || block_size > (1 << 22))
    return bad("block_size", block_size, "block_size even, 16 <= block_size <= 4194304");
  if (lines < 1 || 2 * lines >= block_size)
    return bad("lines", lines, "1 <= lines < block_size / 2 (room for the anti-aliasing filter's transition)");
  if (oversampling < 2 || oversampling > 256) return bad("oversampling", oversampling, "2 <= oversampling <= 256");
  const double record = block_size / sample_rate_hz;
  if (!(trigger_delay_s >= 0) || trigger_delay_s > 0.5 * record)
    return bad("trigger_delay_s", trigger_delay_s, "0 <= trigger_delay_s <= half the record");
  if (!(peak_force_n > 0) || !std::isfinite(peak_force_n)) return bad("peak_force_n", peak_force_n, "peak_force_n > 0");
  if (!(peak_force_spread >= 0 && peak_force_spread <= 0.5))
    return bad("peak_force_spread", peak_force_spread, "0 <= peak_force_spread <= 0.5");
  const double fine = 1.0 / (sample_rate_hz * oversampling);
  if (!(pulse_duration_s >= 10 * fine) || pulse_duration_s > 0.1 * record)
    return bad("pulse_duration_s", pulse_duration_s,
               "10 fine steps (10 / (sample_rate_hz oversampling)) <= pulse_duration_s <= a tenth of the record");
  if (!(pulse_duration_spread >= 0 && pulse_duration_spread <= 0.3))
    return bad("pulse_duration_spread", pulse_duration_spread, "0 <= pulse_duration_spread <= 0.3");
  if (!(blow_deviation_deg >= 0 && blow_deviation_deg <= 30))
    return bad("blow_deviation_deg", blow_deviation_deg, "0 <= blow_deviation_deg <= 30");
  if (!(force_noise_n >= 0) || !std::isfinite(force_noise_n))
    return bad("force_noise_n", force_noise_n, "force_noise_n >= 0");
  if (!(accel_noise >= 0) || !std::isfinite(accel_noise)) return bad("accel_noise", accel_noise, "accel_noise >= 0");
  if (!(force_window_pre_s >= 0) || !(force_window_post_s > 0) || !(force_window_taper_s >= 0) ||
      2 * force_window_taper_s > force_window_pre_s + force_window_post_s)
    return fmt::format(
        "force window (pre {} s, post {} s, taper {} s) violates pre >= 0, post > 0, 0 <= 2 taper <= pre + post",
        force_window_pre_s, force_window_post_s, force_window_taper_s);
  if (force_window_post_s < pulse_duration_s * (1 + 3 * pulse_duration_spread))
    return bad("force_window_post_s", force_window_post_s, "force_window_post_s > the longest pulse");
  if (!(exp_window_tau_s >= 0) || !std::isfinite(exp_window_tau_s))
    return bad("exp_window_tau_s", exp_window_tau_s, "exp_window_tau_s >= 0 (0: no exponential window)");
  if (std::string h = hysteresis.Validate(); !h.empty()) return h;
  if (std::string d = disturbance.Validate(block_size / sample_rate_hz, 0.5 * sample_rate_hz); !d.empty()) return d;
  if (disturbance.double_hit_average >= averages)
    return fmt::format("disturbance.double_hit_average = {} violates double_hit_average < averages = {}",
                       disturbance.double_hit_average, averages);
  return {};
}

std::string TestDisturbance::Validate(double record_s, double nyquist_hz) const {
  if (!(forced_hz >= 0) || forced_hz >= nyquist_hz)
    return fmt::format("disturbance.forced_hz = {} violates 0 <= forced_hz < {} Hz (Nyquist)", forced_hz, nyquist_hz);
  if (!forced_amplitude.allFinite() || (forced_amplitude.array() < 0).any())
    return "disturbance.forced_amplitude violates finite amplitudes >= 0";
  if (!(harmonic_ratio >= 0) || !std::isfinite(harmonic_ratio))
    return fmt::format("disturbance.harmonic_ratio = {} violates harmonic_ratio >= 0", harmonic_ratio);
  if (double_hit_average >= 0 &&
      (!(double_hit_delay_s > 0) || double_hit_delay_s > 0.5 * record_s || !(double_hit_ratio > 0)))
    return fmt::format("disturbance double hit (delay {} s, ratio {}) violates 0 < delay <= half the record, ratio > 0",
                       double_hit_delay_s, double_hit_ratio);
  if (clip_channel < -1 || clip_channel > 2)
    return fmt::format("disturbance.clip_channel = {} violates clip_channel in {{-1, 0, 1, 2}}", clip_channel);
  if (clip_channel >= 0 && !(clip_level > 0 && clip_level <= 1))
    return fmt::format("disturbance.clip_level = {} violates 0 < clip_level <= 1", clip_level);
  if (amplitude_dof < -1)
    return fmt::format("disturbance.amplitude_dof = {} violates amplitude_dof >= -1", amplitude_dof);
  if (amplitude_dof >= 0 && !(amplitude_exponent > 0 && amplitude_exponent <= kMaxAmplitudeExponent))
    return fmt::format("disturbance.amplitude_exponent = {} violates 0 < exponent <= {}", amplitude_exponent,
                       kMaxAmplitudeExponent);
  return {};
}

Eigen::VectorXd AntiAliasingFilter(double fine_rate_hz, double pass_hz, double stop_hz, double attenuation_db) {
  const double dw = 2.0 * kPi * (stop_hz - pass_hz) / fine_rate_hz;
  const double A = attenuation_db;
  const double beta = A > 50 ? 0.1102 * (A - 8.7) : A >= 21 ? 0.5842 * std::pow(A - 21, 0.4) + 0.07886 * (A - 21) : 0.0;
  const int H = static_cast<int>(std::ceil((A - 8.0) / (2.285 * dw) / 2.0));
  const double fc = 0.5 * (pass_hz + stop_hz) / fine_rate_hz;  // cycles per fine sample
  Eigen::VectorXd h(2 * H + 1);
  const double i0 = BesselI0(beta);
  for (int m = -H; m <= H; ++m) {
    const double r = static_cast<double>(m) / H;
    const double window = BesselI0(beta * std::sqrt(std::max(0.0, 1.0 - r * r))) / i0;
    const double sinc = m == 0 ? 2.0 * fc : std::sin(2.0 * kPi * fc * m) / (kPi * m);
    h[m + H] = sinc * window;
  }
  return h / h.sum();
}

FrfData SimulateHammerTest(const ChainModel& model, const HammerTestOptions& options,
                           std::vector<ImpactRecord>* records) {
  const auto params = ListParameters(model);
  return SimulateHammerTest(model, AssembleMbk(model, params, StartValues(params)), options, records);
}

namespace {

// The analyser's windows. A window decay in the model is a test whose exponential window is not
// corrected.
struct Windows {
  double tau = 0.0;  // exponential window time constant [s] (0: none)
  bool model_decay = false;
  bool correct = false;  // the exponential window is undone on H1
  Eigen::VectorXd exp, force;
};

Windows WindowsOf(const Mbk& mbk, const HammerTestOptions& o, const Rig& rig) {
  Windows w;
  w.model_decay = mbk.window_decay > 0;
  w.tau = w.model_decay ? 1.0 / mbk.window_decay : o.exp_window_tau_s;
  w.correct = !w.model_decay && w.tau > 0 && o.exp_window_correction;
  const int N = rig.N;
  w.exp.resize(N);
  w.force.resize(N);
  const double t0 = o.trigger_delay_s;
  const double open = t0 - o.force_window_pre_s, close = t0 + o.force_window_post_s, taper = o.force_window_taper_s;
  for (int n = 0; n < N; ++n) {
    const double t = n * rig.dt;
    w.exp[n] = w.tau > 0 ? std::exp(-t / w.tau) : 1.0;
    double f = 0.0;  // flat on [open, close], half-cosine tapers outside
    if (t >= open && t <= close)
      f = 1.0;
    else if (taper > 0 && t < open && t > open - taper)
      f = 0.5 * (1.0 + std::cos(kPi * (open - t) / taper));
    else if (taper > 0 && t > close && t < close + taper)
      f = 0.5 * (1.0 + std::cos(kPi * (t - close) / taper));
    w.force[n] = f;
  }
  return w;
}

// The half spectrum (bins 0..N/2) of real records of N samples.
class HalfSpectrum {
 public:
  explicit HalfSpectrum(int N) : N_(N), buffer_(static_cast<size_t>(N)) {
    fft_.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  }
  int bins() const { return N_ / 2 + 1; }
  void Forward(const Eigen::VectorXd& v, Eigen::VectorXcd* out) {
    for (int n = 0; n < N_; ++n) buffer_[static_cast<size_t>(n)] = v[n];
    fft_.fwd(spectrum_, buffer_);
    *out = Eigen::Map<Eigen::VectorXcd>(spectrum_.data(), bins());
  }
  // The impulse response of H1 times exp(+lag / tau). The last quarter of the block is taken as
  // negative lags (there a causal response has nothing but the acausal ringing of the band-limited
  // H1 and noise, which exp(+t / tau) at t near the block's end would amplify up to e^(T / tau)
  // times); the true response beyond 3/4 of the block, damped by the window, is below 1e-6 of its
  // start for any mode with decay rate above 3 / T.
  void UndoExponentialWindow(double tau, double dt, Eigen::VectorXcd* H1) {
    std::vector<cd> half(H1->data(), H1->data() + bins());
    std::vector<double> h;
    fft_.inv(h, half);
    const int negative = N_ / 4;
    for (int n = 0; n < N_; ++n) {
      const double lag = (n < N_ - negative ? n : n - N_) * dt;
      h[static_cast<size_t>(n)] *= std::exp(lag / tau);
    }
    fft_.fwd(spectrum_, h);
    *H1 = Eigen::Map<Eigen::VectorXcd>(spectrum_.data(), bins());
  }

 private:
  int N_;
  Eigen::FFT<double> fft_;
  std::vector<double> buffer_;
  std::vector<cd> spectrum_;
};

// The test's disturbances on one impact's noise-free records, with random numbers of their own (an
// undisturbed test is the same bit for bit with or without this code).
void Disturb(const HammerTestOptions& o, const Rig& rig, double T, double P, const Eigen::Vector3d& d, char dir,
             int avg, Eigen::VectorXd* force, Eigen::MatrixXd* resp) {
  constexpr std::uint64_t kDisturbanceSeed = 0x9e3779b97f4a7c15ULL;
  const TestDisturbance& z = o.disturbance;
  if (avg == z.double_hit_average) {  // the load cell sees the second blow too
    Eigen::VectorXd f2;
    Eigen::MatrixXd r2;
    SimulateImpact(rig, o.trigger_delay_s + z.double_hit_delay_s, T, z.double_hit_ratio * P, d, &f2, &r2);
    *force += f2;
    *resp += r2;
  }
  if (z.clip_channel >= 0) {
    const double level = z.clip_level * resp->col(z.clip_channel).cwiseAbs().maxCoeff();
    resp->col(z.clip_channel) = resp->col(z.clip_channel).cwiseMax(-level).cwiseMin(level);
  }
  if (z.forced_hz > 0) {
    Gaussian g(
        SplitMix64(kDisturbanceSeed ^ o.seed ^ SplitMix64(static_cast<std::uint64_t>(dir) * kDirectionStride + avg)));
    const double phi = 2.0 * kPi * g.Uniform(), phi2 = 2.0 * kPi * g.Uniform();
    for (int n = 0; n < resp->rows(); ++n) {
      const double wt = 2.0 * kPi * z.forced_hz * n * rig.dt;
      const double s = std::sin(wt + phi) + z.harmonic_ratio * std::sin(2.0 * wt + phi2);
      resp->row(n) += s * z.forced_amplitude.transpose();
    }
  }
}

// The auto and cross spectra of one impact direction, summed over its averages.
struct DirectionSpectra {
  Eigen::VectorXd Sff;   // force
  Eigen::MatrixXcd Sfa;  // force -> acceleration x, y, z
  Eigen::MatrixXd Saa;   // acceleration x, y, z
};

// The rig a blow of s times the nominal peak force meets (the nominal one unless a joint depends
// on the amplitude).
using RigAt = std::function<Rig(double s)>;

// The blows along `dir`, averaged: each scatters about the mean direction (the nominal one, tilted
// by the model's blow angles where it has them) by a Rayleigh angle of RMS blow_deviation_deg, with
// its own peak force and duration, and the sensors add their noise.
DirectionSpectra AverageDirection(const Mbk& mbk, const HammerTestOptions& o, const Rig& rig, const RigAt& rig_at,
                                  const Windows& windows, char dir, HalfSpectrum* spectrum,
                                  std::vector<ImpactRecord>* records) {
  const int N = rig.N, bins = spectrum->bins();
  const double deviation_rms = o.blow_deviation_deg * kPi / 180.0;
  const Eigen::Vector3d nominal = mbk.D_blow.col(DirectionIndex(dir)).normalized();
  const Eigen::Vector3d next = Eigen::Vector3d::Unit((DirectionIndex(dir) + 1) % 3);
  const Eigen::Vector3d e1 = (next - next.dot(nominal) * nominal).normalized();
  const Eigen::Vector3d e2 = nominal.cross(e1);
  DirectionSpectra sp{Eigen::VectorXd::Zero(bins), Eigen::MatrixXcd::Zero(bins, 3), Eigen::MatrixXd::Zero(bins, 3)};
  for (int avg = 0; avg < o.averages; ++avg) {
    Gaussian g(SplitMix64(o.seed ^ SplitMix64(static_cast<std::uint64_t>(dir) * kDirectionStride + avg)));
    const double P = o.peak_force_n * std::max(kMinPeakFactor, 1.0 + o.peak_force_spread * g.Next());
    const double T = o.pulse_duration_s * std::clamp(1.0 + o.pulse_duration_spread * g.Next(), kMinPulseFactor,
                                                     1.0 + 3 * o.pulse_duration_spread);
    // Rayleigh angle with E[theta^2] = deviation_rms^2, uniform azimuth.
    const double theta = deviation_rms / std::sqrt(2.0) * std::sqrt(-2.0 * std::log(g.Uniform()));
    const double phi = 2.0 * kPi * g.Uniform();
    const Eigen::Vector3d d =
        (std::cos(theta) * nominal + std::sin(theta) * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized();
    Eigen::VectorXd force;
    Eigen::MatrixXd resp;
    const Rig blow_rig = o.disturbance.amplitude_dof >= 0 ? rig_at(P / o.peak_force_n) : Rig{};
    const Rig& r = o.disturbance.amplitude_dof >= 0 ? blow_rig : rig;
    SimulateImpact(r, o.trigger_delay_s, T, P, d, &force, &resp);
    if (o.disturbance.any()) Disturb(o, r, T, P, d, dir, avg, &force, &resp);
    for (int n = 0; n < N; ++n) force[n] += o.force_noise_n * g.Next();
    for (int c = 0; c < 3; ++c)
      for (int n = 0; n < N; ++n) resp(n, c) += o.accel_noise * g.Next();
    if (records) records->push_back({dir, d, P, T, force, resp});

    Eigen::VectorXcd F, A;
    spectrum->Forward(force.cwiseProduct(windows.force).cwiseProduct(windows.exp), &F);
    sp.Sff += F.cwiseAbs2();
    for (int c = 0; c < 3; ++c) {
      spectrum->Forward(resp.col(c).cwiseProduct(windows.exp), &A);
      sp.Sfa.col(c) += F.conjugate().cwiseProduct(A);
      sp.Saa.col(c) += A.cwiseAbs2();
    }
  }
  return sp;
}

// The channel of response direction c for the blows along `dir`: H1 (the exponential window
// undone where asked), converted from accelerance, and the coherence, on lines 1..lines.
FrfChannel ChannelOf(const ChainModel& model, const HammerTestOptions& o, const Rig& rig, const Windows& windows,
                     const DirectionSpectra& sp, char dir, int c, HalfSpectrum* spectrum) {
  Eigen::VectorXcd H1 = sp.Sfa.col(c).cwiseQuotient(sp.Sff.cast<cd>());
  if (windows.correct) spectrum->UndoExponentialWindow(windows.tau, rig.dt, &H1);
  const double df = o.frequency_resolution_hz();
  FrfChannel ch;
  const char resp_dir = "xyz"[c];
  ch.name = std::string("H") + resp_dir + dir;
  ch.response = resp_dir;
  ch.excitation = dir;
  ch.response_dof = model.point(model.measurement_point).name + ":" + resp_dir;
  ch.excitation_dof = model.point(model.measurement_point).name + ":" + dir;
  ch.values.resize(o.lines);
  ch.coherence.resize(o.lines);
  for (int l = 0; l < o.lines; ++l) {
    const double w = 2.0 * kPi * df * (l + 1);
    ch.values[l] = H1[l + 1] / (-w * w);
    const double den = sp.Sff[l + 1] * sp.Saa(l + 1, c);
    ch.coherence[l] = den > 0 ? std::clamp(std::norm(sp.Sfa(l + 1, c)) / den, 0.0, 1.0) : 0.0;
  }
  return ch;
}

// The header keys of shared/data/droop_rein/frf.csv.
void MeasurementHeader(const ChainModel& model, const HammerTestOptions& o, const Windows& windows, FrfData* data) {
  std::string excitation_dirs;
  for (size_t e = 0; e < o.impacts.size(); ++e) excitation_dirs += (e ? " " : "") + std::string(1, o.impacts[e]);
  const Eigen::Vector3d P = model.point(model.measurement_point).position;
  data->header = {
      {"format", "frf-csv/1"},
      {"machine", model.name},
      {"point", model.point(model.measurement_point).name + " (force and acceleration both at this point)"},
      {"point_xyz_m", fmt::format("{:.3f} {:.3f} {:.3f}", P.x(), P.y(), P.z())},
      {"quantity", "receptance"},
      {"units", "m/N"},
      {"convention", "H_ab = displacement along a / force along b; exp(+i w t) time dependence"},
      {"excitation_directions", excitation_dirs},
      {"response_directions", "x y z"},
      {"estimator", "H1"},
      {"averages", std::to_string(o.averages)},
      {"excitation", fmt::format("impact hammer, half-sine pulse {:.3g} ms (spread {:.3g} %), peak {:.4g} N (spread "
                                 "{:.3g} %), blow {:.3g} deg RMS off its nominal direction",
                                 1e3 * o.pulse_duration_s, 100 * o.pulse_duration_spread, o.peak_force_n,
                                 100 * o.peak_force_spread, o.blow_deviation_deg)},
      {"window", fmt::format("force: rectangular {:.4g} ms before to {:.4g} ms after the trigger, {:.3g} ms cosine "
                             "taper outside each edge; {}",
                             1e3 * o.force_window_pre_s, 1e3 * o.force_window_post_s, 1e3 * o.force_window_taper_s,
                             windows.tau > 0 ? "exponential exp(-t/tau) on force and response from the record start"
                                             : "no exponential window")}};
}

// The header keys of the analyser's set-up: windows, sampling, lines, coherence.
void AnalyserHeader(const HammerTestOptions& o, const Windows& windows, FrfData* data) {
  auto& h = data->header;
  const double tau = windows.tau;
  const double df = o.frequency_resolution_hz();
  if (tau > 0) {
    h.emplace_back("exp_window_tau_s", fmt::format("{:.6g}", tau));
    if (windows.correct)
      h.emplace_back(
          "exp_window_correction",
          "applied (H1 impulse response multiplied by exp(+t/tau) before the FFT, t the lag; the last quarter "
          "of the block taken as negative lags)");
    else
      h.emplace_back("exp_window_correction",
                     fmt::format("none (every pole's decay rate is increased by 1/tau = {:.6g} 1/s{})", 1.0 / tau,
                                 windows.model_decay ? ": the model's observation.window_decay" : ""));
  }
  h.emplace_back("trigger_delay_s", fmt::format("{:.6g}", o.trigger_delay_s));
  h.emplace_back("sample_rate_hz", fmt::format("{:.6g}", o.sample_rate_hz));
  h.emplace_back("block_size", std::to_string(o.block_size));
  h.emplace_back("frequency_resolution_hz", fmt::format("{:.6g}", df));
  h.emplace_back("lines", std::to_string(o.lines));
  h.emplace_back("frequency_range_hz", fmt::format("{:.6g} {:.6g}", df, df * o.lines));
  h.emplace_back("conversion", "accelerance / -(2 pi f)^2");
  if (windows.correct) {
    // Multiplying the impulse response by exp(+t/tau) undoes the window on the noise as well:
    // the corrected FRF's random error exceeds the one the windowed coherence implies by
    // sqrt(positive lags / sum_n exp(-2 t_n / tau)).
    double sum = 0;
    for (Eigen::Index n = 0; n < windows.exp.size(); ++n) sum += windows.exp[n] * windows.exp[n];
    h.emplace_back("coherence", fmt::format("ordinary coherence force -> response channel, windowed spectra over the "
                                            "averages (before the exponential-window correction, which raises the "
                                            "random error {:.3g} times above what the coherence implies)",
                                            std::sqrt(0.75 * o.block_size / sum)));
  } else {
    h.emplace_back("coherence", "ordinary coherence force -> response channel, windowed spectra over the averages");
  }
}

// The header keys of how the data were made: the model, seed, noise, filters and the model's
// observation and joint effects.
void SimulationHeader(const ChainModel& model, const Mbk& mbk, const HammerTestOptions& o, const Rig& rig, double pass,
                      double stop, double attenuation_db, FrfData* data) {
  auto& h = data->header;
  h.emplace_back("source",
                 fmt::format("synthetic virtual hammer test (identify simulate: exact state-space response of "
                             "model '{}', anti-aliasing, sensor noise, seed {})",
                             model.name, o.seed));
  h.emplace_back("simulation_model", model.source_file.empty() ? model.name : model.source_file);
  h.emplace_back("simulation_seed", std::to_string(o.seed));
  h.emplace_back("simulation_noise", fmt::format("white Gaussian per analyser sample: force {:.4g} N RMS, each "
                                                 "acceleration channel {:.4g} m/s^2 RMS",
                                                 o.force_noise_n, o.accel_noise));
  h.emplace_back(
      "simulation_anti_aliasing",
      fmt::format(
          "analog 4th-order Butterworth at {:.6g} Hz, then a linear-phase Kaiser FIR ({} taps) on the {:.6g} Hz "
          "simulation grid, flat to {:.6g} Hz, -{:.0f} dB from {:.6g} Hz; the same on force and response",
          o.sample_rate_hz * rig.q / 8.0, rig.taps.size(), o.sample_rate_hz * rig.q, pass, attenuation_db, stop));
  const Eigen::Vector3d ang =
      Eigen::Vector3d(model.observation.sensor_angle_x.start, model.observation.sensor_angle_y.start,
                      model.observation.sensor_angle_z.start);
  if (!mbk.R_sensor.isIdentity(0.0))
    h.emplace_back("simulation_sensor_rotation",
                   fmt::format("accelerometer axes rotated R = Rz Ry Rx, angles ({:.6g}, {:.6g}, {:.6g}) rad: the "
                               "response channels are R^T a",
                               ang.x(), ang.y(), ang.z()));
  for (int b = 0; b < 3; ++b)
    if (!mbk.D_blow.col(b).isApprox(Eigen::Vector3d::Unit(b), 0.0))
      h.emplace_back(std::string("simulation_blow_") + "xyz"[b],
                     fmt::format("the blows nominally along {} strike along ({:.6g}, {:.6g}, {:.6g}) on average",
                                 "xyz"[b], mbk.D_blow(0, b), mbk.D_blow(1, b), mbk.D_blow(2, b)));
  for (const auto& L : rig.ss.ladders)
    h.emplace_back("simulation_hysteresis_" + model.dofs[static_cast<size_t>(L.dof)].name,
                   fmt::format("k(1 + i eta), eta = {:.4g}, realised as a static spring + {} Maxwell elements: "
                               "constant loss factor within {:.2g} % on {:.6g}-{:.6g} Hz, storage stiffness = k at "
                               "{:.4g} Hz, rising as (f/f_ref)^{:.4g}",
                               L.loss_factor, L.k.size(), 100 * L.max_loss_factor_error, L.band_lo_hz, L.band_hi_hz,
                               L.reference_hz, 2.0 / kPi * std::atan(L.loss_factor)));
}

}  // namespace

FrfData SimulateHammerTest(const ChainModel& model, const Mbk& mbk, const HammerTestOptions& o,
                           std::vector<ImpactRecord>* records) {
  if (std::string e = o.Validate(); !e.empty()) throw InputError("", 0, "options", e);
  if (std::string e = CheckMbk(model, mbk); !e.empty()) throw InputError(model.source_file, 0, "", e);
  if (!(mbk.window_decay >= 0))
    throw InputError(model.source_file, 0, "observation.window_decay",
                     fmt::format("window decay {} 1/s < 0 cannot be made by an exponential window", mbk.window_decay));

  const double df = o.frequency_resolution_hz();
  const double pass = o.lines * df, stop = o.sample_rate_hz - pass;
  constexpr double kAttenuationDb = 90.0;  // of the anti-aliasing FIR's stop band
  const Rig rig = MakeRig(model, mbk, o, pass, stop, kAttenuationDb);
  const int j = o.disturbance.amplitude_dof;
  if (j >= mbk.num_dofs())
    throw InputError(model.source_file, 0, "disturbance.amplitude_dof",
                     fmt::format("amplitude-dependent DOF {} violates DOF < {} (the model's DOFs)", j, mbk.num_dofs()));
  const RigAt rig_at = [&](double s) {
    Mbk blow = mbk;
    blow.K(j, j) *= std::pow(s, -o.disturbance.amplitude_exponent);
    blow.B(j, j) *= std::pow(s, o.disturbance.amplitude_exponent);
    return MakeRig(model, blow, o, pass, stop, kAttenuationDb);
  };
  const Windows windows = WindowsOf(mbk, o, rig);
  HalfSpectrum spectrum(rig.N);

  FrfData data;
  data.quantity = FrfQuantity::kReceptance;
  data.units = "m/N";
  data.freq_hz = Eigen::VectorXd::LinSpaced(o.lines, df, df * o.lines);
  if (records) records->clear();
  for (const char dir : o.impacts) {
    const DirectionSpectra sp = AverageDirection(mbk, o, rig, rig_at, windows, dir, &spectrum, records);
    for (int c = 0; c < 3; ++c) data.channels.push_back(ChannelOf(model, o, rig, windows, sp, dir, c, &spectrum));
  }
  data.point_layout = o.impacts == std::vector<char>{'x', 'y'};
  MeasurementHeader(model, o, windows, &data);
  AnalyserHeader(o, windows, &data);
  SimulationHeader(model, mbk, o, rig, pass, stop, kAttenuationDb, &data);
  return data;
}

}  // namespace identify
