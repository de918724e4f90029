// One trial of the independent blind test (trial.hpp): JSON edits of the model, `identify
// simulate` and `identify diagnose` as subprocesses, the effect size from two noise-free tests.
#include "blind/trial.hpp"

#include <fmt/format.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "blind/model_edits.hpp"

namespace identify::blind {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The threads of each of the o.jobs trials run at once.
int Threads(const BlindOptions& o) {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / std::max(1, o.jobs));
}

/// `identify simulate` of `model` into `out`; throws with its message when it fails.
void Simulate(const BlindOptions& o, const fs::path& dir, const std::string& model, const std::string& out,
              std::uint64_t seed, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {o.identify,           "simulate", (dir / model).string(), "-o",
                                   (dir / out).string(), "--seed",   std::to_string(seed)};
  args.insert(args.end(), extra.begin(), extra.end());
  const fs::path err = dir / (out + ".stderr");
  if (RunCommand(args, "/dev/null", err.string()) != 0)
    throw std::runtime_error("identify simulate " + model + " failed: " + ReadText(err));
}

/// The withheld effect drawn for the class: model edits, simulate options, the truth.
json DrawEffect(const std::string& cls, json* model, std::mt19937_64* rng, std::vector<std::string>* sim,
                std::vector<json>* part_models) {
  const auto& structural = StructuralClasses();
  if (cls == "pair") {
    part_models->resize(2);
    const size_t a = std::uniform_int_distribution<size_t>(0, structural.size() - 1)(*rng);
    size_t b = std::uniform_int_distribution<size_t>(0, structural.size() - 2)(*rng);
    if (b >= a) ++b;
    // Each part alone as well (the same draws on the base), for its own size.
    const json base = *model;
    std::mt19937_64 rng_a = *rng;
    json parts = json::array({AddStructuralEffect(structural[a], model, rng)});
    std::mt19937_64 rng_b = *rng;
    parts.push_back(AddStructuralEffect(structural[b], model, rng));
    (*part_models)[0] = base, (*part_models)[1] = base;
    AddStructuralEffect(structural[a], &(*part_models)[0], &rng_a);
    AddStructuralEffect(structural[b], &(*part_models)[1], &rng_b);
    return {{"kind", "pair"}, {"kinds", {structural[a], structural[b]}}, {"parts", parts}};
  }
  for (const auto& s : structural)
    if (s == cls) return AddStructuralEffect(cls, model, rng);
  if (cls == "none") return {{"kind", "none"}};
  if (cls == "amplitude_dependent_joint") return AmplitudeDependentJoint(*model, rng, sim);
  json truth;
  *sim = SimulateOptions(cls, rng, &truth);
  if (sim->empty()) throw std::invalid_argument("unknown class " + cls);
  return truth;
}

