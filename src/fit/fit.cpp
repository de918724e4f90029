#include "identify/fit/fit.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <complex>
#include <fmt/format.h>
#include <mutex>
#include <numbers>
#include <random>
#include <functional>
#include <thread>

#include "fit/covariance.hpp"
#include "fit/local_solvers.hpp"
#include "identify/model/kinematics.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using internal::LocalResult;

// Latin hypercube of `count` points in [lo, hi] (each dimension cut into `count` strata, one
// point in each, strata shuffled independently); the best of a few by the maximin distance.
std::vector<Eigen::VectorXd> SpaceFillingDesign(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int count,
                                                unsigned long long seed) {
  const int d = static_cast<int>(lo.size());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::VectorXd> best;
  double best_score = -1;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::VectorXd> pts(static_cast<size_t>(count), Eigen::VectorXd(d));
    for (int k = 0; k < d; ++k) {
      std::vector<int> perm(static_cast<size_t>(count));
      for (int i = 0; i < count; ++i) perm[static_cast<size_t>(i)] = i;
      std::shuffle(perm.begin(), perm.end(), rng);
      for (int i = 0; i < count; ++i)
        pts[static_cast<size_t>(i)][k] = lo[k] + (hi[k] - lo[k]) * (perm[static_cast<size_t>(i)] + u(rng)) / count;
    }
    double score = std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i)
      for (int j = i + 1; j < count; ++j)
        score = std::min(score, ((pts[static_cast<size_t>(i)] - pts[static_cast<size_t>(j)]).array() / (hi - lo).array())
                                    .matrix()
                                    .norm());
    if (score > best_score) best_score = score, best = pts;
  }
  return best;
}

