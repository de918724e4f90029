#include "identify/compare/compare.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include <sys/resource.h>

#include "identify/common/parallel.hpp"
#include "identify/compare/nested.hpp"
#include "identify/fit/refine.hpp"
#include "identify/model/parameters.hpp"

namespace identify {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// CPU time of the whole process so far (user + system, every thread) [s].
double ProcessCpuSeconds() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// What one held-out fit predicts, before it is summed over the cuts.
struct Prediction {
  bool ok = false, converged = false;
  double num = 0, den = 0;  // coherence-weighted |H_fit - H|^2 and |H|^2 (ChannelMisfit's)
  double sum_e2 = 0;
  long count = 0;  // predicted channel-lines
  double seconds = 0;
};

Prediction Predict(const ChainModel& model, const FitData& data, const DataSplit& split,
                   const Eigen::VectorXd& values) {
  Prediction p;
  const Eigen::MatrixXcd e = StandardisedResiduals(model, data, values);
  if (e.size() == 0) return p;
  p.ok = true;
  for (int c : split.predict_channels) {
    const FitChannel& ch = data.channels[static_cast<size_t>(c)];
    if (!(ch.weight > 0)) continue;
    for (int l : split.predict_lines) {
      const double e2 = std::norm(e(l, c));
      p.sum_e2 += e2;
      ++p.count;
      const double g2 = ch.coherence[l];
      p.num += ch.weight * g2 * e2 * ch.sigma[l] * ch.sigma[l];
      p.den += ch.weight * g2 * std::norm(ch.H[l]);
    }
  }
  return p;
}

void Summarise(const FitData& data, ModelComparison* m) {
  const FitResult& f = m->fit;
  // The chain's own parameters: the blows' tilts belong to the test and every chain has the
  // same ones, so they change no difference between chains.
  auto is_test = [](const ParameterEstimate& p) { return p.name.rfind("blow_", 0) == 0; };
  m->parameters = static_cast<int>(
      std::count_if(f.parameters.begin(), f.parameters.end(), [&](const ParameterEstimate& p) { return !is_test(p); }));
  m->unpaired_modes = 0;
  for (const auto& mc : f.modes) m->unpaired_modes += mc.measured >= 0 && mc.model_pole < 0;
  m->identifiable = f.ok();
  m->worst_factor = 0;
  for (const ParameterEstimate& p : f.parameters) {
    if (is_test(p)) continue;
    if (!p.identifiable || p.at_bound) {
      m->identifiable = false;
      m->not_identifiable.push_back(p.name);
    }
    double factor = std::numeric_limits<double>::quiet_NaN();
    if (p.at_bound || !std::isfinite(p.std_x))
      factor = std::numeric_limits<double>::infinity();
    else if (p.log_scale)
      factor = std::exp(1.96 * p.std_x);
    if (std::isfinite(factor) ? factor > m->worst_factor : std::isinf(factor) && !std::isinf(m->worst_factor)) {
      m->worst_factor = factor;
      m->worst_parameter = p.name;
    }
  }
  m->start_share = f.starts_total > 0 ? static_cast<double>(f.starts_reached_best) / f.starts_total : 0.0;
  (void)data;
}

// Phase 2 of CompareModels for chain b: refit from the best nested smaller chain's optimum where
// the multistart ended worse than that chain. `snapshot` holds every chain's full fit as phase 1
// left it (read only here, so that the tasks of the phase do not race).
void RefineFromNested(const std::vector<FitResult>& snapshot, const FitData& data, const FitOptions& options,
                      std::vector<ModelComparison>* models, int b) {
  ModelComparison& outer = (*models)[static_cast<size_t>(b)];
  const FitResult& own = snapshot[static_cast<size_t>(b)];
  int best = -1;
  for (size_t a = 0; a < snapshot.size(); ++a) {
    const FitResult& inner = snapshot[a];
    // Worse by more than the 1 % within which the fit counts optima as the same (fit/fit.hpp): a
    // multistart that missed the optimum, not the bounds keeping an extra DOF from being rigid.
    if (static_cast<int>(a) == b || !inner.ok() ||
        (own.ok() && !(kSameObjectiveRatio * inner.objective < own.objective)))
      continue;
    if (!IsNested((*models)[a].model, outer.model)) continue;
    if (best < 0 || inner.objective < snapshot[static_cast<size_t>(best)].objective) best = static_cast<int>(a);
  }
  if (best < 0) return;
  const ModelComparison& inner = (*models)[static_cast<size_t>(best)];
  const auto t0 = Clock::now();
  const FitResult& inner_fit = snapshot[static_cast<size_t>(best)];
  FitResult r =
      RefineFit(outer.model, data, NestedValues(inner_fit.fitted_model, inner_fit.values, outer.model), options);
  outer.seconds += Seconds(t0, Clock::now());
  if (!r.ok() || (own.ok() && !(r.objective < own.objective))) return;
  r.warnings.insert(
      r.warnings.begin(),
      own.ok() ? fmt::format("the multistart ended {:.3g} % above the optimum of the nested chain {}; refined "
                             "from that optimum with the extra DOFs rigid",
                             100.0 * (own.objective / snapshot[static_cast<size_t>(best)].objective - 1.0), inner.label)
               : fmt::format("the multistart found no physical model; refined from the optimum of the nested "
                             "chain {} with the extra DOFs rigid",
                             inner.label));
  // The starts that reached the best optimum: those of the multistart if it was within 1 %.
  r.starts_total = own.starts_total;
  r.starts_reached_best = own.ok() && own.objective <= kSameObjectiveRatio * r.objective ? own.starts_reached_best : 0;
  r.start_costs = own.start_costs;
  r.start_values = own.start_values;
  r.start_reached_best.assign(own.start_reached_best.size(), false);
  r.seconds += own.seconds;
  outer.fit = std::move(r);
}

}  // namespace

