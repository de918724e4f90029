#include "identify/estimation/modal_estimation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <tuple>
#include "identify/common/dense_decompositions.hpp"

#include "identify/estimation/lsfd.hpp"
#include "identify/estimation/plscf.hpp"
#include "identify/estimation/pole_refinement.hpp"
#include "identify/modal/poles.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

// A cluster is a mode only with at least this many poles, whatever min_stable_fraction asks.
constexpr double kMinClusterPoles = 3.0;
// Sub-bands keep an upper edge at least this many times the band's lower one, and this many
// lines per model order.
constexpr double kMinSubBandSpan = 4.0;
constexpr int kSubBandLinesPerOrder = 4;
// Refined poles closer than this (relative to |s|) are one mode.
constexpr double kTwinPoleDistance = 1e-3;
// Lines whose coherence is below this hold more noise than response.
constexpr double kNoiseCoherence = 0.5;
// Keeps the relative rise of a misfit finite where the fit is exact.
constexpr double kMisfitFloor = 1e-300;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double StdDev(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

cd PoleFrom(double f_hz, double zeta) {
  const double w = 2.0 * std::numbers::pi * f_hz;
  return {-zeta * w, w * std::sqrt(std::max(0.0, 1.0 - zeta * zeta))};
}

struct Cluster {
  std::vector<int> members;  // indices into the stabilisation list
  std::vector<int> orders;
  double f = 0.0, zeta = 0.0;  // running medians
};

// sigma_2 / sigma_1 of the residue matrix R_or of one mode over the FRF matrix's grid: 0 for the
// rank-one R = psi L^T of a physical mode (any viscous or misaligned system), near 1 for a pole that
// fits noise. 0 with a single reference (nothing to compare).
double ResidueRankRatio(const FrfMatrix& H, const Eigen::VectorXcd& residues) {
  if (H.num_references() < 2 || H.num_outputs() < 2) return 0.0;
  Eigen::MatrixXcd R(H.num_outputs(), H.num_references());
  for (int o = 0; o < H.num_outputs(); ++o)
    for (int r = 0; r < H.num_references(); ++r) {
      const int c = H.channel(o, r);
      R(o, r) = c >= 0 ? residues[c] : std::complex<double>(0.0);
    }
  const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(R);
  const Eigen::VectorXd& sv = svd.singularValues();
  return sv[0] > 0 ? sv[1] / sv[0] : 1.0;
}

// Native quantity from receptance: 1, i w, -w^2.
cd ToNative(FrfQuantity q, double w) {
  switch (q) {
    case FrfQuantity::kReceptance: return 1.0;
    case FrfQuantity::kMobility: return {0.0, w};
    case FrfQuantity::kAccelerance: return -w * w;
  }
  return 1.0;
}

// Correlation |sum conj(m) s|^2 / (sum |m|^2 sum |s|^2) and relative error ||s - m|| / ||m||, each
// line weighted by `weight`.
void Quality(const Eigen::VectorXcd& measured, const Eigen::VectorXcd& model, const Eigen::VectorXd& weight,
             double* correlation, double* relative_error) {
  const cd cross = (weight.cwiseAbs2().cast<cd>().asDiagonal() * measured).dot(model);
  const double mm = (weight.cwiseProduct(measured.cwiseAbs())).squaredNorm();
  const double ss = (weight.cwiseProduct(model.cwiseAbs())).squaredNorm();
  *correlation = mm > 0 && ss > 0 ? std::norm(cross) / (mm * ss) : 0.0;
  *relative_error = mm > 0 ? (weight.cwiseProduct((model - measured).cwiseAbs())).norm() / std::sqrt(mm) : 0.0;
}

}  // namespace

const char* ToString(EstimationStatus s) {
  switch (s) {
    case EstimationStatus::kSuccess: return "success";
    case EstimationStatus::kNoModes: return "no modes";
    case EstimationStatus::kNumericalIssue: return "numerical issue";
  }
  return "?";
}

