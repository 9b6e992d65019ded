// CSV table reader (io/include/imunav/io/csv.hpp).
#include <imunav/io/csv.hpp>

#include <gtest/gtest.h>

#include "support/input_error.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using imunav::io::CsvOptions;
using imunav::io::CsvTable;
using imunav::InputError;
using imunav::io::parse_csv;
using imunav::io::read_csv;

namespace {

using imunav::test::error_of;

CsvTable parse(const std::string& text, const std::vector<std::string>& req,
               const std::vector<std::string>& opt = {}, const CsvOptions& o = {}) {
  return parse_csv(text, "x.csv", req, opt, o);
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("imunav_test_io_csv_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Csv, ColumnsByNameInAnyOrder) {
  const auto t = parse("b,a,c\n1,2,3\n4,5,6\n", {"a", "b"}, {"c", "z"});
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.col("a"), (std::vector<double>{2, 5}));
  EXPECT_EQ(t.col("b"), (std::vector<double>{1, 4}));
  EXPECT_EQ(t.col("c"), (std::vector<double>{3, 6}));
  EXPECT_TRUE(t.has("c"));
  EXPECT_FALSE(t.has("z"));
  EXPECT_EQ(t.find("z"), nullptr);
  EXPECT_THROW(t.col("z"), std::out_of_range);
  EXPECT_EQ(t.header, (std::vector<std::string>{"b", "a", "c"}));
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(t.line, (std::vector<std::size_t>{2, 3}));
  EXPECT_TRUE(t.ignored_columns.empty());
}

TEST(Csv, IgnoredColumnsAreListedAndNotParsed) {
  const auto t = parse("t,comment,x\n1,hello,2\n", {"t"}, {"x"});
  EXPECT_EQ(t.ignored_columns, (std::vector<std::string>{"comment"}));
  EXPECT_EQ(t.col("x")[0], 2.0);
}

TEST(Csv, EmptyOptionalCellIsNaN) {
  const auto t = parse("t,x\n1,\n2, \n3,4\n", {"t"}, {"x"});
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_TRUE(std::isnan(t.col("x")[0]));
  EXPECT_TRUE(std::isnan(t.col("x")[1]));
  EXPECT_EQ(t.col("x")[2], 4.0);
}

TEST(Csv, EmptyRequiredCellIsAnErrorUnlessAllowed) {
  EXPECT_EQ(error_of([] { parse("t,x\n1,2\n,3\n", {"t", "x"}); }),
            "x.csv:3: column 't': empty cell (this column requires a value)");
  CsvOptions o;
  o.required_must_have_values = false;
  const auto t = parse("t,x\n1,2\n,3\n", {"t", "x"}, {}, o);
  EXPECT_TRUE(std::isnan(t.col("t")[1]));
}

TEST(Csv, LineEndingsAndTrailingBlankLines) {
  for (const std::string text : {"t,x\r\n1,2\r\n3,4\r\n", "t,x\n1,2\n3,4", "t,x\n1,2\n3,4\n\n\n", "t,x\r\n1,2\r\n3,4\r\n\r\n  \r\n"}) {
    const auto t = parse(text, {"t", "x"});
    ASSERT_EQ(t.rows(), 2u) << text;
    EXPECT_EQ(t.col("x")[1], 4.0) << text;
    EXPECT_EQ(t.blank_lines_skipped, 0u) << text;
  }
}

TEST(Csv, InteriorBlankLinesAreSkippedAndCounted) {
  const auto t = parse("t,x\n1,2\n\n3,4\n \r\n\n5,6\n\n", {"t", "x"});
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.blank_lines_skipped, 3u);
  EXPECT_EQ(t.first_blank_line, 3u);
  EXPECT_EQ(t.line, (std::vector<std::size_t>{2, 4, 7}));
}

TEST(Csv, NumberSyntax) {
  const auto t = parse("x\n1\n-2.5\n+3\n 4e2 \n.5\n-.25\n1E-3\n\t7\t\n", {"x"});
  EXPECT_EQ(t.col("x"), (std::vector<double>{1, -2.5, 3, 400, 0.5, -0.25, 1e-3, 7}));
}

TEST(Csv, HeaderQuotesSpacesAndBom) {
  const auto t = parse("\xEF\xBB\xBF\"t\", x \n1,2\n", {"t", "x"});
  EXPECT_EQ(t.col("t")[0], 1.0);
  EXPECT_EQ(t.col("x")[0], 2.0);
}

TEST(Csv, NotANumber) {
  EXPECT_EQ(error_of([] { parse("t,gx\n1,2\n2,abc\n", {"t", "gx"}); }), "x.csv:3: column 'gx': not a number: 'abc'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,1.5x\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '1.5x'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,1 2\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '1 2'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,--1\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '--1'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,+-1\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '+-1'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,0x10\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '0x10'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,\"2\"\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '\"2\"'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,-\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '-'");
  EXPECT_EQ(error_of([] { parse("t,gx\n1,1e\n", {"t", "gx"}); }), "x.csv:2: column 'gx': not a number: '1e'");
  // An optional column is checked the same way.
  EXPECT_EQ(error_of([] { parse("t,o\n1,z\n", {"t"}, {"o"}); }), "x.csv:2: column 'o': not a number: 'z'");
}

