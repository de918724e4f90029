// The check tables of the reference machine's specification (shared/reference-machine.md,
// sections 6-8), typed in as printed: M and Kp to the printed digits, G in closed form from the
// paper's parameters (eq. 5), the modal table.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>

namespace identify::reference {

struct DroopReinSpec {
  // Paper parameters (reference-machine.md section 3).
  static constexpr double xh = 0.25, zh = 5.50, xK = 1.60, xJ = 0.20, yJ = 0.30, xP = 0.07, yP = 0.04, zP = -2.80;

  /// Paper eq. (5), columns (theta, beta, alpha, zeta, gamma).
  static Eigen::Matrix<double, 3, 5> G() {
    Eigen::Matrix<double, 3, 5> G;
    G << zh + zP, zP, -(yJ + yP), 0, zP,  //
        0, 0, xJ + xP, -zP, 0,            //
        -(xh + xK + xJ + xP), -(xK + xJ + xP), 0, yP, -xP;
    return G;
  }

  /// Mass matrix check values [kg m^2] (section 6), as printed.
  static constexpr const char* kM[5][5] = {{"1.32342e+06", "54334.1", "-3120.96", "0", "-6128"},
                                           {"54334.1", "63961.4", "23.9382", "0", "3552"},
                                           {"-3120.96", "23.9382", "1563.69", "352", "528"},
                                           {"0", "0", "352", "3552", "0"},
                                           {"-6128", "3552", "528", "0", "3552"}};

  /// Gravity stiffness check values [N m/rad] (section 6), as printed.
  static constexpr const char* kKp[5][5] = {{"-2.4036e+06", "27784", "5609.4", "0", "17266"},
                                            {"27784", "27784", "5609.4", "0", "17266"},
                                            {"5609.4", "5609.4", "0", "0", "0"},
                                            {"0", "0", "0", "17266", "0"},
                                            {"17266", "17266", "0", "0", "17266"}};

  /// Modal table (section 8): f [Hz], zeta.
  static constexpr double kFrequencyHz[5] = {36.10, 47.60, 75.89, 99.58, 114.89};
  static constexpr double kDampingRatio[5] = {0.0800, 0.0300, 0.0600, 0.0600, 0.0400};
};

/// True if `value` rounds to `printed` (a decimal or scientific literal as printed in a
/// table): |value - printed| <= half a unit of the last printed digit.
inline bool EqualToPrintedDigits(double value, const std::string& printed) {
  const double p = std::stod(printed);
  const auto e = printed.find_first_of("eE");
  const std::string mantissa = printed.substr(0, e);
  const int exponent = e == std::string::npos ? 0 : std::stoi(printed.substr(e + 1));
  const auto dot = mantissa.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
  const double unit = std::pow(10.0, exponent - decimals);
  return std::abs(value - p) <= 0.5 * unit * (1.0 + 1e-12);
}

}  // namespace identify::reference
