// Complex mode indicator function (Shih, Tsuei, Allemang, Brown 1988): the singular values of the
// FRF matrix H(w) (outputs x references) at each line. A peak of the first curve marks a mode; a
// peak of the second curve at the same frequency marks a second (close or repeated) mode. With a
// single reference the one curve is |H_o(w)| over the outputs.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "identify/estimation/frf_matrix.hpp"

namespace identify {

struct CmifPeak {
  double f_hz = 0.0;        ///< frequency of the peak line [Hz]
  double value = 0.0;       ///< singular value there [m/N]
  int curve = 0;            ///< 0 for the first (largest) singular value, 1 for the second, ...
  double prominence = 0.0;  ///< peak / the higher of the two valleys that separate it from higher peaks
};

struct Cmif {
  Eigen::VectorXd freq_hz;          ///< the lines [Hz]
  Eigen::MatrixXd singular_values;  ///< lines x min(outputs, references) [m/N], descending per line
  std::vector<CmifPeak> peaks;      ///< by frequency: local maxima with prominence >= the threshold
};

/// The CMIF of the receptance matrix `H`. Peaks: local maxima of each curve whose prominence is at
/// least `min_prominence` (a ratio; 2 = 6 dB) and whose rise above the higher valley is at least 10
/// times the curve's line-to-line jitter nearby (the median over 51 lines), which noise peaks lack.
Cmif ComputeCmif(const FrfMatrix& H, double min_prominence = 2.0);

}  // namespace identify