std::string CompareOptions::Validate() const {
  if (fit.starts < 1) return fmt::format("fit.starts = {}: expected at least 1", fit.starts);
  if (max_band_folds < 0 || max_band_folds == 1)
    return fmt::format("max_band_folds = {}: expected 0 (none) or at least 2", max_band_folds);
  if (heldout_iterations < 1) return fmt::format("heldout_iterations = {}: expected at least 1", heldout_iterations);
  if (!(alpha > 0 && alpha < 0.5)) return fmt::format("alpha = {}: expected a significance level in (0, 0.5)", alpha);
  if (fit.threads < 0) return fmt::format("fit.threads = {}: expected 0 (all cores) or more", fit.threads);
  return "";
}

Eigen::MatrixXcd FittedReceptance(const ChainModel& model, const FitData& data, const Eigen::VectorXd& values) {
  const IdentificationProblem problem(model, data, {});
  FitWorkspace ws = problem.MakeWorkspace();
  if (!problem.Evaluate(problem.XOf(values), &ws)) return {};
  return problem.ModelReceptance(ws);
}

Eigen::MatrixXcd StandardisedResiduals(const ChainModel& model, const FitData& data, const Eigen::VectorXd& values) {
  const Eigen::MatrixXcd H = FittedReceptance(model, data, values);
  if (H.size() == 0) return {};
  Eigen::MatrixXcd e(data.num_lines(), data.num_channels());
  for (int c = 0; c < data.num_channels(); ++c) {
    const FitChannel& ch = data.channels[static_cast<size_t>(c)];
    e.col(c) = (H.col(c) - ch.H).cwiseQuotient(ch.sigma.cast<std::complex<double>>());
  }
  return e;
}

Comparison CompareTipPatterns(const std::vector<ChainModel>& models, const std::vector<std::string>& labels,
                              const FitData& data) {
  assert(models.size() == labels.size());
  Comparison out;
  out.patterns = MeasuredTipPatterns(data);
  for (size_t i = 0; i < models.size(); ++i) {
    ModelComparison m;
    m.label = labels[i];
    m.model = models[i];
    const std::vector<ParameterInfo> params = ListParameters(models[i]);
    m.parameters = static_cast<int>(
        std::count_if(params.begin(), params.end(), [](const ParameterInfo& p) { return !p.spec.fixed; }));
    m.tip = ReproduceTipPatterns(models[i], out.patterns);
    out.models.push_back(std::move(m));
  }
  return out;
}

