#include "identify/estimation/pole_refinement.hpp"

#include <cmath>
#include <complex>
#include <limits>
#include <vector>
#include "identify/common/dense_decompositions.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// 1 / z without the library's overflow-safe (and slow) complex division.
inline cd Inv(cd z) {
  const double d = z.real() * z.real() + z.imag() * z.imag();
  return {z.real() / d, -z.imag() / d};
}

// Variable-projection residuals r = (I - Q Q^T) y per channel, stacked, and Kaufman's Jacobian.
class VarproFunctor {
 public:
  VarproFunctor(const FrfMatrix& H, int poles, bool lower, bool upper)
      : inputs_(2 * poles),
        values_(2 * H.num_lines() * H.num_channels()),
        H_(H),
        P_(poles),
        lower_(lower),
        upper_(upper),
        cols_(2 * poles + (lower ? 1 : 0) + (upper ? 1 : 0)) {}

  static cd Pole(const Eigen::VectorXd& x, int j) { return {-std::exp(x[2 * j]), std::exp(x[2 * j + 1])}; }

  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& fvec) {
    Update(x);
    fvec = residual_;
    return 0;
  }

  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& fjac) {
    Update(x);
    const int L = H_.num_lines();
    fjac.resize(values(), inputs());
    V_.resize(2 * L, inputs());
    Eigen::MatrixXd& V = V_;
    for (int c = 0; c < H_.num_channels(); ++c) {
      const Eigen::VectorXd& w = H_.weight[static_cast<size_t>(c)];
      const Eigen::VectorXd& lin = linear_[static_cast<size_t>(c)];
      const Eigen::HouseholderQR<Eigen::MatrixXd>& qr = qr_[static_cast<size_t>(c)];
      const Eigen::MatrixXd& As = a_[static_cast<size_t>(c)];
      for (int j = 0; j < P_; ++j) {
        const cd s = Pole(x, j);
        const cd xr = lin[2 * j], xi = lin[2 * j + 1];
        // d s / d a = Re s (real), d s / d b = i Im s.
        for (int p = 0; p < 2; ++p) {
          const cd ds = p == 0 ? cd(s.real(), 0.0) : cd(0.0, s.imag());
          for (int k = 0; k < L; ++k) {
            const cd iw(0.0, H_.omega[k]);
            const cd a = Inv(iw - s), b = Inv(iw - std::conj(s));
            const cd da = a * a * ds, db = b * b * std::conj(ds);
            const cd dm = xr * (da + db) + xi * (cd(0, 1) * da - cd(0, 1) * db);
            V(k, 2 * j + p) = w[k] * dm.real();
            V(L + k, 2 * j + p) = w[k] * dm.imag();
          }
        }
      }
      // r = y - A x(s): dr ~ -(I - A A^+) dA x (Kaufman), A A^+ V from the QR of A.
      fjac.middleRows(2 * L * c, 2 * L) = As * qr.solve(V) - V;
    }
    return 0;
  }

  void Update(const Eigen::VectorXd& x) {
    if (have_ && x == x_) return;
    x_ = x;
    have_ = true;
    const int L = H_.num_lines();
    const int C = H_.num_channels();
    residual_.resize(2 * L * C);
    qr_.resize(static_cast<size_t>(C));
    a_.resize(static_cast<size_t>(C));
    linear_.resize(static_cast<size_t>(C));
    B_.resize(L, cols_);  // buffers kept between calls: these are large for fine line spacings
    Eigen::MatrixXcd& B = B_;
    for (int k = 0; k < L; ++k) {
      const cd iw(0.0, H_.omega[k]);
      for (int j = 0; j < P_; ++j) {
        const cd s = Pole(x, j);
        const cd a = Inv(iw - s), b = Inv(iw - std::conj(s));
        B(k, 2 * j) = a + b;
        B(k, 2 * j + 1) = cd(0, 1) * a - cd(0, 1) * b;
      }
      int col = 2 * P_;
      if (upper_) B(k, col++) = 1.0;
      if (lower_) B(k, col++) = -1.0 / (H_.omega[k] * H_.omega[k]);
    }
    Eigen::VectorXd y(2 * L);
    for (int c = 0; c < C; ++c) {
      const Eigen::VectorXd& w = H_.weight[static_cast<size_t>(c)];
      Eigen::MatrixXd& As = a_[static_cast<size_t>(c)];
      As.resize(2 * L, cols_);
      As.topRows(L).noalias() = w.asDiagonal() * B.real();
      As.bottomRows(L).noalias() = w.asDiagonal() * B.imag();
      y.head(L) = w.cwiseProduct(H_.H[static_cast<size_t>(c)].real());
      y.tail(L) = w.cwiseProduct(H_.H[static_cast<size_t>(c)].imag());
      const Eigen::VectorXd scale = As.colwise().norm().transpose().cwiseMax(1e-300).cwiseInverse();
      As *= scale.asDiagonal();
      Eigen::HouseholderQR<Eigen::MatrixXd>& qr = qr_[static_cast<size_t>(c)];
      qr.compute(As);
      const Eigen::VectorXd xs = qr.solve(y);
      linear_[static_cast<size_t>(c)] = scale.cwiseProduct(xs);
      residual_.segment(2 * L * c, 2 * L) = y - As * xs;
    }
  }

  double Cost(const Eigen::VectorXd& x) {
    Update(x);
    return residual_.squaredNorm();
  }
  int inputs() const { return inputs_; }
  int values() const { return values_; }
  const Eigen::VectorXd& residual() const { return residual_; }

 private:
  int inputs_, values_;
  const FrfMatrix& H_;
  int P_;
  bool lower_, upper_;
  int cols_;
  bool have_ = false;
  Eigen::VectorXd x_;
  Eigen::VectorXd residual_;
  std::vector<Eigen::HouseholderQR<Eigen::MatrixXd>> qr_;
  std::vector<Eigen::MatrixXd> a_;
  Eigen::MatrixXcd B_;
  Eigen::MatrixXd V_;
  std::vector<Eigen::VectorXd> linear_;
};

}  // namespace

