#include "fslam/base/text_table.h"

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "fslam/util/check.h"

namespace fslam::base {

std::vector<std::string> split_fields(const std::string& line, FieldSplit split) {
  std::vector<std::string> fields;
  if (split == FieldSplit::kSingleSpace || split == FieldSplit::kComma) {
    const char separator = split == FieldSplit::kSingleSpace ? ' ' : ',';
    std::size_t start = 0;
    while (true) {
      const std::size_t end = line.find(separator, start);
      std::string field = line.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (split == FieldSplit::kComma) {
        const std::size_t a = field.find_first_not_of(" \t");
        const std::size_t b = field.find_last_not_of(" \t");
        field = a == std::string::npos ? std::string() : field.substr(a, b - a + 1);
      }
      fields.push_back(field);
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return fields;
  }
  const char* separators = split == FieldSplit::kWhitespace ? " \t" : " \t,";
  std::size_t pos = line.find_first_not_of(separators);
  while (pos != std::string::npos) {
    const std::size_t end = line.find_first_of(separators, pos);
    fields.push_back(line.substr(pos, end == std::string::npos ? std::string::npos : end - pos));
    pos = end == std::string::npos ? std::string::npos : line.find_first_not_of(separators, end);
  }
  return fields;
}

std::vector<std::string> read_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  FSLAM_CHECK(in.good(), path.string(), ": cannot open file");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
  }
  if (!lines.empty() && lines[0].compare(0, 3, "\xEF\xBB\xBF") == 0) lines[0].erase(0, 3);
  return lines;
}

bool is_blank(const std::string& line) {
  return line.find_first_not_of(" \t") == std::string::npos;
}

bool is_comment(const std::string& line, bool after_spaces) {
  if (!after_spaces) return !line.empty() && line[0] == '#';
  const std::size_t first = line.find_first_not_of(" \t");
  return first != std::string::npos && line[first] == '#';
}

std::vector<TableRow> read_table(const std::filesystem::path& path, std::size_t min_fields, FieldSplit split) {
  const std::vector<std::string> lines = read_lines(path);
  std::vector<TableRow> rows;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (is_blank(lines[i]) || is_comment(lines[i])) continue;
    TableRow row{i + 1, split_fields(lines[i], split)};
    FSLAM_CHECK(row.fields.size() >= min_fields, path.string(), ":", row.line, ": expected at least ", min_fields,
                " fields, got ", row.fields.size(), ": '", lines[i], "'");
    rows.push_back(std::move(row));
  }
  return rows;
}

double parse_number(const std::string& field, const std::filesystem::path& path, std::size_t line, std::size_t k) {
  FSLAM_CHECK(!field.empty(), path.string(), ":", line, ": field ", k + 1,
              " is empty (two separators in a row or a trailing separator?)");
  const char* begin = field.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  FSLAM_CHECK(end != begin && *end == '\0', path.string(), ":", line, ": field ", k + 1, " '", field,
              "' is not a number");
  FSLAM_CHECK(std::isfinite(value), path.string(), ":", line, ": field ", k + 1, " '", field, "' is not finite");
  return value;
}

double parse_number(const std::filesystem::path& path, const TableRow& row, std::size_t k) {
  FSLAM_CHECK(k < row.fields.size(), path.string(), ":", row.line, ": missing field ", k + 1);
  return parse_number(row.fields[k], path, row.line, k);
}

}  // namespace fslam::base
