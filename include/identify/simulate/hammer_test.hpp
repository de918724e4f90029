// The virtual hammer test: a hammer test at the measurement point P done in the time domain as a
// real one is, on the model's exact state-space response (simulate/state_space.hpp).
//
// Per impact (nominal direction b, one of `averages`):
//  1. the blow: a half-sine force pulse p(t) = P sin(pi (t - t0) / T) for t0 <= t <= t0 + T,
//     t0 = trigger delay, peak P and duration T drawn around their nominal values, applied along
//     the hammer axis d = e_b tilted by a random angle (Rayleigh, RMS blow_deviation_deg, random
//     azimuth); the load cell measures p(t) (along its own axis d);
//  2. the response: the state-space model's acceleration at P (the accelerometer reads R^T a, R
//     the model's sensor rotation, columns = sensor axes), passed with the load cell's signal
//     through the same analog anti-aliasing pre-filter (4th-order Butterworth at an eighth of the
//     fine grid's rate, 2560 Hz by default), all as one linear system sampled exactly on a fine grid (sample
//     rate x oversampling): the half-sine comes from a harmonic oscillator appended to the state,
//     so the pulse is propagated by matrix exponentials with no discretisation error, and so is
//     the free response after it;
//  3. the analyser: the same digital decimation filter on every channel (linear-phase Kaiser FIR
//     on the fine grid: flat to lines x df, 90 dB down from sample_rate - lines x df, where
//     aliases would fall into the band), sampling at sample_rate; after the pulse the filtered
//     samples come straight from the state at the analyser rate (the FIR folded into the output
//     matrix), which is what makes a test take milliseconds;
//  4. noise: white Gaussian, added to each analyser sample: force_noise_n on the force,
//     accel_noise on each response channel;
//  5. windows: the force window (flat from force_window_pre_s before to force_window_post_s after
//     the trigger, half-cosine tapers outside) on the force,
//     the exponential window exp(-t / tau) from the record start on force and responses;
// then H1 = S_fa / S_ff and the ordinary coherence |S_fa|^2 / (S_ff S_aa) over the averages
// (windowed spectra), the exponential-window correction (the H1 accelerance's impulse response
// multiplied by exp(+t / tau), t the lag; the last quarter of the block taken as negative lags),
// and conversion to receptance: accelerance / -(2 pi f)^2. The correction undoes the window on
// the noise too: the corrected FRF's random error is sqrt(3N/4 / sum_n exp(-2 t_n / tau)) (2.45
// at the defaults) times what the windowed coherence implies; the header says so.
//
// The observation of the model is simulated, not assumed: the sensor rotation rotates the
// accelerometer, and a window decay sigma > 0 in the model means a test whose exponential window
// has tau = 1 / sigma and is *not* corrected (the data then carry the window's damping; note that
// accelerance(i w + sigma) / -(w^2) is what such a test gives, which differs from the receptance
// H(i w + sigma) by the factor ((i w + sigma) / (i w))^2).
//
// Deterministic: the same model, options and seed give the same data on every run and platform
// (std::mt19937_64 seeded per impact by SplitMix64, own Gaussian transform).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "identify/dynamics/mbk.hpp"
#include "identify/measurement/frf_data.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/simulate/state_space.hpp"

namespace identify {

/// What disturbs a real hammer test besides sensor noise, none by default: causes of a misfit that
/// no structural model explains. They are not written to the header: the data must show them.
struct TestDisturbance {
  /// A forced vibration uncorrelated with the hammer (a pump, a ballscrew defect): an acceleration
  /// a_c sin(2 pi f t + phi) on sensor axis c plus harmonic_ratio a_c sin(2 pi 2 f t + phi2), with
  /// phi, phi2 random in each impact. 0: none.
  double forced_hz = 0.0;
  Eigen::Vector3d forced_amplitude = Eigen::Vector3d::Zero();  ///< [m/s^2] per sensor axis
  double harmonic_ratio = 0.0;                                 ///< at 2 f, relative to f
  /// A double hit: in impact `double_hit_average` (0-based) of every direction a second blow of
  /// double_hit_ratio times the peak, double_hit_delay_s after the first. -1: none.
  int double_hit_average = -1;
  double double_hit_delay_s = 0.0;
  double double_hit_ratio = 0.0;
  /// An overloaded response channel: sensor axis clip_channel (0, 1, 2; -1: none) saturates at
  /// clip_level times the largest magnitude it reaches in each impact.
  int clip_channel = -1;
  double clip_level = 1.0;
  /// An amplitude-dependent joint (micro-slip in a guideway or a bolted joint): DOF amplitude_dof
  /// (-1: none) is softer and more damped the harder the blow; a blow of s times the nominal peak
  /// force meets its diagonal entries of K and B as K_jj s^-amplitude_exponent and
  /// B_jj s^+amplitude_exponent. Each blow sees its own linear machine: the joint linearised at
  /// that blow's level (a describing function); its drift as the response decays is left out.
  int amplitude_dof = -1;
  double amplitude_exponent = 0.0;

