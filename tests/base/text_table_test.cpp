#include "fslam/base/text_table.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "base_test_support.h"
#include "fslam/util/check.h"

namespace fslam::base {
namespace {

using testing::make_temp_dir;
using testing::write_file;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(TextTable, EverySplitRuleSeparatesAsDocumented) {
  using V = std::vector<std::string>;
  EXPECT_EQ(split_fields("1  2\t3,4 ", FieldSplit::kTolerant), (V{"1", "2", "3", "4"}));
  EXPECT_EQ(split_fields("1  2\t3,4 ", FieldSplit::kWhitespace), (V{"1", "2", "3,4"}));
  EXPECT_EQ(split_fields("1  2 ", FieldSplit::kSingleSpace), (V{"1", "", "2", ""}));
  EXPECT_EQ(split_fields(" 1 , 2,,3", FieldSplit::kComma), (V{"1", "2", "", "3"}));
  EXPECT_EQ(split_fields("", FieldSplit::kTolerant), V{});
}

TEST(TextTable, RowsKeepTheirLineNumbersAndSkipCommentsAndBlankLines) {
  const auto dir = make_temp_dir("table");
  const auto path = write_file(dir / "t.txt", "\xEF\xBB\xBF# header\r\n\n  # indented\n1 2 3\r\n\t\n4,5,6\n");
  const std::vector<TableRow> rows = read_table(path, 3);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].line, 4u);
  EXPECT_EQ(rows[1].line, 6u);
  EXPECT_EQ(rows[1].fields, (std::vector<std::string>{"4", "5", "6"}));
  EXPECT_EQ(parse_number(path, rows[1], 2), 6.0);
  EXPECT_EQ(read_lines(path)[0], "# header");  // byte-order mark and '\r' gone
}

TEST(TextTable, ErrorsNameTheFileTheLineAndTheField) {
  const auto dir = make_temp_dir("table_errors");
  const auto path = write_file(dir / "bad.txt", "1 2\n1 x inf\n");
  EXPECT_NE(error_of([&] { read_table(path, 3); }).find("bad.txt:1: expected at least 3 fields, got 2: '1 2'"),
            std::string::npos);
  const std::vector<TableRow> rows = read_table(path, 2);
  EXPECT_NE(error_of([&] { parse_number(path, rows[1], 1); }).find("bad.txt:2: field 2 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_number(path, rows[1], 2); }).find("bad.txt:2: field 3 'inf' is not finite"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_number(path, rows[1], 3); }).find("bad.txt:2: missing field 4"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_number("", path, 9, 0); }).find("bad.txt:9: field 1 is empty"), std::string::npos);
  EXPECT_NE(error_of([&] { read_lines(dir / "missing.txt"); }).find("missing.txt: cannot open file"),
            std::string::npos);
}

}  // namespace
}  // namespace fslam::base
