#include "identify/report/html_report.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "identify/common/atomic_file.hpp"
#include "identify/model/kinematics.hpp"
#include "report/report_demo.hpp"
#include "support/run_cli.hpp"

namespace identify {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string Findings(const json& doc) {
  Diagnostics d;
  ValidateReportDocument(doc, &d);
  return d.ToString();
}

json MinimalFrfDocument() {
  json doc = NewReportDocument("t");
  Eigen::VectorXd f(3);
  f << 1, 2, 3;
  FrfOverlayChannel ch{"Hxx",
                       "",
                       {{"measured", CurveRole::kMeasured, Eigen::VectorXcd::Constant(3, {1e-7, -2e-7}), {}}},
                       Eigen::VectorXd::Constant(3, 0.9)};
  doc["sections"].push_back(FrfOverlaySection("frf", "FRF", f, {ch}));
  return doc;
}

TEST(ReportDocument, BuiltDocumentsAreValid) {
  EXPECT_EQ(Findings(MinimalFrfDocument()), "");
  EXPECT_EQ(Findings(testing::GalleryDocument()), "");
  EXPECT_EQ(Findings(testing::DroopReinDemoDocument()), "");
}

TEST(ReportDocument, FindingsNameTheJsonPath) {
  json doc = MinimalFrfDocument();
  doc["sections"][0]["channels"][0]["curves"][0]["re"].push_back(1.0);
  EXPECT_EQ(Findings(doc),
            "report document: error: field 'sections[0].channels[0].curves[0].re': has 4 entries, expected 3\n");

  doc = MinimalFrfDocument();
  doc["sections"].push_back({{"type", "pie"}, {"title", "x"}});
  EXPECT_NE(Findings(doc).find("field 'sections[1].type': unknown section type \"pie\""), std::string::npos);

  doc = MinimalFrfDocument();
  doc["sections"].push_back(doc["sections"][0]);
  EXPECT_EQ(Findings(doc), "report document: error: field 'sections[1].id': \"frf\" is the id of an earlier section\n");

  doc = MinimalFrfDocument();
  doc["sections"].push_back(HeatmapSection("h", "H", {"a", "b"}, {"c"}, Eigen::MatrixXd::Ones(2, 1)));
  doc["sections"][1]["values"][1] = {1.0, 2.0};
  EXPECT_EQ(Findings(doc),
            "report document: error: field 'sections[1].values[1]': expected 1 numbers (one per column)\n");

  doc = MinimalFrfDocument();
  doc.erase("format");
  EXPECT_EQ(Findings(doc), "report document: error: field 'format': missing\n");
}

TEST(ReportDocument, BuildersRoundAndReplaceNonFinite) {
  Eigen::VectorXd f(2);
  f << 1.0 / 3.0, NAN;
  FrfOverlayChannel ch{"Hxx", "", {{"m", CurveRole::kMeasured, Eigen::VectorXcd::Constant(2, {M_PI, 1e-300}), {}}}, {}};
  const json s = FrfOverlaySection("", "FRF", f, {ch});
  EXPECT_EQ(s["freq_hz"][0].get<double>(), 0.333333);
  EXPECT_TRUE(s["freq_hz"][1].is_null());
  EXPECT_EQ(s["channels"][0]["curves"][0]["re"][0].get<double>(), 3.14159);
  EXPECT_FALSE(s.contains("id"));
  EXPECT_FALSE(s["channels"][0].contains("coherence"));
}

// The builders write the enumerators as the schema's strings.
TEST(ReportDocument, KindsAreWrittenAsTheSchemasStrings) {
  const json summary = SummarySection("s", "S",
                                      {{"a", 1.0, "", ReportStatus::kOk, ""},
                                       {"b", 2.0, "", ReportStatus::kNone, ""},
                                       {"c", "x", "", ReportStatus::kError, ""}});
  EXPECT_EQ(summary["items"][0]["status"], "ok");
  EXPECT_FALSE(summary["items"][1].contains("status"));
  EXPECT_EQ(summary["items"][2]["status"], "error");
  EXPECT_STREQ(ToString(ReportStatus::kWarning), "warning");

  Eigen::VectorXd f(1);
  f << 1.0;
  const Eigen::VectorXcd h = Eigen::VectorXcd::Constant(1, {1e-7, 0.0});
  const FrfOverlayChannel ch{
      "Hxx",
      "",
      {{"m", CurveRole::kMeasured, h, {}}, {"x", CurveRole::kOther, h, {}}, {"a", CurveRole::kAfter, h, {}}},
      {}};
  const json frf = FrfOverlaySection("f", "F", f, {ch});
  EXPECT_EQ(frf["channels"][0]["curves"][0]["role"], "measured");
  EXPECT_EQ(frf["channels"][0]["curves"][1]["role"], "");
  EXPECT_EQ(frf["channels"][0]["curves"][2]["role"], "after");
  for (CurveRole role : {CurveRole::kInitial, CurveRole::kFitted, CurveRole::kBefore}) {
    EXPECT_NE(std::string(ToString(role)), "");
  }

  const json stab = StabilisationSection("st", "St",
                                         {{2, 10.0, 0.01, PoleStability::kNew},
                                          {4, 10.0, 0.01, PoleStability::kFrequency},
                                          {6, 10.0, 0.01, PoleStability::kDamping},
                                          {8, 10.0, 0.01, PoleStability::kStable}},
                                         {}, Eigen::VectorXd(), {});
  EXPECT_EQ(stab["poles"]["class"], json({"new", "frequency", "damping", "stable"}));

  const Eigen::MatrixXd m = Eigen::MatrixXd::Constant(1, 1, 0.5);
  EXPECT_EQ(HeatmapSection("h", "H", {"a"}, {"b"}, m, HeatmapScale::kSequential)["scale"], "sequential");
  const json diverging = HeatmapSection("h", "H", {"a"}, {"b"}, m);
  EXPECT_EQ(diverging["scale"], "diverging");
  EXPECT_EQ(diverging["zmin"], -1.0);  // values within [-1, 1]: the full scale
  EXPECT_FALSE(HeatmapSection("h", "H", {"a"}, {"b"}, m, HeatmapScale::kSequential).contains("zmin"));
  json doc = NewReportDocument("t");
  for (const json& s : {summary, frf, stab, diverging}) doc["sections"].push_back(s);
  EXPECT_EQ(Findings(doc), "");
}

TEST(ReportDocument, CorrelationHeatmapUsesTheFullScale) {
  const json s = HeatmapSection("c", "C", {"a", "b"}, {"a", "b"}, Eigen::Matrix2d::Identity());
  EXPECT_EQ(s["zmin"], -1.0);
  EXPECT_EQ(s["zmax"], 1.0);
}

// Mode shapes of DROOP & REIN: the drawing follows the chain, and each drawn point moves as
// LinearDisplacementMap * U_j; checked against the tip map route (psi_j = G U_j at P).
TEST(ModeShapeSection, DroopReinChainAndShapes) {
  const ChainModel model = LoadChainModelOrThrow(std::string(IDENTIFY_SOURCE_DIR) + "/models/droop_rein.json");
  const auto params = ListParameters(model);
  const Mbk mbk = AssembleMbk(model, params, StartValues(params));
  const ModalSolution solution = ComputePoles(mbk);
  ASSERT_TRUE(solution.ok());
  const json s = ModeShapeSection(model, solution);
  EXPECT_EQ(Findings({{"format", kReportFormat}, {"title", "t"}, {"sections", {s}}}), "");

  // Points: O, H, K, J, P (the pivots coincide with them and move alike), 4 COGs.
  const json& points = s["geometry"]["points"];
  ASSERT_EQ(points.size(), 9u);
  EXPECT_EQ(points[0]["name"], "O (theta)");
  EXPECT_TRUE(points[0]["grounded"].get<bool>());
  EXPECT_EQ(points[1]["name"], "H (beta)");
  EXPECT_EQ(points[3]["name"], "J (zeta, gamma)");
  EXPECT_EQ(points[4]["name"], "P");
  EXPECT_TRUE(points[4]["measurement"].get<bool>());
  EXPECT_EQ(points[5]["kind"], "cog");
  // Lines: each body's COG to its joints and points (gantry: O, H; sliding block: H, K; ...).
  EXPECT_EQ(s["geometry"]["lines"].size(), 8u);
  EXPECT_EQ(s["geometry"]["up"], json({0.0, 0.0, 1.0}));
  EXPECT_GT(s["scale"].get<double>(), 0.0);

  const json& modes = s["modes"];
  ASSERT_EQ(modes.size(), 5u);  // five joints, five oscillatory modes
  const auto table = ModalTable(solution);
  for (size_t m = 0; m < modes.size(); ++m) {
    SCOPED_TRACE(m);
    EXPECT_NEAR(modes[m]["f_hz"].get<double>(), table[m].f_hz, 1e-5 * table[m].f_hz);
    double largest = 0;
    std::vector<Eigen::Vector3cd> u;
    for (size_t p = 0; p < points.size(); ++p) {
      Eigen::Vector3cd v;
      for (int a = 0; a < 3; ++a) v[a] = {modes[m]["re"][p][a].get<double>(), modes[m]["im"][p][a].get<double>()};
      u.push_back(v);
      largest = std::max(largest, v.norm());
    }
    EXPECT_NEAR(largest, 1.0, 1e-5);       // normalised (6 significant digits)
    EXPECT_NEAR(u[0].norm(), 0.0, 1e-12);  // O does not move: the ground pivot
    // P's displacement is proportional to psi_j = G U_j (TipMap), within the rounding.
    const Eigen::Vector3cd psi = solution.psi.col(table[m].pole);
    Eigen::Index a;
    psi.cwiseAbs().maxCoeff(&a);
    const std::complex<double> c = psi[a] / u[4][a];
    EXPECT_LT((psi - c * u[4]).norm(), 1e-5 * psi.norm());
  }
}

TEST(HtmlReport, UnavailableWithoutLibrariesSaysHowToInstall) {
  if (HtmlReportAvailable()) {
    EXPECT_EQ(HtmlReportUnavailableMessage(), "");
    EXPECT_EQ(HtmlReportLibraryVersions()["plotly"], "4.1.1");
    GTEST_SKIP() << "the libraries are embedded in this build";
  }
  try {
    RenderHtmlReport(MinimalFrfDocument());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.diagnostics().items().at(0).field, "--report");
    EXPECT_NE(e.diagnostics().ToString().find("cd src/report/web && npm ci"), std::string::npos);
  }
}

