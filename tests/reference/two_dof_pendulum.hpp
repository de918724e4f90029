// A two-DOF chain worked by hand: two point masses stacked on the z axis, m1 at height L1 and
// m2 at L1 + L2, rotating about y at the origin (q1, carries both) and at (0, 0, L1) (q2,
// carries m2). With u = n x r, e_y x e_z = e_x:
//   u_x(m1) = L1 q1,  u_x(m2) = (L1 + L2) q1 + L2 q2,
//   M = [m1 L1^2 + m2 (L1+L2)^2,  m2 L2 (L1+L2);  m2 L2 (L1+L2),  m2 L2^2],
//   G at m2 = [L1 + L2, L2; 0, 0; 0, 0],
// gravity -z: z(m) = L cos q, so V'' = -m g L (an inverted pendulum):
//   Kp = -g [m1 L1 + m2 (L1+L2),  m2 L2;  m2 L2,  m2 L2],
// and H_xx(w) = G Z^-1 G^T with the 2 x 2 inverse written out.
#pragma once

#include <complex>

namespace identify::reference {

struct TwoDofPendulum {
  double m1, m2, L1, L2, k1, k2, b1, b2, g;

  double M11() const { return m1 * L1 * L1 + m2 * (L1 + L2) * (L1 + L2); }
  double M12() const { return m2 * L2 * (L1 + L2); }
  double M22() const { return m2 * L2 * L2; }
  double Kp11() const { return -g * (m1 * L1 + m2 * (L1 + L2)); }
  double Kp12() const { return -g * m2 * L2; }
  double Kp22() const { return -g * m2 * L2; }

  /// H_xx at the top mass; `with_gravity` adds Kp to K.
  std::complex<double> Hxx(double w, bool with_gravity) const {
    using cd = std::complex<double>;
    const double gk = with_gravity ? 1.0 : 0.0;
    const cd z11 = k1 + gk * Kp11() - w * w * M11() + cd(0, w * b1);
    const cd z12 = gk * Kp12() - w * w * M12();
    const cd z22 = k2 + gk * Kp22() - w * w * M22() + cd(0, w * b2);
    const cd det = z11 * z22 - z12 * z12;
    const double g1 = L1 + L2, g2 = L2;
    // G Z^-1 G^T with Z^-1 = [z22, -z12; -z12, z11] / det
    return (g1 * g1 * z22 - 2.0 * g1 * g2 * z12 + g2 * g2 * z11) / det;
  }
};

}  // namespace identify::reference
