#include "identify/measurement/frf_csv.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "identify/measurement/frf_file.hpp"

namespace identify {
namespace {

// The ten required keys of the point layout, then the column row (FORMATS.md example).
const std::string kPointHeader =
    "# format: frf-csv/1\n"
    "# machine: DROOP & REIN no486/1 reference machine\n"
    "# point: P\n"
    "# quantity: receptance\n"
    "# units: m/N\n"
    "# excitation_directions: x y\n"
    "# response_directions: x y z\n"
    "# averages: 5\n"
    "# window: force + exponential\n"
    "# source: synthetic example\n"
    "freq_hz,Hxx_re,Hxx_im,Hyx_re,Hyx_im,Hzx_re,Hzx_im,Hxy_re,Hxy_im,Hyy_re,Hyy_im,Hzy_re,Hzy_im,coh_xx,coh_yx,"
    "coh_zx,coh_xy,coh_yy,coh_zy\n";
const std::string kRow1 =
    "0.625,9.6e-09,-1.2e-10,1.1e-10,2.0e-12,-3.4e-10,1.0e-11,1.1e-10,2.0e-12,4.7e-09,-6.0e-11,-2.0e-11,1.0e-12,0.71,"
    "0.05,0.12,0.04,0.65,0.02\n";
const std::string kRow2 =
    "1.25,9.7e-09,-1.3e-10,1.2e-10,2.1e-12,-3.5e-10,1.1e-11,1.2e-10,2.1e-12,4.8e-09,-6.1e-11,-2.1e-11,1.1e-12,0.72,"
    "0.06,0.13,0.05,0.66,0.03\n";

const std::string kGeneralHeader =
    "# format: frf-csv/1\n"
    "# source: test\n"
    "# quantity: accelerance\n"
    "# units: (m/s^2)/N as labelled\n"
    "# channel_a1: response 1 +x / force 1 +x\n"
    "freq_hz,a1_re,a1_im,b_2_re,b_2_im,coh_a1\n";

// Parses `text` as file "t.csv" and returns all findings, one per line.
std::string CsvMessages(const std::string& text) {
  Diagnostics d;
  const auto data = ParseFrfCsv(text, "t.csv", &d);
  EXPECT_EQ(data.has_value(), !d.has_errors()) << d.ToString();
  return d.ToString();
}

TEST(FrfCsv, ReadsThePointLayoutOfTheFormatsExample) {
  Diagnostics d;
  const auto data = ParseFrfCsv(kPointHeader + kRow1 + kRow2, "t.csv", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_TRUE(d.items().empty()) << d.ToString();
  EXPECT_TRUE(data->point_layout);
  EXPECT_EQ(data->quantity, FrfQuantity::kReceptance);
  EXPECT_EQ(data->units, "m/N");
  EXPECT_EQ(data->HeaderValue("machine"), "DROOP & REIN no486/1 reference machine");
  EXPECT_EQ(data->HeaderLine("format"), 1);  // each header key's line, for later messages
  EXPECT_EQ(data->HeaderLine("averages"), 8);
  EXPECT_EQ(data->HeaderLine("no_such_key"), 0);
  EXPECT_EQ(data->header_lines.size(), data->header.size());
  ASSERT_EQ(data->num_lines(), 2);
  ASSERT_EQ(data->num_channels(), 6);
  EXPECT_EQ(data->freq_hz[0], 0.625);
  EXPECT_EQ(data->freq_hz[1], 1.25);
  const int yx = data->FindChannel('y', 'x');  // Hyx: response y, excitation x
  ASSERT_EQ(yx, 1);
  EXPECT_EQ(data->channels[1].name, "Hyx");
  EXPECT_EQ(data->channels[1].values[0], std::complex<double>(1.1e-10, 2.0e-12));
  EXPECT_EQ(data->channels[1].coherence[0], 0.05);
  EXPECT_EQ(data->FindChannel('z', 'y'), 5);
  EXPECT_EQ(data->channels[5].coherence[1], 0.03);
  EXPECT_EQ(data->channels[0].values[1], std::complex<double>(9.7e-09, -1.3e-10));
}

TEST(FrfCsv, ReadsTheGeneralLayoutAndSkipsTheZeroHzLineWithANote) {
  Diagnostics d;
  const auto data =
      ParseFrfCsv(kGeneralHeader + "0,1,0,2,0,0.5\n1.5,-1.5,2.5,3,4,1\n2,1e-3,-2e+2,5,6,0\n", "t.csv", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(d.ToString(),
            "t.csv:7: note: field 'freq_hz': the 0 Hz line carries no dynamic information and is skipped\n");
  EXPECT_FALSE(data->point_layout);
  EXPECT_EQ(data->quantity, FrfQuantity::kAccelerance);
  ASSERT_EQ(data->num_lines(), 2);
  ASSERT_EQ(data->num_channels(), 2);
  EXPECT_EQ(data->channels[0].name, "a1");
  EXPECT_EQ(data->channels[0].description, "response 1 +x / force 1 +x");
  EXPECT_EQ(data->channels[0].response, 0);
  EXPECT_EQ(data->channels[1].name, "b_2");
  EXPECT_EQ(data->channels[0].values[1], std::complex<double>(1e-3, -2e2));
  ASSERT_EQ(data->channels[0].coherence.size(), 2);
  EXPECT_EQ(data->channels[0].coherence[0], 1.0);
  EXPECT_EQ(data->channels[1].coherence.size(), 0);  // no coh_b_2 column
}

TEST(FrfCsv, AcceptsCrLfLineEnds) {
  std::string text = kPointHeader + kRow1 + kRow2;
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  Diagnostics d;
  const auto data = ParseFrfCsv(crlf, "t.csv", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_TRUE(data->point_layout);
  EXPECT_EQ(data->channels[5].coherence[1], 0.03);
}

TEST(FrfCsv, NamesTheFieldThatIsNotANumber) {
  std::string row = kRow2;
  row.replace(row.find("-1.3e-10"), 8, "1;2e-7");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row), "t.csv:13: error: field 'Hxx_im': \"1;2e-7\" is not a number\n");
}

TEST(FrfCsv, RejectsNanAndInf) {
  std::string row = kRow2;
  row.replace(row.find("1.2e-10"), 7, "nan");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: field 'Hyx_re': \"nan\" is not a finite number (NaN and Inf are not allowed)\n");
  row = kRow2;
  row.replace(row.find("4.8e-09"), 7, "-inf");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: field 'Hyy_re': \"-inf\" is not a finite number (NaN and Inf are not allowed)\n");
}

TEST(FrfCsv, RejectsAWrongColumnCount) {
  std::string row = kRow2;
  row.replace(row.find("9.7e-09"), 7, "9,7e-09");  // a decimal comma
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: expected 19 comma-separated fields (as in the column header row), found 20\n");
}

TEST(FrfCsv, RejectsEmptyFields) {
  std::string row = kRow2;
  row.replace(row.find("0.72"), 4, "");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: field 'coh_xx': empty field (expected a number)\n");
}

TEST(FrfCsv, RejectsDuplicatedAndDecreasingFrequencies) {
  std::string row = kRow2;
  row.replace(0, 4, "0.625");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: field 'freq_hz': frequency 0.625 Hz duplicates the previous line's (0.625 Hz, line 12): "
            "frequencies must be strictly increasing\n");
  row.replace(0, 5, "0.5");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: field 'freq_hz': frequency 0.5 Hz is below the previous line's (0.625 Hz, line 12): "
            "frequencies must be strictly increasing\n");
}