namespace {

// The cuts of the held-out fits (shared by every chain).
void AddSplits(const FitData& data, const CompareOptions& options, Comparison* out) {
  if (options.excitation_splits)
    for (auto& s : ExcitationSplits(data)) out->splits.push_back(s);
  if (options.max_band_folds >= 2)
    for (auto& s : BandFolds(data, options.max_band_folds)) out->splits.push_back(s);
  if (out->splits.empty())
    out->notes.push_back("no held-out fits: the data have one excitation direction and too few lines for band folds");
}

// Every fit of a comparison as the tasks of one group, in three kinds:
//  1. the full fit of a chain; the richest chains first: they take longest, and the group should
//     not wait for one at the end. Each fit gets its share of the threads.
//  2. once a chain's fit and the fits of every chain nested in it are done: the nested check (a
//     chain that contains another can fit no worse than it; where its multistart ended more than
//     1 % worse, it is refined from the smaller chain's optimum, its extra DOFs rigid), then
//  3. its held-out fits, each warm-started from its full fit.
// So the held-out fits of early chains fill the cores while the last full fits run. Each task
// writes only its own chain's (or cut's) slot; the nested check reads the full fits as phase 1
// left them, copied when the chain is released, so the order the tasks run in changes nothing.
class ComparisonFits {
 public:
  ComparisonFits(const std::vector<ChainModel>& models, const FitData& data, const CompareOptions& options,
                 Comparison* out, Progress* progress)
      : data_(data),
        options_(options),
        out_(*out),
        progress_(progress),
        n_(static_cast<int>(models.size())),
        S_(static_cast<int>(out->splits.size())),
        phase1_(static_cast<size_t>(n_)),
        fitted_(static_cast<size_t>(n_), false),
        released_(static_cast<size_t>(n_), false),
        inner_(static_cast<size_t>(n_)),
        predictions_(static_cast<size_t>(n_), std::vector<Prediction>(static_cast<size_t>(S_))) {
    for (const auto& split : out_.splits) training_.push_back(TrainingData(data, split));
    for (int b = 0; b < n_; ++b)
      for (int a = 0; a < n_; ++a)
        if (a != b && IsNested(models[static_cast<size_t>(a)], models[static_cast<size_t>(b)]))
          inner_[static_cast<size_t>(b)].push_back(a);
    fit_options_ = options.fit;
    fit_options_.threads = std::max(1, out_.threads / n_);
  }