char StabilisationPole::Label() const {
  if (!stable_frequency) return 'o';
  if (stable_damping && stable_vector) return 's';
  if (stable_damping) return 'd';
  if (stable_vector) return 'v';
  return 'f';
}

std::string ModalEstimationOptions::Validate() const {
  auto rule = [](const char* field, double value, const char* what) {
    return fmt::format("option {} = {}: {}", field, value, what);
  };
  if (band_lo_hz < 0.0) return rule("band_lo_hz", band_lo_hz, "must be >= 0");
  if (band_hi_hz < 0.0) return rule("band_hi_hz", band_hi_hz, "must be >= 0");
  if ((band_lo_hz != 0.0 || band_hi_hz != 0.0) && !(band_hi_hz > band_lo_hz))
    return rule("band_hi_hz", band_hi_hz, "must be greater than band_lo_hz");
  if (max_order < 1 || max_order > 200) return rule("max_order", max_order, "must be 1 to 200");
  if (threads < 0) return rule("threads", threads, "must be >= 0 (0: every core)");
  if (min_order < 1 || min_order > max_order) return rule("min_order", min_order, "must be 1 to max_order");
  if (!(stable_frequency > 0.0)) return rule("stable_frequency", stable_frequency, "must be > 0");
  if (!(stable_damping > 0.0)) return rule("stable_damping", stable_damping, "must be > 0");
  if (!(stable_mac > 0.0 && stable_mac <= 1.0)) return rule("stable_mac", stable_mac, "must be in (0, 1]");
  if (!(max_damping_ratio > 0.0 && max_damping_ratio < 1.0))
    return rule("max_damping_ratio", max_damping_ratio, "must be in (0, 1)");
  if (!(min_stable_fraction > 0.0 && min_stable_fraction <= 1.0))
    return rule("min_stable_fraction", min_stable_fraction, "must be in (0, 1]");
  if (!(cluster_frequency > 0.0)) return rule("cluster_frequency", cluster_frequency, "must be > 0");
  if (!(cluster_damping > 0.0)) return rule("cluster_damping", cluster_damping, "must be > 0");
  if (!(min_mode_significance >= 0.0)) return rule("min_mode_significance", min_mode_significance, "must be >= 0");
  if (!(max_residue_rank_ratio > 0.0)) return rule("max_residue_rank_ratio", max_residue_rank_ratio, "must be > 0");
  if (!(band_edge_margin >= 0.0 && band_edge_margin < 0.5))
    return rule("band_edge_margin", band_edge_margin, "must be in [0, 0.5)");
  return "";
}

Eigen::VectorXcd ModalEstimate::Synthesise(int c, const Eigen::VectorXd& omega) const {
  Eigen::VectorXcd poles(static_cast<Eigen::Index>(modes.size())), residues(static_cast<Eigen::Index>(modes.size()));
  for (size_t j = 0; j < modes.size(); ++j) {
    poles[static_cast<Eigen::Index>(j)] = modes[j].pole;
    residues[static_cast<Eigen::Index>(j)] = modes[j].residues[c];
  }
  const ChannelFit& ch = channels[static_cast<size_t>(c)];
  return SynthesiseReceptance(poles, residues, ch.upper_residual, ch.lower_residual, omega);
}

