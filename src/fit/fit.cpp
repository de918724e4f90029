// The multistart search and refinement of the fit (fit.hpp's steps 1-3; the result at the
// optimum, step 4, is EvaluateAt's, evaluate.cpp).
#include "identify/fit/fit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "fit/local_solvers.hpp"
#include "identify/common/parallel.hpp"
#include "identify/model/kinematics.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using internal::LocalResult;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// Latin hypercubes drawn for the start design, the best kept: enough that the best spreads its
// points well, few next to the starts' fits.
constexpr int kDesignCandidates = 20;
// Simplex evaluations per free parameter and start where FitOptions leaves the budget open.
constexpr int kSimplexEvaluationsPerParameter = 30;
// Two basins whose moves end within this distance (5 % in log p) have reached one optimum. Looser
// than kSameOptimumDistance: it only decides which basin's end point names it, not which optima
// count as distinct.
constexpr double kKnownOptimumDistance = 0.05;

// Latin hypercube of `count` points in [lo, hi] (each dimension cut into `count` strata, one
// point in each, strata shuffled independently); the best of a few by the maximin distance.
std::vector<Eigen::VectorXd> SpaceFillingDesign(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int count,
                                                unsigned long long seed) {
  const int d = static_cast<int>(lo.size());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::VectorXd> best;
  double best_score = -1;
  for (int trial = 0; trial < kDesignCandidates; ++trial) {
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
        score = std::min(
            score,
            ((pts[static_cast<size_t>(i)] - pts[static_cast<size_t>(j)]).array() / (hi - lo).array()).matrix().norm());
    if (score > best_score) best_score = score, best = pts;
  }
  return best;
}

struct StartOutcome {
  Eigen::VectorXd x0;
  LocalResult modal;  // after simplex, LM and assignment moves
  int cluster = -1;   // into the distinct optima (DistinctOptima), -1 if the start ended nowhere
};

// The largest component of |a - b|: the distance by which optima are told apart.
double Distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

// The two objectives of the search: the whole one (the measurement's own uncertainties), and the
// one steps 1-2 minimise: the modal residuals alone (cheap, smooth) with the search's wider
// floors, or, without measured modes, with the receptance.
struct SearchProblems {
  SearchProblems(const ChainModel& model, const FitData& data, const FitOptions& options)
      : weights(ObjectiveWeightsOf(data, options.weights)),
        search_receptance(data.modes.empty()),
        problem(model, data, weights),
        search(model, data, SearchWeights(weights, search_receptance), options.search_floors) {}
  static ObjectiveWeights SearchWeights(ObjectiveWeights w, bool with_receptance) {
    if (!with_receptance) w.receptance = 0.0;
    return w;
  }
  ObjectiveWeights weights;
  bool search_receptance;
  IdentificationProblem problem, search;
};

// 1. The start design: the model's start vector, then a Latin hypercube over the box (or over
// start_spread_decades around the start values).
std::vector<Eigen::VectorXd> StartDesign(const IdentificationProblem& problem, const FitOptions& options) {
  const int nq = problem.num_free();
  const Eigen::VectorXd x_start = problem.StartX();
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
  std::vector<Eigen::VectorXd> x0{x_start};
  if (starts > 1)
    for (Eigen::VectorXd& x : SpaceFillingDesign(lo, hi, starts - 1, options.seed)) x0.push_back(std::move(x));
  return x0;
}

// Groups points that are the same optimum: every x within kSameOptimumDistance of the group's
// first (best) member. Returns the group of each point (-1 for a non-finite cost) and the
// groups' representatives, best first.
std::vector<int> GroupOptima(const std::vector<LocalResult>& results, std::vector<int>* group_of) {
  std::vector<int> order;
  for (size_t i = 0; i < results.size(); ++i)
    if (std::isfinite(results[i].cost)) order.push_back(static_cast<int>(i));
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return results[static_cast<size_t>(a)].cost < results[static_cast<size_t>(b)].cost; });
  group_of->assign(results.size(), -1);
  std::vector<int> reps;
  for (int i : order) {
    int& g = (*group_of)[static_cast<size_t>(i)];
    for (size_t r = 0; r < reps.size() && g < 0; ++r)
      if (Distance(results[static_cast<size_t>(i)].x, results[static_cast<size_t>(reps[r])].x) < kSameOptimumDistance)
        g = static_cast<int>(r);
    if (g < 0) {
      g = static_cast<int>(reps.size());
      reps.push_back(i);
    }
  }
  return reps;
}