struct StartOutcome {
  Eigen::VectorXd x0;
  LocalResult modal;  // after simplex, LM and assignment moves
  int cluster = -1;
};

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
      if (std::abs(v[i]) > 0.25) idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) { return std::abs(v[a]) > std::abs(v[b]); });
    if (idx.empty()) continue;
    std::string combo;
    for (int i : idx) combo += fmt::format("{}{}^{:.2f}", combo.empty() ? "" : " * ", names[static_cast<size_t>(i)], v[i]);
    const std::string factor =
        std::isfinite(sd) ? fmt::format("a factor {:.3g}", std::exp(1.96 * sd)) : std::string("without limit");
    if (idx.size() == 1) {
      out.push_back(fmt::format("{} is not determined by the data: its 95 % interval spans {} "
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
  if (!problem.Evaluate(x, &ws)) {
    res.warnings.push_back("the model is not physical at these parameters: " + ws.failure);
    return res;
  }
  res.ok = true;
  const FitData& data = problem.data();
  const ModePairing pairing = problem.PairModes(ws);
  Eigen::VectorXd rm(problem.num_modal_residuals()), rh(problem.num_receptance_residuals());
  Eigen::MatrixXd Jm, Jh;
  problem.ModalResiduals(ws, pairing, rm.data(), with_covariance ? &Jm : nullptr);
  problem.ReceptanceResiduals(ws, rh.data(), with_covariance ? &Jh : nullptr);
  res.modal_objective = rm.squaredNorm();
  res.receptance_objective = rh.squaredNorm();
  res.objective = res.modal_objective + res.receptance_objective;
  res.num_residuals = static_cast<int>(rh.size());
  if (!std::isfinite(res.objective)) {
    // NaN or infinity in the data or in the model's receptance (an undamped mode at a measured
    // line): no estimate can be judged by it, and NaN must not reach the output silently.
    res.ok = false;
    res.warnings.push_back(fmt::format(
        "the objective is not a finite number at these parameters (modal part {}, receptance part {}): a measured "
        "value, its uncertainty or the model's receptance at a measured line is not finite",
        res.modal_objective, res.receptance_objective));
    return res;
  }

  // Modal table: measured modes with their pair, then model modes in the band nobody claimed.
  std::vector<bool> claimed(static_cast<size_t>(ws.solution.num_poles()), false);
  const auto table = ModalTable(ws.solution);
  auto direction_of = [&](int pole) {
    for (const auto& m : table)
      if (m.pole == pole) return m.dominant_direction;
    return 'x';
  };
  for (size_t i = 0; i < data.modes.size(); ++i) {
    ModeComparison mc;
    mc.measured = static_cast<int>(i);
    mc.f_measured = data.modes[i].f_hz;
    mc.zeta_measured = data.modes[i].zeta;
    mc.model_pole = pairing.model_pole[i];
    if (mc.model_pole >= 0 && std::abs(std::log(NaturalFrequencyHz(problem.ObservedPole(ws, mc.model_pole)) /
                                                  mc.f_measured)) > 0.2) {
      res.warnings.push_back(fmt::format(
          "measured mode at {:.2f} Hz has no model mode near it (the nearest is at {:.2f} Hz): the model cannot "
          "produce this mode",
          mc.f_measured, NaturalFrequencyHz(problem.ObservedPole(ws, mc.model_pole))));
      mc.model_pole = -1;
    }
    if (mc.model_pole >= 0) {
      const auto s = problem.ObservedPole(ws, mc.model_pole);
      mc.f_fitted = NaturalFrequencyHz(s);
      mc.zeta_fitted = DampingRatio(s);
      mc.mac = pairing.mac[i];
      mc.direction = direction_of(mc.model_pole);
      claimed[static_cast<size_t>(mc.model_pole)] = true;
    } else {
      res.warnings.push_back(fmt::format("measured mode at {:.2f} Hz cannot be paired with any mode of the model",
                                         mc.f_measured));
    }
    res.modes.push_back(mc);
  }
  for (const auto& m : table) {
    if (claimed[static_cast<size_t>(m.pole)] || m.overdamped) continue;
    const double f = NaturalFrequencyHz(problem.ObservedPole(ws, m.pole));
    if (f < data.band_lo_hz || f > data.band_hi_hz) continue;
    ModeComparison mc;
    mc.model_pole = m.pole;
    mc.f_fitted = f;
    mc.zeta_fitted = DampingRatio(problem.ObservedPole(ws, m.pole));
    mc.direction = m.dominant_direction;
    res.modes.push_back(mc);
  }
  std::stable_sort(res.modes.begin(), res.modes.end(), [](const ModeComparison& a, const ModeComparison& b) {
    return (a.measured >= 0 ? a.f_measured : a.f_fitted) < (b.measured >= 0 ? b.f_measured : b.f_fitted);
  });

  res.channels = ChannelMisfits(data, problem.ModelReceptance(ws), &res.misfit_total);

  // Parameters, intervals, identifiability.
  const int nq = problem.num_free();
  const auto& params = problem.parameters();
  res.covariance_x = Eigen::MatrixXd::Zero(nq, nq);
  res.correlation = Eigen::MatrixXd::Identity(nq, nq);
  Eigen::VectorXd std_x = Eigen::VectorXd::Constant(nq, std::numeric_limits<double>::quiet_NaN());
  const double limit = std::log(options.identifiable_factor) / 1.96;  // std in log p
  if (with_covariance && nq > 0) {
    const internal::ParameterCovariance cov = internal::CovarianceAtOptimum(data, rm, Jm, rh, Jh);
    res.covariance_x = cov.covariance_x;
    res.singular_values = cov.singular_values;
    res.noise_line_correlation = cov.noise_line_correlation;
    std_x = res.covariance_x.diagonal().cwiseMax(0).cwiseSqrt();
    for (int i = 0; i < nq; ++i)
      for (int j = 0; j < nq; ++j)
        res.correlation(i, j) = std_x[i] > 0 && std_x[j] > 0 ? res.covariance_x(i, j) / (std_x[i] * std_x[j]) : (i == j);
    res.identifiability = UndeterminedCombinations(cov, res.free_names, limit);
  }
  for (int q = 0; q < nq; ++q) {
    const ParameterInfo& p = params[static_cast<size_t>(problem.free()[static_cast<size_t>(q)])];
    ParameterEstimate e;
    e.name = p.name;
    e.unit = p.unit;
    e.log_scale = p.log_scale;
    e.value = res.values[problem.free()[static_cast<size_t>(q)]];
    e.start = p.spec.start;
    e.std_x = std_x[q];
    const double half = 1.96 * e.std_x;
    e.ci95_lo = p.log_scale ? std::exp(x[q] - half) : e.value - half;
    e.ci95_hi = p.log_scale ? std::exp(x[q] + half) : e.value + half;
    const double span = problem.UpperX()[q] - problem.LowerX()[q];
    e.at_bound = x[q] <= problem.LowerX()[q] + 1e-6 * span || x[q] >= problem.UpperX()[q] - 1e-6 * span;
    e.identifiable = std::isfinite(e.std_x) && (p.log_scale ? e.std_x <= limit : true) && !e.at_bound;
    if (e.at_bound)
      res.warnings.push_back(fmt::format("{} = {:.4g} {} is at a bound of its range [{:.4g}, {:.4g}]: widen the bound "
                                         "in the model, or the model lacks what this parameter tries to make up for",
                                         e.name, e.value, e.unit, p.spec.lower, p.spec.upper));
    res.parameters.push_back(e);
  }

  // The fitted model: values and their covariance in SI (dp = p dx for log-scaled parameters).
  res.fitted_model = WithParameterValues(problem.model(), params, res.values);
  const Eigen::VectorXd dpdx = problem.ValueDerivative(x);
  res.fitted_covariance.names = res.free_names;
  res.fitted_covariance.matrix = dpdx.asDiagonal() * res.covariance_x * dpdx.asDiagonal();
  return res;
}

namespace {

// The machine's identification: multistart search, then refinement of the best optima.
FitResult IdentifyMachine(const ChainModel& model, const FitData& data, const FitOptions& options, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const ObjectiveWeights weights = ObjectiveWeightsOf(data, options.weights);
  const IdentificationProblem problem(model, data, weights);
  // The search runs on the modal residuals alone (cheap, smooth); without measured modes it
  // needs the receptance.
  const bool search_receptance = data.modes.empty();
  ObjectiveWeights search_weights = weights;
  if (!search_receptance) search_weights.receptance = 0.0;
  const IdentificationProblem search(model, data, search_weights, options.search_floors);
  const int nq = problem.num_free();
  const Eigen::VectorXd x_start = problem.StartX();

  // 1. The start design: the model's start vector, then a Latin hypercube over the box.
  Eigen::VectorXd lo = problem.LowerX(), hi = problem.UpperX();
  if (options.start_spread_decades > 0) {
    for (int q = 0; q < nq; ++q) {
      if (!problem.parameters()[static_cast<size_t>(problem.free()[static_cast<size_t>(q)])].log_scale) continue;
      const double w = options.start_spread_decades * std::log(10.0);
      lo[q] = std::max(lo[q], x_start[q] - w);
      hi[q] = std::min(hi[q], x_start[q] + w);
    }
  }
  const int starts = std::max(1, options.starts);
  std::vector<StartOutcome> outcomes(static_cast<size_t>(starts));
  outcomes[0].x0 = x_start;
  if (starts > 1) {
    const auto design = SpaceFillingDesign(lo, hi, starts - 1, options.seed);
    for (int s = 1; s < starts; ++s) outcomes[static_cast<size_t>(s)].x0 = design[static_cast<size_t>(s - 1)];
  }
  const int max_evals = options.simplex_max_evaluations > 0 ? options.simplex_max_evaluations : 30 * nq;

  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  auto parallel_for = [&](int count, const std::function<void(int, FitWorkspace*)>& body) {
    std::atomic<int> next{0};
    auto worker = [&] {
      FitWorkspace ws = search.MakeWorkspace();
      for (int i; (i = next++) < count;) body(i, &ws);
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::min(threads, count); ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  };
  // Groups points that are the same optimum: every x within 0.02 (2 % in log p) of the group's
  // first (best) member. Returns the group of each point and the groups' representatives.
  auto group = [](const std::vector<LocalResult>& results, std::vector<int>* group_of) {
    std::vector<int> order;
    for (size_t i = 0; i < results.size(); ++i)
      if (std::isfinite(results[i].cost)) order.push_back(static_cast<int>(i));
    std::sort(order.begin(), order.end(), [&](int a, int b) { return results[static_cast<size_t>(a)].cost < results[static_cast<size_t>(b)].cost; });
    group_of->assign(results.size(), -1);
    std::vector<int> reps;
    for (int i : order) {
      for (size_t g = 0; g < reps.size() && (*group_of)[static_cast<size_t>(i)] < 0; ++g)
        if ((results[static_cast<size_t>(i)].x - results[static_cast<size_t>(reps[g])].x).cwiseAbs().maxCoeff() < 0.02)
          (*group_of)[static_cast<size_t>(i)] = static_cast<int>(g);
      if ((*group_of)[static_cast<size_t>(i)] < 0) {
        (*group_of)[static_cast<size_t>(i)] = static_cast<int>(reps.size());
        reps.push_back(i);
      }
    }
    return reps;
  };

  // 2a. Simplex then Levenberg-Marquardt from every start, on all cores.
  if (progress) progress->Start("multistart", starts);
  std::vector<LocalResult> local(static_cast<size_t>(starts));
  parallel_for(starts, [&](int s, FitWorkspace* ws) {
    LocalResult r = internal::Simplex(search, outcomes[static_cast<size_t>(s)].x0, max_evals, search_receptance, ws);
    if (std::isfinite(r.cost)) {
      LocalResult lm = internal::LevenbergMarquardt(search, r.x, search_receptance, 50);
      if (lm.cost <= r.cost) r = lm;
    }
    local[static_cast<size_t>(s)] = r;
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();

  // 2b. Polish each distinct local optimum on the modal terms with the measurement's own
  // uncertainties; the polished points that coincide are one basin.
  std::vector<int> local_group;
  const std::vector<int> local_reps = group(local, &local_group);
  std::vector<LocalResult> polished(local_reps.size());
  parallel_for(static_cast<int>(local_reps.size()), [&](int g, FitWorkspace*) {
    polished[static_cast<size_t>(g)] =
        internal::LevenbergMarquardt(problem, local[static_cast<size_t>(local_reps[static_cast<size_t>(g)])].x, false, 100);
  });
  std::vector<int> basin_of;
  const std::vector<int> basin_reps = group(polished, &basin_of);
  // 2c. Assignment moves once per basin (every start in a basin would repeat the same
  // deterministic moves), then the polish again.
  std::vector<LocalResult> moved(basin_reps.size());
  // Optima found so far (polished); the moves of a basin stop once they reach one of them.
  std::mutex known_mutex;
  std::vector<LocalResult> known;
  auto find_known = [&](const Eigen::VectorXd& x, LocalResult* out) {
    std::lock_guard<std::mutex> lock(known_mutex);
    for (const LocalResult& k : known)
      if ((k.x - x).cwiseAbs().maxCoeff() < 0.05) {
        if (out) *out = k;
        return true;
      }
    return false;
  };
  if (progress) progress->Start("mode assignments", static_cast<int>(basin_reps.size()));
  parallel_for(static_cast<int>(basin_reps.size()), [&](int b, FitWorkspace*) {
    LocalResult r = polished[static_cast<size_t>(basin_reps[static_cast<size_t>(b)])];
    if (options.assignment_moves && !search_receptance && std::isfinite(r.cost)) {  // moves pair modes
      // Moves run on the search objective; "known" means: polishing from here gives a known optimum.
      auto known_from = [&](const Eigen::VectorXd& x) {
        const LocalResult p = internal::LevenbergMarquardt(problem, x, false, 100);
        return find_known(p.x, nullptr);
      };
      r = internal::AssignmentMoves(search, r, 4, options.assignment_screen_iterations, known_from);
      r = internal::LevenbergMarquardt(problem, r.x, false, 100);
      LocalResult k;
      if (find_known(r.x, &k)) {
        r = k;
      } else {
        std::lock_guard<std::mutex> lock(known_mutex);
        known.push_back(r);
      }
    }
    moved[static_cast<size_t>(b)] = r;
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();
  for (int s = 0; s < starts; ++s) {
    const int g = local_group[static_cast<size_t>(s)];
    const int b = g >= 0 ? basin_of[static_cast<size_t>(g)] : -1;
    outcomes[static_cast<size_t>(s)].modal = b >= 0 ? moved[static_cast<size_t>(b)] : local[static_cast<size_t>(s)];
  }
  const auto t_multistart = std::chrono::steady_clock::now();

  // Distinct modal optima.
  std::vector<int> order;
  for (int s = 0; s < starts; ++s)
    if (std::isfinite(outcomes[static_cast<size_t>(s)].modal.cost)) order.push_back(s);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return outcomes[static_cast<size_t>(a)].modal.cost < outcomes[static_cast<size_t>(b)].modal.cost;
  });
  std::vector<Eigen::VectorXd> centres;
  for (int s : order) {
    StartOutcome& o = outcomes[static_cast<size_t>(s)];
    for (size_t c = 0; c < centres.size() && o.cluster < 0; ++c)
      if ((o.modal.x - centres[c]).cwiseAbs().maxCoeff() < 0.02) o.cluster = static_cast<int>(c);
    if (o.cluster < 0) {
      o.cluster = static_cast<int>(centres.size());
      centres.push_back(o.modal.x);
    }
  }
  FitResult result;
  result.starts_total = starts;
  if (centres.empty()) {
    result.free_names = problem.free_names();
    // Say why: at the model's start values, the reason is usually the same everywhere.
    FitWorkspace ws = problem.MakeWorkspace();
    std::string why;
    if (!problem.Evaluate(x_start, &ws))
      why = ": at the start values, " + ws.failure;
    else if (!std::isfinite(problem.Objective(x_start, true, &ws)))
      why = ": the objective is not a finite number at the start values";
    result.warnings.push_back("no start gave a physical model (every evaluation failed" + why +
                              "); check the model's bounds");
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
  }

  // 3. Refine the best distinct optima on the whole objective.
  const int K = std::min<int>(std::max(1, options.refine_candidates), static_cast<int>(centres.size()));
  if (progress) progress->Start("refinement", K);
  std::vector<LocalResult> refined(static_cast<size_t>(K));
  {
    std::atomic<int> next_k{0};
    auto refine = [&] {
      for (int k; (k = next_k++) < K;) {
        refined[static_cast<size_t>(k)] =
            internal::LevenbergMarquardt(problem, centres[static_cast<size_t>(k)], true, std::max(1, options.refine_max_iterations));
        if (progress) progress->Step();
      }
    };
    std::vector<std::thread> rpool;
    for (int t = 0; t < std::min(threads, K); ++t) rpool.emplace_back(refine);
    for (auto& t : rpool) t.join();
  }
  if (progress) progress->Finish();
  const auto t_refine = std::chrono::steady_clock::now();
  int best = 0;
  for (int k = 1; k < K; ++k)
    if (refined[static_cast<size_t>(k)].cost < refined[static_cast<size_t>(best)].cost) best = k;
  const LocalResult& winner = refined[static_cast<size_t>(best)];

  // Which refined optima are the same as the best (objective within 1 %, parameters close).
  std::vector<bool> same(static_cast<size_t>(K), false);
  for (int k = 0; k < K; ++k)
    same[static_cast<size_t>(k)] = refined[static_cast<size_t>(k)].cost <= winner.cost * 1.01;
  int reached = 0;
  std::vector<double> start_costs;
  std::vector<bool> start_best;
  std::vector<Eigen::VectorXd> start_values;
  for (const auto& o : outcomes) {
    const bool hit = o.cluster >= 0 && o.cluster < K && same[static_cast<size_t>(o.cluster)];
    reached += hit;
    start_costs.push_back(o.modal.cost);
    start_values.push_back(o.modal.x.size() ? problem.Values(o.modal.x) : Eigen::VectorXd());
    start_best.push_back(hit);
  }

  result = EvaluateAt(problem, winner.x, true, options);
  result.starts_total = starts;
  result.starts_reached_best = reached;
  result.start_costs = start_costs;
  result.start_reached_best = start_best;
  result.start_values = start_values;
  result.converged = winner.converged;
  if (!winner.converged)
    result.warnings.push_back("the refinement stopped before meeting its tolerance" +
                              (winner.message.empty() ? std::string() : ": " + winner.message));
  // The best distinct alternative that is not the same optimum.
  for (int k = 0; k < K; ++k) {
    const LocalResult& r = refined[static_cast<size_t>(k)];
    if (k == best || !std::isfinite(r.cost)) continue;
    if ((r.x - winner.x).cwiseAbs().maxCoeff() < 0.02) continue;
    const double ratio = r.cost / winner.cost;
    if (!result.alternative || ratio < result.alternative->first) result.alternative = std::make_pair(ratio, problem.Values(r.x));
  }
  FitWorkspace ws0 = problem.MakeWorkspace();
  if (problem.Evaluate(x_start, &ws0)) ChannelMisfits(data, problem.ModelReceptance(ws0), &result.start_misfit_total);
  const auto t_end = std::chrono::steady_clock::now();
  result.seconds = std::chrono::duration<double>(t_end - t0).count();
  result.stage_seconds = {{"multistart", std::chrono::duration<double>(t_multistart - t0).count()},
                          {"refinement", std::chrono::duration<double>(t_refine - t_multistart).count()},
                          {"intervals", std::chrono::duration<double>(t_end - t_refine).count()}};
  return result;
}

// The model with every free blow tilt fixed at its start value (the search leaves them alone).
ChainModel WithFixedBlowDirections(const ChainModel& model, bool* had_free) {
  ChainModel out = model;
  for (auto& row : out.observation.blow)
    for (ParameterSpec& spec : row)
      if (!spec.fixed) {
        *had_free = true;
        spec = {spec.start, spec.start, spec.start, true};
      }
  return out;
}

}  // namespace

ChainModel WithFreeBlowDirections(const ChainModel& model, const FitData& data, double bound) {
  ChainModel out = model;
  const Eigen::MatrixXd G = TipMap(model, model.measurement_point);
  const double scale = G.rowwise().norm().maxCoeff();
  for (const FitChannel& ch : data.channels)
    for (int c = 0; c < 3; ++c) {
      ParameterSpec& spec = out.observation.blow[static_cast<size_t>(ch.excitation)][static_cast<size_t>(c)];
      if (c == ch.excitation || !spec.fixed || G.row(c).norm() <= 1e-9 * scale) continue;
      spec = {std::clamp(spec.start, -bound, bound), -bound, bound, false};
      out.observation.active = true;
    }
  return out;
}

FitResult Identify(const ChainModel& model, const FitData& data, const FitOptions& options, Progress* progress) {
  // The blow tilts are nuisances of the test, small and smooth in the objective: the search
  // would spend its simplex on them for nothing, so they join only the last refinement.
  bool had_free = false;
  const ChainModel machine = WithFixedBlowDirections(model, &had_free);
  FitResult stage = IdentifyMachine(machine, data, options, progress);
  // The search's end points and alternative, in the input model's parameters (the fixed blows
  // at zero are not among the machine's).
  const std::vector<ParameterInfo> from = ListParameters(machine), to = ListParameters(model);
  auto to_input = [&](const Eigen::VectorXd& v) {
    if (v.size() == 0) return v;
    Eigen::VectorXd out = StartValues(to);
    for (size_t i = 0; i < to.size(); ++i)
      if (const int j = FindParameter(from, to[i].name); j >= 0) out[static_cast<Eigen::Index>(i)] = v[j];
    return out;
  };
  for (Eigen::VectorXd& v : stage.start_values) v = to_input(v);
  if (stage.alternative) stage.alternative->second = to_input(stage.alternative->second);
  if (!stage.ok || !(options.blow_directions || had_free)) return stage;
  const auto t0 = std::chrono::steady_clock::now();
  ChainModel at_optimum = WithParameterValues(machine, ListParameters(machine), stage.values);
  for (size_t b = 0; b < 3; ++b)  // the blows the input model frees, free again
    for (size_t c = 0; c < 3; ++c)
      if (!model.observation.blow[b][c].fixed) at_optimum.observation.blow[b][c] = model.observation.blow[b][c];
  if (options.blow_directions) at_optimum = WithFreeBlowDirections(at_optimum, data, options.blow_bound);
  const IdentificationProblem problem(at_optimum, data, ObjectiveWeightsOf(data, options.weights));
  if (problem.num_free() == static_cast<int>(stage.free_names.size())) return stage;  // nothing to add
  const internal::LocalResult r =
      internal::LevenbergMarquardt(problem, problem.StartX(), true, std::max(1, options.refine_max_iterations));
  if (!std::isfinite(r.cost) || !(r.cost <= stage.objective)) return stage;
  FitResult result = EvaluateAt(problem, r.x, true, options);
  if (!result.ok) return stage;
  // The start values are the input model's (the refinement started from the search's optimum).
  for (ParameterEstimate& e : result.parameters)
    if (const int i = FindParameter(to, e.name); i >= 0) e.start = to[static_cast<size_t>(i)].spec.start;
  // What the search found stays the search's (in the machine's parameters).
  result.starts_total = stage.starts_total;
  result.starts_reached_best = stage.starts_reached_best;
  result.start_costs = stage.start_costs;
  result.start_reached_best = stage.start_reached_best;
  result.start_values = stage.start_values;
  result.alternative = stage.alternative;
  result.start_misfit_total = stage.start_misfit_total;
  result.converged = r.converged;
  if (!r.converged)
    result.warnings.push_back("the refinement stopped before meeting its tolerance" +
                              (r.message.empty() ? std::string() : ": " + r.message));
  const double extra = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.stage_seconds = stage.stage_seconds;
  for (auto& [name, seconds] : result.stage_seconds)
    if (name == "refinement") seconds += extra;
  result.seconds = stage.seconds + extra;
  return result;
}

}  // namespace identify
