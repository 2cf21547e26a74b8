#include <gtest/gtest.h>

#include <clocale>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <sstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "csv_reference.hpp"

using namespace auvsurvey;
using namespace auvsurvey::io;

TEST(Csv, ColumnsAreFoundByNameWhateverTheirOrder) {
  auto t = CsvTable::parse("y_m,x_m,extra\n2,1,a\n4.5,3,b\n", "t.csv");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.number(0, t.column("x_m")), 1.0);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("y_m")), 4.5);
  EXPECT_EQ(t.field(1, t.column("extra")), "b");
}

TEST(Csv, MissingColumnNamesTheFileAndColumn) {
  auto t = CsvTable::parse("a,b\n1,2\n", "t.csv");
  try {
    t.column("z_m");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "t.csv:1: missing column 'z_m' in the header");
  }
}

TEST(Csv, RaggedRowReportsItsLine) {
  try {
    CsvTable::parse("a,b\n1,2\n\n3\n", "t.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.line(), 4);
  }
}

TEST(Csv, NonFiniteAndNonNumericFieldsAreRefused) {
  auto t = CsvTable::parse("a\nnan\ninf\nabc\n1e999\n\n", "t.csv");
  for (std::size_t r = 0; r < t.rows(); ++r) EXPECT_THROW(t.number(r, 0), Error) << r;
}

TEST(Csv, EmptyFieldIsMissing) {
  auto t = CsvTable::parse("a,b\n,2\n", "t.csv");
  EXPECT_FALSE(t.optional_number(0, 0).has_value());
  EXPECT_THROW(t.number(0, 0), Error);
}

TEST(Csv, QuotedFieldsAndCrLf) {
  auto t = CsvTable::parse("name,v\r\n\"a, \"\"b\"\"\",1\r\n", "t.csv");
  EXPECT_EQ(t.field(0, 0), "a, \"b\"");
  EXPECT_DOUBLE_EQ(t.number(0, 1), 1.0);
  EXPECT_THROW(CsvTable::parse("a\n\"open\n", "t.csv"), Error);
}

TEST(Csv, EmptyFileHasNoHeader) { EXPECT_THROW(CsvTable::parse("", "t.csv"), Error); }

TEST(Csv, NumbersRoundTripAndIgnoreTheLocale) {
  // A locale with a decimal comma must change nothing (if one is installed).
  const char* old = std::setlocale(LC_NUMERIC, nullptr);
  std::string saved = old ? old : "C";
  std::setlocale(LC_NUMERIC, "de_DE.UTF-8");
  for (double v : {0.1, 1.0 / 3.0, -123456.789e-7, 5e-324, 1.7976931348623157e308, 500000.123456789}) {
    const std::string text = format_double(v);
    EXPECT_EQ(text.find(','), std::string::npos);
    auto back = parse_double(text);
    ASSERT_TRUE(back.has_value()) << text;
    EXPECT_EQ(*back, v) << text;
  }
  EXPECT_DOUBLE_EQ(*parse_double("2.5"), 2.5);
  std::setlocale(LC_NUMERIC, saved.c_str());
}

TEST(Csv, WriterChecksRowWidthAndLeavesNonFiniteEmpty) {
  std::ostringstream out;
  CsvWriter w(out, {"a", "b", "c"});
  w << 1.5 << std::numeric_limits<double>::quiet_NaN() << "x,y";
  w.end_row();
  EXPECT_EQ(out.str(), "a,b,c\n1.5,,\"x,y\"\n");
  w << 1.0;
  EXPECT_THROW(w.end_row(), Error);
}

TEST(Csv, ParseEqualsTheReferenceParserOnRandomText) {
  std::mt19937_64 rng(11);
  const std::string alphabet = "ab1.,,,\"\"\n\n \t\r";
  std::size_t tables = 0, errors = 0;
  for (int n = 0; n < 60000; ++n) {
    std::string text;
    const auto length = static_cast<std::size_t>(rng() % 48);
    for (std::size_t k = 0; k < length; ++k) text += rng() % 500 == 0 ? '\0' : alphabet[rng() % alphabet.size()];
    std::optional<test_support::ReferenceCsvTable> expected;
    std::string expected_error;
    try {
      expected = test_support::reference_csv_parse(text, "t.csv");
    } catch (const Error& e) {
      expected_error = e.what();
    }
    try {
      const CsvTable t = CsvTable::parse(text, "t.csv");
      ASSERT_TRUE(expected) << "the reference refused it (" << expected_error << "): " << ::testing::PrintToString(text);
      ASSERT_EQ(t.header(), expected->header) << ::testing::PrintToString(text);
      ASSERT_EQ(t.rows(), expected->rows.size()) << ::testing::PrintToString(text);
      for (std::size_t r = 0; r < t.rows(); ++r) {
        ASSERT_EQ(t.line_of(r), expected->lines[r]) << ::testing::PrintToString(text);
        for (std::size_t c = 0; c < t.header().size(); ++c)
          ASSERT_EQ(t.field(r, c), expected->rows[r][c]) << ::testing::PrintToString(text);
      }
      ++tables;
    } catch (const Error& e) {
      ASSERT_FALSE(expected) << "refused (" << e.what() << "): " << ::testing::PrintToString(text);
      ASSERT_EQ(std::string(e.what()), expected_error) << ::testing::PrintToString(text);
      ++errors;
    }
  }
  // Both kinds of input were met many times.
  EXPECT_GT(tables, 5000u);
  EXPECT_GT(errors, 5000u);
  EXPECT_THROW(CsvTable::parse("a,b\n1,2\n", "t.csv").field(1, 0), std::out_of_range);
  EXPECT_THROW(CsvTable::parse("a,b\n1,2\n", "t.csv").field(0, 2), std::out_of_range);
}