  // Runs every fit; returns each chain's held-out predictions, one per cut.
  std::vector<std::vector<Prediction>> Run() {
    std::vector<int> order(static_cast<size_t>(n_));
    for (int i = 0; i < n_; ++i) order[static_cast<size_t>(i)] = i;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return out_.models[static_cast<size_t>(a)].parameters > out_.models[static_cast<size_t>(b)].parameters;
    });
    if (progress_) progress_->Start("compare", n_ * (1 + S_));
    for (int i : order) group_.Add([this, i] { FullFit(i); });
    group_.Run(out_.threads);
    if (progress_) progress_->Finish();
    return std::move(predictions_);
  }

 private:
  // 1. Chain i's full fit, then the release of every chain it completes.
  void FullFit(int i) {
    ModelComparison& m = out_.models[static_cast<size_t>(i)];
    FitResult fit = Identify(m.model, data_, fit_options_, nullptr);
    if (progress_) progress_->Step();
    const std::lock_guard<std::mutex> lock(mutex_);
    m.seconds += fit.seconds;
    m.fit = fit;
    phase1_[static_cast<size_t>(i)] = std::move(fit);
    fitted_[static_cast<size_t>(i)] = true;
    ReleaseReady();
  }

  // Releases every chain whose own fit and whose nested chains' fits are now done; it reads the
  // phase-1 fits only (copied here, under the lock), never another chain's final fit.
  void ReleaseReady() {
    for (int b = 0; b < n_; ++b) {
      if (released_[static_cast<size_t>(b)] || !fitted_[static_cast<size_t>(b)]) continue;
      bool ready = true;
      for (int a : inner_[static_cast<size_t>(b)]) ready = ready && fitted_[static_cast<size_t>(a)];
      if (!ready) continue;
      released_[static_cast<size_t>(b)] = true;
      std::vector<FitResult> snapshot(static_cast<size_t>(n_));
      snapshot[static_cast<size_t>(b)] = phase1_[static_cast<size_t>(b)];
      for (int a : inner_[static_cast<size_t>(b)]) snapshot[static_cast<size_t>(a)] = phase1_[static_cast<size_t>(a)];
      group_.Add([this, b, snapshot = std::move(snapshot)] { Finish(b, snapshot); });
    }
  }

  // 2. The nested check of chain b, then its held-out fits.
  void Finish(int b, const std::vector<FitResult>& snapshot) {
    RefineFromNested(snapshot, data_, options_.fit, &out_.models, b);
    if (!out_.models[static_cast<size_t>(b)].fit.ok()) {
      if (progress_) progress_->Step(S_);
      return;
    }
    for (int s = 0; s < S_; ++s) group_.Add([this, b, s] { HeldOut(b, s); });
  }

  // 3. Chain i's fit of cut s, from the fit of the whole in its own parameters (the chain's, and
  // the blows' it freed), and its prediction of what the cut left out.
  void HeldOut(int i, int s) {
    const auto ts = Clock::now();
    const ModelComparison& m = out_.models[static_cast<size_t>(i)];
    RefineOptions ro;
    ro.max_iterations = options_.heldout_iterations;
    ro.with_covariance = false;
    const ChainModel& fitted = m.fit.fitted_model;
    const FitResult r = RefineFit(fitted, training_[static_cast<size_t>(s)], m.fit.values, options_.fit, ro);
    Prediction pr = Predict(fitted, data_, out_.splits[static_cast<size_t>(s)], r.ok() ? r.values : m.fit.values);
    pr.ok = pr.ok && r.ok();
    pr.converged = r.converged();
    pr.seconds = Seconds(ts, Clock::now());
    predictions_[static_cast<size_t>(i)][static_cast<size_t>(s)] = pr;
    if (progress_) progress_->Step();
  }

  const FitData& data_;
  const CompareOptions& options_;
  Comparison& out_;
  Progress* progress_;
  const int n_, S_;
  FitOptions fit_options_;
  std::vector<FitData> training_;  // what each cut's fit sees
  std::mutex mutex_;               // of phase1_, fitted_, released_
  std::vector<FitResult> phase1_;  // each fit as the multistart left it
  std::vector<bool> fitted_, released_;
  std::vector<std::vector<int>> inner_;  // the chains nested in each
  std::vector<std::vector<Prediction>> predictions_;
  TaskGroup group_;
};

// The held-out summaries of a chain with a full fit, from its predictions of the cuts.
void SummariseHeldOut(const std::vector<Prediction>& predictions, ModelComparison* m) {
  double num = 0, den = 0, log_loss = 0;
  bool all_ok = true;
  for (size_t s = 0; s < predictions.size(); ++s) {
    const Prediction& p = predictions[s];
    HeldOutFit h;
    h.split = static_cast<int>(s);
    h.ok = p.ok;
    h.converged = p.converged;
    h.misfit = p.den > 0 ? std::sqrt(p.num / p.den) : 0.0;
    h.chi2 = p.count > 0 ? p.sum_e2 / (2.0 * p.count) : 0.0;
    h.seconds = p.seconds;
    m->heldout.push_back(h);
    m->seconds += p.seconds;
    all_ok = all_ok && p.ok && h.chi2 > 0;
    num += p.num;
    den += p.den;
    log_loss += std::log(std::max(h.chi2, 1e-300));
  }
  if (!all_ok)
    m->fit.warnings.push_back("a held-out fit failed; its cut is predicted from the full fit (not held out)");
  m->heldout_misfit = den > 0 ? std::sqrt(num / den) : 0.0;
  m->heldout_loss = std::exp(log_loss / static_cast<double>(predictions.size()));
}

