// The fit's result at given parameter values: the evaluation, the measured-versus-fitted modal
// table, the misfit per channel, the covariance (with the noise's correlation between lines) and
// what it says: the intervals and the parameter combinations the data cannot determine.
#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>

#include "fit/covariance.hpp"
#include "identify/fit/fit.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

// The 97.5 % quantile of the standard normal distribution: a 95 % interval is +-kZ95 sd.
constexpr double kZ95 = 1.96;
// A measured mode whose paired model mode lies further than this in ln f (about 22 %) has no
// model mode near it: the pairing took the least bad of the poles, not a match.
constexpr double kFarPairLogFrequency = 0.2;
// A parameter whose x lies within this fraction of its range from a bound sits on the bound.
constexpr double kAtBoundFraction = 1e-6;
// The parameters an undetermined direction is named by: its singular vector's entries above
// this (of unit length, a combination of up to 16 parameters).
constexpr double kCombinationMember = 0.25;

// The largest standard deviation of log p of an identifiable parameter: its 95 % interval spans
// the identifiability factor either way.
double IdentifiableStd(const FitOptions& options) { return std::log(options.identifiable_factor) / kZ95; }

// Directions of parameter space the data do not pin down: a 95 % interval along a singular
// vector wider than the identifiability factor (`limit`, the largest std of log p), each named as
// the combination of the parameters it moves.
std::vector<std::string> UndeterminedCombinations(const internal::ParameterCovariance& cov,
                                                  const std::vector<std::string>& names, double limit) {
  std::vector<std::string> out;
  const Eigen::VectorXd& sv = cov.singular_values;
  const double smax = sv.size() ? sv[0] : 0.0;
  const int nq = static_cast<int>(names.size());
  for (int k = static_cast<int>(sv.size()) - 1; k >= 0; --k) {
    const double sd = internal::Determined(sv[k], smax) ? std::sqrt(cov.residual_variance) / sv[k]
                                                        : std::numeric_limits<double>::infinity();
    if (sd <= limit) continue;
    const Eigen::VectorXd v = cov.singular_vectors.col(k);
    std::vector<int> idx;
    for (int i = 0; i < nq; ++i)
      if (std::abs(v[i]) > kCombinationMember) idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return std::abs(v[a]) > std::abs(v[b]); });
    if (idx.empty()) continue;
    std::string combo;
    for (int i : idx)
      combo += fmt::format("{}{}^{:.2f}", combo.empty() ? "" : " * ", names[static_cast<size_t>(i)], v[i]);
    const std::string factor =
        std::isfinite(sd) ? fmt::format("a factor {:.3g}", std::exp(kZ95 * sd)) : std::string("without limit");
    if (idx.size() == 1) {
      out.push_back(
          fmt::format("{} is not determined by the data: its 95 % interval spans {} "
                      "either way; it hardly changes the FRFs at P",
                      names[static_cast<size_t>(idx[0])], factor));
    } else {
      std::string list;
      for (size_t a = 0; a < idx.size(); ++a)
        list += (a == 0 ? "" : a + 1 == idx.size() ? " and " : ", ") + names[static_cast<size_t>(idx[a])];
      out.push_back(fmt::format(
          "the data determine {} only together: the combination {} can change by {} (95 %) with no significant "
          "change of the fit; {}",
          list, combo, factor,
          v[idx[0]] * v[idx[1]] < 0 ? "raising one and lowering the other gives the same FRFs"
                                    : "raising both together gives the same FRFs"));
    }
  }
  return out;
}

// The residuals at x and, if wanted, their Jacobians.
struct Residuals {
  Eigen::VectorXd modal, receptance;
  Eigen::MatrixXd modal_jacobian, receptance_jacobian;
};

// Evaluates the model and the objective at x into `res` (its objective's parts; the reason in
// its termination and warnings where there is no estimate). True if there is an estimate.
bool EvaluateObjective(const IdentificationProblem& problem, const Eigen::VectorXd& x, bool with_jacobian,
                       FitWorkspace* ws, ModePairing* pairing, Residuals* r, FitResult* res) {
  if (!problem.Evaluate(x, ws)) {
    res->termination = FitTermination::kNotPhysical;
    res->warnings.push_back("the model is not physical at these parameters: " + ws->failure);
    return false;
  }
  *pairing = problem.PairModes(*ws);
  r->modal.resize(problem.num_modal_residuals());
  r->receptance.resize(problem.num_receptance_residuals());
  problem.ModalResiduals(*ws, *pairing, r->modal.data(), with_jacobian ? &r->modal_jacobian : nullptr);
  problem.ReceptanceResiduals(*ws, r->receptance.data(), with_jacobian ? &r->receptance_jacobian : nullptr);
  res->modal_objective = r->modal.squaredNorm();
  res->receptance_objective = r->receptance.squaredNorm();
  res->objective = res->modal_objective + res->receptance_objective;
  res->num_residuals = static_cast<int>(r->receptance.size());
  if (!std::isfinite(res->objective)) {
    // NaN or infinity in the data or in the model's receptance (an undamped mode at a measured
    // line): no estimate can be judged by it, and NaN must not reach the output silently.
    res->termination = FitTermination::kObjectiveNotFinite;
    res->warnings.push_back(fmt::format(
        "the objective is not a finite number at these parameters (modal part {}, receptance part {}): a measured "
        "value, its uncertainty or the model's receptance at a measured line is not finite",
        res->modal_objective, res->receptance_objective));
    return false;
  }
  res->termination = FitTermination::kEvaluated;
  return true;
}

