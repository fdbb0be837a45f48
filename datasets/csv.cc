#include "datasets/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "calib/json_util.h"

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
  throw InputError(file + ": line " + std::to_string(lines[r]) + ", column '" + header[c] +
                   "': " + message);
}

double CsvTable::Number(size_t r, int c) const {
  const std::string& cell = rows[r][c];
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end != cell.c_str() + cell.size() || errno == ERANGE) {
    Fail(r, c, "expected a number, got '" + cell + "'");
  }
  if (!std::isfinite(x)) Fail(r, c, "expected a finite number, got '" + cell + "'");
  return x;
}

CsvTable ReadCsv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open file");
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
                       std::to_string(table.header.size()) + " columns, got " +
                       std::to_string(cells.size()));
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
