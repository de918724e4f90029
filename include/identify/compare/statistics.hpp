// The statistics of a chain comparison: how much independent information the residuals hold,
// information criteria from the residual likelihood, and a paired test of predictive accuracy.
//
// Residuals here are the standardised receptance residuals e = (H_model - H_meas) / sigma of the
// fit (sigma the coherence-based noise of each line, fit/fit_data.hpp), real and imaginary parts.
//
// Correlation. The analyser's windows (force window, exponential window) smooth the spectra, and
// the noise level sigma is itself smoothed over neighbouring lines, so the residuals of
// neighbouring lines are correlated; channels of one impact share its force noise. N = 2 lines
// channels then overstates the independent information, and AIC/BIC and any test that counted
// lines as independent would favour extra parameters. Both effects are measured on the residuals
// of the model that fits best (the closest to pure noise) and applied to every model alike (the
// data are the same):
//   tau  = 1 + 2 sum_{k=1..K} rho_k, the integrated autocorrelation time along the lines (pooled
//          over channels, real and imaginary parts), by Geyer's initial monotone sequence
//          estimator (Geyer 1992, Statistical Science 7: the sums of adjacent pairs of rho are
//          positive and decreasing for a stationary series; the sum stops at the first pair that
//          is not positive, each pair capped by the one before), at least 1;
//   d_ch = C / C_eff, C_eff = C^2 / sum_ij rho_ij^2 the effective number of independent channels
//          (participation ratio of the channels' residual correlation matrix);
//   N_eff = N / (tau d_ch).
//
// Likelihood. Gaussian residuals of unknown common scale: -2 ln L = N_eff ln(RSS / N) + const,
//   AIC = N_eff ln(RSS / N) + 2 p,   BIC = N_eff ln(RSS / N) + p ln(N_eff)   (p free parameters).
//
// Paired test of prediction. Two models' held-out losses cut by cut (data_splits.hpp: each cut
// is refitted without its data and predicts them): d_s = ln(loss_A,s / loss_B,s), the log ratio
// of the mean squared standardised prediction errors of cut s. The mean of d over the k cuts over
// its standard error is Student's t with k - 1 degrees of freedom when both predict equally well.
// The cut, not the line, is the unit: the difference between two chains' prediction errors is a
// smooth function of frequency (its autocorrelation along the lines is 0.6-0.95 at lag 1 on the
// shipped data), so the lines of one band are one piece of evidence, not hundreds; and the log
// ratio weighs a band where one chain is twice as wrong the same whether it holds a resonance
// peak or not, where a difference of raw squared errors would be decided by a few peak lines.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace identify {

struct ResidualCorrelation {
  std::vector<double> autocorrelation;  ///< rho_k along the lines, k = 0..max lag examined
  int correlated_lags = 0;              ///< K: lags summed into tau (0: none, tau = 1)
  double tau = 1.0;                     ///< integrated autocorrelation time along the lines [lines]
  double channel_factor = 1.0;          ///< d_ch = C / C_eff
  double effective_channels = 1.0;
  double n = 0;      ///< residuals (2 lines channels)
  double n_eff = 0;  ///< N / (tau d_ch)
};

/// From standardised residuals (lines x channels, complex). Lines must be in frequency order;
/// at most `max_lag` lags are examined.
ResidualCorrelation EstimateResidualCorrelation(const Eigen::MatrixXcd& e, int max_lag = 60);

struct InformationCriteria {
  double rss = 0;             ///< sum of squared standardised residuals
  double log_likelihood = 0;  ///< -N_eff/2 ln(RSS/N) (without the constant)
  double aic = 0, bic = 0;
};

/// Precondition: rss > 0, n >= n_eff > 0.
InformationCriteria ComputeInformationCriteria(double rss, double n, double n_eff, int parameters);

struct PairedTest {
  double mean_log_ratio = 0;  ///< mean of d (> 0: A predicts worse)
  double ratio = 1;           ///< exp(mean): A's held-out loss over B's, geometric mean over the cuts
  double standard_error = 0;  ///< of the mean
  double t = 0;               ///< mean / standard error (0 when both are 0, +-inf when only the error is)
  int cuts = 0;
  int worse_cuts = 0;  ///< cuts where A's loss is larger
  double p_value = 1;  ///< one-sided, P(T >= t) for T ~ t(cuts - 1); 1 with fewer than 2 cuts
};

/// The paired t test above on two models' per-cut held-out losses (same cuts, all > 0).
PairedTest PairedLogRatioTest(const std::vector<double>& loss_a, const std::vector<double>& loss_b);

/// P(T >= t) for Student's t with `dof` > 0 degrees of freedom.
double StudentTUpperTail(double t, double dof);

}  // namespace identify
