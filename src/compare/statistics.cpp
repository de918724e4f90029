#include "identify/compare/statistics.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace identify {

ResidualCorrelation EstimateResidualCorrelation(const Eigen::MatrixXcd& e, int max_lag) {
  ResidualCorrelation out;
  const Eigen::Index L = e.rows(), C = e.cols();
  out.n = 2.0 * static_cast<double>(L * C);
  out.n_eff = out.n;
  if (L < 3 || C < 1) return out;
  // Real and imaginary parts of every channel as 2C series along the lines, centred.
  Eigen::MatrixXd s(L, 2 * C);
  for (Eigen::Index c = 0; c < C; ++c) {
    s.col(2 * c) = e.col(c).real();
    s.col(2 * c + 1) = e.col(c).imag();
  }
  s.rowwise() -= s.colwise().mean();
  const double var = s.squaredNorm();
  if (!(var > 0) || !std::isfinite(var)) return out;

  // Pooled autocorrelation along the lines.
  const int K = static_cast<int>(std::min<Eigen::Index>(max_lag, L / 4));
  out.autocorrelation.push_back(1.0);
  for (int k = 1; k <= K; ++k) {
    const double cov = (s.topRows(L - k).array() * s.bottomRows(L - k).array()).sum();
    out.autocorrelation.push_back(cov / var);
  }
  // Geyer's initial monotone sequence: the sums of adjacent pairs G_m = rho_2m + rho_2m+1 are
  // positive and decreasing for a stationary series; sum them until the first that is not
  // positive, each capped by the one before (sampling noise at long lags is cut off that way).
  double tau = -1.0, previous = std::numeric_limits<double>::infinity();
  for (int m = 0; 2 * m + 1 <= K; ++m) {
    double g = out.autocorrelation[static_cast<size_t>(2 * m)] + out.autocorrelation[static_cast<size_t>(2 * m + 1)];
    if (!(g > 0)) break;
    g = std::min(g, previous);
    previous = g;
    tau += 2.0 * g;
    out.correlated_lags = 2 * m + 1;
  }
  out.tau = std::max(1.0, tau);
  if (out.tau == 1.0) out.correlated_lags = 0;

  // Correlation between channels at the same line (real and imaginary parts as samples).
  if (C > 1) {
    Eigen::MatrixXd x(2 * L, C);
    for (Eigen::Index c = 0; c < C; ++c) {
      x.col(c).head(L) = s.col(2 * c);
      x.col(c).tail(L) = s.col(2 * c + 1);
    }
    Eigen::MatrixXd R = x.transpose() * x;
    const Eigen::VectorXd d = R.diagonal().cwiseMax(1e-300).cwiseSqrt();
    R = d.cwiseInverse().asDiagonal() * R * d.cwiseInverse().asDiagonal();
    out.effective_channels = static_cast<double>(C * C) / R.squaredNorm();
    out.channel_factor = std::max(1.0, static_cast<double>(C) / out.effective_channels);
  }
  out.n_eff = out.n / (out.tau * out.channel_factor);
  return out;
}

InformationCriteria ComputeInformationCriteria(double rss, double n, double n_eff, int parameters) {
  assert(rss > 0 && n >= n_eff && n_eff > 0);
  InformationCriteria ic;
  ic.rss = rss;
  ic.log_likelihood = -0.5 * n_eff * std::log(rss / n);
  ic.aic = -2.0 * ic.log_likelihood + 2.0 * parameters;
  ic.bic = -2.0 * ic.log_likelihood + parameters * std::log(n_eff);
  return ic;
}

namespace {

// Continued fraction of the regularised incomplete beta function (Lentz; Numerical Recipes 6.4).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  d = 1.0 / (std::abs(d) < kTiny ? kTiny : d);
  double h = d;
  for (int m = 1; m <= 300; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + aa * d;
    d = 1.0 / (std::abs(d) < kTiny ? kTiny : d);
    c = 1.0 + aa / c;
    c = std::abs(c) < kTiny ? kTiny : c;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + aa * d;
    d = 1.0 / (std::abs(d) < kTiny ? kTiny : d);
    c = 1.0 + aa / c;
    c = std::abs(c) < kTiny ? kTiny : c;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEps) break;
  }
  return h;
}

// I_x(a, b).
double RegularisedIncompleteBeta(double a, double b, double x) {
  if (x <= 0) return 0.0;
  if (x >= 1) return 1.0;
  const double front =
      std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - front * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

}  // namespace

double StudentTUpperTail(double t, double dof) {
  assert(dof > 0);
  if (std::isnan(t)) return 1.0;
  if (std::isinf(t)) return t > 0 ? 0.0 : 1.0;
  const double tail = 0.5 * RegularisedIncompleteBeta(0.5 * dof, 0.5, dof / (dof + t * t));  // P(T >= |t|)
  return t >= 0 ? tail : 1.0 - tail;
}

PairedTest PairedLogRatioTest(const std::vector<double>& loss_a, const std::vector<double>& loss_b) {
  assert(loss_a.size() == loss_b.size());
  PairedTest t;
  t.cuts = static_cast<int>(loss_a.size());
  if (t.cuts == 0) return t;
  std::vector<double> d;
  for (size_t s = 0; s < loss_a.size(); ++s) {
    assert(loss_a[s] > 0 && loss_b[s] > 0);
    d.push_back(std::log(loss_a[s] / loss_b[s]));
    t.worse_cuts += loss_a[s] > loss_b[s];
  }
  double mean = 0;
  for (double x : d) mean += x;
  mean /= t.cuts;
  t.mean_log_ratio = mean;
  t.ratio = std::exp(mean);
  if (t.cuts < 2) return t;
  double ss = 0;
  for (double x : d) ss += (x - mean) * (x - mean);
  t.standard_error = std::sqrt(ss / (t.cuts - 1) / t.cuts);
  t.t = t.standard_error > 0 ? mean / t.standard_error : (mean == 0 ? 0.0 : std::copysign(INFINITY, mean));
  t.p_value = StudentTUpperTail(t.t, t.cuts - 1);
  return t;
}

}  // namespace identify