namespace {

// The modes one (sub-)band's stabilisation diagram supports, before refinement.
struct Candidate {
  EstimatedMode mode;
  std::vector<int> members;  // indices into ModalEstimate::stabilisation
  double support = 0.0;      // members / orders of the diagram
};

// 2. Stability of pole p of `ord` against the nearest pole of the previous order `prev`.
void MarkStability(const FrfMatrix& H, const ModalEstimationOptions& options, const PlscfOrder& ord, Eigen::Index p,
                   const PlscfOrder& prev, StabilisationPole* sp) {
  Eigen::Index best = -1;
  double best_d = 0.0;
  for (Eigen::Index q = 0; q < prev.s.size(); ++q) {
    const double d = std::abs(prev.s[q] - sp->s);
    if (best < 0 || d < best_d) {
      best = q;
      best_d = d;
    }
  }
  const double f0 = NaturalFrequencyHz(prev.s[best]);
  const double z0 = DampingRatio(prev.s[best]);
  sp->stable_frequency = std::abs(sp->f_hz - f0) <= options.stable_frequency * sp->f_hz;
  sp->stable_damping = sp->zeta > 0 && std::abs(sp->zeta - z0) <= options.stable_damping * sp->zeta;
  sp->stable_vector =
      H.num_references() == 1 ||
      ModalAssuranceCriterion(ord.participation.col(p), prev.participation.col(best)) >= options.stable_mac;
}

// 1-2 on one diagram: its poles from min_order on, appended to `stabilisation` (physical only
// within [lo, hi]). Returns the number of orders whose normal equations were solved.
int AppendStabilisationPoles(const FrfMatrix& H, int band, double lo, double hi, const ModalEstimationOptions& options,
                             const std::vector<PlscfOrder>& orders, std::vector<StabilisationPole>* stabilisation) {
  int solved_orders = 0;
  for (size_t oi = 0; oi < orders.size(); ++oi) {
    const PlscfOrder& ord = orders[oi];
    if (ord.s.size() > 0) ++solved_orders;
    const PlscfOrder* prev = oi > 0 ? &orders[oi - 1] : nullptr;
    if (ord.order < options.min_order) continue;
    for (Eigen::Index p = 0; p < ord.s.size(); ++p) {
      StabilisationPole sp;
      sp.band = band;
      sp.order = ord.order;
      sp.s = ord.s[p];
      sp.f_hz = NaturalFrequencyHz(sp.s);
      sp.zeta = DampingRatio(sp.s);
      sp.physical = sp.s.real() < 0.0 && sp.zeta < options.max_damping_ratio && sp.f_hz >= lo && sp.f_hz <= hi;
      if (prev && prev->s.size() > 0) MarkStability(H, options, ord, p, *prev, &sp);
      stabilisation->push_back(sp);
    }
  }
  return solved_orders;
}

// 3. Clusters of the physical poles stable in frequency (from index `first` on), across orders: a
// pole joins the nearest cluster (running medians of f and zeta) within the tolerances that has no
// pole of its order yet.
std::vector<Cluster> ClusterStablePoles(const std::vector<StabilisationPole>& stabilisation, size_t first,
                                        const ModalEstimationOptions& options) {
  std::vector<Cluster> clusters;
  for (size_t i = first; i < stabilisation.size(); ++i) {
    const StabilisationPole& sp = stabilisation[i];
    if (!(sp.physical && sp.stable_frequency)) continue;
    int best = -1;
    double best_d = 0.0;
    for (size_t c = 0; c < clusters.size(); ++c) {
      const Cluster& cl = clusters[c];
      if (!cl.orders.empty() && cl.orders.back() == sp.order) continue;
      const double df = std::abs(sp.f_hz - cl.f) / cl.f;
      const double dz = std::abs(sp.zeta - cl.zeta) / cl.zeta;
      if (df > options.cluster_frequency || dz > options.cluster_damping) continue;
      const double d = df / options.cluster_frequency + dz / options.cluster_damping;
      if (best < 0 || d < best_d) {
        best = static_cast<int>(c);
        best_d = d;
      }
    }
    if (best < 0) {
      clusters.push_back({});
      best = static_cast<int>(clusters.size()) - 1;
    }
    Cluster& cl = clusters[static_cast<size_t>(best)];
    cl.members.push_back(static_cast<int>(i));
    cl.orders.push_back(sp.order);
    std::vector<double> f, z;
    for (int m : cl.members) {
      f.push_back(stabilisation[static_cast<size_t>(m)].f_hz);
      z.push_back(stabilisation[static_cast<size_t>(m)].zeta);
    }
    cl.f = Median(f);
    cl.zeta = Median(z);
  }
  return clusters;
}

// The clusters that hold a pole in at least min_stable_fraction of the diagram's orders (and 3),
// as candidate modes: the medians and spreads of their poles.
void AppendCandidates(const std::vector<Cluster>& clusters, const std::vector<StabilisationPole>& stabilisation,
                      const ModalEstimationOptions& options, std::vector<Candidate>* candidates) {
  const int diagram_orders = options.max_order - options.min_order + 1;
  const auto needed =
      static_cast<size_t>(std::max(kMinClusterPoles, std::ceil(options.min_stable_fraction * diagram_orders)));
  for (const Cluster& cl : clusters) {
    if (cl.members.size() < needed) continue;
    Candidate c;
    std::vector<double> f, z;
    for (int i : cl.members) {
      f.push_back(stabilisation[static_cast<size_t>(i)].f_hz);
      z.push_back(stabilisation[static_cast<size_t>(i)].zeta);
    }
    EstimatedMode& m = c.mode;
    m.f_hz = m.f_hz_plscf = Median(f);
    m.zeta = m.zeta_plscf = Median(z);
    m.f_hz_std = StdDev(f);
    m.zeta_std = StdDev(z);
    m.pole = PoleFrom(m.f_hz, m.zeta);
    m.num_stable_orders = static_cast<int>(cl.members.size());
    m.first_stable_order = *std::min_element(cl.orders.begin(), cl.orders.end());
    c.members = cl.members;
    c.support = static_cast<double>(cl.members.size()) / diagram_orders;
    candidates->push_back(std::move(c));
  }
}

// Steps 1-3 on one band of lines: pLSCF at every order, stability, clusters. Appends the poles to
// `stabilisation` and returns the clusters that pass the support threshold. Modes are accepted only
// within [lo, hi]. Returns false if every order was singular.
bool AnalyseBand(const FrfMatrix& H, int band, double lo, double hi, const ModalEstimationOptions& options,
                 const std::function<void()>& after_order, std::vector<StabilisationPole>* stabilisation,
                 std::vector<Candidate>* candidates) {
  const std::vector<PlscfOrder> orders = EstimatePolesPlscf(H, options.max_order, after_order, options.threads);
  const size_t first = stabilisation->size();
  if (AppendStabilisationPoles(H, band, lo, hi, options, orders, stabilisation) == 0) return false;
  AppendCandidates(ClusterStablePoles(*stabilisation, first, options), *stabilisation, options, candidates);
  return true;
}

// The band [lo, hi] and the sub-bands [lo, hi / 2^b] of the diagrams: the z-domain basis of a band
// resolves the modes far below its upper edge poorly, so each halving brings the low modes into
// view. At most max_sub_bands in all, each with 4 max_order lines and an upper edge above 4 lo.
std::vector<std::pair<double, double>> SubBands(const FrfMatrix& H, double lo, double hi,
                                                const ModalEstimationOptions& options) {
  std::vector<std::pair<double, double>> bands{{lo, hi}};
  while (static_cast<int>(bands.size()) < options.max_sub_bands) {
    const double top = bands.back().second / 2.0;
    int lines = 0;
    for (int k = 0; k < H.num_lines(); ++k) lines += H.freq_hz[k] <= top;
    if (top < kMinSubBandSpan * lo || lines < kSubBandLinesPerOrder * options.max_order) break;
    bands.emplace_back(lo, top);
  }
  return bands;
}

// 1-3 on every diagram of est->sub_bands, the poles into est->stabilisation; modes are accepted
// within [lo, hi] of the band and clear of an artificial upper edge. False if every order of every
// diagram was singular.
bool AnalyseBands(const FrfMatrix& H, double lo, double hi, const ModalEstimationOptions& options, ModalEstimate* est,
                  std::vector<Candidate>* candidates) {
  bool solved = false;
  const int total = options.max_order * static_cast<int>(est->sub_bands.size());
  int done = 0;
  const std::function<void()> after_order = [&]() {
    if (options.progress) options.progress(++done, total);
  };
  for (size_t b = 0; b < est->sub_bands.size(); ++b) {
    const auto [blo, bhi] = est->sub_bands[b];
    const FrfMatrix sub = b == 0 ? FrfMatrix() : SubBand(H, blo, bhi);
    // An artificial upper edge models the modes above it by poles near it: keep clear of it.
    const double top = b == 0 ? hi : bhi * (1.0 - options.sub_band_edge_margin);
    solved = AnalyseBand(b == 0 ? H : sub, static_cast<int>(b), lo, top, options, after_order, &est->stabilisation,
                         candidates) ||
             solved;
  }
  return solved;
}

// The modes kept so far, each with its poles in the stabilisation diagram.
struct Selection {
  std::vector<EstimatedMode> modes;
  std::vector<std::vector<int>> members;  // indices into ModalEstimate::stabilisation