TEST(Csv, NonFiniteIsRejected) {
  const std::string hint = " (leave the cell empty for no value)";
  EXPECT_EQ(error_of([] { parse("t,ax\n1,nan\n", {"t", "ax"}); }), "x.csv:2: column 'ax': not a finite number: 'nan'" + hint);
  EXPECT_EQ(error_of([] { parse("t,ax\n1,NaN\n", {"t", "ax"}); }), "x.csv:2: column 'ax': not a finite number: 'NaN'" + hint);
  EXPECT_EQ(error_of([] { parse("t,ax\n1,-inf\n", {"t", "ax"}); }), "x.csv:2: column 'ax': not a finite number: '-inf'" + hint);
  EXPECT_EQ(error_of([] { parse("t,ax\n1,Infinity\n", {"t", "ax"}); }),
            "x.csv:2: column 'ax': not a finite number: 'Infinity'" + hint);
  EXPECT_EQ(error_of([] { parse("t,ax\n1,1e999\n", {"t", "ax"}); }), "x.csv:2: column 'ax': not a finite number: '1e999'" + hint);
}

TEST(Csv, WrongNumberOfCells) {
  EXPECT_EQ(error_of([] { parse("t,x,y\n1,2,3\n1,2\n", {"t"}); }), "x.csv:3: expected 3 cells as in the header, found 2");
  EXPECT_EQ(error_of([] { parse("t,x\n1,2,\n", {"t"}); }), "x.csv:2: expected 2 cells as in the header, found 3");
}

TEST(Csv, HeaderErrors) {
  EXPECT_EQ(error_of([] { parse("", {"t"}); }), "x.csv: file is empty (a header row is required)");
  EXPECT_EQ(error_of([] { parse("\n1\n", {"t"}); }), "x.csv:1: line 1 is blank: a header row is required");
  EXPECT_EQ(error_of([] { parse("t,ax\n1,2\n", {"t", "ax", "gz", "gy"}); }),
            "x.csv:1: missing required columns 'gz', 'gy' (the header has: t,ax)");
  EXPECT_EQ(error_of([] { parse("t\n1\n", {"t", "ax"}); }), "x.csv:1: missing required column 'ax' (the header has: t)");
  EXPECT_EQ(error_of([] { parse("t,ax,t\n1,2,3\n", {"t"}); }),
            "x.csv:1: column 't': appears twice in the header (columns 1 and 3)");
  EXPECT_EQ(error_of([] { parse("t,,x\n1,2,3\n", {"t"}); }), "x.csv:1: header column 2 has no name");
  // A numeric first row is not a header.
  EXPECT_EQ(error_of([] { parse("1,2\n3,4\n", {"t"}); }), "x.csv:1: missing required column 't' (the header has: 1,2)");
}

TEST(Csv, HeaderOnlyGivesNoRows) {
  const auto t = parse("t,x\n", {"t"}, {"x"});
  EXPECT_EQ(t.rows(), 0u);
  EXPECT_TRUE(t.col("t").empty());
}

TEST(Csv, ErrorCarriesFileLineField) {
  try {
    parse("t,gx\n1,2\n2,abc\n", {"t", "gx"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "x.csv");
    EXPECT_EQ(e.line(), 3u);
    EXPECT_EQ(e.field(), "gx");
    EXPECT_EQ(e.message(), "not a number: 'abc'");
  }
}

TEST(Csv, TableErrorHelper) {
  const auto t = parse("t,x\n1,2\n\n3,4\n", {"t", "x"});
  EXPECT_STREQ(t.error(1, "x", "too large").what(), "x.csv:4: column 'x': too large");
}

TEST(Csv, ReadFileAndMissingFile) {
  const fs::path d = temp_dir("read");
  const std::string p = (d / "a.csv").string();
  std::ofstream(p) << "t,v\n0.5,1\n1.5,2\n";
  const auto t = read_csv(p, {"t", "v"});
  EXPECT_EQ(t.path, p);
  EXPECT_EQ(t.col("v"), (std::vector<double>{1, 2}));
  const std::string missing = (d / "nope.csv").string();
  EXPECT_EQ(error_of([&] { read_csv(missing, {"t"}); }), missing + ": cannot open file: No such file or directory");
  EXPECT_EQ(error_of([&] { read_csv(d.string(), {"t"}); }), d.string() + ": is a directory, not a file");
  fs::remove_all(d);
}

TEST(Csv, ExampleImuReadTime) {
  const std::string p = std::string(IMUNAV_SOURCE_DIR) + "/examples/rtk-walk/imu.csv";
  const auto t0 = std::chrono::steady_clock::now();
  const auto t = read_csv(p, {"t", "ax", "ay", "az", "gx", "gy", "gz"});
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(t.rows(), 20455u);
  std::printf("[ timing ] read_csv(examples/rtk-walk/imu.csv): %zu rows in %.2f ms\n", t.rows(),
              std::chrono::duration<double, std::milli>(t1 - t0).count());
}