TEST(FrfCsv, RejectsAZeroHzLineInThePointLayout) {
  std::string row = kRow1;
  row.replace(0, 5, "0");
  EXPECT_EQ(CsvMessages(kPointHeader + row + kRow2),
            "t.csv:12: error: field 'freq_hz': frequency 0 Hz must be greater than 0 (the point layout stores no 0 Hz "
            "line)\n");
}

TEST(FrfCsv, RejectsAChannelThatIsZeroOnEveryLine) {
  EXPECT_EQ(CsvMessages(kGeneralHeader + "1,1,0,0,0,0.5\n2,1,1,0,-0,1\n"),
            "t.csv:6: error: field 'b_2_re': channel 'b_2' is zero on every line (a dead or unconnected channel?)\n");
}

TEST(FrfCsv, RejectsAMissingRequiredKey) {
  std::string header = kPointHeader;
  header.erase(header.find("# averages: 5\n"), 14);
  EXPECT_EQ(CsvMessages(header + kRow1),
            "t.csv:10: error: field 'averages': missing required header key '# averages: ...' (the point layout of "
            "frf-csv/1)\n");
  std::string general = kGeneralHeader;
  general.erase(general.find("# source: test\n"), 15);
  EXPECT_EQ(CsvMessages(general + "1,1,0,2,0,0.5\n"),
            "t.csv:5: error: field 'source': missing required header key '# source: ...' (the general layout of "
            "frf-csv/1)\n");
}

