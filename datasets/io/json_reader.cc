#include "datasets/io/json_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>

#include "datasets/io/input_files.h"
#include "models/base/plausible.h"

namespace calib {

namespace {

constexpr int kMaxJsonDepth = 64;

// Tracks where the parser is ("solver.loss.type", "datasets[1]") so that a
// key given twice, or a number too large, can be named.
class JsonPathTracker {
 public:
  explicit JsonPathTracker(std::string file) : file_(std::move(file)) {}

  bool operator()(int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        // No file of ours nests deeper than a few levels; a hostile one could
        // nest deep enough to exhaust the stack of code that walks the tree.
        if (depth >= kMaxJsonDepth) {
          throw InputError(file_ + ": nested deeper than " + std::to_string(kMaxJsonDepth) +
                           " levels (not a file of this program's formats)");
        }
        frames_.push_back({event == E::array_start, ChildName(), 0, {}, ""});
        break;
      case E::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) {
          throw InputError(file_ + ": " + Path() + ": key given twice in one object (only one value may be given)");
        }
        break;
      }
      case E::object_end:
      case E::array_end:
        frames_.pop_back();
        Advance();
        break;
      case E::value:
        Advance();
        break;
    }
    return true;
  }

  // The field being read: "solver.max_iterations", "top level".
  std::string Path() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (!f.name.empty()) p += (p.empty() || f.name[0] == '[' ? "" : ".") + f.name;
    }
    if (!frames_.empty() && !frames_.back().array && !frames_.back().key.empty()) {
      p += (p.empty() ? "" : ".") + frames_.back().key;
    }
    return p.empty() ? "top level" : p;
  }

 private:
  struct Frame {
    bool array;
    std::string name;  // this container's name in its parent
    int count;         // array: elements read so far
    std::set<std::string> keys;
    std::string key;  // object: the key being read
  };
  std::string ChildName() const {
    if (frames_.empty()) return "";
    const Frame& f = frames_.back();
    return f.array ? "[" + std::to_string(f.count) + "]" : f.key;
  }
  void Advance() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().count;
  }
  std::string file_;
  std::vector<Frame> frames_;
};

}  // namespace

namespace {

// No key or string of a JSON input holds NUL: a name or path would be cut
// there by the system (what `where` leads to names it).
void RefuseNul(const nlohmann::json& j, const std::string& file, const std::string& where) {
  const auto fail = [&](std::string at) {
    // The NUL itself would cut the message where it stands.
    for (size_t k = at.find('\0'); k != std::string::npos; k = at.find('\0', k)) at.replace(k, 1, "\\u0000");
    throw InputError(file + ": " + (at.empty() ? std::string("(top level)") : at) + ": holds a NUL byte (\\u0000)");
  };
  if (j.is_string()) {
    if (j.get_ref<const std::string&>().find('\0') != std::string::npos) fail(where);
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string at = where.empty() ? it.key() : where + "." + it.key();
      if (it.key().find('\0') != std::string::npos) fail(at);
      RefuseNul(it.value(), file, at);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) RefuseNul(j[i], file, where + "[" + std::to_string(i) + "]");
  }
}

}  // namespace

nlohmann::json ParseJsonText(const std::string& text, const std::string& file) {
  JsonPathTracker tracker(file);
  try {
    nlohmann::json j = nlohmann::json::parse(text, std::ref(tracker));
    RefuseNul(j, file, "");
    return j;
  } catch (const nlohmann::json::parse_error& e) {
    // "[json.exception.parse_error.101] parse error at line 3, column 1: ..."
    // without the library's tag.
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (what.rfind("[json.exception", 0) == 0 && bracket != std::string::npos) what = what.substr(bracket + 2);
    throw InputError(file + ": malformed JSON: " + what);
  } catch (const nlohmann::json::out_of_range& e) {
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    throw InputError(file + ": " + tracker.Path() + ": " + what + " (out of the range of a double)");
  }
}

nlohmann::json ReadJsonFile(const std::filesystem::path& file) {
  return ParseJsonText(ReadInputFile(file), file.string());
}

