// The report in a real browser: headless Chromium opens the page from a file (offline, fresh
// profile), the page records what it drew (report.js: #report-status), and the test compares
// that with the document: per plot the number of traces and points, no script error. It also
// takes a screenshot. Skipped, saying why, where no Chromium is installed or the libraries are
// not embedded.
//
// The pages and screenshots are kept for a person to look at, in <build>/report_demo/
// (droop_rein_report.html/.png, gallery_report.html/.png, compare_report.html/.png,
// modal_report.html/.png).
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "identify/common/atomic_file.hpp"
#include "report/compare_demo.hpp"
#include "report/report_demo.hpp"
#include "support/run_cli.hpp"

namespace identify {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// Chromium from $IDENTIFY_CHROMIUM or the usual places, or "" if none.
std::string FindChromium() {
  if (const char* env = std::getenv("IDENTIFY_CHROMIUM"); env && *env) return env;
  for (const char* p :
       {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome", "/usr/bin/google-chrome-stable"}) {
    if (::access(p, X_OK) == 0) return p;
  }
  return "";
}

/// Where the demo pages stay: <build>/report_demo (the test binary is in <build>/bin).
fs::path DemoDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir =
      ec ? fs::temp_directory_path() / "identify_report_demo" : exe.parent_path().parent_path() / "report_demo";
  fs::create_directories(dir);
  return dir;
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Runs headless Chromium on `page` with `action` (--dump-dom, --screenshot=...), a new empty
/// profile, no network services, at most `timeout_s` seconds. Returns stdout.
std::string RunChromium(const std::string& chromium, const fs::path& page, const std::string& action, int timeout_s,
                        int* exit_status) {
  char profile_template[] = "/tmp/identify_chromium_XXXXXX";
  const char* profile = ::mkdtemp(profile_template);
  EXPECT_NE(profile, nullptr);
  const fs::path log = page.parent_path() / (page.stem().string() + ".chromium.log");
  // virtual-time-budget: the page's timers and frames run until it is idle (or 8 s of page time).
  const std::string command =
      "timeout -k 5 " + std::to_string(timeout_s) + " " + Quote(chromium) +
      " --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking"
      " --disable-component-update --disable-sync --disable-quic --disable-extensions --mute-audio"
      " --hide-scrollbars --user-data-dir=" +
      Quote(profile) + " --virtual-time-budget=8000 " + action + " " + Quote("file://" + fs::absolute(page).string()) +
      " 2>" + Quote(log.string());
  std::string out;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buffer[65536];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
    const int status = ::pclose(pipe);
    *exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  } else {
    *exit_status = -1;
  }
  fs::remove_all(profile);
  return out;
}

/// The status the page wrote into #report-status, from the dumped DOM.
json PageStatus(const std::string& dom) {
  const std::string open = "<script type=\"application/json\" id=\"report-status\">";
  const size_t begin = dom.find(open);
  if (begin == std::string::npos) return nullptr;
  const size_t end = dom.find("</script>", begin);
  return json::parse(dom.substr(begin + open.size(), end - begin - open.size()), nullptr, false);
}

struct Expected {
  std::string kind;
  long traces = 0, points = 0;
};

long Len(const json& a) { return a.is_array() ? static_cast<long>(a.size()) : 0; }

/// What report.js must draw for each plot of the document (the rules of report/html_report.hpp).
std::map<std::string, Expected> ExpectedPlots(const json& doc) {
  std::map<std::string, Expected> out;
  for (const json& s : doc["sections"]) {
    const std::string id = s["id"], type = s["type"];
    if (type == "frf_overlay") {
      for (size_t c = 0; c < s["channels"].size(); ++c) {
        const json& ch = s["channels"][c];
        Expected e{"plotly"};
        for (const json& curve : ch["curves"]) {
          e.traces += 2;
          e.points += 2 * Len(curve.contains("re") ? curve["re"] : curve["mag"]);
        }
        if (Len(ch.value("coherence", json())) > 0) {
          e.traces += 1;
          e.points += Len(ch["coherence"]);
        }
        out[id + "-" + std::to_string(c)] = e;
      }
    } else if (type == "stabilisation") {
      Expected e{"plotly"};
      std::map<std::string, long> classes;
      for (const json& k : s["poles"]["class"]) classes[k.get<std::string>()]++;
      for (const auto& [k, n] : classes) {
        e.traces += 1;
        e.points += n;
      }
      if (Len(s.value("selected", json())) > 0) {
        e.traces += 1;
        e.points += Len(s["selected"]);
      }
      if (s.contains("cmif")) {
        for (const json& c : s["cmif"]["curves"]) {
          e.traces += 1;
          e.points += Len(c["values"]);
        }
      }
      out[id + "-plot"] = e;
    } else if (type == "parameters") {
      Expected e{"plotly"};
      std::vector<std::string> units;
      for (const json& p : s["parameters"]) {
        if (std::find(units.begin(), units.end(), p.value("unit", "")) == units.end())
          units.push_back(p.value("unit", ""));
      }
      for (const auto& unit : units) {
        long bounds = 0, start = 0, estimate = 0, unidentifiable = 0, fixed = 0;
        for (const json& p : s["parameters"]) {
          if (p.value("unit", "") != unit) continue;
          bounds += p.contains("lower") && p.contains("upper");
          start += p.contains("start");
          const bool is_fixed = p.value("fixed", false), identifiable = p.value("identifiable", true);
          fixed += is_fixed;
          estimate += !is_fixed && identifiable;
          unidentifiable += !is_fixed && !identifiable;
        }
        for (long n : {bounds, start, estimate, unidentifiable, fixed}) {
          e.traces += n > 0;
          e.points += n;
        }
      }
      out[id + "-plot"] = e;
    } else if (type == "heatmap") {
      out[id + "-plot"] = {"plotly", 1, Len(s["rows"]) * Len(s["columns"])};
    } else if (type == "bars") {
      out[id + "-plot"] = {"plotly", Len(s["series"]), Len(s["series"]) * Len(s["labels"])};
    } else if (type == "modal_comparison") {
      Expected e{"plotly"};
      for (const char* side : {"measured", "model"}) {
        long n = 0;
        for (const json& m : s["modes"]) n += m.contains(side);
        e.traces += n > 0;
        e.points += n;
      }
      out[id + "-plot"] = e;
    } else if (type == "mode_shapes") {
      out[id + "-view"] = {"three", Len(s["modes"]), Len(s["geometry"]["points"])};
    } else if (type == "lobes") {
      // Per curve: the band's two edges, the depth, the chatter frequency; the pockets' markers.
      Expected e{"plotly"};
      const long n = Len(s["rpm"]);
      for (const json& c : s["curves"]) {
        const long parts = 1 + 2 * (c.contains("lo_mm") && c.contains("hi_mm")) + c.contains("chatter_hz");
        e.traces += parts;
        e.points += parts * n;
      }
      if (Len(s.value("pockets", json())) > 0) {
        e.traces += 1;
        e.points += Len(s["pockets"]);
      }
      out[id + "-plot"] = e;
    }
  }
  return out;
}

class BrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = FindChromium();
    if (chromium_.empty()) {
      GTEST_SKIP() << "no Chromium found (install Debian's: apt-get install -y chromium, or set IDENTIFY_CHROMIUM)";
    }
    IDENTIFY_SKIP_WITHOUT_HTML_REPORT();
  }

  /// Renders `doc` to <demo>/<name>.html, checks it in the browser, screenshots it.
  void CheckInBrowser(const std::string& name, const json& doc, int screenshot_height) {
    const fs::path page = DemoDir() / (name + ".html");
    WriteHtmlReport(page.string(), doc);
    CheckPageInBrowser(page, doc, screenshot_height);
  }

  /// Checks the page `page` (written from `doc`) in the browser and screenshots it.
  void CheckPageInBrowser(const fs::path& page, const json& doc, int screenshot_height) {
    const fs::path dir = page.parent_path();
    const std::string name = page.stem().string();
    const fs::path png = dir / (name + ".png");
    const auto bytes = fs::file_size(page);
    std::printf("report page: %s (%.2f MB)\n", page.c_str(), static_cast<double>(bytes) / 1e6);
    EXPECT_LT(bytes, 5u * 1000 * 1000);

    int exit_status = 0;
    const std::string dom = RunChromium(chromium_, page, "--dump-dom", 90, &exit_status);
    ASSERT_EQ(exit_status, 0) << "chromium failed or timed out; see " << (dir / (name + ".chromium.log"));
    const json status = PageStatus(dom);
    ASSERT_TRUE(status.is_object()) << "no #report-status in the page";
    EXPECT_EQ(status["state"], "done") << status.dump();
    EXPECT_EQ(status["errors"], json::array()) << "script errors in the page";
    EXPECT_NE(dom.find("data-report-state=\"done\""), std::string::npos);

    const auto expected = ExpectedPlots(doc);
    std::map<std::string, json> drawn;
    for (const json& p : status["plots"]) drawn[p["id"].get<std::string>()] = p;
    EXPECT_EQ(drawn.size(), expected.size());
    for (const auto& [id, e] : expected) {
      SCOPED_TRACE(id);
      ASSERT_TRUE(drawn.count(id)) << "plot not drawn";
      EXPECT_EQ(drawn[id]["kind"], e.kind);
      EXPECT_EQ(drawn[id]["traces"].get<long>(), e.traces);
      EXPECT_EQ(drawn[id]["points"].get<long>(), e.points);
      if (e.kind == "three") {
        EXPECT_EQ(status["webgl"], true) << "no WebGL in headless Chromium";
        EXPECT_GE(drawn[id]["frames"].get<long>(), 1);
      }
    }

    fs::remove(png);
    RunChromium(chromium_, page,
                "--window-size=1360," + std::to_string(screenshot_height) + " --screenshot=" + Quote(png.string()), 90,
                &exit_status);
    ASSERT_EQ(exit_status, 0) << "chromium failed or timed out taking the screenshot";
    ASSERT_TRUE(fs::exists(png));
    const std::string head = ReadFileToString(png).substr(0, 8);
    EXPECT_EQ(head, "\x89PNG\r\n\x1a\n");
    EXPECT_GT(fs::file_size(png), 50'000u);  // a page with plots, not a blank one
    std::printf("screenshot: %s\n", png.c_str());
  }

  std::string chromium_;
};