TEST(FrfCsv, RejectsABadQuantityOrUnits) {
  std::string header = kGeneralHeader;
  header.replace(header.find("accelerance"), 11, "compliance");
  EXPECT_EQ(CsvMessages(header + "1,1,0,2,0,0.5\n"),
            "t.csv:3: error: field 'quantity': quantity \"compliance\" is not receptance, mobility or accelerance\n");
  header = kGeneralHeader;
  header.replace(header.find("(m/s^2)/N"), 9, "m/N");
  EXPECT_EQ(CsvMessages(header + "1,1,0,2,0,0.5\n"),
            "t.csv:4: error: field 'units': units \"m/N as labelled\" are not those of accelerance (expected "
            "(m/s^2)/N)\n");
  header = kPointHeader;
  header.replace(header.find("# units: m/N"), 12, "# units: mm/N");
  EXPECT_EQ(CsvMessages(header + kRow1),
            "t.csv:5: error: field 'units': units \"mm/N\": the point layout holds receptance in m/N\n");
  header = kPointHeader;
  header.replace(header.find("frf-csv/1"), 9, "frf-csv/2");
  EXPECT_EQ(CsvMessages(header + kRow1),
            "t.csv:1: error: field 'format': format \"frf-csv/2\" is not supported (expected "
            "frf-csv/1)\n");
}

TEST(FrfCsv, ReportsATruncatedFile) {
  EXPECT_EQ(CsvMessages(kPointHeader), "t.csv:12: error: no data rows after the column header row: truncated file?\n");
  EXPECT_EQ(CsvMessages("# format: frf-csv/1\n"),
            "t.csv:2: error: no column header row (expected freq_hz,<name>_re,<name>_im,... after the '# key: value' "
            "lines): empty or truncated file\n");
  // A row cut in the middle.
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + kRow2.substr(0, 40)),
            "t.csv:13: error: expected 19 comma-separated fields (as in the column header row), found 6 (the file "
            "ends inside this line: truncated file?)\n");
  // Fewer rows than the header's `lines`.
  std::string header = kPointHeader;
  header.insert(header.find("freq_hz"), "# lines: 800\n");
  EXPECT_EQ(CsvMessages(header + kRow1 + kRow2),
            "t.csv:14: error: field 'lines': the header says 800 lines but the file holds 2 data rows: truncated "
            "file?\n");
}

TEST(FrfCsv, RejectsMalformedColumnRows) {
  EXPECT_EQ(CsvMessages("# format: frf-csv/1\n# source: s\n# quantity: receptance\n# units: m/N\nf,a_re,a_im\n1,1,1\n"),
            "t.csv:5: error: field 'f': the column header row must start with 'freq_hz', found \"f\"\n");
  EXPECT_EQ(CsvMessages("# format: frf-csv/1\n# source: s\n# quantity: receptance\n# units: m/N\nfreq_hz,a_re,b_im\n"),
            "t.csv:5: error: field 'a_re': column \"a_re\" must be followed by \"a_im\"\n"
            "t.csv:5: error: field 'b_im': column \"b_im\" is not <name>_re, <name>_im or coh_<name> (each channel is "
            "a pair <name>_re,<name>_im)\n");
  EXPECT_EQ(
      CsvMessages("# format: frf-csv/1\n# source: s\n# quantity: receptance\n# units: m/N\nfreq_hz,a_re,a_im,coh_b\n"),
      "t.csv:5: error: field 'coh_b': coherence column \"coh_b\" names no channel of this file (expected "
      "coh_<name> for a channel with <name>_re,<name>_im columns)\n");
}