std::string Describe(const nlohmann::json& value) {
  std::string text = JsonText(value);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return std::string(value.type_name()) + " " + text;
}

JsonObject::JsonObject(const nlohmann::json& value, std::string file, std::string path)
    : value_(value), file_(std::move(file)), path_(std::move(path)) {
  if (!value_.is_object()) {
    throw InputError(file_ + ": " + (path_.empty() ? "top level" : path_) + ": expected an object, got " +
                     Describe(value_));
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

double JsonObject::Number(const std::string& key, double fallback) { return Has(key) ? Number(key) : fallback; }

namespace {

std::string Bound(double x, const std::string& unit) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf + (unit.empty() ? "" : " " + unit);
}

}  // namespace

double JsonObject::NumberIn(const std::string& key, double min_value, double max_value, const std::string& unit) {
  const nlohmann::json& v = Raw(key);
  const double x = Number(key);
  if (!(x >= min_value && x <= max_value)) {
    Fail(key,
         "expected a number in [" + Bound(min_value, "") + ", " + Bound(max_value, unit) + "], got " + Describe(v));
  }
  return x;
}

double JsonObject::NumberIn(
    const std::string& key, double fallback, double min_value, double max_value, const std::string& unit) {
  return Has(key) ? NumberIn(key, min_value, max_value, unit) : fallback;
}

double JsonObject::Positive(const std::string& key, double max_value, const std::string& unit) {
  const nlohmann::json& v = Raw(key);
  const double x = Number(key);
  if (!(x > 0 && x <= max_value)) {
    Fail(key, "expected a positive number up to " + Bound(max_value, unit) + ", got " + Describe(v));
  }
  return x;
}

double JsonObject::Positive(const std::string& key, double fallback, double max_value, const std::string& unit) {
  return Has(key) ? Positive(key, max_value, unit) : fallback;
}

double JsonObject::Sigma(const std::string& key, double max_value, const std::string& unit) {
  const double x = Positive(key, max_value, unit);
  if (x < plausible::kMinSigma) Fail(key, plausible::SigmaRule() + " (got " + Describe(Raw(key)) + ")");
  return x;
}

int JsonObject::Int(const std::string& key, int min_value, int max_value) {
  const nlohmann::json& v = Raw(key);
  bool in_range = false;
  long long x = 0;
  if (v.is_number_unsigned()) {
    const unsigned long long u = v.get<unsigned long long>();
    in_range = u <= static_cast<unsigned long long>(std::max(max_value, 0));
    x = in_range ? static_cast<long long>(u) : 0;
    in_range = in_range && x >= min_value;
  } else if (v.is_number_integer()) {
    x = v.get<long long>();
    in_range = x >= min_value && x <= max_value;
  }
  if (!in_range) {
    Fail(key,
         "expected an integer in [" + std::to_string(min_value) + ", " + std::to_string(max_value) + "], got " +
             Describe(v));
  }
  return static_cast<int>(x);
}

int JsonObject::Int(const std::string& key, int fallback, int min_value, int max_value) {
  return Has(key) ? Int(key, min_value, max_value) : fallback;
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
  const std::string expected = size < 0 ? "an array of numbers" : "an array of " + std::to_string(size) + " numbers";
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
  // Written where it stands: every output goes into a temporary folder that
  // is moved into place whole (datasets/io/output_folder.h). A failed write is
  // not bad input: a full disk says so ("No space left on device").
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (!out) throw std::runtime_error(file.string() + ": cannot write file: " + std::strerror(errno));
  const bool wrote = std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fflush(out) == 0;
  const int error = errno;
  const bool closed = std::fclose(out) == 0;
  if (!wrote || !closed) {
    throw std::runtime_error(file.string() + ": cannot write file: " + std::strerror(wrote ? errno : error));
  }
}

}  // namespace calib

namespace calib {

void WriteJsonFile(const std::filesystem::path& file, const nlohmann::json& j) {
  WriteTextFile(file, j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

std::string JsonText(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

}  // namespace calib
