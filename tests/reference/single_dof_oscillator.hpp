// Closed form of the single-DOF oscillator m x'' + b x' + k x = f (textbook):
//   H(w) = 1 / (k - m w^2 + i b w),  poles s = -zeta w0 +- i w0 sqrt(1 - zeta^2),
//   w0 = sqrt(k/m), zeta = b / (2 sqrt(k m)); impulse response h(t) = exp(-zeta w0 t) sin(wd t)/(m wd).
#pragma once

#include <cmath>
#include <complex>

namespace identify::reference {

struct SingleDofOscillator {
  double m, b, k;

  std::complex<double> Receptance(double w) const { return 1.0 / std::complex<double>(k - m * w * w, b * w); }
  double w0() const { return std::sqrt(k / m); }
  double zeta() const { return b / (2.0 * std::sqrt(k * m)); }
  /// The pole with Im > 0 (underdamped only).
  std::complex<double> Pole() const { return {-zeta() * w0(), w0() * std::sqrt(1.0 - zeta() * zeta())}; }
  double ImpulseResponse(double t) const {
    const double wd = w0() * std::sqrt(1.0 - zeta() * zeta());
    return std::exp(-zeta() * w0() * t) * std::sin(wd * t) / (m * wd);
  }
};

}  // namespace identify::reference