TEST(FrfCsv, RejectsCommentsInsideTheDataAndCoherenceOutOfRange) {
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + "# late comment\n" + kRow2),
            "t.csv:13: error: comment line after the column header row (comments may appear only before it)\n");
  std::string row = kRow2;
  row.replace(row.find("0.66"), 4, "1.5");
  EXPECT_EQ(CsvMessages(kPointHeader + kRow1 + row),
            "t.csv:13: error: field 'coh_yy': coherence \"1.5\" is outside 0 to 1\n");
}

TEST(FrfCsv, IgnoresUnknownKeysAndFreeComments) {
  Diagnostics d;
  const auto data = ParseFrfCsv("# just a remark\n" + kGeneralHeader.substr(0, kGeneralHeader.find("freq_hz")) +
                                    "# licence: MIT\nfreq_hz,a1_re,a1_im,b_2_re,b_2_im\n1,1,0,2,0\n",
                                "t.csv", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(data->HeaderValue("licence"), "MIT");
}

// Writing then reading gives the same doubles, bit for bit, with the fewest digits.
TEST(FrfCsv, RoundTripsEveryDoubleExactly) {
  FrfData data;
  data.header = {{"format", "frf-csv/1"}, {"source", "random"}, {"quantity", "mobility"}, {"units", "(m/s)/N"}};
  data.quantity = FrfQuantity::kMobility;
  data.units = "(m/s)/N";
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), e(-300.0, 300.0);
  const int n = 200;
  data.freq_hz.resize(n);
  for (int l = 0; l < n; ++l) data.freq_hz[l] = 0.1 * (l + 1) + 1e-3 * u(rng) * 0.01;
  for (int c = 0; c < 3; ++c) {
    FrfChannel ch;
    ch.name = "ch" + std::to_string(c);
    ch.values.resize(n);
    for (int l = 0; l < n; ++l) ch.values[l] = {u(rng) * std::pow(10.0, e(rng)), u(rng) * std::pow(10.0, e(rng) / 10)};
    if (c != 1) ch.coherence = (Eigen::VectorXd::Random(n).array() * 0.5 + 0.5).matrix();
    if (c == 2) ch.description = "third";
    data.channels.push_back(ch);
  }
  const std::string text = FormatFrfCsv(data);
  Diagnostics d;
  const auto back = ParseFrfCsv(text, "w.csv", &d);
  ASSERT_TRUE(back) << d.ToString();
  EXPECT_EQ(back->freq_hz, data.freq_hz);
  ASSERT_EQ(back->num_channels(), 3);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(back->channels[c].name, data.channels[c].name);
    EXPECT_EQ(back->channels[c].values, data.channels[c].values);
    EXPECT_EQ(back->channels[c].coherence, data.channels[c].coherence);
  }
  EXPECT_EQ(back->channels[2].description, "third");
  EXPECT_EQ(back->quantity, FrfQuantity::kMobility);
  EXPECT_EQ(FormatFrfCsv(*back), text);
  EXPECT_NE(text.find("\nfreq_hz,ch0_re,ch0_im,ch1_re,ch1_im,ch2_re,ch2_im,coh_ch0,coh_ch2\n"), std::string::npos);
}

TEST(FrfCsv, WritesShortestDigitsAndThePointLayout) {
  Diagnostics d;
  const auto data = ParseFrfCsv(kPointHeader + kRow1 + kRow2, "t.csv", &d);
  ASSERT_TRUE(data);
  const std::string text = FormatFrfCsv(*data);
  // Same header, same rows, except that "2.0e-12" is written "2e-12".
  std::string expected = kPointHeader + kRow1 + kRow2;
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{{"2.0e-12", "2e-12"},
                                                                                 {"6.0e-11", "6e-11"},
                                                                                 {"2.0e-11", "2e-11"},
                                                                                 {"1.0e-11", "1e-11"},
                                                                                 {"1.0e-12", "1e-12"}})
    for (size_t p; (p = expected.find(from)) != std::string::npos;) expected.replace(p, from.size(), to);
  EXPECT_EQ(text, expected);
}

