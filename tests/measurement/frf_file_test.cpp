#include "identify/measurement/frf_file.hpp"

#include <gtest/gtest.h>

namespace identify {
namespace {

TEST(FrfFile, ReportsAnUnreadableOrUnknownFile) {
  Diagnostics d;
  EXPECT_FALSE(ReadFrfFile("/nonexistent/dir/f.csv", &d));
  EXPECT_EQ(d.ToString(),
            "/nonexistent/dir/f.csv: error: cannot open the file for reading (missing or not readable)\n");
  Diagnostics d2;
  EXPECT_FALSE(ParseFrfFile("hello,world\n", "h.txt", &d2));
  EXPECT_EQ(d2.items().at(0).line, 1);
  EXPECT_EQ(DetectFrfFormat("\n    -1\n    58\n"), FrfFileFormat::kUff58);
  EXPECT_EQ(DetectFrfFormat("freq_hz,a_re,a_im\n"), FrfFileFormat::kFrfCsv);
}

}  // namespace
}  // namespace identify