// The row of measured mode i and its paired model mode (model_pole -1 where the pairing found
// none, or one too far away to be this mode; each said in a warning). Marks the pole claimed.
ModeComparison PairedModeRow(const IdentificationProblem& problem, const FitWorkspace& ws, const ModePairing& pairing,
                             const std::vector<ModeSummary>& table, size_t i, std::vector<bool>* claimed,
                             FitResult* res) {
  const MeasuredMode& measured = problem.data().modes[i];
  ModeComparison mc;
  mc.measured = static_cast<int>(i);
  mc.f_measured = measured.f_hz;
  mc.zeta_measured = measured.zeta;
  mc.model_pole = pairing.model_pole[i];
  if (mc.model_pole >= 0 && std::abs(std::log(NaturalFrequencyHz(problem.ObservedPole(ws, mc.model_pole)) /
                                              mc.f_measured)) > kFarPairLogFrequency) {
    res->warnings.push_back(fmt::format(
        "measured mode at {:.2f} Hz has no model mode near it (the nearest is at {:.2f} Hz): the model cannot "
        "produce this mode",
        mc.f_measured, NaturalFrequencyHz(problem.ObservedPole(ws, mc.model_pole))));
    mc.model_pole = -1;
  }
  if (mc.model_pole < 0) {
    res->warnings.push_back(
        fmt::format("measured mode at {:.2f} Hz cannot be paired with any mode of the model", mc.f_measured));
    return mc;
  }
  const auto s = problem.ObservedPole(ws, mc.model_pole);
  mc.f_fitted = NaturalFrequencyHz(s);
  mc.zeta_fitted = DampingRatio(s);
  mc.mac = pairing.mac[i];
  for (const auto& m : table)
    if (m.pole == mc.model_pole) {
      mc.direction = m.dominant_direction;
      break;
    }
  (*claimed)[static_cast<size_t>(mc.model_pole)] = true;
  return mc;
}

// Modal table: measured modes with their pair, then model modes in the band nobody claimed,
// in order of frequency.
void CompareModes(const IdentificationProblem& problem, const FitWorkspace& ws, const ModePairing& pairing,
                  FitResult* res) {
  const FitData& data = problem.data();
  std::vector<bool> claimed(static_cast<size_t>(ws.solution.num_poles()), false);
  const auto table = ModalTable(ws.solution);
  for (size_t i = 0; i < data.modes.size(); ++i)
    res->modes.push_back(PairedModeRow(problem, ws, pairing, table, i, &claimed, res));
  for (const auto& m : table) {
    if (claimed[static_cast<size_t>(m.pole)] || m.overdamped) continue;
    const double f = NaturalFrequencyHz(problem.ObservedPole(ws, m.pole));
    if (f < data.band_lo_hz || f > data.band_hi_hz) continue;
    ModeComparison mc;
    mc.model_pole = m.pole;
    mc.f_fitted = f;
    mc.zeta_fitted = DampingRatio(problem.ObservedPole(ws, m.pole));
    mc.direction = m.dominant_direction;
    res->modes.push_back(mc);
  }
  std::stable_sort(res->modes.begin(), res->modes.end(), [](const ModeComparison& a, const ModeComparison& b) {
    return (a.measured >= 0 ? a.f_measured : a.f_fitted) < (b.measured >= 0 ? b.f_measured : b.f_fitted);
  });
}

// The covariance of x from the Jacobian at x (the line-correlation sandwich included,
// internal::CovarianceAtOptimum), its correlation matrix and the directions it leaves
// undetermined. Returns the standard deviation of each x.
Eigen::VectorXd SetCovariance(const IdentificationProblem& problem, const Residuals& r, double limit, FitResult* res) {
  const int nq = problem.num_free();
  const internal::ParameterCovariance cov =
      internal::CovarianceAtOptimum(problem.data(), r.modal, r.modal_jacobian, r.receptance, r.receptance_jacobian);
  res->covariance_x = cov.covariance_x;
  res->singular_values = cov.singular_values;
  res->noise_line_correlation = cov.noise_line_correlation;
  const Eigen::VectorXd std_x = res->covariance_x.diagonal().cwiseMax(0).cwiseSqrt();
  for (int i = 0; i < nq; ++i)
    for (int j = 0; j < nq; ++j)
      res->correlation(i, j) =
          std_x[i] > 0 && std_x[j] > 0 ? res->covariance_x(i, j) / (std_x[i] * std_x[j]) : (i == j);
  res->identifiability = UndeterminedCombinations(cov, res->free_names, limit);
  return std_x;
}

