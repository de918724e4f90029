// Disturbances of the test: causes of a misfit that are not the machine's structure, found in the
// data themselves rather than in the model's gap to the modal estimate (which misses them as the
// model does).
//
// A forced vibration uncorrelated with the hammer (a pump, a ballscrew defect, a neighbouring
// machine) adds response power that the averages do not explain: the coherence dips at its line
// in every channel of the response axes it reaches, whichever direction the hammer strikes. The
// incoherent response power of a channel,
//   N(f) = |w^2 H(f)|^2 (1 - gamma^2(f)) / gamma^2(f)   (acceleration per unit force spectrum),
// is the sensor noise (flat) plus the scatter of the blows (smooth, following the modes): a
// forced line is a narrow peak of N at the same frequency for both excitation directions, away
// from the measured modes or narrower than they are, often with harmonics at 2f, 3f.
//
// An overloaded (clipped) response channel is not linear in the force: what the clipping cuts off
// has a mean, so the channel's accelerance does not vanish at 0 Hz, and it is coherent with the
// force (it grows with each blow), where sensor noise is not. A grounded machine's receptance
// tends to its static compliance below its first mode; a clipped channel's rises as 1/f^2 there,
// with high coherence. The driving-point channel tells: its poles and zeros alternate, a pole
// first, so below the first mode it can only rise with frequency, where a cross channel may fall
// into an antiresonance. Where noise hides the low lines, the response to a blow tells: the
// accelerance transformed back is the record the sensor gave (per unit blow), and a clipped one
// has several half-cycles cut flat at the same level. Such channels are set aside whole, every
// channel of the sensor's axis.
// A double hit (the hammer rebounds) whose second blow the force window cuts off while the
// response keeps it: that impact's response holds the first blow's response and r times it
// delayed by tau, its force only the first blow, so the averaged H1 of every channel struck along
// that direction is H (1 + a exp(-i w tau)), a near r / averages at the driving point: a ripple
// 1 / tau Hz apart of the same complex size across the band. The measured receptance over the
// modal estimate's, transformed to lags, peaks at tau; no structure makes the same delayed copy
// in the lower and the upper half of the band. Once found, the ripple is divided out (FRFs of that
// direction over 1 + a exp(-i w tau)).
// (A double hit that the load cell records and the force window keeps leaves H1 unbiased: the
// FRFs do not show it, and it needs the time records. Its one trace is in the coherence: that
// average's force spectrum |1 + r exp(-i w tau)|^2 ripples log N by about 2 r / averages
// cos(w tau). A filter matched to that ripple found the strong rebounds of the development sets
// (r above 0.3: 7 of 18) at their delay, but its own scatter, from log N's correlation between
// lines, crossed the same level on tests without a double hit (the shipped hysteretic_damping set
// on its fit band): it is not used.)
// A joint that depends on the amplitude (friction, micro-slip in a guideway or a bolted joint:
// softer and more damped under a harder blow) gives each blow its own linear machine: the modes
// that strain it move from blow to blow (the blows' peak forces scatter by 10 % or so). The
// averaged H1 is the blows' mean, which a linear model fits, but what each blow adds to it
// differs, by dH = (dH / dw_r) dw_r: incoherent with the force, largest at the resonance, where
// dH / H = -i dw_r / (zeta w_r) (one mode dominating), so the coherence there falls to
// 1 - var(dw_r / w_r) / zeta^2, in every channel the mode dominates. In a driving point b b nothing
// linear does so beyond a known bound: sensor noise is least at the resonance, and a blow off its
// nominal direction by an angle e mixes in e phi_c / phi_b of the other directions' response there,
// an incoherent share of var(e) |phi_c / phi_b|^2 (1 degree: 3e-4 where the mode's shape is
// largest along b). What the sensor adds to all its records alike (the leakage of a strong
// vibration a few hertz off) is told from it by the same sensor's records under the other blows:
// dH grows with each record's |H|^2, the sensor's share does not.
#pragma once

#include <complex>
#include <functional>
#include <string>
#include <vector>

#include "identify/estimation/modal_estimation.hpp"
#include "identify/fit/fit_data.hpp"

