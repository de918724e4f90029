// Experimental modal analysis of measured FRFs: the modes a measurement holds, with the residues a
// fitted model's must match.
//
//   1. pLSCF (plscf.hpp) for every model order 1..max_order: a stabilisation diagram, on the band
//      and on sub-bands [lo, hi/2], [lo, hi/4] (the z-domain basis of a band resolves modes far
//      below its upper edge poorly; each halving brings the low modes into view).
//   2. Stability between consecutive orders: frequency, damping ratio and participation vector
//      (MAC) within tolerances.
//   3. Automatic selection: the poles stable in frequency are clustered across orders (frequency
//      and damping close to the cluster's running median); a cluster is a mode if it holds a pole in
//      at least min_stable_fraction of the orders (physical poles persist once the order suffices,
//      noise poles wander), lies inside the band, and is damped but not overdamped. The spread
//      over the cluster is the mode's uncertainty.
//   4. The selected poles are refined by weighted nonlinear least squares (pole_refinement.hpp),
//      which removes the noise bias of the linearised pLSCF poles; poles that merge are joined.
//   5. LSFD residues with lower and upper residual terms (lsfd.hpp). A mode is noise and is dropped
//      (one at a time, then the residues are fitted again) if its removal does not worsen the
//      weighted fit of some channel by min_mode_significance (relative), or if its residues over
//      the FRF matrix are not rank one (a physical mode's are psi L^T; max_residue_rank_ratio).
//      This is done before and after the refinement.
//   6. Fit quality of the synthesised FRF per channel, and the CMIF (cmif.hpp).
// Lines are weighted by the coherence where the file has it (FrfMatrix::weight).
//
// Units: SI inside (s [rad/s]), f in Hz. Residue convention of modal/poles.hpp:
//   H_c(w) = sum_j [ R_jc/(i w - s_j) + conj(R_jc)/(i w - conj(s_j)) ] + UR_c - LR_c / w^2,
// receptance [m/N], s_j with Re < 0 and Im > 0, f = |s|/2pi, zeta = -Re s/|s|.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <functional>
#include <string>
#include <vector>

#include "identify/estimation/cmif.hpp"
#include "identify/estimation/frf_matrix.hpp"
#include "identify/measurement/frf_data.hpp"

namespace identify {

struct ModalEstimationOptions {
  /// Band of lines used [Hz]. 0 and 0: CoherentBand() of the file (from the first to the last
  /// line where some channel's coherence reaches auto_band_coherence; the whole file without
  /// coherence).
  double band_lo_hz = 0.0;
  double band_hi_hz = 0.0;
  double auto_band_coherence = 0.9;
  int max_order = 40;  ///< highest pLSCF order n (each order gives n * references poles)
  int min_order = 2;   ///< lowest order in the stabilisation diagram
  bool use_coherence = true;
  bool lower_residual = true;  ///< LR_c / w^2 term (modes below the band, rigid body)
  bool upper_residual = true;  ///< UR_c term (modes above the band)
  // Stability between consecutive orders.
  double stable_frequency = 0.01;  ///< |df| / f
  double stable_damping = 0.05;    ///< |dzeta| / zeta
  double stable_mac = 0.98;        ///< MAC of the participation vectors (with 2 or more references)
  // Selection.
  double max_damping_ratio = 0.3;     ///< above: overdamped or a noise pole
  double min_stable_fraction = 0.25;  ///< of the orders min_order..max_order
  double cluster_frequency = 0.02;    ///< |f - f_cluster| / f_cluster to join a cluster
  double cluster_damping = 0.5;       ///< |zeta - zeta_cluster| / zeta_cluster to join a cluster
  bool refine_poles = true;           ///< weighted nonlinear least-squares refinement of the poles
  /// Diagrams on the band and on [lo, hi / 2], [lo, hi / 4], ... (at most this many in all, each
  /// with at least 4 max_order lines and an upper edge above 4 lo).
  int max_sub_bands = 3;
  double sub_band_edge_margin = 0.1;    ///< modes in the top fraction of a sub-band are left to wider ones
  double min_mode_significance = 0.05;  ///< relative rise of a channel's weighted misfit without the mode
  /// sigma_2 / sigma_1 of a mode's residue matrix over the FRF matrix (outputs x references): a
  /// physical mode's is rank one (R = psi L^T); a pole fitting noise is not. Only with >= 2 x 2.
  double max_residue_rank_ratio = 0.12;
  /// ... unless the mode carries this much of a channel's weighted misfit (significance): where
  /// two close modes are not yet split, the biased residues of their neighbours are
  /// inconsistent too, and dropping them one by one would empty the whole set.
  double max_inconsistent_significance = 0.5;
  double band_edge_margin = 0.01;  ///< modes within this fraction of the band edges are dropped

