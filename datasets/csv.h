// A small strict CSV reader for sample files: a header row naming the columns,
// then one row per sample; '#' starts a comment line. Every error names the
// file, the line and the column.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace calib {

struct CsvTable {
  std::string file;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // 1-based line number of each row

  int Column(const std::string& name) const;  // -1 when absent
  // A finite number in row r, column c; throws InputError otherwise.
  double Number(size_t r, int c) const;
  [[noreturn]] void Fail(size_t r, int c, const std::string& message) const;
};

CsvTable ReadCsv(const std::filesystem::path& file);
// Quotes nothing: callers write only numbers and ';'-joined ids.
void WriteCsv(const std::filesystem::path& file,
              const std::vector<std::string>& header,
              const std::vector<std::vector<std::string>>& rows,
              const std::string& comment);

}  // namespace calib