  Eigen::VectorXcd Poles() const {
    Eigen::VectorXcd p(static_cast<Eigen::Index>(modes.size()));
    for (size_t j = 0; j < modes.size(); ++j) p[static_cast<Eigen::Index>(j)] = modes[j].pole;
    return p;
  }
  void Erase(size_t j) {
    modes.erase(modes.begin() + static_cast<std::ptrdiff_t>(j));
    members.erase(members.begin() + static_cast<std::ptrdiff_t>(j));
  }
};

// One candidate per mode: the best-supported of those within the cluster tolerances.
Selection SelectCandidates(std::vector<Candidate> candidates, const ModalEstimationOptions& options) {
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.support > b.support; });
  Selection sel;
  for (const Candidate& c : candidates) {
    bool duplicate = false;
    for (const EstimatedMode& m : sel.modes)
      duplicate = duplicate || (std::abs(c.mode.f_hz - m.f_hz) <= options.cluster_frequency * m.f_hz &&
                                std::abs(c.mode.zeta - m.zeta) <= options.cluster_damping * m.zeta);
    if (duplicate) continue;
    sel.modes.push_back(c.mode);
    sel.members.push_back(c.members);
  }
  return sel;
}

// Drops, one at a time, the mode whose removal raises no channel's weighted misfit by
// min_mode_significance (or, with `check_consistency`, the least consistent mode, whose residues
// are furthest from rank one); returns the residue fit of what is left.
ResidueFit Prune(const FrfMatrix& H, const ModalEstimationOptions& options, bool check_consistency, Selection* sel) {
  std::vector<EstimatedMode>& modes = sel->modes;
  ResidueProblem problem(H, sel->Poles(), options.lower_residual, options.upper_residual);
  while (true) {
    ResidueFit fit = problem.Fit();
    if (modes.empty()) return fit;
    const Eigen::MatrixXd without = problem.MisfitWithoutEachPole();
    int weakest = -1, least_consistent = -1;
    for (size_t j = 0; j < modes.size(); ++j) {
      double rise = 0.0;
      for (int c = 0; c < H.num_channels(); ++c)
        rise = std::max(rise, (without(c, static_cast<Eigen::Index>(j)) - fit.weighted_rss[c]) /
                                  std::max(fit.weighted_rss[c], kMisfitFloor));
      modes[j].significance = rise;
      modes[j].residue_rank_ratio = ResidueRankRatio(H, fit.residues.col(static_cast<Eigen::Index>(j)));
      if (weakest < 0 || rise < modes[static_cast<size_t>(weakest)].significance) weakest = static_cast<int>(j);
      if (check_consistency && modes[j].residue_rank_ratio > options.max_residue_rank_ratio &&
          rise < options.max_inconsistent_significance &&
          (least_consistent < 0 ||
           modes[j].residue_rank_ratio > modes[static_cast<size_t>(least_consistent)].residue_rank_ratio))
        least_consistent = static_cast<int>(j);
    }
    int drop = least_consistent;
    if (drop < 0 && modes[static_cast<size_t>(weakest)].significance < options.min_mode_significance) drop = weakest;
    if (drop < 0) return fit;
    sel->Erase(static_cast<size_t>(drop));
    problem.RemovePole(drop);
  }
}