// Each free parameter's estimate with its 95 % interval (log-normal for log-scaled ones), and
// whether the data identify it (an interval within the factor, not at a bound; a warning if at one).
void EstimateParameters(const IdentificationProblem& problem, const Eigen::VectorXd& x, const Eigen::VectorXd& std_x,
                        double limit, FitResult* res) {
  const auto& params = problem.parameters();
  for (int q = 0; q < problem.num_free(); ++q) {
    const ParameterInfo& p = params[static_cast<size_t>(problem.free()[static_cast<size_t>(q)])];
    ParameterEstimate e;
    e.name = p.name;
    e.unit = p.unit;
    e.log_scale = p.log_scale;
    e.value = res->values[problem.free()[static_cast<size_t>(q)]];
    e.start = p.spec.start;
    e.std_x = std_x[q];
    const double half = kZ95 * e.std_x;
    e.ci95_lo = p.log_scale ? std::exp(x[q] - half) : e.value - half;
    e.ci95_hi = p.log_scale ? std::exp(x[q] + half) : e.value + half;
    const double margin = kAtBoundFraction * (problem.UpperX()[q] - problem.LowerX()[q]);
    e.at_bound = x[q] <= problem.LowerX()[q] + margin || x[q] >= problem.UpperX()[q] - margin;
    e.identifiable = std::isfinite(e.std_x) && (p.log_scale ? e.std_x <= limit : true) && !e.at_bound;
    if (e.at_bound)
      res->warnings.push_back(
          fmt::format("{} = {:.4g} {} is at a bound of its range [{:.4g}, {:.4g}]: widen the bound "
                      "in the model, or the model lacks what this parameter tries to make up for",
                      e.name, e.value, e.unit, p.spec.lower, p.spec.upper));
    res->parameters.push_back(e);
  }
}

}  // namespace

std::vector<ChannelMisfit> ChannelMisfits(const FitData& data, const Eigen::MatrixXcd& model, double* total) {
  std::vector<ChannelMisfit> out;
  double num_all = 0, den_all = 0;
  for (int c = 0; c < data.num_channels(); ++c) {
    const FitChannel& ch = data.channels[static_cast<size_t>(c)];
    double num = 0, den = 0, chi2 = 0;
    for (int l = 0; l < data.num_lines(); ++l) {
      const double g2 = ch.coherence[l];
      num += g2 * std::norm(model(l, c) - ch.H[l]);
      den += g2 * std::norm(ch.H[l]);
      chi2 += std::norm((model(l, c) - ch.H[l]) / ch.sigma[l]);
    }
    out.push_back({ch.name, den > 0 ? std::sqrt(num / den) : 0.0, chi2 / (2.0 * data.num_lines())});
    num_all += num * ch.weight;
    den_all += den * ch.weight;
  }
  if (total) *total = den_all > 0 ? std::sqrt(num_all / den_all) : 0.0;
  return out;
}

FitResult EvaluateAt(const IdentificationProblem& problem, const Eigen::VectorXd& x, bool with_covariance,
                     const FitOptions& options) {
  FitResult res;
  res.free_names = problem.free_names();
  res.x = x;
  res.values = problem.Values(x);
  FitWorkspace ws = problem.MakeWorkspace();
  ModePairing pairing;
  Residuals r;
  if (!EvaluateObjective(problem, x, with_covariance, &ws, &pairing, &r, &res)) return res;
  CompareModes(problem, ws, pairing, &res);
  res.channels = ChannelMisfits(problem.data(), problem.ModelReceptance(ws), &res.misfit_total);

  // Parameters, intervals, identifiability.
  const int nq = problem.num_free();
  const double limit = IdentifiableStd(options);
  res.covariance_x = Eigen::MatrixXd::Zero(nq, nq);
  res.correlation = Eigen::MatrixXd::Identity(nq, nq);
  const Eigen::VectorXd std_x = with_covariance && nq > 0
                                    ? SetCovariance(problem, r, limit, &res)
                                    : Eigen::VectorXd::Constant(nq, std::numeric_limits<double>::quiet_NaN());
  EstimateParameters(problem, x, std_x, limit, &res);

  // The fitted model: values and their covariance in SI (dp = p dx for log-scaled parameters).
  res.fitted_model = WithParameterValues(problem.model(), problem.parameters(), res.values);
  const Eigen::VectorXd dpdx = problem.ValueDerivative(x);
  res.fitted_covariance.names = res.free_names;
  res.fitted_covariance.matrix = dpdx.asDiagonal() * res.covariance_x * dpdx.asDiagonal();
  return res;
}

}  // namespace identify