  /// Called after each pLSCF order of each diagram with (done, total), for a progress bar.
  std::function<void(int, int)> progress;
  /// The pLSCF orders of a diagram are solved on this many threads (0: every core); the
  /// estimate does not depend on it.
  int threads = 0;

  /// Empty if valid, else which option breaks which rule.
  std::string Validate() const;
};

/// One pole of the stabilisation diagram.
struct StabilisationPole {
  int band = 0;  ///< index into ModalEstimate::sub_bands of the diagram the pole belongs to
  int order = 0;
  std::complex<double> s;  ///< [rad/s], Im s > 0
  double f_hz = 0.0;
  double zeta = 0.0;
  bool stable_frequency = false;  ///< against the nearest pole of the previous order
  bool stable_damping = false;
  bool stable_vector = false;  ///< always true with one reference
  bool physical = false;       ///< damped (Re s < 0), zeta < max, inside the band
  int mode = -1;               ///< index into ModalEstimate::modes if the pole belongs to a selected mode
  /// 'o' new or unstable, 'f' frequency stable, 'd' frequency and damping, 'v' frequency and vector,
  /// 's' all three (the usual stabilisation-diagram letters).
  char Label() const;
};

struct EstimatedMode {
  std::complex<double> pole;  ///< s [rad/s], Re < 0, Im > 0
  double f_hz = 0.0;          ///< |s| / 2 pi
  double zeta = 0.0;          ///< -Re s / |s|
  double f_hz_std = 0.0;      ///< spread (standard deviation) over its stable orders [Hz]
  double zeta_std = 0.0;
  double f_hz_plscf = 0.0;  ///< median of the cluster (before refinement) [Hz]
  double zeta_plscf = 0.0;
  int num_stable_orders = 0;
  int first_stable_order = 0;
  Eigen::VectorXcd residues;        ///< R_jc per channel (ModalEstimate::channel_names order) [m/N rad/s]
  double significance = 0.0;        ///< largest relative rise of a channel's weighted misfit without this mode
  double residue_rank_ratio = 0.0;  ///< sigma_2 / sigma_1 of its residue matrix (0: single reference)
};

struct ChannelFit {
  std::string name;
  double upper_residual = 0.0;  ///< UR_c [m/N]
  double lower_residual = 0.0;  ///< LR_c [m/N rad^2/s^2]
  /// On the band lines, in the file's own quantity: |sum conj(H_m) H_s|^2 / (sum|H_m|^2 sum|H_s|^2)
  /// (1 = same shape) and ||H_s - H_m|| / ||H_m||; lines whose coherence is below 0.5 (noise
  /// dominated) are left out when the file has coherence.
  double correlation = 0.0;
  double relative_error = 0.0;
  /// The same with each line weighted by FrfMatrix::weight (coherence), where noise counts less.
  double weighted_correlation = 0.0;
  double weighted_relative_error = 0.0;
};

enum class EstimationStatus {
  kSuccess,
  kNoModes,         ///< no stable physical pole: the band holds no mode above the noise
  kNumericalIssue,  ///< the normal equations were singular at every order
};
const char* ToString(EstimationStatus s);

struct ModalEstimate {
  EstimationStatus status = EstimationStatus::kNumericalIssue;
  std::string message;
  double band_lo_hz = 0.0, band_hi_hz = 0.0;  ///< band actually used [Hz]
  int num_lines = 0;
  int num_references = 0;  ///< columns of the FRF matrix the estimator used
  std::vector<std::string> channel_names;
  std::vector<EstimatedMode> modes;  ///< by frequency
  std::vector<ChannelFit> channels;
  std::vector<StabilisationPole> stabilisation;      ///< every pole of every order and sub-band
  std::vector<std::pair<double, double>> sub_bands;  ///< [lo, hi] of each diagram [Hz]; [0] is the band
  Cmif cmif;
  FrfMatrix matrix;  ///< the receptance and weights the estimate was made from

  bool ok() const { return status == EstimationStatus::kSuccess; }
  /// The modal model of channel c (receptance [m/N]) at `omega` [rad/s].
  Eigen::VectorXcd Synthesise(int c, const Eigen::VectorXd& omega) const;
};

/// Estimates the modes of `data` (any quantity: mobility and accelerance are converted to
/// receptance; without coherence the noise is taken as uniform in the file's own quantity).
/// Precondition: options.Validate() is empty. A band with fewer than 2 max_order + 2 lines gives
/// kNumericalIssue (identify modal asks for 4 max_order). Never throws; the outcome is in `status`.
ModalEstimate EstimateModes(const FrfData& data, const ModalEstimationOptions& options);

}  // namespace identify