// Refinement of the poles (pole_refinement.hpp), if asked for and if it lowers the misfit.
void Refine(const FrfMatrix& H, const ModalEstimationOptions& options, Selection* sel) {
  if (!options.refine_poles || sel->modes.empty()) return;
  const PoleRefinement r = RefinePoles(H, sel->Poles(), options.lower_residual, options.upper_residual);
  if (!r.improved) return;
  for (size_t j = 0; j < sel->modes.size(); ++j) {
    EstimatedMode& m = sel->modes[j];
    m.pole = r.poles[static_cast<Eigen::Index>(j)];
    m.f_hz = NaturalFrequencyHz(m.pole);
    m.zeta = DampingRatio(m.pole);
  }
}

// Drops the modes that left the physical range [lo, hi] or the damping limit, and of poles that
// met (kTwinPoleDistance) the less supported one; true if any was dropped.
bool DropOutsideAndTwins(const ModalEstimationOptions& options, double lo, double hi, Selection* sel) {
  const std::vector<EstimatedMode>& modes = sel->modes;
  bool any = false;
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t j = 0; j < modes.size() && !changed; ++j) {
      const bool out = modes[j].zeta >= options.max_damping_ratio || modes[j].f_hz < lo || modes[j].f_hz > hi;
      size_t twin = j;
      for (size_t q = j + 1; q < modes.size(); ++q)
        if (std::abs(modes[q].pole - modes[j].pole) < kTwinPoleDistance * std::abs(modes[j].pole)) twin = q;
      if (out || twin != j) {
        // Of twins, keep the better supported one's statistics.
        sel->Erase(out ? j : (modes[twin].num_stable_orders > modes[j].num_stable_orders ? j : twin));
        changed = any = true;
      }
    }
  }
  return any;
}