/// The size of the effect in `model` (a model file in dir; `tag` names its files): the relative RMS
/// change of the noise-free receptance against the base's (base_noise_free.csv, no sensor noise,
/// blows along their nominal directions), and, unless a disturbance, its identifiable size: the
/// model (o.model, the structure without the effect) fitted by `identify` to a test with a tenth
/// of the noise, its misfit to the noise-free receptance; at most the change itself (the base's
/// true k and b take up no less than that, where the fit's weighted objective may stop short).
std::pair<double, double> SizeOf(const BlindOptions& o, const fs::path& dir, const std::string& model,
                                 const std::string& tag, std::uint64_t seed, const std::vector<std::string>& sim,
                                 const std::string& header, bool disturbance) {
  std::vector<std::string> clean = {"--noise", "0", "--blow-deviation", "0"};
  clean.insert(clean.end(), sim.begin(), sim.end());
  Simulate(o, dir, model, tag + "_noise_free.csv", seed, clean);
  const std::string effect = ReadText(dir / (tag + "_noise_free.csv"));
  const double raw = RelativeRmsChange(ReadText(dir / "base_noise_free.csv"), effect);
  if (disturbance) return {raw, -1.0};  // outside the model: nothing of it to take up
  std::vector<std::string> quiet = {"--noise", "0.1", "--blow-deviation", "0"};
  quiet.insert(quiet.end(), sim.begin(), sim.end());
  Simulate(o, dir, model, tag + "_quiet.csv", seed + 1, quiet);
  std::string data;  // the neutral header, as the diagnosis gets it: it declares no window
  SplitHeader(ReadText(dir / (tag + "_quiet.csv")), &data);
  WriteText(dir / (tag + "_quiet.csv"), header + data);
  const fs::path fit = dir / (tag + "_size_fit");
  const std::vector<std::string> args = {o.identify,
                                         (fs::current_path() / o.model).string(),
                                         (dir / (tag + "_quiet.csv")).string(),
                                         "-o",
                                         fit.string(),
                                         "--no-report",
                                         "--nominal-blows",
                                         "--threads",
                                         std::to_string(Threads(o))};
  const std::string err = (dir / (tag + "_size_fit.stderr")).string();
  if (RunCommand(args, "/dev/null", err) != 0)
    throw std::runtime_error("identify (the size's fit) failed: " + ReadText(err));
  return {raw, std::min(raw, RelativeRmsMisfit(effect, ReadText(fit / "frf_fit.csv")))};
}

/// The trial's sizes: of its effect, and of each part of a pair alone (part<k>.json).
void EffectSize(const BlindOptions& o, const fs::path& dir, std::uint64_t seed, const std::vector<std::string>& sim,
                const std::string& header, TrialResult* t) {
  Simulate(o, dir, "base.json", "base_noise_free.csv", seed, {"--noise", "0", "--blow-deviation", "0"});
  std::tie(t->effect_size, t->identifiable_size) =
      SizeOf(o, dir, "model.json", "effect", seed, sim, header, IsDisturbance(t->cls));
  for (int k = 0; fs::exists(dir / fmt::format("part{}.json", k)); ++k)
    t->part_sizes.push_back(
        SizeOf(o, dir, fmt::format("part{}.json", k), fmt::format("part{}", k), seed, sim, header, false).second);
}

/// `identify diagnose` of the neutral FRF file, timed; its JSON document.
json Diagnose(const BlindOptions& o, const fs::path& dir, TrialResult* t) {
  const int threads = Threads(o);
  std::vector<std::string> args = {o.identify,
                                   "diagnose",
                                   o.model,
                                   (dir / "frf.csv").string(),
                                   "--json",
                                   "-o",
                                   (dir / "diagnosis").string(),
                                   "--no-report",
                                   "--threads",
                                   std::to_string(threads)};
  if (o.diagnose_starts > 0) args.insert(args.end(), {"--starts", std::to_string(o.diagnose_starts)});
  const auto start = std::chrono::steady_clock::now();
  const int status = RunCommand(args, (dir / "diagnosis.stdout.json").string(), (dir / "diagnosis.stderr").string());
  t->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  json j = json::parse(ReadText(dir / "diagnosis.stdout.json"), nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw std::runtime_error(
        fmt::format("identify diagnose exited with {} and no JSON: {}", status, ReadText(dir / "diagnosis.stderr")));
  return j;
}

}  // namespace

