// The exact (Clopper-Pearson) binomial interval of the independent blind test: the beta quantile
// by bisection on the regularized incomplete beta function I_x(a, b) (continued fraction,
// modified Lentz). Nothing here comes from the library: the blind test shares no code with it.
#pragma once

#include <cmath>
#include <utility>

namespace identify::blind {

/// I_x(a, b)'s continued fraction (Numerical Recipes' betacf, modified Lentz), for x < (a+1)/(a+b+2).
inline double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0, d = 1.0 - qab * x / qap;
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d, c = 1.0 + aa / c;
    if (std::abs(d) < kTiny) d = kTiny;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d, h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d, c = 1.0 + aa / c;
    if (std::abs(d) < kTiny) d = kTiny;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < kEps) break;
  }
  return h;
}

/// The regularized incomplete beta function I_x(a, b), a, b > 0, 0 <= x <= 1.
inline double RegularizedIncompleteBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double front =
      std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * BetaContinuedFraction(a, b, x) / a;
  return 1.0 - front * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

/// The p-quantile of the Beta(a, b) distribution, by bisection (I_x is increasing in x).
inline double BetaQuantile(double p, double a, double b) {
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (RegularizedIncompleteBeta(a, b, mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The exact two-sided (1 - alpha) Clopper-Pearson interval of k successes in n trials; [0, 1] for n = 0.
inline std::pair<double, double> ClopperPearson(int k, int n, double alpha = 0.05) {
  if (n <= 0) return {0.0, 1.0};
  const double lo = k == 0 ? 0.0 : BetaQuantile(alpha / 2, k, n - k + 1.0);
  const double hi = k == n ? 1.0 : BetaQuantile(1.0 - alpha / 2, k + 1.0, n - k);
  return {lo, hi};
}

}  // namespace identify::blind