// 5. The modes by frequency, with their residues, and the diagram's poles marked with their mode.
void AttachModes(const Selection& sel, const ResidueFit& fit, ModalEstimate* est) {
  std::vector<size_t> order(sel.modes.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return sel.modes[a].f_hz < sel.modes[b].f_hz; });
  for (size_t j = 0; j < sel.modes.size(); ++j) {
    EstimatedMode m = sel.modes[order[j]];
    m.residues = fit.residues.col(static_cast<Eigen::Index>(order[j]));
    for (int i : sel.members[order[j]]) est->stabilisation[static_cast<size_t>(i)].mode = static_cast<int>(j);
    est->modes.push_back(std::move(m));
  }
}

// 6. The residual terms and the fit quality of every channel, in the file's own quantity.
void AssessFit(const FrfData& data, const ModalEstimationOptions& options, const ResidueFit& fit, ModalEstimate* est) {
  const FrfMatrix& H = est->matrix;
  for (int c = 0; c < H.num_channels(); ++c) {
    ChannelFit cf;
    cf.name = H.channel_names[static_cast<size_t>(c)];
    cf.upper_residual = fit.upper[c];
    cf.lower_residual = fit.lower[c];
    est->channels.push_back(cf);
  }
  for (int c = 0; c < H.num_channels(); ++c) {
    const Eigen::VectorXcd model = est->Synthesise(c, H.omega);
    Eigen::VectorXcd native_m(H.num_lines()), native_s(H.num_lines());
    for (int k = 0; k < H.num_lines(); ++k) {
      const cd t = ToNative(H.measured_quantity, H.omega[k]);
      native_m[k] = H.H[static_cast<size_t>(c)][k] * t;
      native_s[k] = model[k] * t;
    }
    ChannelFit& cf = est->channels[static_cast<size_t>(c)];
    // Noisy lines are left out of the plain figures (they are in the weighted ones, at their weight).
    Eigen::VectorXd keep = Eigen::VectorXd::Ones(H.num_lines());
    const FrfChannel& ch = data.channels[static_cast<size_t>(c)];
    if (options.use_coherence && ch.coherence.size() == data.num_lines())
      for (int k = 0; k < H.num_lines(); ++k)
        keep[k] = ch.coherence[H.lines[static_cast<size_t>(k)]] >= kNoiseCoherence ? 1.0 : 0.0;
    Quality(native_m, native_s, keep, &cf.correlation, &cf.relative_error);
    Quality(H.H[static_cast<size_t>(c)], model, H.weight[static_cast<size_t>(c)], &cf.weighted_correlation,
            &cf.weighted_relative_error);
  }
}

}  // namespace