TEST_F(BrowserTest, DroopReinDemoReport) {
  CheckInBrowser("droop_rein_report", testing::DroopReinDemoDocument(), 4200);
}

// The report of `identify compare` on a real comparison (compare_demo.hpp): the ranking bars and
// the per-chain overlays hold a run's numbers (compare_report_test.cpp checks the document), and
// here every plot of them is drawn with all its traces and points.
TEST_F(BrowserTest, CompareReport) {
  const testing::CompareDemo demo;
  const FitData& data = demo.data;
  const json doc = CompareReportDocument(demo.run);
  // What the page must draw: the bars and one overlay plot per channel of each chain.
  const auto expected = ExpectedPlots(doc);
  EXPECT_EQ(expected.count("misfit-bars-plot"), 1u);
  EXPECT_EQ(expected.count("frf-2-" + std::to_string(data.num_channels() - 1)), 1u);
  CheckInBrowser("compare_report", doc, 4200);
}

/// The report document a page carries (#report-document), or null.
json PageDocument(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"report-document\">";
  const size_t begin = html.find(open);
  if (begin == std::string::npos) return nullptr;
  const size_t end = html.find("</script>", begin);
  return json::parse(html.substr(begin + open.size(), end - begin - open.size()), nullptr, false);
}

// `identify modal FRF --report PAGE` on the shipped measurement: the stabilisation diagram with
// the selected poles and the CMIF, the FRFs measured against the LSFD model with coherence, the
// modal table; every plot holds the run's data.
TEST_F(BrowserTest, ModalCommandReport) {
  const fs::path page = DemoDir() / "modal_report.html";
  fs::remove(page);
  const std::string command = Quote(IDENTIFY_BINARY) + " modal " +
                              Quote(std::string(IDENTIFY_SOURCE_DIR) + "/measurements/droop_rein/frf.csv") +
                              " --report " + Quote(page.string()) + " > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  ASSERT_TRUE(fs::exists(page));
  const json doc = PageDocument(ReadFileToString(page));
  ASSERT_TRUE(doc.is_object()) << "no #report-document in " << page;
  std::map<std::string, json> sections;
  for (const json& s : doc["sections"]) sections[s["id"].get<std::string>()] = s;
  ASSERT_TRUE(sections.count("stabilisation"));
  const json& stab = sections["stabilisation"];
  EXPECT_GT(stab["poles"]["order"].size(), 100u);
  EXPECT_GE(stab["selected"].size(), 3u);
  ASSERT_TRUE(stab.contains("cmif"));
  EXPECT_GE(stab["cmif"]["curves"].size(), 1u);
  ASSERT_TRUE(sections.count("frf"));
  EXPECT_EQ(sections["frf"]["channels"].size(), 6u);
  for (const json& ch : sections["frf"]["channels"]) {
    EXPECT_EQ(ch["curves"].size(), 2u);
    EXPECT_EQ(ch["coherence"].size(), sections["frf"]["freq_hz"].size());
  }
  ASSERT_TRUE(sections.count("modes"));
  EXPECT_EQ(sections["modes"]["modes"].size(), stab["selected"].size());
  CheckPageInBrowser(page, doc, 5200);
}