PoleRefinement RefinePoles(const FrfMatrix& H, const Eigen::VectorXcd& initial, bool lower_residual,
                           bool upper_residual, int max_evaluations) {
  PoleRefinement out;
  out.poles = initial;
  const int P = static_cast<int>(initial.size());
  if (P == 0) return out;
  Eigen::VectorXd x(2 * P);
  for (int j = 0; j < P; ++j) {
    x[2 * j] = std::log(std::max(-initial[j].real(), 1e-12 * std::abs(initial[j])));
    x[2 * j + 1] = std::log(std::max(initial[j].imag(), 1e-12));
  }
  VarproFunctor f(H, P, lower_residual, upper_residual);
  out.initial_cost = f.Cost(x);
  // Levenberg-Marquardt on the normal equations of the 2P parameters (J^T J is small; a QR of the
  // tall Jacobian would cost more than the model).
  double cost = out.initial_cost;
  double lambda = 1e-3;
  Eigen::MatrixXd J;
  int evaluations = 1;
  while (evaluations < max_evaluations) {
    f.df(x, J);
    const Eigen::VectorXd g = J.transpose() * f.residual();
    const Eigen::MatrixXd A = J.transpose() * J;
    const Eigen::VectorXd D = A.diagonal().cwiseMax(1e-300);
    bool accepted = false;
    Eigen::VectorXd step;
    while (evaluations < max_evaluations && lambda < 1e12) {
      Eigen::MatrixXd Al = A;
      Al.diagonal() += lambda * D;
      step = -Al.ldlt().solve(g);
      const Eigen::VectorXd trial = x + step;
      const double c = trial.allFinite() ? f.Cost(trial) : std::numeric_limits<double>::infinity();
      ++evaluations;
      if (c < cost) {
        const double decrease = (cost - c) / cost;
        x = trial;
        cost = c;
        lambda = std::max(lambda / 3.0, 1e-12);
        accepted = true;
        if (decrease < 1e-7 || step.norm() < 1e-9 * (1.0 + x.norm())) evaluations = max_evaluations;  // converged
        break;
      }
      lambda *= 4.0;
    }
    if (!accepted) break;
  }
  out.evaluations = evaluations;
  out.final_cost = f.Cost(x);
  if (!x.allFinite() || !(out.final_cost < out.initial_cost)) {
    out.final_cost = out.initial_cost;
    return out;
  }
  out.improved = true;
  for (int j = 0; j < P; ++j) out.poles[j] = VarproFunctor::Pole(x, j);
  return out;
}

}  // namespace identify