// 2a. Simplex then Levenberg-Marquardt from every start, on all cores; each worker keeps one
// workspace for its simplex evaluations.
std::vector<LocalResult> SearchFromStarts(const SearchProblems& p, const std::vector<Eigen::VectorXd>& x0,
                                          const FitOptions& options, Progress* progress) {
  const int starts = static_cast<int>(x0.size());
  const int max_evals = options.simplex_max_evaluations > 0 ? options.simplex_max_evaluations
                                                            : kSimplexEvaluationsPerParameter * p.problem.num_free();
  if (progress) progress->Start("multistart", starts);
  std::vector<LocalResult> local(static_cast<size_t>(starts));
  std::vector<FitWorkspace> workspaces(static_cast<size_t>(ParallelWorkers(starts, options.threads)),
                                       p.search.MakeWorkspace());
  ParallelFor(starts, options.threads, [&](int s, int worker) {
    LocalResult r = internal::Simplex(p.search, x0[static_cast<size_t>(s)], max_evals, p.search_receptance,
                                      &workspaces[static_cast<size_t>(worker)]);
    if (std::isfinite(r.cost)) {
      LocalResult lm = internal::LevenbergMarquardt(p.search, r.x, p.search_receptance, options.search_iterations);
      if (lm.cost <= r.cost) r = lm;
    }
    local[static_cast<size_t>(s)] = r;
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();
  return local;
}

// 2b. Polishes the representatives on the modal terms with the measurement's own uncertainties.
std::vector<LocalResult> Polish(const SearchProblems& p, const std::vector<LocalResult>& local,
                                const std::vector<int>& reps, const FitOptions& options) {
  std::vector<LocalResult> polished(reps.size());
  ParallelFor(static_cast<int>(reps.size()), options.threads, [&](int g) {
    polished[static_cast<size_t>(g)] = internal::LevenbergMarquardt(
        p.problem, local[static_cast<size_t>(reps[static_cast<size_t>(g)])].x, false, options.polish_iterations);
  });
  return polished;
}

// The optima the assignment moves of the basins have reached so far (polished), shared by the
// workers; the moves of a basin stop once they reach one of them.
// 2c. Assignment moves once per basin (every start in a basin would repeat the same
// deterministic moves), then the polish again. The basins run side by side and each to its end;
// where several reach one optimum, the best basin's result names it (basins are in cost order), so
// that the fit does not depend on which thread finished first.
std::vector<LocalResult> MoveAssignments(const SearchProblems& p, const std::vector<LocalResult>& polished,
                                         const std::vector<int>& basin_reps, const FitOptions& options,
                                         Progress* progress) {
  std::vector<LocalResult> moved(basin_reps.size());
  const internal::AssignmentMoveOptions moves{options.assignment_rounds, options.assignment_screen_iterations,
                                              options.polish_iterations};
  if (progress) progress->Start("mode assignments", static_cast<int>(basin_reps.size()));
  ParallelFor(static_cast<int>(basin_reps.size()), options.threads, [&](int b) {
    LocalResult r = polished[static_cast<size_t>(basin_reps[static_cast<size_t>(b)])];
    if (options.assignment_moves && !p.search_receptance && std::isfinite(r.cost)) {  // moves pair modes
      r = internal::AssignmentMoves(p.search, r, moves, nullptr);
      r = internal::LevenbergMarquardt(p.problem, r.x, false, options.polish_iterations);
    }
    moved[static_cast<size_t>(b)] = r;
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();
  for (size_t b = 1; b < moved.size(); ++b)
    for (size_t e = 0; e < b; ++e)
      if (std::isfinite(moved[e].cost) && Distance(moved[e].x, moved[b].x) < kKnownOptimumDistance) {
        moved[b] = moved[e];
        break;
      }
  return moved;
}

// Steps 2a-2c: where each start ends on the modal objective.
std::vector<StartOutcome> MultistartSearch(const SearchProblems& p, const FitOptions& options, Progress* progress) {
  const std::vector<Eigen::VectorXd> x0 = StartDesign(p.problem, options);
  std::vector<StartOutcome> outcomes(x0.size());
  const std::vector<LocalResult> local = SearchFromStarts(p, x0, options, progress);
  // The polished points that coincide are one basin.
  std::vector<int> local_group, basin_of;
  const std::vector<int> local_reps = GroupOptima(local, &local_group);
  const std::vector<LocalResult> polished = Polish(p, local, local_reps, options);
  const std::vector<int> basin_reps = GroupOptima(polished, &basin_of);
  const std::vector<LocalResult> moved = MoveAssignments(p, polished, basin_reps, options, progress);
  for (size_t s = 0; s < outcomes.size(); ++s) {
    outcomes[s].x0 = x0[s];
    const int g = local_group[s];
    const int b = g >= 0 ? basin_of[static_cast<size_t>(g)] : -1;
    outcomes[s].modal = b >= 0 ? moved[static_cast<size_t>(b)] : local[s];
  }
  return outcomes;
}

// The distinct modal optima, best first (each outcome's cluster set to its index): every end
// point within kSameOptimumDistance of a better one is that one.
std::vector<Eigen::VectorXd> DistinctOptima(std::vector<StartOutcome>* outcomes) {
  std::vector<int> order;
  for (size_t s = 0; s < outcomes->size(); ++s)
    if (std::isfinite((*outcomes)[s].modal.cost)) order.push_back(static_cast<int>(s));
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return (*outcomes)[static_cast<size_t>(a)].modal.cost < (*outcomes)[static_cast<size_t>(b)].modal.cost;
  });
  std::vector<Eigen::VectorXd> centres;
  for (int s : order) {
    StartOutcome& o = (*outcomes)[static_cast<size_t>(s)];
    for (size_t c = 0; c < centres.size() && o.cluster < 0; ++c)
      if (Distance(o.modal.x, centres[c]) < kSameOptimumDistance) o.cluster = static_cast<int>(c);
    if (o.cluster < 0) {
      o.cluster = static_cast<int>(centres.size());
      centres.push_back(o.modal.x);
    }
  }
  return centres;
}

// The result where no start ended at a physical model, saying why: at the model's start values,
// the reason is usually the same everywhere.
FitResult NoPhysicalStart(const IdentificationProblem& problem, int starts) {
  FitResult result;
  result.termination = FitTermination::kNoPhysicalStart;
  result.starts_total = starts;
  result.free_names = problem.free_names();
  const Eigen::VectorXd x_start = problem.StartX();
  FitWorkspace ws = problem.MakeWorkspace();
  std::string why;
  if (!problem.Evaluate(x_start, &ws))
    why = ": at the start values, " + ws.failure;
  else if (!std::isfinite(problem.Objective(x_start, true, &ws)))
    why = ": the objective is not a finite number at the start values";
  result.warnings.push_back("no start gave a physical model (every evaluation failed" + why +
                            "); check the model's bounds");
  return result;
}

// 3. Refines the best distinct optima on the whole objective.
std::vector<LocalResult> RefineBest(const IdentificationProblem& problem, const std::vector<Eigen::VectorXd>& centres,
                                    const FitOptions& options, Progress* progress) {
  const int K = std::min<int>(std::max(1, options.refine_candidates), static_cast<int>(centres.size()));
  if (progress) progress->Start("refinement", K);
  std::vector<LocalResult> refined(static_cast<size_t>(K));
  ParallelFor(K, options.threads, [&](int k) {
    refined[static_cast<size_t>(k)] = internal::LevenbergMarquardt(problem, centres[static_cast<size_t>(k)], true,
                                                                   std::max(1, options.refine_max_iterations));
    if (progress) progress->Step();
  });
  if (progress) progress->Finish();
  return refined;
}

// Where each start ended and whether that is the best optimum: its cluster is one of the
// refined optima whose objective is within kSameObjectiveRatio of the best's.
void RecordStarts(const IdentificationProblem& problem, const std::vector<StartOutcome>& outcomes,
                  const std::vector<LocalResult>& refined, const LocalResult& winner, FitResult* result) {
  result->starts_total = static_cast<int>(outcomes.size());
  result->starts_reached_best = 0;
  for (const StartOutcome& o : outcomes) {
    const bool hit = o.cluster >= 0 && o.cluster < static_cast<int>(refined.size()) &&
                     refined[static_cast<size_t>(o.cluster)].cost <= winner.cost * kSameObjectiveRatio;
    result->starts_reached_best += hit;
    result->start_costs.push_back(o.modal.cost);
    result->start_values.push_back(o.modal.x.size() ? problem.Values(o.modal.x) : Eigen::VectorXd());
    result->start_reached_best.push_back(hit);
  }
}

// The best distinct alternative to the winner that is not the same optimum (further than
// kSameOptimumDistance), by its objective relative to the winner's.
void RecordAlternative(const IdentificationProblem& problem, const std::vector<LocalResult>& refined, int best,
                       FitResult* result) {
  const LocalResult& winner = refined[static_cast<size_t>(best)];
  for (size_t k = 0; k < refined.size(); ++k) {
    const LocalResult& r = refined[k];
    if (static_cast<int>(k) == best || !std::isfinite(r.cost)) continue;
    if (Distance(r.x, winner.x) < kSameOptimumDistance) continue;
    const double ratio = r.cost / winner.cost;
    if (!result->alternative || ratio < result->alternative->first)
      result->alternative = std::make_pair(ratio, problem.Values(r.x));
  }
}

// The machine's identification: multistart search, then refinement of the best optima.
FitResult IdentifyMachine(const ChainModel& model, const FitData& data, const FitOptions& options, Progress* progress) {
  const auto t0 = Clock::now();
  const SearchProblems p(model, data, options);
  const IdentificationProblem& problem = p.problem;
  std::vector<StartOutcome> outcomes = MultistartSearch(p, options, progress);
  const auto t_multistart = Clock::now();
  const std::vector<Eigen::VectorXd> centres = DistinctOptima(&outcomes);
  if (centres.empty()) {
    FitResult result = NoPhysicalStart(problem, static_cast<int>(outcomes.size()));
    result.seconds = Seconds(t0, Clock::now());
    return result;
  }

  const std::vector<LocalResult> refined = RefineBest(problem, centres, options, progress);
  const auto t_refine = Clock::now();
  int best = 0;
  for (size_t k = 1; k < refined.size(); ++k)
    if (refined[k].cost < refined[static_cast<size_t>(best)].cost) best = static_cast<int>(k);
  const LocalResult& winner = refined[static_cast<size_t>(best)];

  // 4. The result at the best optimum.
  FitResult result = EvaluateAt(problem, winner.x, true, options);
  RecordStarts(problem, outcomes, refined, winner, &result);
  internal::RecordRefinement(winner, &result);
  RecordAlternative(problem, refined, best, &result);
  FitWorkspace ws0 = problem.MakeWorkspace();
  if (problem.Evaluate(problem.StartX(), &ws0))
    ChannelMisfits(data, problem.ModelReceptance(ws0), &result.start_misfit_total);
  const auto t_end = Clock::now();
  result.seconds = Seconds(t0, t_end);
  result.stage_seconds = {{"multistart", Seconds(t0, t_multistart)},
                          {"refinement", Seconds(t_multistart, t_refine)},
                          {"intervals", Seconds(t_refine, t_end)}};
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
  auto to_input = [&](const Eigen::VectorXd& v) { return v.size() == 0 ? v : ValuesByName(from, v, to); };
  for (Eigen::VectorXd& v : stage.start_values) v = to_input(v);
  if (stage.alternative) stage.alternative->second = to_input(stage.alternative->second);
  if (!stage.ok() || !(options.blow_directions || had_free)) return stage;
  const auto t0 = Clock::now();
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
  if (!result.ok()) return stage;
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
  internal::RecordRefinement(r, &result);
  const double extra = Seconds(t0, Clock::now());
  result.stage_seconds = stage.stage_seconds;
  for (auto& [name, seconds] : result.stage_seconds)
    if (name == "refinement") seconds += extra;
  result.seconds = stage.seconds + extra;
  return result;
}

}  // namespace identify
