// `calib tables` on runs a user has: a folder of run folders of any job, runs
// of one job told apart, folders that are not runs named and skipped, and a
// result.json that is damaged or lacks a key named with its file and run.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "tests/test_util.h"

namespace calib {
namespace {

using test::Calib;
using test::Output;
using test::Source;

class TablesTest : public ::testing::Test {
 protected:
  // One run of the tracker example (a URDF robot, not the seed's DH chain), made once.
  static void SetUpTestSuite() {
    run_ = new std::filesystem::path(std::filesystem::path(::testing::TempDir()) /
                                     ("calib_tables_run_" + std::to_string(getpid())));
    std::filesystem::remove_all(*run_);
    const Output o = Calib("run --quiet " + Source("examples/tracker/ur5_urdf.json") + " --out " + run_->string());
    ASSERT_EQ(o.code, 0) << o.text;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(*run_); }

  // A copy of the run as `dir`/`name`.
  static std::filesystem::path CopyRun(const std::filesystem::path& dir, const std::string& name) {
    std::filesystem::create_directories(dir / name);
    std::filesystem::copy_file(*run_ / "result.json", dir / name / "result.json");
    return dir / name;
  }
  static nlohmann::json Result(const std::filesystem::path& run) {
    return nlohmann::json::parse(test::ReadText(run / "result.json"));
  }
  static std::filesystem::path* run_;
};
std::filesystem::path* TablesTest::run_ = nullptr;

TEST_F(TablesTest, AFolderOfRunsOfAnyJob) {
  const auto dir = test::ScratchDir("runs");
  CopyRun(dir, "first");
  CopyRun(dir, "second");
  std::filesystem::create_directories(dir / "an_analysis");  // not a run: named, not read
  test::WriteFile(dir / "notes.txt", "a file beside the runs");
  const Output o = Calib("tables " + dir.string());
  ASSERT_EQ(o.code, 0) << o.text;
  EXPECT_NE(o.text.find("Table II"), std::string::npos) << o.text;
  // Two runs of one job, told apart by their folders.
  EXPECT_NE(o.text.find("| ur5_urdf (first) | 1 | "), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("| ur5_urdf (second) | 1 | "), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("note: " + (dir / "an_analysis").string() + ": no result.json"), std::string::npos) << o.text;
  // The URDF chain is not in DH: Table I says so instead of failing.
  EXPECT_NE(o.text.find("Table I: not shown: joint 'shoulder_pan_joint' of run 'ur5_urdf (first)' is not in DH"),
            std::string::npos)
      << o.text;
  // --quiet: the tables alone.
  const Output quiet = Calib("tables --quiet " + dir.string());
  EXPECT_EQ(quiet.code, 0);
  EXPECT_EQ(quiet.text.find("note:"), std::string::npos) << quiet.text;
}

TEST_F(TablesTest, ARunWithoutATruthShowsDashes) {
  const auto dir = test::ScratchDir("notruth");
  const auto run = CopyRun(dir, "real");
  nlohmann::json r = Result(run);
  for (nlohmann::json& t : r["trials"]) {
    for (const char* phase : {"before", "after"}) {
      t[phase].erase("held_out");
      t[phase].erase("parameter_error");
    }
  }
  test::WriteFile(run / "result.json", r.dump());
  const Output o = Calib("tables " + run.string());
  ASSERT_EQ(o.code, 0) << o.text;
  EXPECT_NE(o.text.find("| - | - | - → - | - → - |"), std::string::npos) << o.text;
}

TEST_F(TablesTest, AnEmptyFolderSaysThereIsNoRun) {
  const auto dir = test::ScratchDir("empty");
  const Output o = Calib("tables " + dir.string());
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_NE(o.text.find(dir.string() + ": no result.json in it, nor in any of the 0 folders directly inside it"),
            std::string::npos)
      << o.text;
}

TEST_F(TablesTest, ABrokenResultNamesItsFile) {
  const auto dir = test::ScratchDir("broken");
  const auto run = CopyRun(dir, "run");
  const std::string text = test::ReadText(run / "result.json");
  test::WriteFile(run / "result.json", text.substr(0, text.size() / 2));  // cut off mid-write
  const Output o = Calib("tables " + dir.string());
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_NE(o.text.find((run / "result.json").string()), std::string::npos) << o.text;
  EXPECT_EQ(o.text.find("map::at"), std::string::npos) << o.text;
}

// A key a table reads, missing: the file, the run and the key.
TEST_F(TablesTest, AMissingKeyIsNamedWithItsFileAndRun) {
  const auto dir = test::ScratchDir("missing");
  const auto run = CopyRun(dir, "run");
  nlohmann::json r = Result(run);
  r["trials"][0]["after"]["held_out"].erase("mean_m");
  test::WriteFile(run / "result.json", r.dump());
  const Output o = Calib("tables " + run.string());
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_NE(
      o.text.find((run / "result.json").string() + ": run 'ur5_urdf': trials[0].after.held_out.mean_m is missing"),
      std::string::npos)
      << o.text;
  // A seed-002 evaluation without its numbers.
  r = Result(CopyRun(dir, "hand_eye"));
  r["evaluation"] = {{"protocol", "seed2_top_down"}, {"tests", 3}};
  test::WriteFile(dir / "hand_eye" / "result.json", r.dump());
  const Output e = Calib("tables " + (dir / "hand_eye").string());
  EXPECT_EQ(e.code, 2) << e.text;
  EXPECT_NE(e.text.find((dir / "hand_eye" / "result.json").string() + ": run 'ur5_urdf': the seed-002 table reads"),
            std::string::npos)
      << e.text;
  EXPECT_TRUE(std::regex_search(e.text, std::regex("lacks: key '(uncalibrated|knn|parametric|hybrid)_m' not found")))
      << e.text;
}

}  // namespace
}  // namespace calib