ModalEstimate EstimateModes(const FrfData& data, const ModalEstimationOptions& options) {
  ModalEstimate est;
  double band_lo = options.band_lo_hz, band_hi = options.band_hi_hz;
  if (band_lo == 0.0 && band_hi == 0.0 && options.use_coherence)
    std::tie(band_lo, band_hi) = CoherentBand(data, options.auto_band_coherence);
  int band_lines = 0;
  for (int l = 0; l < data.num_lines(); ++l)
    band_lines += (band_lo == 0.0 && band_hi == 0.0) || (data.freq_hz[l] >= band_lo && data.freq_hz[l] <= band_hi);
  if (band_lines < 2 * options.max_order + 2 || data.num_channels() == 0) {
    est.status = EstimationStatus::kNumericalIssue;
    est.message = fmt::format("the band holds {} lines of {} channels: too few for order {}", band_lines,
                              data.num_channels(), options.max_order);
    return est;
  }
  est.matrix = BuildFrfMatrix(data, band_lo, band_hi, options.use_coherence);
  const FrfMatrix& H = est.matrix;
  est.band_lo_hz = H.freq_hz[0];
  est.band_hi_hz = H.freq_hz[H.num_lines() - 1];
  est.num_lines = H.num_lines();
  est.num_references = H.num_references();
  est.channel_names = H.channel_names;
  est.cmif = ComputeCmif(H);
  const double lo = est.band_lo_hz * (1.0 + options.band_edge_margin);
  const double hi = est.band_hi_hz * (1.0 - options.band_edge_margin);

  // 1-3 on the band and on the sub-bands.
  est.sub_bands = SubBands(H, est.band_lo_hz, est.band_hi_hz, options);
  std::vector<Candidate> candidates;
  if (!AnalyseBands(H, lo, hi, options, &est, &candidates)) {
    est.status = EstimationStatus::kNumericalIssue;
    est.message = "the pLSCF normal equations were singular at every order";
    return est;
  }
  Selection sel = SelectCandidates(std::move(candidates), options);

  // 4. Significance of the pLSCF modes (their residues are not yet consistent: the poles are
  // biased), refinement, then significance and consistency of the refined modes; poles that meet
  // are one mode, poles that leave the physical range are dropped.
  Prune(H, options, false, &sel);
  Refine(H, options, &sel);
  const size_t before = sel.modes.size();
  const bool dropped = DropOutsideAndTwins(options, lo, hi, &sel);
  ResidueFit fit = Prune(H, options, true, &sel);
  if (dropped || sel.modes.size() != before) {
    Refine(H, options, &sel);
    DropOutsideAndTwins(options, lo, hi, &sel);
    fit = Prune(H, options, true, &sel);
  }
  AttachModes(sel, fit, &est);
  AssessFit(data, options, fit, &est);
  est.status = est.modes.empty() ? EstimationStatus::kNoModes : EstimationStatus::kSuccess;
  est.message = est.modes.empty() ? "no stable physical pole in the band" : "";
  return est;
}

}  // namespace identify
