#include "identify/stability/stability.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "identify/common/diagnostics.hpp"
#include "identify/common/parallel.hpp"
#include "identify/dynamics/mbk.hpp"
#include "identify/modal/poles.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsMachineParameter(ParameterKind kind) {
  return kind != ParameterKind::kSensorAngle && kind != ParameterKind::kWindowDecay &&
         kind != ParameterKind::kBlowAngle;
}

/// The machine parameters of the covariance: index into params and into the covariance.
struct CovariantParameter {
  int param = -1, row = -1;
  double sigma = 0;
};
std::vector<CovariantParameter> CovariantParameters(const FittedCovariance& covariance,
                                                    const std::vector<ParameterInfo>& params) {
  std::vector<CovariantParameter> out;
  if (covariance.matrix.rows() != static_cast<Eigen::Index>(covariance.names.size())) return out;
  for (size_t r = 0; r < covariance.names.size(); ++r) {
    const int p = FindParameter(params, covariance.names[r]);
    const double var = covariance.matrix(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(r));
    if (p < 0 || !IsMachineParameter(params[static_cast<size_t>(p)].kind) || !(var > 0)) continue;
    out.push_back({p, static_cast<int>(r), std::sqrt(var)});
  }
  return out;
}

Mbk CheckedMbk(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values) {
  const Mbk mbk = AssembleMbk(model, params, values);
  if (std::string e = CheckMbk(model, mbk); !e.empty()) throw InputError(model.source_file, 0, "", e);
  return mbk;
}

ModalSolution CheckedPoles(const Mbk& mbk) {
  ModalSolution sol = ComputePoles(mbk);
  if (!sol.ok() && !sol.frequency_dependent && sol.status != ModalStatus::kDefective)
    throw NumericalError("the model's poles: " + sol.message);
  return sol;
}

/// The half-step of parameter c's central difference: half a standard deviation, kept inside
/// the positive range of a log-scale parameter.
double Step(const ParameterInfo& info, double value, double sigma) {
  double h = 0.5 * sigma;
  if (info.log_scale) h = std::min(h, 0.5 * std::abs(value));
  return h;
}

/// depth +- 1.96 sqrt(J Sigma J^T) at each speed; J: speeds x parameters [m / SI].
void SetBand(const Eigen::MatrixXd& J, const Eigen::MatrixXd& sigma, StabilityResult* r) {
  const size_t n = r->boundary.rpm.size();
  r->depth_lo_m.assign(n, kNaN);
  r->depth_hi_m.assign(n, kNaN);
  for (size_t i = 0; i < n; ++i) {
    const double d = r->boundary.depth_m[i];
    const Eigen::RowVectorXd j = J.row(static_cast<Eigen::Index>(i));
    if (!std::isfinite(d) || !j.allFinite()) continue;
    const double half = 1.96 * std::sqrt(std::max(0.0, (j * sigma * j.transpose())(0, 0)));
    r->depth_lo_m[i] = std::max(0.0, d - half);
    r->depth_hi_m[i] = d + half;
  }
}

Eigen::MatrixXd SubCovariance(const FittedCovariance& covariance, const std::vector<CovariantParameter>& cov) {
  Eigen::MatrixXd S(cov.size(), cov.size());
  for (size_t a = 0; a < cov.size(); ++a)
    for (size_t b = 0; b < cov.size(); ++b) S(a, b) = covariance.matrix(cov[a].row, cov[b].row);
  return S;
}

/// The zero-order boundary of the machine at `values` on the chatter grid `omega`.
StabilityBoundary ZeroOrderAt(const ChainModel& model, const std::vector<ParameterInfo>& params,
                              const Eigen::VectorXd& values, const Eigen::VectorXd& omega, const StabilityOptions& o) {
  const Mbk mbk = CheckedMbk(model, params, values);
  const ModalSolution sol = CheckedPoles(mbk);
  TipReceptance tip;
  tip.omega = omega;
  tip.G = ModelTipReceptance(mbk, sol, omega);
  return ZeroOrderLobes(o.cut, tip, o.rpm);
}

