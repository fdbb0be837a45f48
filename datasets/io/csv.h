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
  // A number in [min_value, max_value]; `unit` goes into the message.
  double NumberIn(size_t r, int c, double min_value, double max_value, const char* unit) const;
  [[noreturn]] void Fail(size_t r, int c, const std::string& message) const;
};

// Reads a regular file (see datasets/io/input_files.h). A UTF-8 BOM, CRLF or
// CR-only line ends and blank lines are accepted.
CsvTable ReadCsv(const std::filesystem::path& file);
// A decimal number ("1.5", "-2e-3", "+4"); no hex floats, no spaces.
bool ParseDecimal(const std::string& text, double* x);
// A base-10 integer in [min_value, max_value]; no overflow, no fraction.
bool ParseInteger(const std::string& text, long long min_value, long long max_value, long long* x);
// Quotes nothing: callers write only numbers and ';'-joined ids.
void WriteCsv(const std::filesystem::path& file,
              const std::vector<std::string>& header,
              const std::vector<std::vector<std::string>>& rows,
              const std::string& comment);

}  // namespace calib