std::uint64_t SeedBase(const std::string& set) {
  if (set == "dev") return 20240001;
  if (set == "eval") return 77000001;
  if (set == "eval2") return 91000001;   // eval's trials have been looked at
  if (set == "eval3") return 53000001;   // eval2's have been compared run by run
  if (set == "eval4") return 64000001;   // eval3's misses have been looked at
  if (set == "eval5") return 35000001;   // eval4's misses have been looked at
  if (set == "eval6") return 48000001;   // eval5's misses have been looked at
  if (set == "eval7") return 26000001;   // eval6's misses have been looked at
  if (set == "eval8") return 17000001;   // eval7's misses have been looked at
  if (set == "eval9") return 83000001;   // eval8's misses have been looked at
  if (set == "eval10") return 71000001;  // eval9's misses have been looked at
  if (set == "eval11") return 44000001;
  if (set == "eval12") return 59000001;
  if (set == "eval13") return 38000001;
  if (set == "eval14") return 62000001;
  if (set == "eval15") return 86000001;
  if (set == "eval16") return 23000001;
  if (set == "eval17") return 57000001;
  if (set == "eval18") return 31000001;
  if (set == "eval19") return 68000001;  // the false alarms alone (--classes none) at c5d952a
  if (set == "eval20") return 95000001;  // eval18's trials have been looked at
  if (set == "eval21") return 49000001;  // eval20's trials have been looked at
  if (set == "eval22") return 82000001;  // a fresh evaluation set: eval21's trials have been looked at
  throw std::invalid_argument("--set " + set + ": expected dev, eval, eval2, ..., eval21 or eval22");
}

