// The one reader of line-oriented text tables (trajectories, image lists, calibration files): lines with their
// 1-based numbers, fields split by a named rule, numbers parsed with errors that name the file, line and field.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace fslam::base {

enum class FieldSplit {
  kSingleSpace,  // every single ' ' separates, so empty fields are possible (evo's strict TUM reader)
  kWhitespace,   // runs of spaces and tabs
  kTolerant,     // runs of spaces, tabs and commas (the TUM benchmark tools, TUM-style lists)
  kComma,        // every ',' separates, fields trimmed of spaces and tabs (EuRoC csv)
};

std::vector<std::string> split_fields(const std::string& line, FieldSplit split);

// Every line of the file, without a trailing '\r' and without a UTF-8 byte-order mark on the first line.
// An unreadable file is an error "<path>: cannot open file".
std::vector<std::string> read_lines(const std::filesystem::path& path);

bool is_blank(const std::string& line);
// '#' first, or first after spaces and tabs when `after_spaces`.
bool is_comment(const std::string& line, bool after_spaces = true);

struct TableRow {
  std::size_t line = 0;  // 1-based line number in the file
  std::vector<std::string> fields;
};

// The data rows of a file: blank lines and comment lines ('#' after leading spaces) skipped, fields split by `split`.
// A row with fewer than `min_fields` fields is an error "<file>:<line>: expected at least N fields, got M: '<line>'".
std::vector<TableRow> read_table(const std::filesystem::path& path, std::size_t min_fields,
                                 FieldSplit split = FieldSplit::kTolerant);

// Field k (0-based) of a row as a finite number; an error "<file>:<line>: field <k+1> ..." naming the text otherwise.
double parse_number(const std::filesystem::path& path, const TableRow& row, std::size_t k);
double parse_number(const std::string& field, const std::filesystem::path& path, std::size_t line, std::size_t k);

}  // namespace fslam::base
