// The bad-input corpus (tests/bad_inputs/): every case is a folder with the
// files of one hostile (or odd but valid) input and a case.json stating the
// command, the exit code and the words its message must contain (the file and
// the field, or the line). Each case runs on a copy, next to a copy of
// common/ (the valid files the cases break); besides its own expectations every
// case must leave the input files byte for byte as they were, write no output
// when it fails, leave no temporary folder behind, and end with the program's
// own message rather than an abort or a raw library line.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace calib {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string name;
  std::string about;
  std::vector<std::string> args;
  int exit = 0;
  std::vector<std::string> message;
  nlohmann::json make;
};

fs::path CorpusDir() { return test::Source("tests/bad_inputs"); }

std::vector<Case> LoadCases() {
  std::vector<Case> cases;
  for (const fs::directory_entry& e : fs::directory_iterator(CorpusDir())) {
    if (!fs::exists(e.path() / "case.json")) continue;
    const nlohmann::json j = nlohmann::json::parse(test::ReadText(e.path() / "case.json"));
    Case c;
    c.name = e.path().filename().string();
    c.about = j.at("about").get<std::string>();
    c.args = j.at("args").get<std::vector<std::string>>();
    c.exit = j.at("exit").get<int>();
    c.message = j.at("message").get<std::vector<std::string>>();
    if (j.contains("make")) c.make = j.at("make");
    cases.push_back(c);
  }
  std::sort(cases.begin(), cases.end(), [](const Case& a, const Case& b) { return a.name < b.name; });
  return cases;
}

std::string Quoted(const std::string& s) {
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

// The folder given after --out, if any.
std::string OutArgument(const std::vector<std::string>& args) {
  for (size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--out") return args[i + 1];
  }
  return "";
}

bool HasTemporary(const fs::path& dir) {
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().rfind(".calib-tmp", 0) == 0) return true;
  }
  return false;
}

void RunCase(const Case& c, const fs::path& scratch) {
  SCOPED_TRACE(c.name + ": " + c.about);
  const fs::path work = scratch / c.name;
  fs::copy(CorpusDir() / c.name, work, fs::copy_options::recursive);
  fs::remove(work / "case.json");
  if (c.make.contains("sparse")) {
    const fs::path file = work / c.make["sparse"].get<std::string>();
    test::WriteFile(file, "");
    fs::resize_file(file, c.make["bytes"].get<std::uintmax_t>());
  } else if (c.make.contains("nest")) {
    // Deep XML: "@NEST@" in the file becomes `depth` nested elements named
    // `element` (default x).
    const fs::path file = work / c.make["nest"].get<std::string>();
    std::string text = test::ReadText(file);
    const size_t at = text.find("@NEST@");
    ASSERT_NE(at, std::string::npos) << file;
    std::string deep;
    const int depth = c.make["depth"].get<int>();
    const std::string element = c.make.value("element", std::string("x"));
    for (int i = 0; i < depth; ++i) deep += "<" + element + ">";
    for (int i = 0; i < depth; ++i) deep += "</" + element + ">";
    text.replace(at, 6, deep);
    test::WriteFile(file, text);
  } else if (!c.make.is_null() && !c.make.empty()) {
    ADD_FAILURE() << "unknown make entry " << c.make.dump();
  }
  const std::string out_arg = OutArgument(c.args);
  // (error_code forms: an --out beyond NAME_MAX or PATH_MAX is a case too)
  std::error_code ec;
  const bool out_existed = !out_arg.empty() && fs::exists(work / out_arg, ec);
  const std::map<std::string, std::string> before = test::Snapshot(work);

  std::string command = "cd " + Quoted(work.string()) + " && " + CALIB_BINARY;
  for (const std::string& a : c.args) command += " " + Quoted(a);
  const test::Output o = test::RunShell(command);

  EXPECT_EQ(o.code, c.exit) << o.text;
  for (const std::string& m : c.message)
    EXPECT_NE(o.text.find(m), std::string::npos) << "no '" << m << "' in:\n" << o.text;
  for (const char* raw : {"terminate called",
                          "Aborted",
                          "Check failed",
                          "*** ",
                          "Segmentation",
                          "AddressSanitizer",
                          "runtime error:",
                          "json.exception",
                          "filesystem error",
                          "basic_string",
                          "std::",
                          "map::at",
                          "vector::_M"}) {
    EXPECT_EQ(o.text.find(raw), std::string::npos) << "a raw '" << raw << "' line:\n" << o.text;
  }
  // glog's own lines (Ceres' "E20261217 18:13:05 ... file.cc:71] ...").
  EXPECT_FALSE(std::regex_search(o.text, std::regex("(^|\n)[IWEF][0-9]{8} [0-9:.]+ +[0-9]+ [a-z_]+\\.cc:[0-9]+\\]")))
      << "a raw log line:\n"
      << o.text;
  if (c.exit != 0) {
    EXPECT_NE(o.text.find("error: "), std::string::npos) << o.text;
  }
  EXPECT_FALSE(HasTemporary(work)) << "a temporary folder was left behind";

  // Inputs are never touched; a failed command writes nothing.
  std::map<std::string, std::string> after = test::Snapshot(work);
  if (c.exit == 0 && !out_arg.empty() && !out_existed) {
    EXPECT_TRUE(fs::exists(work / out_arg, ec)) << o.text;
    for (auto it = after.begin(); it != after.end();) {
      const bool written = it->first == out_arg || it->first.rfind(out_arg + "/", 0) == 0;
      it = written ? after.erase(it) : std::next(it);
    }
  }
  if (c.exit != 0 && !out_arg.empty() && !out_existed) {
    EXPECT_FALSE(fs::exists(work / out_arg, ec)) << "a failed command left output in " << out_arg;
  }
  EXPECT_EQ(after.size(), before.size()) << "files were added or removed";
  for (const auto& [file, text] : before) {
    EXPECT_TRUE(after.count(file) && after.at(file) == text) << file << " was changed or removed";
  }
}

TEST(BadInputs, EveryCaseEndsAsItsCaseFileStates) {
  const std::vector<Case> cases = LoadCases();
  const fs::path scratch = test::ScratchDir("corpus");
  fs::copy(CorpusDir() / "common", scratch / "common", fs::copy_options::recursive);
  const std::map<std::string, std::string> common = test::Snapshot(scratch / "common");
  for (const Case& c : cases) RunCase(c, scratch);
  EXPECT_EQ(test::Snapshot(scratch / "common"), common) << "a case changed the shared valid files";
}

// The corpus covers what the issue lists: at least 60 failing cases, each kind
// of file, and the odd inputs that are accepted.
TEST(BadInputs, TheCorpusCoversEveryKindOfInput) {
  const std::vector<Case> cases = LoadCases();
  int failing = 0, valid = 0;
  std::set<std::string> prefixes;
  for (const Case& c : cases) {
    (c.exit == 0 ? valid : failing) += 1;
    prefixes.insert(c.name.substr(0, c.name.find('_')));
    if (c.exit != 0) {
      EXPECT_GE(c.message.size(), 1u) << c.name << " states no message";
    }
  }
  EXPECT_GE(failing, 60);
  EXPECT_GE(valid, 5);
  for (const char* p :
       {"job", "robot", "csv", "dataset", "skin", "closed", "planar", "camera", "simulate", "plan", "correct", "cli"}) {
    EXPECT_TRUE(prefixes.count(p)) << "no case for " << p;
  }
}

}  // namespace
}  // namespace calib