void ZeroOrderBand(const ChainModel& model, const std::vector<ParameterInfo>& params, const Eigen::VectorXd& values,
                   const Eigen::VectorXd& omega, const StabilityOptions& o, const std::vector<CovariantParameter>& cov,
                   const FittedCovariance& covariance, StabilityResult* r) {
  Eigen::MatrixXd J(o.rpm.size(), cov.size());
  for (size_t c = 0; c < cov.size(); ++c) {
    const int p = cov[c].param;
    const double h = Step(params[static_cast<size_t>(p)], values[p], cov[c].sigma);
    Eigen::VectorXd up = values, down = values;
    up[p] += h, down[p] -= h;
    const StabilityBoundary bu = ZeroOrderAt(model, params, up, omega, o),
                            bd = ZeroOrderAt(model, params, down, omega, o);
    for (size_t i = 0; i < o.rpm.size(); ++i) J(i, c) = (bu.depth_m[i] - bd.depth_m[i]) / (2 * h);
  }
  SetBand(J, SubCovariance(covariance, cov), r);
}

CuttingStructure StructureAt(const ChainModel& model, const std::vector<ParameterInfo>& params,
                             const Eigen::VectorXd& values, const StabilityOptions& o) {
  return CuttingStructureOf(RealiseStateSpace(model, CheckedMbk(model, params, values), o.hysteresis));
}

void SemiDiscretizationBand(const ChainModel& model, const std::vector<ParameterInfo>& params,
                            const Eigen::VectorXd& values, const StabilityOptions& o,
                            const std::vector<CovariantParameter>& cov, const FittedCovariance& covariance,
                            const CuttingStructure& nominal, StabilityResult* r) {
  std::vector<CuttingStructure> up(cov.size()), down(cov.size());
  std::vector<double> steps(cov.size());
  for (size_t c = 0; c < cov.size(); ++c) {
    const int p = cov[c].param;
    steps[c] = Step(params[static_cast<size_t>(p)], values[p], cov[c].sigma);
    Eigen::VectorXd u = values, d = values;
    u[p] += steps[c], d[p] -= steps[c];
    up[c] = StructureAt(model, params, u, o), down[c] = StructureAt(model, params, d, o);
  }
  const auto H = PeriodicDirectionalMatrix(o.cut, std::max(2, o.sd.intervals));
  Eigen::MatrixXd J = Eigen::MatrixXd::Constant(o.rpm.size(), cov.size(), kNaN);
  ParallelFor(static_cast<int>(o.rpm.size()), o.sd.threads, [&](int i) {
    const double a = r->boundary.depth_m[static_cast<size_t>(i)], n = o.rpm[static_cast<size_t>(i)];
    if (!std::isfinite(a)) return;
    auto f = [&](const CuttingStructure& s, double depth) {
      return std::log(std::abs(CriticalMultiplier(s, o.cut, H, n, depth)));
    };
    const double da = 1e-3 * a;
    const double slope = (f(nominal, a + da) - f(nominal, a - da)) / (2 * da);
    if (!(slope > 0)) return;
    for (size_t c = 0; c < cov.size(); ++c)
      J(i, static_cast<Eigen::Index>(c)) = -(f(up[c], a) - f(down[c], a)) / (2 * steps[c]) / slope;
  });
  SetBand(J, SubCovariance(covariance, cov), r);
}

void Finish(StabilityResult* r) {
  r->pockets = StablePockets(r->boundary);
  if (r->method == StabilityMethod::kSemiDiscretization) {
    r->min_depth_m = INFINITY;
    for (size_t i = 0; i < r->boundary.rpm.size(); ++i)
      if (r->boundary.depth_m[i] < r->min_depth_m)
        r->min_depth_m = r->boundary.depth_m[i], r->min_depth_chatter_hz = r->boundary.chatter_hz[i];
  }
}

}  // namespace

const char* ToString(StabilityMethod method) { return method == StabilityMethod::kZeroOrder ? "zoa" : "sd"; }