namespace identify {

enum class DisturbanceKind {
  kForcedLine,           ///< a periodic vibration uncorrelated with the hammer, at f_hz (and harmonics)
  kClipping,             ///< response channels not linear in the force (an overloaded sensor or amplifier)
  kDoubleHit,            ///< a second blow in an impact that the force window cut off (a ripple on the FRFs)
  kAmplitudeDependence,  ///< a mode whose frequency moves from blow to blow (a joint not linear in them)
};
/// "forced_line", "clipping", "double_hit", "amplitude_dependence"
const char* ToString(DisturbanceKind k);

struct Disturbance {
  DisturbanceKind kind = DisturbanceKind::kForcedLine;
  double f_hz = 0;                    ///< the line (interpolated between the analyser's lines)
  std::vector<double> harmonics_hz;   ///< its harmonics found in the data (2f, 3f, ...)
  std::vector<std::string> channels;  ///< channels where it stands out
  /// Forced line: the incoherent power at the line over that around it (median over `channels`).
  /// Clipping: the receptance's rise toward 0 Hz (|H| at the lowest judged line over the highest,
  /// median over the falling channels), or, for an axis found by its flat tops, their count over
  /// the count allowed.
  double excess = 0;
  std::vector<std::pair<double, double>> bands_hz;  ///< the lines it spoils, set aside from the fit [Hz]
  /// Double hit: the second blow's delay after the first [s] (f_hz is the ripple's spacing,
  /// 1 / delay_s), the ripple a of H (1 + a exp(-i w delay_s)) on the channels struck along
  /// `excitation` (0 x, 1 y, 2 z), and `excess` is |a|.
  double delay_s = 0;
  std::complex<double> ripple = 0;
  int excitation = -1;
  bool consistent = false;  ///< double hit: the same in both halves of the band, |a| < 1
  /// Amplitude dependence: f_hz is the mode's, `channels` the driving points that show it, `excess`
  /// the larger median incoherent share 1 - gamma^2 over its half-power band (in the one struck
  /// along `excitation`), and this the blows' scatter of its frequency that share implies, RMS of
  /// dw_r / w_r. Its lines stay in the fit (bands_hz empty): the fit takes the blows' mean there.
  double frequency_scatter = 0;
};

struct DisturbanceOptions {
  /// A line counts where the incoherent power exceeds its surroundings by this factor in every
  /// excitation direction of a response axis: ten times the noise, as a user would call a line
  /// disturbed. With 5 averages the estimate of N scatters by a factor of about 1.6 (its log has
  /// a standard deviation near 0.5), so two independent channels both beyond 10 by chance is a
  /// 1e-11 event per line.
  double factor = 10.0;
  /// And where that excess is beyond the channels' own scatter: the axis' standardised excesses
  /// combined (Stouffer's sum / sqrt(n), each channel's excess over 1.4826 times its median
  /// absolute excess) above this many standard deviations (a Gaussian tail of 3e-7 per line).
  double evidence = 5.0;
  double harmonic_evidence = 3.0;
  /// A harmonic counts at a lower factor: its frequency is known.
  double harmonic_factor = 3.0;
  /// Lines within this distance of a measured mode (or two lines) are searched only for a line
  /// narrower than the modes there: the blows' scatter also raises the incoherent power, as broad
  /// as the mode (beyond its half-power half-width zeta f it is below the local level the excess is
  /// measured from) [zeta f]. Narrower: in every record of a sensor axis, the peak `factor` above
  /// both lines three lines away, beyond the 2 ln(1 + x^2) the modes' |H|^2 (1 - gamma^2) falls
  /// over those x half-widths.
  double mode_guard = 1.0;
  /// Lines each side of the line set aside from the fit (the exponential window's leakage).
  double set_aside_hz = 3.0;
  /// A response axis is clipped where, below half the first measured mode and over the lines whose
  /// coherence is at least 0.5, its driving-point receptance (or, without one, every channel's of
  /// that axis, at least two) falls with frequency by a log-log slope steeper than this: a mass
  /// line (-2) rather than a static compliance (0).
  double clipping_slope = -1.0;
  /// Or where a channel's response to a blow (its accelerance transformed back) has more peaks
  /// within this share of its largest than the measured modes' decay allows, and at least
  /// `flat_top_peaks`: a sensor at its limit cuts every half-cycle that would exceed it to the
  /// same level, where a linear structure's response decays from its largest peak (by exp(-pi
  /// zeta) per half-cycle of its slowest mode; at zeta = 2 %, 7 % takes two and a half). The
  /// response is rebuilt from the analyser's lines (to 500 Hz on the reference test, tapered), so
  /// a cut half-cycle keeps its level only to a few per cent, the less the shorter it is: on the
  /// development sets' clipped records the cut peaks spread over 2-9 % below the largest, where
  /// 3 % found a third of them. At least seven: two modes' beat brings a linear response's peaks
  /// back to within 7 % of its largest up to six times there (a damping of 1 % allows as many).
  double flat_top_within = 0.07;
  int flat_top_peaks = 7;
  /// A double hit's ripple counts where it removes this many times the noise of the lags'
  /// spectrum (its median level over ln 2: the mean of an exponential variate, as |A(tau)|^2 is
  /// for noise) at its delay: a chance peak of 1e-9 per lag, 1e-6 over the thousand or so the
  /// search resolves.
  double ripple_evidence = 20.0;
  /// And where the lower and the upper half of the band each show it on their own beyond this
  /// many times that noise, with ripples that agree within this share of the whole band's: the
  /// same delayed copy across the band, as no structure makes it (a misfit the modal estimate
  /// leaves at its modes peaks at lags of 1 / (zeta w), in the half of the band that holds them).
  double ripple_half_evidence = 9.0;
  double ripple_agreement = 0.5;
  /// Rounds of dividing the ripple out and estimating the modes again (each leaves of the ripple
  /// what the estimate's residues took up of it: a fifth at first, under 1 % after three).
  int ripple_rounds = 3;
  /// A mode is amplitude-dependent where the median incoherent share 1 - gamma^2 over the lines of
  /// its half-power band, in a driving point b b, exceeds this times max(1, |phi_c / phi_b|^2)
  /// (c the other directions), its incoherent power is `factor` times the channel's median (not
  /// sensor noise), and, where |H_bb|^2 is `factor` times |H_bc|^2 (c another blow) or more, its
  /// incoherent power is above the geometric mean of H_bc's and |H_bb / H_bc|^2 times it (nearer
  /// what the blow's machine adds than what the sensor adds):
  /// beyond what a blow that scatters by 0.1 rad (6 degrees) RMS gives, and what its frequency
  /// scattering by a tenth of its damping ratio from blow to blow gives.
  double amplitude_incoherence = 0.01;
  /// And where that median is this many times the one over the band's flanks (2 to 4 half-widths
  /// from the mode), as dw_r makes it (a tenth there while dw_r << zeta w_r, 1 / (1 + x^2); a third
  /// where it scatters by half the damping, the averaged peak broadened too), and a scatter of the
  /// blows' whole FRF (a rebound the force window cut off in one average) does not (the same there:
  /// 0.7-1.4 on eval14's cut double hits).
  double amplitude_peaking = 2.0;
  int amplitude_min_lines = 3;  ///< lines of the half-power band, and of its flanks, needed to judge it
};

/// The forced lines, clipped axes and amplitude-dependent modes in `data` (needs its coherence;
/// none found without it). `data.modes`, if attached, are the measured modes whose neighbourhoods
/// are not searched for lines, and whose resonances are judged for amplitude dependence. `record`, if given,
/// is the same measurement on every line of its file (the fit's band leaves out the low lines
/// that noise dominates), whose responses to a blow are judged for flat tops and whose lines are
/// searched for forced lines; else `data`'s.
std::vector<Disturbance> FindDisturbances(const FitData& data, const DisturbanceOptions& options = {},
                                          const FitData* record = nullptr);

/// The modal estimate of the measurement with the ripples of these double hits divided out.
using EstimateWithout = std::function<ModalEstimate(const std::vector<Disturbance>& hits)>;

/// Double hits the force window cut off (see above), per excitation direction, in `data`'s
/// channels against `estimate`'s receptance and then against `estimate_without` them, on the
/// lines outside the bands of the disturbances `found` before (forced lines). `data` needs its
/// coherence (none found without it).
std::vector<Disturbance> FindCutDoubleHits(const FitData& data, const ModalEstimate& estimate,
                                           const EstimateWithout& estimate_without,
                                           const std::vector<Disturbance>& found = {},
                                           const DisturbanceOptions& options = {});

/// `data` with each double hit's ripple divided out of the channels of its direction.
FrfData WithoutRipples(const FrfData& data, const std::vector<Disturbance>& disturbances);

/// The channels a disturbance spoils whole (clipping).
std::vector<std::string> SpoiltChannels(const std::vector<Disturbance>& disturbances);

/// Whether any of them is a mode not linear in the force (amplitude dependence): the machine's,
/// not the test's, and nothing of it set aside.
bool AnyAmplitudeDependence(const std::vector<Disturbance>& disturbances);

/// Whether there are disturbances and all of them are amplitude dependences: a test with nothing
/// of it set aside from the fit.
bool OnlyAmplitudeDependence(const std::vector<Disturbance>& disturbances);

/// `data` without the channels named.
FitData WithoutChannels(const FitData& data, const std::vector<std::string>& names);

/// The lines of `data` outside every disturbance's bands.
std::vector<int> UndisturbedLines(const FitData& data, const std::vector<Disturbance>& disturbances);

}  // namespace identify