TEST(HtmlReport, PageInlinesLibrariesAndData) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  json doc = MinimalFrfDocument();
  doc["title"] = "A <b>title</b>";
  doc["command"] = "identify m.json d.csv";
  doc["sections"].push_back(TextSection("t", "T", {"</script><script>alert(1)</script>"}));
  const std::string html = RenderHtmlReport(doc);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("<title>A &lt;b&gt;title&lt;/b&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("$ identify m.json d.csv"), std::string::npos);
  EXPECT_NE(html.find("plotly.js (cartesian - minified) v4.1.1"), std::string::npos);
  EXPECT_NE(html.find("three.js r0.187.0"), std::string::npos);
  EXPECT_NE(html.find("window.__reportStatus"), std::string::npos);  // the glue
  for (const char* marker :
       {"TITLE", "VERSION", "HEADER", "REPORT_CSS", "REPORT_JS", "PLOTLY_JS", "THREE_JS", "DOCUMENT_JSON"}) {
    EXPECT_EQ(html.find(std::string("@@") + marker + "@@"), std::string::npos) << marker;
  }
  // The data: in its element, '<' escaped so that no "</script>" can end it early.
  const std::string open = "<script type=\"application/json\" id=\"report-document\">";
  const size_t begin = html.find(open) + open.size();
  const size_t end = html.find("</script>", begin);
  const json back = json::parse(html.substr(begin, end - begin));
  EXPECT_EQ(back, doc);
  EXPECT_EQ(html.substr(begin, end - begin).find('<'), std::string::npos);
  // No external resource: nothing is loaded from elsewhere.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_LT(html.size(), 2.5e6);  // the libraries (about 2.06 MB) and a small document
}

