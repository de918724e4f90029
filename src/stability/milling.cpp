#include "identify/stability/milling.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace identify {
namespace {

constexpr double kPi = std::numbers::pi;

/// The antiderivative of D(phi) (see the header).
Eigen::Matrix2d ToothDirectionalIntegral(double phi, double kr) {
  // Integrals of sin^2, sin cos, cos^2.
  const double ss = phi / 2 - std::sin(2 * phi) / 4;
  const double sc = -std::cos(2 * phi) / 4;
  const double cc = phi / 2 + std::sin(2 * phi) / 4;
  Eigen::Matrix2d m;
  m << -(sc + kr * ss), -(cc + kr * sc),  //
      ss - kr * sc, sc - kr * cc;
  return m;
}

/// The integral of D over [a, b] intersected with [lo, hi] (all rad).
Eigen::Matrix2d CutIntegral(double a, double b, double lo, double hi, double kr) {
  const double from = std::max(a, lo), to = std::min(b, hi);
  if (!(to > from)) return Eigen::Matrix2d::Zero();
  return ToothDirectionalIntegral(to, kr) - ToothDirectionalIntegral(from, kr);
}

}  // namespace

std::string MillingConditions::Validate() const {
  if (teeth < 1) return fmt::format("--teeth = {} violates teeth >= 1", teeth);
  if (!(std::isfinite(kt) && kt > 0)) return fmt::format("--kt = {} violates Kt > 0 [N/m^2]", kt);
  if (!(std::isfinite(kr) && kr >= 0)) return fmt::format("--kr = {} violates Kr >= 0", kr);
  if (!(std::isfinite(entry_deg) && entry_deg >= 0))
    return fmt::format("--entry-deg = {} violates 0 <= entry (degrees from +y, clockwise)", entry_deg);
  if (!(std::isfinite(exit_deg) && exit_deg <= 180))
    return fmt::format("--exit-deg = {} violates exit <= 180 (degrees from +y, clockwise)", exit_deg);
  if (!(entry_deg < exit_deg))
    return fmt::format("--entry-deg = {} violates entry < exit (--exit-deg = {})", entry_deg, exit_deg);
  return "";
}

double MillingConditions::entry_rad() const { return entry_deg * kPi / 180; }
double MillingConditions::exit_rad() const { return exit_deg * kPi / 180; }

Eigen::Matrix2d DirectionalCoefficients(const MillingConditions& cut) {
  const double kr = cut.kr;
  auto at = [kr](double p) {
    Eigen::Matrix2d a;
    a << 0.5 * (std::cos(2 * p) - 2 * kr * p + kr * std::sin(2 * p)),
        0.5 * (-std::sin(2 * p) - 2 * p + kr * std::cos(2 * p)),
        0.5 * (-std::sin(2 * p) + 2 * p + kr * std::cos(2 * p)),
        0.5 * (-std::cos(2 * p) - 2 * kr * p - kr * std::sin(2 * p));
    return a;
  };
  return at(cut.exit_rad()) - at(cut.entry_rad());
}

Eigen::Matrix2d ToothDirectionalMatrix(double phi, double kr) {
  const double s = std::sin(phi), c = std::cos(phi);
  Eigen::Matrix2d d;
  d << -(c + kr * s) * s, -(c + kr * s) * c,  //
      (s - kr * c) * s, (s - kr * c) * c;
  return d;
}

Eigen::Matrix2d MeanDirectionalMatrix(const MillingConditions& cut, double phi0, double phi1) {
  const double pitch = 2 * kPi / cut.teeth;
  const double lo = cut.entry_rad(), hi = cut.exit_rad();
  Eigen::Matrix2d sum = Eigen::Matrix2d::Zero();
  for (int j = 0; j < cut.teeth; ++j) {
    // Tooth j's immersion over the interval, shifted into [0, 2 pi); an interval that wraps
    // past 2 pi meets the cut again one revolution on.
    double a = std::fmod(phi0 + j * pitch, 2 * kPi);
    if (a < 0) a += 2 * kPi;
    const double b = a + (phi1 - phi0);
    sum += CutIntegral(a, b, lo, hi, cut.kr) + CutIntegral(a, b, lo + 2 * kPi, hi + 2 * kPi, cut.kr);
  }
  return cut.kt * sum / (phi1 - phi0);
}

std::vector<Eigen::Matrix2d> PeriodicDirectionalMatrix(const MillingConditions& cut, int intervals) {
  const double pitch = 2 * kPi / cut.teeth;
  std::vector<Eigen::Matrix2d> h(static_cast<size_t>(intervals));
  for (int i = 0; i < intervals; ++i)
    h[static_cast<size_t>(i)] = MeanDirectionalMatrix(cut, pitch * i / intervals, pitch * (i + 1) / intervals);
  return h;
}

double ToothPeriod(const MillingConditions& cut, double rpm) { return 60.0 / (cut.teeth * rpm); }

}  // namespace identify
