// Tests of the CSV time-series reader and writer: round trip, skipped columns, every malformed input.
#include <cmath>

#include <gtest/gtest.h>

#include "core/learning/TimeSeries.h"
#include "support/TestSupport.h"

using flame::learning::TimeSeries;

TEST(TimeSeries, RoundTripIsExact) {
  TimeSeries ts;
  ts.columns = {"a", "b"};
  ts.values.resize(3, 2);
  ts.values << 0.1, 1e-300, -3.25, 1.0 / 3.0, 7, 123456789.123456789;
  const std::string path = flame::test::scratchDir() + "/s.csv";
  ASSERT_TRUE(ts.writeCsv(path).ok());
  auto back = TimeSeries::readCsv(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->columns, ts.columns);
  EXPECT_EQ(back->values, ts.values);
}

TEST(TimeSeries, SkipsNamedColumnsAndToleratesCrlf) {
  auto ts = TimeSeries::parseCsv("frame_id,height,width_0\r\n0,1.5,2\r\n1, 1.6 ,2.5\r\n\r\n", "p.csv", {"frame_id"});
  ASSERT_TRUE(ts.ok()) << ts.error();
  EXPECT_EQ(ts->columns, (std::vector<std::string>{"height", "width_0"}));
  EXPECT_EQ(ts->values.rows(), 2);
  EXPECT_DOUBLE_EQ(ts->values(1, 0), 1.6);
}

TEST(TimeSeries, EmptyCellsAreWrittenForNaN) {
  TimeSeries ts;
  ts.columns = {"x"};
  ts.values.resize(2, 1);
  ts.values << std::nan(""), 2.0;
  const std::string path = flame::test::scratchDir() + "/p.csv";
  ASSERT_TRUE(ts.writeCsv(path).ok());
  EXPECT_EQ(flame::test::readFile(path), "x\n\n2\n");
}

TEST(TimeSeries, RejectsMalformedFiles) {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"", "empty file"},
      {"\n\n", "empty file"},
      {"a,b\n", "0 data rows"},
      {"a,b\n1,2\n", "1 data row,"},
      {"a,b\n1,2\n3\n", "X.csv:3: 1 fields, the header has 2"},
      {"a,b\n1,2\n3,4,5\n", "X.csv:3: 3 fields"},
      {"a,b\n1,2\n3,abc\n", "X.csv:3: column 'b': 'abc' is not a number"},
      {"a,b\n1,2\n3,\n", "X.csv:3: column 'b': '' is not a number"},
      {"a,b\n1,2\n3,1e999\n", "X.csv:3"},
      {"a,b\n1,2\n3,nan\n", "X.csv:3"},
      {"a,b\n1,2\n\n3,4\n", "X.csv:3: empty line"},
      {"1,2\n3,4\n5,6\n", "X.csv:1: the first line must be a header"},
      {"a,a\n1,2\n3,4\n", "duplicate column name 'a'"},
      {"a,\n1,2\n3,4\n", "header column 2 has no name"},
      {"a,b\n1,2x\n3,4\n", "X.csv:2"},
  };
  for (const Case& c : cases) {
    auto r = TimeSeries::parseCsv(c.text, "X.csv");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_NE(r.error().find(c.expect), std::string::npos) << "input: " << c.text << "\nerror: " << r.error();
  }
  auto missing = TimeSeries::readCsv("/nonexistent/X.csv");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("/nonexistent/X.csv: cannot open"), std::string::npos);
}
