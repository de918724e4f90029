// The channels of a measurement arranged as an FRF matrix H(w) (outputs x references) on the lines
// of a frequency band, in receptance, with a noise weight per channel and line: the common input of
// the modal estimators (pLSCF, LSFD, CMIF).
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "identify/measurement/frf_data.hpp"

namespace identify {

struct FrfMatrix {
  Eigen::VectorXd freq_hz;                                   ///< the lines of the band [Hz]
  Eigen::VectorXd omega;                                     ///< the same [rad/s]
  std::vector<int> lines;                                    ///< index of each band line in FrfData::freq_hz
  FrfQuantity measured_quantity = FrfQuantity::kReceptance;  ///< the quantity of the file
  /// Receptance [m/N] of each channel (FrfData order) on the band lines.
  std::vector<Eigen::VectorXcd> H;
  /// 1 / sigma per channel and line [N/m]: sigma^2 = |H|^2 (1 - g^2) / g^2 from the coherence g^2
  /// (the variance of the H1 estimate, up to the number of averages), averaged over the line and
  /// its two neighbours on each side (so that the weights do not follow the noise of each line),
  /// floored at 1e-3 of the channel's RMS; without coherence, noise of the same level on every line in the file's own
  /// quantity (so accelerance noise is not amplified 1/w^2 times by the conversion), scaled to the
  /// channel's RMS. Every channel is thus weighted relative to its own level.
  std::vector<Eigen::VectorXd> weight;
  /// channel(o, r): the FrfData channel at output o and reference r, or -1. When the channels'
  /// DOFs (response_dof / excitation_dof, else the direction letters) form a complete grid, the
  /// references are the excitation DOFs, or the response DOFs if there are more excitations than
  /// responses (transposed = true; H^T has the same poles); otherwise each channel is an output
  /// of one common reference.
  Eigen::MatrixXi channel;
  bool transposed = false;
  std::vector<std::string> output_labels, reference_labels;
  std::vector<std::string> channel_names;  ///< FrfData channel names

  int num_lines() const { return static_cast<int>(freq_hz.size()); }
  int num_outputs() const { return static_cast<int>(channel.rows()); }
  int num_references() const { return static_cast<int>(channel.cols()); }
  int num_channels() const { return static_cast<int>(H.size()); }
};

/// Builds the matrix on the lines lo_hz <= f <= hi_hz (the whole file if both are 0), converting
/// mobility and accelerance to receptance. `use_coherence` false ignores the coherence columns.
/// Precondition: the band holds at least one line (callers check).
FrfMatrix BuildFrfMatrix(const FrfData& data, double lo_hz, double hi_hz, bool use_coherence = true);

/// The band a measurement holds response in: from the first to the last line where the best
/// channel's coherence, averaged over that line and 5 on each side, is at least `min_coherence`.
/// The whole file if it has no coherence (or no line qualifies). [Hz]
std::pair<double, double> CoherentBand(const FrfData& data, double min_coherence = 0.9);

/// The lines lo_hz <= f <= hi_hz of `H`, with their weights unchanged.
FrfMatrix SubBand(const FrfMatrix& H, double lo_hz, double hi_hz);

}  // namespace identify