int RunCommand(const std::vector<std::string>& args, const std::string& stdout_path, const std::string& stderr_path) {
  std::string cmd;
  for (const auto& a : args) cmd += (cmd.empty() ? "" : " ") + Quote(a);
  cmd += " >" + Quote(stdout_path) + " 2>" + Quote(stderr_path) + " </dev/null";
  const int status = std::system(cmd.c_str());
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

std::string SplitHeader(const std::string& csv, std::string* rest) {
  size_t pos = 0;
  while (pos < csv.size() && csv[pos] == '#') {
    const size_t end = csv.find('\n', pos);
    pos = end == std::string::npos ? csv.size() : end + 1;
  }
  if (rest) *rest = csv.substr(pos);
  return csv.substr(0, pos);
}

namespace {

/// The numeric table of a CSV text after its '#' lines: column names, rows.
std::pair<std::vector<std::string>, std::vector<std::vector<double>>> ReadTable(const std::string& csv) {
  std::string data;
  SplitHeader(csv, &data);
  std::istringstream in(data);
  std::string line;
  std::vector<std::string> names;
  std::getline(in, line);
  std::istringstream header(line);
  for (std::string n; std::getline(header, n, ',');) names.push_back(n);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::vector<double> row;
    for (std::string v; std::getline(cells, v, ',');) row.push_back(std::stod(v));
    if (row.size() == names.size()) rows.push_back(std::move(row));
  }
  return {names, rows};
}

int Column(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

}  // namespace

double RelativeRmsChange(const std::string& a_csv, const std::string& b_csv) {
  const auto [names, a] = ReadTable(a_csv);
  const auto [names_b, b] = ReadTable(b_csv);
  auto part = [](const std::string& n) {  // a receptance column: <name>_re or <name>_im
    return n.size() > 3 && (n.compare(n.size() - 3, 3, "_re") == 0 || n.compare(n.size() - 3, 3, "_im") == 0);
  };
  double num = 0, den = 0;
  for (size_t c = 0; c < names.size(); ++c) {
    const int cb = Column(names_b, names[c]);
    if (!part(names[c]) || cb < 0) continue;
    for (size_t l = 0; l < a.size() && l < b.size(); ++l) {
      const double x = a[l][c], y = b[l][static_cast<size_t>(cb)];
      num += (y - x) * (y - x), den += x * x;
    }
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

double RelativeRmsMisfit(const std::string& truth_csv, const std::string& fit_csv) {
  const auto [tn, truth] = ReadTable(truth_csv);
  const auto [fn, fit] = ReadTable(fit_csv);
  std::map<long long, const std::vector<double>*> by_line;  // truth rows by frequency in mHz
  for (const auto& row : truth) by_line[std::llround(1e3 * row[0])] = &row;
  double num = 0, den = 0;
  for (size_t c = 0; c < tn.size(); ++c) {
    if (tn[c].size() <= 3 || tn[c].compare(tn[c].size() - 3, 3, "_re") != 0) continue;
    const std::string name = tn[c].substr(0, tn[c].size() - 3);
    const int fr = Column(fn, name + "_fit_re"), fi = Column(fn, name + "_fit_im"), ti = Column(tn, name + "_im");
    if (fr < 0 || fi < 0 || ti < 0) continue;
    for (const auto& row : fit) {
      const auto it = by_line.find(std::llround(1e3 * row[0]));
      if (it == by_line.end()) continue;
      const double re = (*it->second)[c], im = (*it->second)[static_cast<size_t>(ti)];
      const double dr = row[static_cast<size_t>(fr)] - re, di = row[static_cast<size_t>(fi)] - im;
      num += dr * dr + di * di, den += re * re + im * im;
    }
  }
  if (!(den > 0)) throw std::runtime_error("the size's fit and the noise-free test share no line or channel");
  return std::sqrt(num / den);
}

namespace {

/// An amplitude-dependent joint's truth from its noise-free test (no sensor noise, every blow along
/// its direction: only the joint spoils the coherence): `lines` where a driving point's incoherent
/// share 1 - gamma^2 is at least a quarter of its largest, `size_r` the largest.
void AmplitudeTruth(const std::string& noise_free_csv, json* truth) {
  const auto [names, rows] = ReadTable(noise_free_csv);
  const int xx = Column(names, "coh_xx"), yy = Column(names, "coh_yy");
  if (xx < 0 || yy < 0) throw std::runtime_error("the noise-free test has no driving-point coherence");
  std::vector<double> share(rows.size());
  double largest = 0;
  for (size_t l = 0; l < rows.size(); ++l) {
    share[l] = 1 - std::min(rows[l][static_cast<size_t>(xx)], rows[l][static_cast<size_t>(yy)]);
    largest = std::max(largest, share[l]);
  }
  json lines = json::array();
  for (size_t l = 0; l < rows.size(); ++l)
    if (largest > 0 && share[l] >= 0.25 * largest) lines.push_back({{"f_hz", rows[l][0]}, {"share", share[l]}});
  (*truth)["lines"] = lines;
  (*truth)["size_r"] = largest;
}

}  // namespace

TrialResult RunTrial(const BlindOptions& o, int index, const std::string& dir_name, const std::string& header) {
  TrialResult t;
  t.index = index;
  t.cls = o.classes[static_cast<size_t>(index) % o.classes.size()];
  std::seed_seq seq{SeedBase(o.set), static_cast<std::uint64_t>(index)};
  std::mt19937_64 rng(seq);
  const fs::path dir(dir_name);
  try {
    fs::create_directories(dir);
    json model = json::parse(ReadText(o.model));
    PerturbBase(&model, &rng);
    WriteText(dir / "base.json", model.dump(2) + "\n");
    std::vector<std::string> sim;
    std::vector<json> parts;
    t.truth = DrawEffect(t.cls, &model, &rng, &sim, &parts);
    for (size_t k = 0; k < parts.size(); ++k) WriteText(dir / fmt::format("part{}.json", k), parts[k].dump(2) + "\n");
    t.sim_seed = rng() % 1000000000 + 1;
    WriteText(dir / "model.json", model.dump(2) + "\n");
    Simulate(o, dir, "model.json", "simulated.csv", t.sim_seed, sim);
    if (t.cls != "none") EffectSize(o, dir, t.sim_seed, sim, header, &t);
    if (t.cls == "amplitude_dependent_joint") AmplitudeTruth(ReadText(dir / "effect_noise_free.csv"), &t.truth);
    std::string data;
    SplitHeader(ReadText(dir / "simulated.csv"), &data);
    WriteText(dir / "frf.csv", header + data);  // the neutral header: it names neither window nor effect
    ScoreTrial(Diagnose(o, dir, &t), &t);
  } catch (const std::exception& e) {
    t.error = e.what();
    t.verdict = t.answered = "error";
    t.correct = false;
  }
  return t;
}

}  // namespace identify::blind