// Correlation of the residuals, from the best in-sample fit; then the likelihood of each.
void AddLikelihoods(const FitData& data, Comparison* out) {
  const int n = static_cast<int>(out->models.size());
  std::vector<Eigen::MatrixXcd> residuals(static_cast<size_t>(n));
  std::vector<int> used;
  for (int c = 0; c < data.num_channels(); ++c)
    if (data.channels[static_cast<size_t>(c)].weight > 0) used.push_back(c);
  double best_rss = std::numeric_limits<double>::infinity();
  std::vector<double> rss(static_cast<size_t>(n), std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < n; ++i) {
    const ModelComparison& m = out->models[static_cast<size_t>(i)];
    if (!m.fit.ok()) continue;
    const Eigen::MatrixXcd e = StandardisedResiduals(m.fit.fitted_model, data, m.fit.values);
    if (e.size() == 0) continue;
    Eigen::MatrixXcd eu(e.rows(), static_cast<Eigen::Index>(used.size()));
    for (size_t k = 0; k < used.size(); ++k) eu.col(static_cast<Eigen::Index>(k)) = e.col(used[k]);
    rss[static_cast<size_t>(i)] = eu.squaredNorm();
    if (rss[static_cast<size_t>(i)] < best_rss) best_rss = rss[static_cast<size_t>(i)], out->correlation_model = i;
    residuals[static_cast<size_t>(i)] = std::move(eu);
  }
  if (out->correlation_model < 0) return;
  out->correlation = EstimateResidualCorrelation(residuals[static_cast<size_t>(out->correlation_model)]);
  for (int i = 0; i < n; ++i) {
    ModelComparison& m = out->models[static_cast<size_t>(i)];
    const double r = rss[static_cast<size_t>(i)];
    if (std::isfinite(r) && r > 0)
      m.criteria = ComputeInformationCriteria(r, out->correlation.n, out->correlation.n_eff, m.parameters);
  }
}

// What the ranking rule needs of each chain.
std::vector<RankingCandidate> RankingCandidates(const Comparison& out) {
  std::vector<RankingCandidate> candidates;
  for (const ModelComparison& m : out.models) {
    RankingCandidate c;
    c.label = m.label;
    c.parameters = m.parameters;
    c.ok = m.fit.ok() && m.criteria.rss > 0;
    c.misfit = m.fit.misfit_total;
    c.heldout_misfit = m.heldout_misfit;
    c.heldout_loss = m.heldout_loss;
    for (const HeldOutFit& h : m.heldout) c.heldout_cut_loss.push_back(h.chi2);
    c.bic = m.criteria.bic;
    c.identifiable = m.identifiable;
    c.not_identifiable = m.not_identifiable;
    c.unpaired_modes = m.unpaired_modes;
    candidates.push_back(std::move(c));
  }
  return candidates;
}

}  // namespace

Comparison CompareModels(const std::vector<ChainModel>& models, const std::vector<std::string>& labels,
                         const FitData& data, const CompareOptions& options, Progress* progress) {
  assert(options.Validate().empty());
  assert(models.size() == labels.size() && !models.empty());
  const auto t0 = Clock::now();
  const double cpu0 = ProcessCpuSeconds();
  Comparison out = CompareTipPatterns(models, labels, data);
  out.threads = ResolveThreads(options.fit.threads);
  if (options.heldout) AddSplits(data, options, &out);
  const std::vector<std::vector<Prediction>> predictions = ComparisonFits(models, data, options, &out, progress).Run();
  for (size_t i = 0; i < out.models.size(); ++i) {
    ModelComparison& m = out.models[i];
    Summarise(data, &m);
    if (m.fit.ok() && !out.splits.empty()) SummariseHeldOut(predictions[i], &m);
  }
  AddLikelihoods(data, &out);
  RankingOptions ro;
  ro.alpha = options.alpha;
  out.ranking = RankModels(RankingCandidates(out), ro);
  out.seconds = Seconds(t0, Clock::now());
  out.cpu_seconds = ProcessCpuSeconds() - cpu0;
  return out;
}

}  // namespace identify
