#include "identify/measurement/uff58.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <random>

#include "identify/measurement/frf_csv.hpp"
#include "identify/measurement/frf_file.hpp"

namespace identify {
namespace {

// A hand-written dataset 58: complex single precision, even abscissa (0.5 Hz from 1 Hz), 6E13.5.
const std::string kHeader =
    "    -1\n"
    "    58\n"
    "H1 : #  2 / #  1\n"
    "NONE\n"
    "23-Mar-17 19:02:23\n"
    "NONE\n"
    "NONE\n"
    "    4         0    0         0 NONE               1   2 NONE               1   1\n"
    "         5         3         1  1.00000e+00  5.00000e-01  0.00000e+00\n"
    "        18    0    0    0 Frequency            Hz                  \n"
    "         8    1    0    0 Displacement         m                   \n"
    "        13    0    1    0 Force                N                   \n"
    "         0    0    0    0 NONE                 NONE                \n";
const std::string kData =
    " 1.00000e-06 -2.00000e-07  3.00000e-06  4.00000e-07 -5.00000e-06  6.00000e-07\n"
    "    -1\n";

std::string UffMessages(const std::string& text) {
  Diagnostics d;
  const auto data = ParseUff58(text, "u.uff", &d);
  EXPECT_EQ(data.has_value(), !d.has_errors()) << d.ToString();
  return d.ToString();
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

TEST(Uff58, ReadsAComplexSingleEvenDataset) {
  Diagnostics d;
  const auto data = ParseUff58(kHeader + kData, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_TRUE(d.items().empty()) << d.ToString();
  EXPECT_EQ(data->quantity, FrfQuantity::kReceptance);
  ASSERT_EQ(data->num_lines(), 3);
  EXPECT_EQ(data->freq_hz[2], 2.0);
  ASSERT_EQ(data->num_channels(), 1);
  const FrfChannel& ch = data->channels[0];
  EXPECT_EQ(ch.name, "Hyx");  // record 1 is not a name: from the DOFs, response +Y, reference +X
  EXPECT_EQ(ch.response, 'y');
  EXPECT_EQ(ch.excitation, 'x');
  EXPECT_EQ(ch.response_dof, "1:+Y");
  EXPECT_EQ(ch.values[1], std::complex<double>(3e-6, 4e-7));  // the decimal text, not rounded to float
  EXPECT_NE(ch.description.find("H1 : #  2 / #  1"), std::string::npos);
}

TEST(Uff58, ReadsCrLfRealDoubleAndUnevenAbscissa) {
  // Real double, uneven: 2(E13.5,E20.12) pairs of abscissa and value.
  std::string text = Replace(kHeader, "         5         3         1  1.00000e+00  5.00000e-01",
                             "         4         3         0  0.00000e+00  0.00000e+00");
  text +=
      "  1.00000e+00  1.000000000000e-06  1.50000e+00 -2.000000000000e-06\n"
      "  4.00000e+00  3.000000000000e-06\n    -1\n";
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  Diagnostics d;
  const auto data = ParseUff58(crlf, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  ASSERT_EQ(data->num_lines(), 3);
  EXPECT_EQ(data->freq_hz[1], 1.5);
  EXPECT_EQ(data->freq_hz[2], 4.0);
  EXPECT_EQ(data->channels[0].values[1], std::complex<double>(-2e-6, 0.0));
}

TEST(Uff58, ReadsFieldsThatRunTogether) {
  // 4E20.12 with three-digit exponents leaves no blank between fields.
  std::string text = Replace(kHeader, "         5         3         1", "         6         2         1");
  text += "-1.000000000000e-100-2.000000000000e-100 3.000000000000e-01 4.000000000000e-01\n    -1\n";
  Diagnostics d;
  const auto data = ParseUff58(text, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(data->channels[0].values[0], std::complex<double>(-1e-100, -2e-100));
  EXPECT_EQ(data->channels[0].values[1], std::complex<double>(0.3, 0.4));
}

TEST(Uff58, ReadsBigEndianBinary) {
  std::string text = "    -1\n    58b     2     2          11          48     0     0           0           0\n";
  text += kHeader.substr(kHeader.find("H1 :"));
  text = Replace(text, "         5         3         1", "         6         3         1");
  for (double v : {1.0, -2.0, 3.5, 4.0, -5.0, 6.25}) {
    unsigned char b[8];
    std::memcpy(b, &v, 8);
    if (std::endian::native == std::endian::little)
      for (int k = 0; k < 4; ++k) std::swap(b[k], b[7 - k]);
    text.append(reinterpret_cast<const char*>(b), 8);
  }
  text += "    -1\n";
  Diagnostics d;
  const auto data = ParseUff58(text, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_TRUE(d.items().empty()) << d.ToString();
  EXPECT_EQ(data->channels[0].values[1], std::complex<double>(3.5, 4.0));
  EXPECT_EQ(data->channels[0].values[2], std::complex<double>(-5.0, 6.25));
}

TEST(Uff58, SkipsOtherDatasetsAndNonFrfFunctions) {
  const std::string dataset151 = "    -1\n   151\nmodel\ndescription\n    -1\n";
  const std::string time = Replace(kHeader + kData, "    4         0    0", "    1         0    0");
  Diagnostics d;
  const auto data = ParseUff58(dataset151 + time + kHeader + kData, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(data->num_channels(), 1);
  EXPECT_EQ(d.ToString(),
            "u.uff:1: note: dataset 151 skipped (only datasets 58 hold functions)\n"
            "u.uff:6: note: field 'record 6: function type': dataset 58 of function type 1 skipped (only 4, frequency "
            "response function, and 6, coherence, are read)\n");
}

TEST(Uff58, ReportsTruncationAndBadRecords) {
  EXPECT_EQ(UffMessages(kHeader.substr(0, kHeader.find("        18"))),
            "u.uff:10: error: the file ends inside the header of the dataset 58 that starts at line 1 (found 7 of "
            "its 11 header records): truncated file?\n");
  EXPECT_EQ(UffMessages(kHeader + " 1.00000e-06 -2.00000e-07  3.00000e-06"),
            "u.uff:15: error: field 'record 12': the dataset 58 that starts at line 1 holds 3 numbers, but record 7 "
            "announces 3 complex values (6 numbers): truncated file?\n");
  EXPECT_EQ(UffMessages(Replace(kHeader, "  5.00000e-01", "  5,00000e-01") + kData),
            "u.uff:9: error: field 'record 7: abscissa increment': \"5,00000e-01\" is not a finite number\n");
  EXPECT_EQ(UffMessages(Replace(kHeader, "         5         3", "         3         3") + kData),
            "u.uff:9: error: field 'record 7: ordinate data type': 3 is not 2, 4, 5 or 6 (real single, real double, "
            "complex single, complex double)\n");
  EXPECT_EQ(UffMessages(kHeader + Replace(kData, "3.00000e-06", "        NaN")),
            "u.uff:14: error: field 'record 12: value 3': \"NaN\" is not a finite number (NaN and Inf are not "
            "allowed)\n");
  EXPECT_EQ(UffMessages(kHeader + Replace(kData, "3.00000e-06", "  3.0000x-06")),
            "u.uff:14: error: field 'record 12: value 3': \"3.0000x-06\" is not a number\n");
  EXPECT_EQ(UffMessages(Replace(kHeader, "        13    0    1", "         8    0    1") + kData),
            "u.uff:12: error: field 'record 10: specific data type': the ordinate denominator has data type 8, not 13 "
            "(excitation force): not a response per force\n");
  EXPECT_EQ(UffMessages(Replace(kHeader, "         8    1    0    0 Displacement         m ",
                                "         1    1    0    0 Function             V ") +
                        kData),
            "u.uff:11: error: field 'record 9: units label': the ordinate's data type is general and its units label "
            "\"V\" does not say whether it is displacement, velocity or acceleration per force (expected data type 8, "
            "11 or 12, or a label such as m/N, (m/s)/N, (1/N)*(m/s^2))\n");
  EXPECT_EQ(UffMessages("hello\n"),
            "u.uff:1: error: expected the '    -1' line that starts a dataset, found \"hello\"\n");
  EXPECT_EQ(
      UffMessages(kHeader + " 0.00000e+00  0.00000e+00  0.00000e+00  0.00000e+00  0.00000e+00  0.00000e+00\n    -1\n"),
      "u.uff:1: error: field 'Hyx': channel 'Hyx' is zero on every line (a dead or unconnected channel?)\n");
}

TEST(Uff58, RejectsFrequenciesThatDoNotIncrease) {
  std::string text = Replace(kHeader, "         5         3         1  1.00000e+00  5.00000e-01",
                             "         4         2         0  0.00000e+00  0.00000e+00");
  text += "  2.00000e+00  1.000000000000e-06  2.00000e+00 -2.000000000000e-06\n    -1\n";
  EXPECT_EQ(UffMessages(text),
            "u.uff:14: error: field 'record 12: abscissa 2': frequency 2 Hz does not exceed the previous "
            "2 Hz: frequencies must be positive and strictly increasing\n");
}

// frf-csv/1 reads a column coh_<x> as coherence: such a record 1 is no channel name (a CSV file
// written with such a channel would not read back).
TEST(Uff58, ARecordOneStartingWithCohIsNotAChannelName) {
  Diagnostics d;
  const auto data = ParseUff58(Replace(kHeader, "H1 : #  2 / #  1", "coh_xy") + kData, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(data->channels[0].name, "Hyx");
  Diagnostics back;
  EXPECT_TRUE(ParseFrfCsv(FormatFrfCsv(*data), "back.csv", &back)) << back.ToString();
}

TEST(Uff58, ReadsTheNonAsciiHeaderExport) {
  const std::filesystem::path path = IDENTIFY_SOURCE_DIR "/measurements/real/pyuff_beam/non_ascii_header.uff";
  Diagnostics d;
  const auto data = ReadFrfFile(path, &d);
  ASSERT_TRUE(data) << d.ToString();
  EXPECT_EQ(data->quantity, FrfQuantity::kAccelerance);  // from the label (1/N)*(m/s²), data type general
  EXPECT_EQ(data->HeaderValue("units_as_labelled"), "(1/N)*(m/s\u00b2)");  // 0xB2 read as ISO-8859-1
  ASSERT_EQ(data->num_lines(), 5);                                         // six lines, 0 Hz skipped
  EXPECT_EQ(data->freq_hz[0], 0.195313);
  EXPECT_EQ(data->channels[0].values[0], std::complex<double>(-5.99924e-02, -5.53260e-02));
  EXPECT_EQ(data->channels[0].values[4], std::complex<double>(3.75037e+00, 2.93363e+00));
}

TEST(Uff58, ReadsThePyuffExportLikeItsTextFiles) {
  const std::filesystem::path path = IDENTIFY_SHARED_DIR "/data/real/pyuff_beam/measurement.uff";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not present: " << path;
  Diagnostics d;
  const auto uff = ReadFrfFile(path, &d);
  ASSERT_TRUE(uff) << d.ToString();
  Diagnostics d2;
  const auto csv = ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/real/pyuff_beam/frf.csv", &d2);
  ASSERT_TRUE(csv) << d2.ToString();
  EXPECT_EQ(uff->quantity, FrfQuantity::kAccelerance);
  ASSERT_EQ(uff->num_lines(), csv->num_lines());
  EXPECT_EQ(uff->freq_hz, csv->freq_hz);
  ASSERT_EQ(uff->num_channels(), 3);
  EXPECT_EQ(uff->channels[1].name, "H1x_2x");
  EXPECT_EQ(uff->channels[1].excitation_dof, "2:+X");
  for (int c = 0; c < 3; ++c) {
    // The export rounds to 12 significant digits (E20.12 of pyuff's %20.11e).
    const double err = (uff->channels[c].values - csv->channels[c].values).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 1e-11 * csv->channels[c].values.cwiseAbs().maxCoeff()) << c;
  }
}

FrfData RandomData(int lines, bool even) {
  FrfData data;
  data.quantity = FrfQuantity::kMobility;
  data.units = "(m/s)/N";
  data.header = {{"format", "frf-csv/1"}, {"quantity", "mobility"}, {"units", "(m/s)/N"}, {"source", "random"}};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  data.freq_hz.resize(lines);
  for (int l = 0; l < lines; ++l) data.freq_hz[l] = even ? 0.01953125 * (l + 1) : 0.1 * (l + 1) + 0.01 * u(rng);
  for (int c = 0; c < 2; ++c) {
    FrfChannel ch;
    ch.name = c == 0 ? "Hxy" : "tip_2";
    ch.response = c == 0 ? 'x' : 0;
    ch.excitation = c == 0 ? 'y' : 0;
    ch.description = c == 0 ? "first" : "";
    ch.values.resize(lines);
    for (int l = 0; l < lines; ++l) ch.values[l] = {u(rng) * 1e-5, u(rng) * std::pow(10.0, 5 * u(rng))};
    ch.coherence = (Eigen::VectorXd::Random(lines).array() * 0.5 + 0.5).matrix();
    data.channels.push_back(ch);
  }
  return data;
}

TEST(Uff58, BinaryRoundTripIsExactForEvenAndUnevenAxes) {
  for (bool even : {true, false}) {
    const FrfData data = RandomData(37, even);
    const std::string text = FormatUff58(data, Uff58Encoding::kBinary);
    Diagnostics d;
    const auto back = ParseFrfFile(text, "b.uff", &d);
    ASSERT_TRUE(back) << d.ToString();
    EXPECT_TRUE(d.items().empty()) << d.ToString();
    EXPECT_EQ(back->freq_hz, data.freq_hz);
    EXPECT_EQ(back->quantity, FrfQuantity::kMobility);
    ASSERT_EQ(back->num_channels(), 2);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(back->channels[c].name, data.channels[c].name);
      EXPECT_EQ(back->channels[c].description, data.channels[c].description);
      EXPECT_EQ(back->channels[c].values, data.channels[c].values);
      EXPECT_EQ(back->channels[c].coherence, data.channels[c].coherence);
    }
    EXPECT_EQ(back->channels[0].response, 'x');
    EXPECT_EQ(back->channels[0].excitation, 'y');
  }
}

// Two FRFs of one response and reference DOF, only the second with a coherence: the coherence
// stays on it through both encodings (the writer repeats the channel's name in the coherence's
// record 1; matched on the DOF alone it would go to either). Entity names do not tell DOFs apart.
TEST(Uff58, ACoherenceStaysOnItsFrfWhereTwoShareItsDofs) {
  const std::string coherence = Replace(Replace(Replace(Replace(kHeader, "    4         0", "    6         0"),
                                                        "         5         3", "         2         3"),
                                                "         8    1    0    0 Displacement         m   ",
                                                "         0    0    0    0 Coherence            NONE"),
                                        "H1 : #  2 / #  1", "second");
  const std::string text = kHeader + kData +
                           Replace(Replace(kHeader, "H1 : #  2 / #  1", "second"), "0 NONE ", "0 BEAM ") + kData +
                           coherence + "  9.00000e-01  5.00000e-01  1.00000e-01\n    -1\n";
  Diagnostics d;
  const auto data = ParseUff58(text, "u.uff", &d);
  ASSERT_TRUE(data) << d.ToString();
  ASSERT_EQ(data->num_channels(), 2);
  EXPECT_EQ(data->channels[0].response_dof, data->channels[1].response_dof);
  EXPECT_EQ(data->channels[0].coherence.size(), 0);
  ASSERT_EQ(data->channels[1].coherence.size(), 3);
  EXPECT_EQ(data->channels[1].coherence[1], 0.5);
  for (Uff58Encoding encoding : {Uff58Encoding::kBinary, Uff58Encoding::kAscii}) {
    Diagnostics db;
    const auto back = ParseUff58(FormatUff58(*data, encoding), "b.uff", &db);
    ASSERT_TRUE(back) << db.ToString();
    ASSERT_EQ(back->num_channels(), 2);
    EXPECT_EQ(back->channels[0].coherence.size(), 0);
    EXPECT_EQ(back->channels[1].coherence, data->channels[1].coherence);
  }
}

TEST(Uff58, AsciiRoundTripKeepsThirteenDigitsAndTheExactAxis) {
  for (bool even : {true, false}) {
    const FrfData data = RandomData(37, even);
    const std::string text = FormatUff58(data, Uff58Encoding::kAscii);
    Diagnostics d;
    const auto back = ParseFrfFile(text, "a.uff", &d);
    ASSERT_TRUE(back) << d.ToString();
    EXPECT_EQ(back->freq_hz, data.freq_hz);  // abscissa written in its exact digits
    for (int c = 0; c < 2; ++c) {
      const auto& a = data.channels[c].values;
      const auto& b = back->channels[c].values;
      for (int l = 0; l < a.size(); ++l) {
        // E20.12: 13 significant digits, half a unit of the last.
        EXPECT_LE(std::abs(a[l].real() - b[l].real()), 5e-13 * std::abs(a[l].real())) << l;
        EXPECT_LE(std::abs(a[l].imag() - b[l].imag()), 5e-13 * std::abs(a[l].imag())) << l;
      }
      EXPECT_LE((data.channels[c].coherence - back->channels[c].coherence).cwiseAbs().maxCoeff(), 5e-13);
    }
    // Written again, the same text.
    EXPECT_EQ(FormatUff58(*back, Uff58Encoding::kAscii), text);
  }
}

// frf-csv -> UFF 58 -> frf-csv gives the same numbers to the last digit written (the datasets
// carry 7 significant digits, the ASCII UFF 13, the binary all).
TEST(Uff58, CsvToUffToCsvRoundTripOfDroopRein) {
  Diagnostics d;
  const auto csv = ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/droop_rein/frf.csv", &d);
  ASSERT_TRUE(csv) << d.ToString();
  auto rows = [](const std::string& text) { return text.substr(text.find("\nfreq_hz") + 1); };
  FrfData general = *csv;
  general.point_layout = false;  // the universal file does not hold the point layout's header keys
  const std::string expected = rows(FormatFrfCsv(general));
  for (auto encoding : {Uff58Encoding::kAscii, Uff58Encoding::kBinary}) {
    Diagnostics d2;
    const auto uff = ParseFrfFile(FormatUff58(*csv, encoding), "x.uff", &d2);
    ASSERT_TRUE(uff) << d2.ToString();
    EXPECT_EQ(rows(FormatFrfCsv(*uff)), expected);
    for (int c = 0; c < 6; ++c) {
      EXPECT_EQ(uff->channels[c].response, csv->channels[c].response);
      EXPECT_EQ(uff->channels[c].excitation, csv->channels[c].excitation);
    }
  }
}

}  // namespace
}  // namespace identify

namespace identify {
namespace {

// Every prefix and many corruptions of a real file: an answer or an error, never a crash.
TEST(Uff58, NeverCrashesOnTruncatedOrCorruptedFiles) {
  Diagnostics d0;
  const auto csv = ReadFrfFile(IDENTIFY_SOURCE_DIR "/measurements/real/pyuff_beam/frf.csv", &d0);
  ASSERT_TRUE(csv);
  FrfData small = *csv;
  small.freq_hz = small.freq_hz.head(20).eval();
  for (auto& ch : small.channels) ch.values = ch.values.head(20).eval();
  for (auto encoding : {Uff58Encoding::kAscii, Uff58Encoding::kBinary}) {
    const std::string text = FormatUff58(small, encoding);
    for (size_t cut = 0; cut < text.size(); cut += 7) {
      Diagnostics d;
      const auto data = ParseFrfFile(text.substr(0, cut), "cut.uff", &d);
      EXPECT_EQ(data.has_value(), !d.has_errors());
    }
    std::mt19937 rng(11);
    for (int trial = 0; trial < 300; ++trial) {
      std::string bad = text;
      for (int k = 0; k < 3; ++k) bad[rng() % bad.size()] = static_cast<char>(rng() % 256);
      Diagnostics d;
      const auto data = ParseFrfFile(bad, "bad.uff", &d);
      EXPECT_EQ(data.has_value(), !d.has_errors());
    }
  }
}

}  // namespace
}  // namespace identify