  bool any() const { return forced_hz > 0 || double_hit_average >= 0 || clip_channel >= 0 || amplitude_dof >= 0; }
  std::string Validate(double record_s, double nyquist_hz) const;
};

struct HammerTestOptions {
  std::vector<char> impacts = {'x', 'y'};  ///< nominal impact directions ('x', 'y', 'z'), in order
  int averages = 5;                        ///< impacts per direction
  std::uint64_t seed = 1;                  ///< same seed, same data

  // Analyser (defaults: the settings of shared/data/droop_rein/frf.csv).
  double sample_rate_hz = 1280.0;  ///< [Hz]
  int block_size = 2048;           ///< samples per record (even)
  int lines = 800;                 ///< lines kept, df = sample_rate / block_size
  double trigger_delay_s = 0.02;   ///< pulse start in the record [s]
  int oversampling = 16;           ///< fine grid = sample_rate x oversampling (the "analog" world)

  // Hammer.
  double peak_force_n = 3000.0;         ///< nominal peak P [N]
  double peak_force_spread = 0.10;      ///< relative standard deviation of P [-]
  double pulse_duration_s = 0.002;      ///< nominal half-sine duration T [s]
  double pulse_duration_spread = 0.05;  ///< relative standard deviation of T [-]
  double blow_deviation_deg = 1.0;      ///< RMS angle between the blow and its nominal direction [deg]

  // Sensor noise: standard deviation per analyser sample (white over 0 .. sample_rate / 2).
  // Calibrated against the coherence of shared/data/droop_rein/frf.csv: with the model
  // tests/simulate/data/droop_rein_calibration.json (the reference machine, k and b fitted to
  // that file), the median coherence of each FRF in 8 bands from 1 to 500 Hz matches the file
  // best (mean difference 0.073 over 48 channel-bands and 8 seeds, against 0.091 at 0.015 and
  // 0.083 at 0.03 m/s^2); the force noise is inside the force window only and changes nothing
  // measurable. Test: HammerTest.DefaultNoiseReproducesTheShippedCoherence.
  double force_noise_n = 1.0;  ///< [N] (inside the force window only: hardly matters)
  double accel_noise = 0.022;  ///< [m/s^2], each response channel

  // Windows.
  double force_window_pre_s = 0.010;    ///< force window opens this long before the trigger [s]
  double force_window_post_s = 0.0324;  ///< and closes this long after it [s]
  double force_window_taper_s = 0.004;  ///< half-cosine taper outside each edge [s]
  double exp_window_tau_s = 0.4;        ///< exponential window exp(-t / tau) [s]; 0: none
  bool exp_window_correction = true;    ///< remove the window's damping from H1

  HysteresisOptions hysteresis;  ///< time-domain realisation of hysteretic joints
  TestDisturbance disturbance;   ///< none by default

  /// Empty if valid, else "field = value violates rule" (Ceres' Options::IsValid style).
  std::string Validate() const;
  double frequency_resolution_hz() const { return sample_rate_hz / block_size; }
};

/// One impact's analyser records (after anti-aliasing, sampling and noise, before windows).
struct ImpactRecord {
  char direction = 'x';           ///< nominal direction
  Eigen::Vector3d hammer_axis;    ///< actual direction of the blow (unit, machine frame)
  double peak_force_n = 0.0;      ///< [N]
  double pulse_duration_s = 0.0;  ///< [s]
  Eigen::VectorXd force;          ///< block_size samples [N]
  Eigen::MatrixXd response;       ///< block_size x 3 accelerometer samples (sensor axes) [m/s^2]
};

/// Runs the test on the model at its own (start) parameter values. The result is receptance in
/// the point layout of frf-csv/1 when impacts are {x, y}, else the general layout (channels
/// H<response><excitation>), with a header saying how it was made. Precondition:
/// options.Validate() is empty and the model is valid (CheckMbk empty); throws InputError
/// otherwise. `records`, if given, receives every impact's time records.
FrfData SimulateHammerTest(const ChainModel& model, const HammerTestOptions& options,
                           std::vector<ImpactRecord>* records = nullptr);

/// The same for the parameter values already in `mbk` (the blind test's many calls).
FrfData SimulateHammerTest(const ChainModel& model, const Mbk& mbk, const HammerTestOptions& options,
                           std::vector<ImpactRecord>* records = nullptr);

/// The anti-aliasing filter: symmetric FIR taps h[-H..H] (2H+1 values) on the fine grid, unit
/// gain at DC, Kaiser window for `attenuation_db` between pass_hz and stop_hz.
Eigen::VectorXd AntiAliasingFilter(double fine_rate_hz, double pass_hz, double stop_hz, double attenuation_db);

}  // namespace identify
