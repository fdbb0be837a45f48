#include "calib/json_util.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace calib {

nlohmann::json ReadJsonFile(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file.string() + ": malformed JSON: " + e.what());
  }
}

std::string Describe(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return std::string(value.type_name()) + " " + text;
}

JsonObject::JsonObject(const nlohmann::json& value, std::string file, std::string path)
    : value_(value), file_(std::move(file)), path_(std::move(path)) {
  if (!value_.is_object()) {
    throw InputError(file_ + ": " + (path_.empty() ? "top level" : path_) +
                     ": expected an object, got " + Describe(value_));
  }
}

std::string JsonObject::Where(const std::string& key) const {
  return file_ + ": " + (path_.empty() ? key : path_ + "." + key);
}

void JsonObject::Fail(const std::string& key, const std::string& message) const {
  throw InputError(Where(key) + ": " + message);
}

bool JsonObject::Has(const std::string& key) {
  read_.insert(key);
  return value_.contains(key);
}

const nlohmann::json& JsonObject::Raw(const std::string& key) {
  if (!Has(key)) Fail(key, "missing required field");
  return value_.at(key);
}

double JsonObject::Number(const std::string& key) {
  const nlohmann::json& v = Raw(key);
  if (!v.is_number()) Fail(key, "expected a number, got " + Describe(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) Fail(key, "expected a finite number");
  return x;
}

double JsonObject::Number(const std::string& key, double fallback) {
  return Has(key) ? Number(key) : fallback;
}

int JsonObject::Int(const std::string& key, int min_value) {
  const nlohmann::json& v = Raw(key);
  if (!v.is_number_integer() || v.get<long long>() < min_value ||
      v.get<long long>() > 1000000000LL) {
    Fail(key, "expected an integer >= " + std::to_string(min_value) + ", got " + Describe(v));
  }
  return v.get<int>();
}

int JsonObject::Int(const std::string& key, int fallback, int min_value) {
  return Has(key) ? Int(key, min_value) : fallback;
}

bool JsonObject::Bool(const std::string& key, bool fallback) {
  if (!Has(key)) return fallback;
  const nlohmann::json& v = value_.at(key);
  if (!v.is_boolean()) Fail(key, "expected true or false, got " + Describe(v));
  return v.get<bool>();
}

std::string JsonObject::String(const std::string& key) {
  const nlohmann::json& v = Raw(key);
  if (!v.is_string()) Fail(key, "expected a string, got " + Describe(v));
  return v.get<std::string>();
}

std::string JsonObject::String(const std::string& key, const std::string& fallback) {
  return Has(key) ? String(key) : fallback;
}

std::string JsonObject::Choice(const std::string& key,
                               const std::string& fallback,
                               const std::vector<std::string>& choices) {
  const std::string s = String(key, fallback);
  for (const std::string& c : choices) {
    if (s == c) return s;
  }
  std::string list;
  for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
  Fail(key, "expected one of [" + list + "], got \"" + s + "\"");
}

std::vector<double> JsonObject::Numbers(const std::string& key, int size) {
  const nlohmann::json& v = Raw(key);
  const std::string expected =
      size < 0 ? "an array of numbers" : "an array of " + std::to_string(size) + " numbers";
  if (!v.is_array() || (size >= 0 && static_cast<int>(v.size()) != size)) {
    Fail(key, "expected " + expected + ", got " + Describe(v));
  }
  std::vector<double> out;
  for (const nlohmann::json& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      Fail(key, "expected " + expected + ", got " + Describe(v));
    }
    out.push_back(x.get<double>());
  }
  return out;
}

std::vector<std::string> JsonObject::Strings(const std::string& key) {
  const nlohmann::json& v = Raw(key);
  if (!v.is_array()) Fail(key, "expected an array of strings, got " + Describe(v));
  std::vector<std::string> out;
  for (const nlohmann::json& x : v) {
    if (!x.is_string()) Fail(key, "expected an array of strings, got " + Describe(v));
    out.push_back(x.get<std::string>());
  }
  return out;
}

JsonObject JsonObject::Object(const std::string& key) {
  return JsonObject(Raw(key), file_, path_.empty() ? key : path_ + "." + key);
}

std::vector<JsonObject> JsonObject::Objects(const std::string& key) {
  const nlohmann::json& v = Raw(key);
  if (!v.is_array()) Fail(key, "expected an array of objects, got " + Describe(v));
  std::vector<JsonObject> out;
  const std::string base = path_.empty() ? key : path_ + "." + key;
  for (size_t i = 0; i < v.size(); ++i) {
    out.emplace_back(v[i], file_, base + "[" + std::to_string(i) + "]");
  }
  return out;
}

std::vector<std::string> JsonObject::Keys() const {
  std::vector<std::string> keys;
  for (auto it = value_.begin(); it != value_.end(); ++it) keys.push_back(it.key());
  return keys;
}

void JsonObject::Finish() const {
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (read_.count(it.key()) == 0) {
      std::string known;
      for (const std::string& k : read_) known += (known.empty() ? "" : ", ") + k;
      Fail(it.key(), "unknown key (known keys here: " + known + ")");
    }
  }
}

void JsonObject::CheckKeys(const std::vector<std::string>& known) const {
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      Fail(it.key(), "unknown key (known keys here: " + list + ")");
    }
  }
}

void WriteTextFile(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw InputError(file.string() + ": cannot write file");
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace calib
