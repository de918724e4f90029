// The milling process as the stability analysis sees it: the cut, the cutting-force law and the
// directional coefficients that turn the tool tip's vibration into a regenerative force.
//
// Conventions (those of Altintas & Budak 1995): the feed is along the machine's x axis and the
// cut lies in the x-y plane. The immersion angle phi of a tooth is measured from +y, clockwise
// (the cutter turns clockwise seen from +z); a tooth cuts while entry <= phi <= exit (slotting
// 0..180 deg, down-milling half immersion 90..180, up-milling half immersion 0..90). The chip of
// a tooth is h = f_z sin(phi) plus its dynamic part; the tangential force is F_t = Kt a h and the
// radial force F_r = Kr F_t, a the axial depth of cut.
//
// The dynamic chip is the radial projection of the tip's displacement now minus one tooth period
// tau ago, so that the force on the tool is
//   F(t) = a H(t) (u(t) - u(t - tau)),   H(t) = Kt sum_j g_j(t) D(phi_j(t)),
//   D(phi) = [ -(cos + Kr sin) sin   -(cos + Kr sin) cos ]
//            [  (sin - Kr cos) sin    (sin - Kr cos) cos ],
// u = (u_x, u_y) [m], F [N], a [m], Kt [N/m^2], H [N/m^2]; g_j the screen function of tooth j
// (1 while it cuts). The mean of H over a tooth period is Kt N alpha / (4 pi), alpha the average
// directional coefficients of the zero-order solution.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace identify {

/// One milling operation (the cutter and the cut); angles in degrees.
struct MillingConditions {
  int teeth = 2;           ///< N, teeth of the cutter (equally spaced)
  double kt = 0.0;         ///< Kt, tangential cutting-force coefficient [N/m^2], > 0
  double kr = 0.0;         ///< Kr = F_r / F_t [-], >= 0
  double entry_deg = 0.0;  ///< entry angle [deg], 0 <= entry < exit
  double exit_deg = 180;   ///< exit angle [deg], <= 180

  /// Empty if valid, else a message naming the offending option (--teeth, --kt, --kr,
  /// --entry-deg, --exit-deg) and the rule it violates.
  std::string Validate() const;
  double entry_rad() const;
  double exit_rad() const;
};

/// The average directional coefficients alpha of the zero-order solution [-] (Altintas & Budak):
///   alpha_xx = 1/2 [ cos 2phi - 2 Kr phi + Kr sin 2phi ],  alpha_xy = 1/2 [ -sin 2phi - 2 phi + Kr cos 2phi ],
///   alpha_yx = 1/2 [ -sin 2phi + 2 phi + Kr cos 2phi ],  alpha_yy = 1/2 [ -cos 2phi - 2 Kr phi - Kr sin 2phi ],
/// each evaluated from entry to exit.
Eigen::Matrix2d DirectionalCoefficients(const MillingConditions& cut);

/// D(phi) of the header [-] for one tooth at immersion phi [rad] (no screen function).
Eigen::Matrix2d ToothDirectionalMatrix(double phi, double kr);

/// The mean of H(t) [N/m^2] while the cutter turns from phi0 to phi1 (tooth 0's immersion, rad,
/// phi1 > phi0, phi1 - phi0 <= 2 pi / N), integrated in closed form over the parts of the interval
/// in which each tooth cuts.
Eigen::Matrix2d MeanDirectionalMatrix(const MillingConditions& cut, double phi0, double phi1);

/// The time-periodic directional matrix of one tooth period cut into `intervals` equal parts:
/// entry i is the mean of H over part i [N/m^2] (the semi-discretization's H_i).
std::vector<Eigen::Matrix2d> PeriodicDirectionalMatrix(const MillingConditions& cut, int intervals);

/// Tooth period tau [s] at `rpm`: 60 / (N rpm).
double ToothPeriod(const MillingConditions& cut, double rpm);

}  // namespace identify
