#include "datasets/io/csv.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"

namespace calib {
namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

}  // namespace

int CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return static_cast<int>(i);
  }
  return -1;
}

void CsvTable::Fail(size_t r, int c, const std::string& message) const {
  throw InputError(file + ": line " + std::to_string(lines[r]) + ", column '" + header[c] + "': " + message);
}

double CsvTable::Number(size_t r, int c) const {
  const std::string& cell = rows[r][c];
  double x = 0;
  if (!ParseDecimal(cell, &x)) Fail(r, c, "expected a decimal number, got '" + cell + "'");
  if (!std::isfinite(x)) Fail(r, c, "expected a finite number, got '" + cell + "'");
  return x;
}

double CsvTable::NumberIn(size_t r, int c, double min_value, double max_value, const char* unit) const {
  const double x = Number(r, c);
  if (!(x >= min_value && x <= max_value)) {
    char msg[160];
    std::snprintf(msg,
                  sizeof msg,
                  "expected a number in [%g, %g]%s%s, got '%s'",
                  min_value,
                  max_value,
                  unit[0] ? " " : "",
                  unit,
                  rows[r][c].c_str());
    Fail(r, c, msg);
  }
  return x;
}

bool ParseDecimal(const std::string& text, double* x) {
  // Plain decimal or scientific notation only: from_chars takes no hex floats,
  // and a leading '+' is allowed by hand.
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end) return false;
  const auto [ptr, ec] = std::from_chars(begin, end, *x, std::chars_format::general);
  return ec == std::errc() && ptr == end;
}

bool ParseInteger(const std::string& text, long long min_value, long long max_value, long long* x) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end) return false;
  const auto [ptr, ec] = std::from_chars(begin, end, *x, 10);
  return ec == std::errc() && ptr == end && *x >= min_value && *x <= max_value;
}

CsvTable ReadCsv(const std::filesystem::path& file) {
  std::string text = ReadInputFile(file);
  // A UTF-8 byte-order mark is dropped; CRLF and CR-only line ends are lines.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r') text[i] = (i + 1 < text.size() && text[i + 1] == '\n') ? ' ' : '\n';
  }
  if (text.find('\0') != std::string::npos) {
    throw InputError(file.string() + ": holds NUL bytes: not a text (CSV) file");
  }
  std::istringstream in(text);
  CsvTable table;
  table.file = file.string();
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> cells = Split(trimmed);
    if (table.header.empty()) {
      std::set<std::string> seen;
      for (const std::string& h : cells) {
        if (h.empty() || !seen.insert(h).second) {
          throw InputError(table.file + ": line " + std::to_string(number) +
                           ": header has an empty or repeated column name '" + h + "'");
        }
      }
      table.header = cells;
      continue;
    }
    if (cells.size() != table.header.size()) {
      throw InputError(table.file + ": line " + std::to_string(number) + ": expected " +
                       std::to_string(table.header.size()) + " columns, got " + std::to_string(cells.size()));
    }
    table.rows.push_back(std::move(cells));
    table.lines.push_back(number);
  }
  if (table.header.empty()) throw InputError(table.file + ": empty file (no header row)");
  return table;
}

void WriteCsv(const std::filesystem::path& file,
              const std::vector<std::string>& header,
              const std::vector<std::vector<std::string>>& rows,
              const std::string& comment) {
  std::ostringstream out;
  if (!comment.empty()) out << "# " << comment << "\n";
  for (size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
  out << "\n";
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << row[i];
    out << "\n";
  }
  WriteTextFile(file, out.str());
}

}  // namespace calib
