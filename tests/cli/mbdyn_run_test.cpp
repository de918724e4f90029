// The exported MBDyn files run in MBDyn itself: the reference model and the model fitted to the
// shipped data (`identify export ... --format mbdyn --mbdyn-eigenanalysis`, then
// `mbdyn -f FILE -o OUT`) run to their final time, and the modes of MBDyn's eigenanalysis at
// t = 0 equal identify's poles. Skipped, with the way to install it, where MBDyn is absent:
// `sh ../shared/tools/mbdyn/build.sh` (MBDyn 1.7.3, about 15 minutes on 2 cores) puts it in
// /opt/mbdyn; IDENTIFY_MBDYN or the PATH may name another.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "identify/modal/poles.hpp"
#include "identify/model/model_io.hpp"
#include "support/cli_files.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

namespace identify {
namespace {

using cd = std::complex<double>;

std::string FindMbdyn() {
  if (const char* env = std::getenv("IDENTIFY_MBDYN"); env && std::filesystem::exists(env)) return env;
  if (std::filesystem::exists("/opt/mbdyn/bin/mbdyn")) return "/opt/mbdyn/bin/mbdyn";
  if (std::system("command -v mbdyn >/dev/null 2>&1") == 0) return "mbdyn";
  return "";
}

// The finite eigenvalues of MBDyn's eigenanalysis (OUT_0.m): alpha = [alphar alphai beta] rows
// of the pencil A - z B assembled with dCoef = h / 2, mapped back as lambda = (z - 1) / (z + 1)
// / dCoef (MBDyn's do_eig); the constraints' infinite ones (beta = 0) are left out.
std::vector<cd> MbdynEigenvalues(const std::string& m_file) {
  std::ifstream in(m_file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto at = text.find("dCoef = ");
  EXPECT_NE(at, std::string::npos) << m_file;
  if (at == std::string::npos) return {};
  const double dcoef = std::stod(text.substr(at + 8));
  const auto start = text.find("alpha = [");
  EXPECT_NE(start, std::string::npos) << m_file;
  const auto stop = text.find("];", start);
  std::istringstream rows(text.substr(start + 9, stop - start - 9));
  std::vector<cd> out;
  for (std::string row; std::getline(rows, row, ';');) {
    std::istringstream r(row);
    double ar = 0, ai = 0, b = 0;
    if (!(r >> ar >> ai >> b) || std::abs(b) < 1e-300) continue;
    const cd z(ar / b, ai / b);
    out.push_back((z - 1.0) / (z + 1.0) / dcoef);
  }
  return out;
}

struct MbdynRun {
  int status = -1;
  std::string log;
  std::vector<cd> eigenvalues;
};

MbdynRun RunMbdyn(const std::string& mbdyn, const testing::TempDir& dir, const std::string& model_path,
                  const std::string& name) {
  const std::string mbd = dir / (name + ".mbd");
  const auto exported =
      testing::RunIdentify({"export", model_path, "--format", "mbdyn", "--mbdyn-eigenanalysis", "-o", mbd});
  EXPECT_EQ(exported.status, 0) << exported.err;
  MbdynRun run;
  const std::string out = dir / name, log = dir / (name + ".log");
  run.status = std::system(("'" + mbdyn + "' -f '" + mbd + "' -o '" + out + "' >'" + log + "' 2>&1").c_str());
  run.log = testing::ReadText(log);
  if (std::filesystem::exists(out + "_0.m")) run.eigenvalues = MbdynEigenvalues(out + "_0.m");
  return run;
}

// Each oscillating pole of identify's model has an MBDyn eigenvalue within `tolerance` in
// natural frequency and damping ratio.
void ExpectSamePoles(const ChainModel& model, const std::vector<cd>& mbdyn, double tolerance) {
  const ModalSolution sol = ComputePoles(testing::StartMbk(model));
  ASSERT_TRUE(sol.ok());
  int compared = 0;
  for (int j : sol.modes) {
    const cd s = sol.s[j];
    if (!(s.imag() > 0)) continue;
    ASSERT_FALSE(mbdyn.empty());
    const cd* nearest = &mbdyn[0];
    for (const cd& l : mbdyn)
      if (std::abs(l - s) < std::abs(*nearest - s)) nearest = &l;
    const double f = NaturalFrequencyHz(s), zeta = DampingRatio(s);
    EXPECT_NEAR(NaturalFrequencyHz(*nearest) / f, 1.0, tolerance) << model.name << ": mode at " << f << " Hz";
    EXPECT_NEAR(DampingRatio(*nearest) / zeta, 1.0, tolerance) << model.name << ": mode at " << f << " Hz";
    std::printf("  %-28s identify %12.7f Hz  zeta %.8f   MBDyn %12.7f Hz  zeta %.8f\n", model.name.c_str(), f, zeta,
                NaturalFrequencyHz(*nearest), DampingRatio(*nearest));
    ++compared;
  }
  EXPECT_EQ(compared, model.num_dofs());
}

TEST(MbdynRun, ReferenceAndFittedModelsRunToTheirEndWithIdentifysPoles) {
  const std::string mbdyn = FindMbdyn();
  if (mbdyn.empty())
    GTEST_SKIP() << "MBDyn is not installed: sh ../shared/tools/mbdyn/build.sh (MBDyn 1.7.3, about 15 minutes on "
                    "2 cores, into /opt/mbdyn), or put mbdyn on the PATH, or set IDENTIFY_MBDYN";
  testing::TempDir dir;
  const auto fit =
      testing::RunIdentify({testing::SourcePath("models/droop_rein.json"),
                            testing::SourcePath("measurements/droop_rein/frf.csv"), "-o", dir / "fit", "--no-report"});
  ASSERT_EQ(fit.status, 0) << fit.err;
  const std::vector<std::pair<std::string, std::string>> models = {
      {"reference", testing::SourcePath("models/droop_rein.json")}, {"fitted", dir / "fit/fitted_model.json"}};
  for (const auto& [name, path] : models) {
    const MbdynRun run = RunMbdyn(mbdyn, dir, path, name);
    EXPECT_EQ(run.status, 0) << name << ": MBDyn stopped:\n" << run.log;
    EXPECT_EQ(run.log.find("Max iterations"), std::string::npos) << run.log;
    EXPECT_NE(run.log.find("End of simulation"), std::string::npos) << name << " did not reach its final time:\n"
                                                                    << run.log;
    ExpectSamePoles(LoadChainModelOrThrow(path), run.eigenvalues, 1e-6);
  }
}

}  // namespace
}  // namespace identify
