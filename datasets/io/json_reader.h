// Strict reading of user JSON files: every error names the file and the field
// ("job.json: solver.max_iterations: expected an integer >= 1, got -3"), and
// keys that nobody asked for are errors, not no-ops.
#pragma once

#include <filesystem>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/base/errors.h"
#include "models/base/name_table.h"

namespace calib {

// Parses a file (a regular file of bounded size, see datasets/io/input_files.h);
// syntax errors carry the file name and line/column, a key given twice in one
// object and a number out of the double range name the file and the field.
nlohmann::json ReadJsonFile(const std::filesystem::path& file);
// The same for text already read; `file` names it in errors.
nlohmann::json ParseJsonText(const std::string& text, const std::string& file);

// A view of one JSON object that records which keys were read.
class JsonObject {
 public:
  JsonObject(const nlohmann::json& value, std::string file, std::string path);

  bool Has(const std::string& key);
  const nlohmann::json& Raw(const std::string& key);  // required key
  double Number(const std::string& key);
  double Number(const std::string& key, double fallback);
  // A finite number in [min_value, max_value]; `unit` ("m", "rad") goes into errors.
  double NumberIn(const std::string& key, double min_value, double max_value, const std::string& unit);
  double NumberIn(const std::string& key, double fallback, double min_value, double max_value, const std::string& unit);
  // A finite number in (0, max_value].
  double Positive(const std::string& key, double max_value, const std::string& unit);
  double Positive(const std::string& key, double fallback, double max_value, const std::string& unit);
  // A measurement noise: Positive, and at least plausible::kMinSigma.
  double Sigma(const std::string& key, double max_value, const std::string& unit);
  // An integer in [min_value, max_value] (no overflow, no fraction).
  int Int(const std::string& key, int fallback, int min_value, int max_value);
  int Int(const std::string& key, int min_value, int max_value);
  bool Bool(const std::string& key, bool fallback);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& fallback);
  // One of `choices`.
  std::string Choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& choices);
  // One of the names in `table`, as its enum value.
  template <class E>
  E Choice(const std::string& key, E fallback, const NameTable<E>& table) {
    return *table.Find(Choice(key, std::string(table.Name(fallback)), table.Names()));
  }
  template <class E>
  E Choice(const std::string& key, const NameTable<E>& table) {
    const std::string name = String(key);
    if (const std::optional<E> v = table.Find(name)) return *v;
    Fail(key, "expected one of [" + table.List() + "], got \"" + name + "\"");
  }
  std::vector<double> Numbers(const std::string& key, int size);  // size -1: any
  std::vector<std::string> Strings(const std::string& key);
  JsonObject Object(const std::string& key);
  std::vector<JsonObject> Objects(const std::string& key);
  // Errors on any key that was not read.
  void Finish() const;
  // Errors early on any key outside `known` (before expensive work).
  void CheckKeys(const std::vector<std::string>& known) const;

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  std::string Where(const std::string& key) const;
  // This object itself: "job.json: datasets[0]" ("job.json: top level").
  std::string Location() const { return file_ + ": " + (path_.empty() ? "top level" : path_); }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  // where this object is in the file ("" at the top)
  const nlohmann::json& value() const { return value_; }
  std::vector<std::string> Keys() const;

 private:
  const nlohmann::json& value_;
  std::string file_;
  std::string path_;
  std::set<std::string> read_;
};

// A JSON value as errors show it: its type and text (cut at 60 characters).
std::string Describe(const nlohmann::json& value);

// Writes `text` to `file` where it stands (every output goes into a temporary
// folder moved into place whole: datasets/io/output_folder.h); a failure
// throws std::runtime_error with the system's reason.
void WriteTextFile(const std::filesystem::path& file, const std::string& text);
// `j` indented by one, a line end after; a byte that is not UTF-8 (a path
// in another encoding) is written as U+FFFD.
void WriteJsonFile(const std::filesystem::path& file, const nlohmann::json& j);
// `j` on one line, for messages, the same way.
std::string JsonText(const nlohmann::json& j);

}  // namespace calib