TEST(FrfCsv, ReadsTheShippedDatasets) {
  Diagnostics d;
  const auto droop = ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv", &d);
  ASSERT_TRUE(droop) << d.ToString();
  EXPECT_TRUE(droop->point_layout);
  EXPECT_EQ(droop->num_lines(), 800);
  EXPECT_EQ(droop->freq_hz[799], 500.0);
  EXPECT_EQ(droop->num_channels(), 6);
  EXPECT_EQ(droop->HeaderValue("exp_window_correction").substr(0, 7), "applied");
  // Rewritten and read again: the same numbers.
  Diagnostics d2;
  const auto again = ParseFrfCsv(FormatFrfCsv(*droop), "again", &d2);
  ASSERT_TRUE(again) << d2.ToString();
  EXPECT_TRUE(again->point_layout);
  for (int c = 0; c < 6; ++c) EXPECT_EQ(again->channels[c].values, droop->channels[c].values);

  Diagnostics d3;
  const auto beam = ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/real/pyuff_beam/frf.csv", &d3);
  ASSERT_TRUE(beam) << d3.ToString();
  EXPECT_EQ(beam->quantity, FrfQuantity::kAccelerance);
  EXPECT_EQ(beam->num_lines(), 1000);  // 0..1000 Hz, 0 Hz skipped
  EXPECT_EQ(beam->freq_hz[0], 1.0);
  EXPECT_EQ(beam->channels[0].values[0], std::complex<double>(-0.17515115491765987, -0.12042372070051006));
  ASSERT_EQ(d3.items().size(), 1u);
  EXPECT_EQ(d3.items()[0].severity, Severity::kNote);
}

TEST(FrfCsv, ReadsEveryEffectDataset) {
  const std::filesystem::path dir = IDENTIFY_SOURCE_DIR "/measurements/effects";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    Diagnostics d;
    const auto data = ReadFrfFile(entry.path() / "frf.csv", &d);
    ASSERT_TRUE(data) << d.ToString();
    EXPECT_TRUE(data->point_layout) << entry.path();
    EXPECT_EQ(data->num_lines(), 800);
    ++count;
  }
  EXPECT_EQ(count, 11);
}

TEST(FrfCsv, ReadsTheModelabBeamFromShared) {
  const std::filesystem::path path = IDENTIFY_SHARED_DIR "/data/real/modelab_beam/frf.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not present: " << path;
  Diagnostics d;
  const auto data = ReadFrfFile(path, &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(data->num_lines(), 51200);
  EXPECT_EQ(data->freq_hz[0], 0.01953125);
  EXPECT_EQ(data->channels[1].name, "run04");
  EXPECT_EQ(data->channels[0].values[0], std::complex<double>(-0.1366724, 0.007331555));
}

}  // namespace
}  // namespace identify

namespace identify {
namespace {

TEST(FrfCsv, NeverCrashesOnTruncatedOrCorruptedFiles) {
  const std::string text = kPointHeader + kRow1 + kRow2;
  for (size_t cut = 0; cut < text.size(); ++cut) {
    Diagnostics d;
    const auto data = ParseFrfCsv(text.substr(0, cut), "cut.csv", &d);
    EXPECT_EQ(data.has_value(), !d.has_errors());
  }
  std::mt19937 rng(3);
  for (int trial = 0; trial < 500; ++trial) {
    std::string bad = text;
    for (int k = 0; k < 2; ++k) bad[rng() % bad.size()] = static_cast<char>(rng() % 256);
    Diagnostics d;
    const auto data = ParseFrfCsv(bad, "bad.csv", &d);
    EXPECT_EQ(data.has_value(), !d.has_errors());
  }
}

}  // namespace
}  // namespace identify