StabilityResult ModelStability(const ChainModel& model, const StabilityOptions& o, const FittedCovariance& covariance) {
  if (model.measurement_point < 0)
    throw InputError(model.source_file, 0, "measurement_point",
                     "the model has no measurement point P: the stability analysis needs the tool tip");
  if (model.point(model.measurement_point).body < 0)
    throw InputError(model.source_file, 0, "measurement_point",
                     "the measurement point P is on the ground: the tool tip does not move, there are no lobes");
  const auto params = ListParameters(model);
  const Eigen::VectorXd values = StartValues(params);
  const Mbk mbk = CheckedMbk(model, params, values);
  const ModalSolution sol = CheckedPoles(mbk);
  const Eigen::VectorXd omega = ChatterFrequencyGrid(sol, o.f_max_hz);
  const TipReceptance tip = ModelTipReceptanceOn(mbk, sol, omega);

  StabilityResult r;
  r.method = o.method;
  r.source = "model";
  r.boundary = ZeroOrderLobes(o.cut, tip, o.rpm);
  r.min_depth_m = ZeroOrderMinimumDepth(o.cut, tip, &r.min_depth_chatter_hz);
  CuttingStructure structure;
  if (o.method == StabilityMethod::kSemiDiscretization) {
    structure = StructureAt(model, params, values, o);
    std::vector<double> near = r.boundary.chatter_hz;
    for (double& f : near)
      if (!std::isfinite(f)) f = r.min_depth_chatter_hz;
    r.boundary = SemiDiscretizationLobes(structure, o.cut, o.rpm, r.boundary.depth_m, near, o.sd);
  }
  const auto cov = CovariantParameters(covariance, params);
  r.band_parameters = static_cast<int>(cov.size());
  if (!o.band) {
    r.band_method = "not asked for";
  } else if (cov.empty()) {
    r.band_method = "none: the model carries no covariance of its machine parameters (fit it to get one)";
  } else if (o.method == StabilityMethod::kZeroOrder) {
    ZeroOrderBand(model, params, values, omega, o, cov, covariance, &r);
    r.band_method = fmt::format(
        "linearisation of the fit's covariance ({} machine parameters, central differences "
        "of half a standard deviation): depth +- 1.96 sd",
        cov.size());
  } else {
    SemiDiscretizationBand(model, params, values, o, cov, covariance, structure, &r);
    r.band_method = fmt::format(
        "linearisation of the fit's covariance ({} machine parameters; implicit function "
        "rho(a, theta) = 1, central differences): depth +- 1.96 sd",
        cov.size());
  }
  Finish(&r);
  return r;
}

StabilityResult MeasuredStability(const TipReceptance& tip, const StabilityOptions& o) {
  StabilityResult r;
  r.method = StabilityMethod::kZeroOrder;
  r.source = tip.source;
  r.boundary = ZeroOrderLobes(o.cut, tip, o.rpm);
  r.min_depth_m = ZeroOrderMinimumDepth(o.cut, tip, &r.min_depth_chatter_hz);
  r.band_method = "none: a measurement";
  Finish(&r);
  return r;
}

std::vector<SpeedRange> LobeDisagreements(const StabilityResult& model, const StabilityResult& measured) {
  std::vector<SpeedRange> out;
  const auto& rpm = model.boundary.rpm;
  bool open = false;
  for (size_t i = 0; i < rpm.size() && i < measured.boundary.rpm.size(); ++i) {
    const double d = model.boundary.depth_m[i], m = measured.boundary.depth_m[i];
    const bool band = !model.depth_lo_m.empty() && std::isfinite(model.depth_lo_m[i]);
    const double lo = band ? model.depth_lo_m[i] : d, hi = band ? model.depth_hi_m[i] : d;
    const bool differ = std::isfinite(d) && std::isfinite(m) && (m < lo || m > hi) && m != d;
    if (differ && !open) out.push_back({rpm[i], rpm[i], 0.0}), open = true;
    if (differ) {
      out.back().hi_rpm = rpm[i];
      if (std::abs(m - d) > std::abs(out.back().largest_difference_m)) out.back().largest_difference_m = m - d;
    } else {
      open = false;
    }
  }
  return out;
}

}  // namespace identify
