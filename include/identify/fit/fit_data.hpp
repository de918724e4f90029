// What the fit compares the model against: the measured receptances of the channels the model
// can predict (response and excitation along x, y or z at the measurement point), on the lines
// of the fitted band, each line with its noise level; and the measured modes.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

#include "identify/common/diagnostics.hpp"
#include "identify/common/progress.hpp"
#include "identify/estimation/modal_estimation.hpp"
#include "identify/measurement/frf_data.hpp"
#include "identify/model/chain_model.hpp"
#include "identify/model/fit_record.hpp"

namespace identify {

/// One measured channel H_ab in the fit.
struct FitChannel {
  std::string name;     ///< Hxx, Hyx, ...
  int response = 0;     ///< a: 0 x, 1 y, 2 z
  int excitation = 0;   ///< b
  double weight = 1.0;  ///< rho_w of the paper's eq. (9)
  Eigen::VectorXcd H;   ///< measured receptance on the fitted lines [m/N]
  /// Standard deviation of the measured H at each line [m/N], from the coherence: the noise
  /// power |H|^2 (1 - g^2) / g^2 (noise-to-force spectral ratio, smooth in frequency) smoothed
  /// over neighbouring lines, over 2 n_averages (the H1 estimator's random error); plus the
  /// leakage of the other excitation columns by the scatter of the hammer's direction
  /// (FitDataOptions::impact_scatter_deg).
  Eigen::VectorXd sigma;
  Eigen::VectorXd coherence;  ///< as measured (1 where the file has none)
};

/// A measured mode, from the modal estimator (rational-fraction fit of the FRFs).
struct MeasuredMode {
  std::complex<double> pole;  ///< s [rad/s], Im > 0
  double f_hz = 0, zeta = 0;
  double f_hz_std = 0, zeta_std = 0;  ///< spread over stable model orders
  /// Residue at each fit channel (same order as FitData::channels), in the convention
  /// H = sum R / (i w - s) + conj [m/N rad/s].
  Eigen::VectorXcd residues;
};

struct FitData {
  std::string file;
  Eigen::VectorXd f_hz;   ///< fitted lines [Hz]
  Eigen::VectorXd omega;  ///< [rad/s]
  std::vector<FitChannel> channels;
  std::vector<MeasuredMode> modes;
  int averages = 1;
  /// Exponential-window damping the file's header says is left in the data: 1 / tau when the
  /// header has exp_window_tau_s and exp_window_correction "none ..." [1/s]; 0 otherwise.
  double header_window_decay = 0.0;
  /// 2 if the receptance was converted from accelerance (header "conversion"), 1 from
  /// mobility, 0 if measured as receptance: the power of (s / i w) a window decay leaves.
  int window_power = 2;
  double band_lo_hz = 0, band_hi_hz = 0;
  std::vector<std::string> notes;  ///< what was decided on reading (band, channels left out)
  /// The model file's fit settings the data were prepared with (FitDataOptions::settings): their
  /// objective weights are the fit's (ObjectiveWeightsOf), and a fitted model file carries them on.
  FitSettings settings;

  int num_lines() const { return static_cast<int>(f_hz.size()); }
  int num_channels() const { return static_cast<int>(channels.size()); }
};

struct FitDataOptions {
  /// The model file's fit settings (FitRecord::settings of model/fit_record.hpp): their band and
  /// channel weights apply where the fields below give none; FitData carries them on.
  FitSettings settings;
  double band_lo_hz = 0;  ///< 0: from settings.band_lo_hz (fit.band_hz), else automatic from coherence
  double band_hi_hz = 0;  ///< 0: from settings.band_hi_hz, else the last line
  /// Channel weights rho_w by name, overriding settings.channel_weights (fit.channel_weights).
  std::vector<std::pair<std::string, double>> channel_weights;
  /// RMS angle between a hammer blow and its nominal direction [deg]. Averaging n blows leaves
  /// a mean deviation of that size / sqrt(n) that leaks the other excitation columns into each
  /// FRF (H_yx gets a share of H_yy): invisible in the coherence, it is added to each line's
  /// uncertainty, sigma^2 += theta^2 |H_a,other|^2 / (4 n). Hammer tests by hand: about 1 deg.
  double impact_scatter_deg = 1.0;
};

/// Selects the channels and lines to fit and their noise levels. The measurement must be a
/// receptance (see ToReceptance). A channel whose response or excitation direction is not x, y
/// or z at the model's measurement point cannot be predicted: it is an error naming the channel
/// (give it weight 0 to leave it out). Returns nullopt with diagnostics on error.
std::optional<FitData> PrepareFitData(const FrfData& receptance, const ChainModel& model, const FitDataOptions& options,
                                      Diagnostics* diagnostics);

/// Takes the estimator's modes that lie in the fitted band as the measured modes, with their
/// residues reordered to the fit's channels (a channel the estimate lacks gets residue 0).
void AttachMeasuredModes(const ModalEstimate& estimate, FitData* data);

/// The measured modes: the rational-fraction (pLSCF + LSFD) estimate of `measured` on the fit
/// band of `data`, attached to it; when it finds none, a note says the fit uses the receptances
/// alone. Progress, if given, shows the estimation; `threads` as in ModalEstimationOptions.
ModalEstimate EstimateAndAttachModes(const FrfData& measured, FitData* data, Progress* progress = nullptr,
                                     int threads = 0);

/// The same data on a subset of its lines (indices into f_hz), for held-out fits; the measured
/// modes are dropped unless `keep_modes` (they summarise every line).
FitData SelectLines(const FitData& data, const std::vector<int>& lines, bool keep_modes);

/// The lowest frequency from which the driving-point coherence stays high (>= 0.8 over most of
/// the following lines): below it the data are noise-dominated (low-frequency hammer tests).
double AutomaticBandStart(const FrfData& receptance);

}  // namespace identify