TEST(HtmlReport, InvalidDocumentIsRefusedWithItsPath) {
  json doc = MinimalFrfDocument();
  doc["sections"][0]["freq_hz"] = "1 2 3";
  try {
    RenderHtmlReport(doc);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("field 'sections[0].freq_hz': expected an array, got string"),
              std::string::npos);
  }
}

TEST(HtmlReport, WriteIsAtomic) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  const fs::path dir = fs::temp_directory_path() / ("identify_report_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path path = dir / "sub" / "report.html";
  WriteHtmlReport(path.string(), MinimalFrfDocument());
  const std::string first = ReadFileToString(path);
  EXPECT_EQ(first, RenderHtmlReport(MinimalFrfDocument()));
  // A document that cannot be rendered leaves the old page untouched, and no temporary file.
  json bad = MinimalFrfDocument();
  bad["sections"][0]["type"] = "nope";
  EXPECT_THROW(WriteHtmlReport(path.string(), bad), std::invalid_argument);
  EXPECT_EQ(ReadFileToString(path), first);
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1);
  // A path that cannot be written is an IoError naming it.
  EXPECT_THROW(WriteHtmlReport((path / "x.html").string(), MinimalFrfDocument()), IoError);
  fs::remove_all(dir);
}

TEST(HtmlReport, DemoPageWeighsLessThanFiveMegabytes) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  const std::string html = RenderHtmlReport(testing::DroopReinDemoDocument());
  EXPECT_LT(html.size(), 5u * 1000 * 1000);
}

}  // namespace
}  // namespace identify