// `identify stability MODEL --frf FRF --report PAGE` on the shipped model and measurement: the
// model's lobes and the measured FRFs' beside them, with their chatter frequencies and the stable
// pockets, every point of them drawn.
TEST_F(BrowserTest, StabilityCommandReport) {
  const fs::path page = DemoDir() / "stability_report.html";
  fs::remove(page);
  const std::string command =
      Quote(IDENTIFY_BINARY) + " stability " + Quote(std::string(IDENTIFY_SOURCE_DIR) + "/models/droop_rein.json") +
      " --teeth 4 --kt 6e8 --kr 0.3 --entry-deg 0 --exit-deg 180 --speeds 300:6000 --points 400" + " --frf " +
      Quote(std::string(IDENTIFY_SOURCE_DIR) + "/measurements/droop_rein/frf.csv") + " --report " +
      Quote(page.string()) + " > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const json doc = PageDocument(ReadFileToString(page));
  ASSERT_TRUE(doc.is_object()) << "no #report-document in " << page;
  const json* lobes = nullptr;
  for (const json& s : doc["sections"])
    if (s["type"] == "lobes") lobes = &s;
  ASSERT_NE(lobes, nullptr) << "no lobes section";
  EXPECT_EQ((*lobes)["rpm"].size(), 400u);
  ASSERT_EQ((*lobes)["curves"].size(), 2u) << "the model's lobes and the measured ones";
  EXPECT_GE((*lobes)["pockets"].size(), 1u);
  CheckPageInBrowser(page, doc, 4200);
}

TEST_F(BrowserTest, GalleryOfAllSectionTypes) { CheckInBrowser("gallery_report", testing::GalleryDocument(), 5200); }

}  // namespace
}  // namespace identify
