// No command deletes or overwrites what it did not write. Every case runs in a
// scratch folder holding a sentinel file, a job and its dataset: after each
// command they must all be byte-identical, and no temporary may be left.
// Signals are real (sent by this test to the process group, as a terminal
// does); the program waits at a named stage only so that the signal lands
// there (CALIB_TEST_HOLD_AT).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

namespace fs = std::filesystem;
using test::Output;
using test::ReadText;
using test::Snapshot;
using test::Source;
using test::WriteFile;

std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().rfind(".calib-tmp-", 0) == 0) out.push_back(e.path().filename().string());
  }
  return out;
}

// `out` is a refusal: exit code 2 and a message that says `says`.
void ExpectRefused(const Output& out, const std::string& says) {
  EXPECT_EQ(out.code, 2) << out.text;
  EXPECT_NE(out.text.find(says), std::string::npos) << out.text;
}

// A job calibrating r_elbow on the self-touch dataset at `dataset`.
test::JobBuilder Job(const std::string& dataset) { return test::IcubSkinTouchJob(dataset).Free({"r_elbow"}); }

class OutputSafetyTest : public ::testing::Test {
 protected:
  // scratch/sentinel.txt, scratch/j/job.json, scratch/j/data/* (a user's
  // dataset: the bundled self-touch data).
  void SetUp() override {
    dir_ = test::ScratchDir("s");
    WriteFile(dir_ / "sentinel.txt", "irreplaceable measurements\n");
    fs::create_directories(dir_ / "j" / "data");
    for (const char* f : {"dataset.json", "samples.csv", "held_out.csv", "truth.json"}) {
      fs::copy_file(Source("datasets/data/icub_selftouch/") + f, dir_ / "j" / "data" / f);
    }
    Job("data/dataset.json").Write(dir_ / "j");
    before_ = Snapshot(dir_);
  }

  // The inputs and the sentinel are byte-identical, and no temporary is left.
  void ExpectUntouched() const {
    const std::map<std::string, std::string> now = Snapshot(dir_);
    for (const auto& [file, bytes] : before_) {
      auto it = now.find(file);
      ASSERT_NE(it, now.end()) << file << " was deleted";
      EXPECT_EQ(it->second, bytes) << file << " was changed";
    }
    EXPECT_TRUE(Temporaries(dir_).empty());
    EXPECT_TRUE(Temporaries(dir_ / "j").empty());
  }

  // `calib run` of the scratch job in the scratch folder, not --quiet: the
  // notes on what became of earlier outputs are part of what is checked.
  Output Run(const std::string& out, const std::string& job = "j/job.json") const {
    return test::RunShell("cd " + dir_.string() + " && " + CALIB_BINARY + " run " + job + " --out '" + out + "'");
  }

  fs::path dir_;
  std::map<std::string, std::string> before_;
};

TEST_F(OutputSafetyTest, CurrentFolderIsRefused) {
  ExpectRefused(Run("."), "is the current folder");
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, TheDatasetsFolderIsRefused) {
  for (const char* out_dir : {"j/data", "j/data/", "./j/data/."}) {
    ExpectRefused(Run(out_dir), "contains an input of this command");
  }
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, TheJobsFolderAndAnAncestorOfTheInputsAreRefused) {
  EXPECT_EQ(Run("j").code, 2);
  // From elsewhere, the scratch folder is an ancestor of every input.
  const Output out = test::RunShell("cd / && " + std::string(CALIB_BINARY) + " run --quiet " +
                                    (dir_ / "j" / "job.json").string() + " --out " + dir_.string());
  ExpectRefused(out, "contains an input");
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, AnInputFileItselfIsRefused) {
  ExpectRefused(Run("j/data/samples.csv"), "is an input of this command");
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, AFolderOfSomeoneElseIsRefused) {
  fs::create_directories(dir_ / "theirs");
  WriteFile(dir_ / "theirs" / "notes.txt", "mine\n");
  before_ = Snapshot(dir_);
  ExpectRefused(Run("theirs"), "calib did not write (it holds notes.txt)");
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, AnExistingFileIsRefused) {
  ExpectRefused(Run("sentinel.txt"), "exists and is not a folder");
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, RootHomeAndAncestorsAreRefused) {
  fs::create_directories(dir_ / "home" / "user");
  const std::string home = (dir_ / "home" / "user").string();
  for (const std::string& out_dir : {std::string("/"), home, (dir_ / "home").string(), std::string("..")}) {
    const Output out = test::RunShell("cd " + dir_.string() + " && HOME=" + home + " " + CALIB_BINARY +
                                      " run --quiet j/job.json --out " + out_dir);
    EXPECT_EQ(out.code, 2) << out_dir << ": " << out.text;
  }
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, ASymbolicLinkIsRefused) {
  fs::create_directories(dir_ / "real");
  fs::create_directory_symlink(dir_ / "real", dir_ / "link");
  ExpectRefused(Run("link"), "symbolic link");
  EXPECT_TRUE(fs::is_empty(dir_ / "real"));
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, AnEarlierOutputIsReplacedWithOrWithoutATrailingSlash) {
  ASSERT_EQ(Run("out").code, 0);
  const std::string marker = ReadText(dir_ / "out" / ".calib-output.json");
  EXPECT_NE(marker.find("\"command\": \"run\""), std::string::npos) << marker;
  const Output again = Run("out/");
  ASSERT_EQ(again.code, 0) << again.text;
  EXPECT_NE(again.text.find("replaced the earlier output"), std::string::npos) << again.text;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "result.json"));
  // An empty folder is also fine.
  fs::create_directories(dir_ / "empty");
  EXPECT_EQ(Run("empty").code, 0);
  EXPECT_TRUE(fs::exists(dir_ / "empty" / "result.json"));
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, AnEarlierOutputWithAForeignFileIsRefused) {
  ASSERT_EQ(Run("out").code, 0);
  WriteFile(dir_ / "out" / "my_notes.txt", "notes\n");
  fs::create_directories(dir_ / "out" / "my_folder");
  before_ = Snapshot(dir_);
  const Output out = Run("out");
  ExpectRefused(out, "calib did not write (my_notes.txt");
  EXPECT_NE(out.text.find("my_notes.txt"), std::string::npos) << out.text;
  EXPECT_TRUE(fs::is_directory(dir_ / "out" / "my_folder"));
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, ADatasetIsNotReplacedByARun) {
  const Output sim = test::RunShell("cd " + dir_.string() + " && " + CALIB_BINARY +
                                    " simulate --quiet --samples 20 --held_out 5 --robot " +
                                    Source("models/robots/icub_v1.json") + " --out sim");
  ASSERT_EQ(sim.code, 0) << sim.text;
  before_ = Snapshot(dir_);
  ExpectRefused(Run("sim"), "holds a dataset made by `calib simulate`");
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, ALongOutputNameFits) {
  const std::string name(250, 'x');
  const Output out = Run(name);
  ASSERT_EQ(out.code, 0) << out.text;
  EXPECT_TRUE(fs::exists(dir_ / name / "result.json"));
  ASSERT_EQ(Run(name).code, 0);  // and is replaced
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, DevicesFoldersAndFifosAreRefusedAsInputs) {
  for (const char* job : {"/dev/zero", "/dev/urandom", "j"}) {
    const Output out = Run("out", job);
    EXPECT_EQ(out.code, 2) << job << ": " << out.text;
    EXPECT_NE(out.text.find("expected a regular file"), std::string::npos) << out.text;
  }
  Job("/dev/zero").Write(dir_ / "j", "dev.json");
  ExpectRefused(Run("out", "j/dev.json"), "/dev/zero: is a character device");
  ASSERT_EQ(mkfifo((dir_ / "fifo").c_str(), 0644), 0);
  ExpectRefused(Run("out", "fifo"), "FIFO");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  ExpectUntouched();
}

// --- signals -----------------------------------------------------------

class SignalTest : public OutputSafetyTest {
 protected:
  // Runs the job into `out`, holding at `stage`, sends `signal` to the
  // process group once it holds there, and returns the exit code.
  int RunAndSignal(const std::string& stage, int signal, const std::vector<std::string>& extra = {}) {
    const fs::path hold = dir_ / "hold.txt";
    fs::remove(hold);
    std::vector<std::string> args = {"run", "--quiet", "j/job.json", "--out", "out"};
    args.insert(args.end(), extra.begin(), extra.end());
    const pid_t pid = test::StartCalib(
        args, {"CALIB_TEST_HOLD_AT=" + stage, "CALIB_TEST_HOLD_FILE=" + hold.string()}, dir_, dir_ / "log.txt");
    EXPECT_TRUE(test::WaitForFile(hold, 60)) << "never reached " << stage;
    kill(-pid, signal);
    const int code = test::WaitExit(pid);
    log_ = ReadText(dir_ / "log.txt");
    fs::remove(hold);
    fs::remove(dir_ / "log.txt");
    return code;
  }

  // An earlier output to keep: the run's result.json as written by a first run.
  void MakeEarlierOutput() {
    ASSERT_EQ(Run("out").code, 0);
    before_ = Snapshot(dir_);
  }

  std::string log_;
};

// Two runs into one --out at one time: the one that starts writing second
// stops with a message naming the other, which ends with a complete output.
TEST_F(SignalTest, TwoRunsIntoOneOutputEndWithOneCompleteOutputAndAMessage) {
  MakeEarlierOutput();
  const fs::path hold = dir_ / "hold.txt";
  fs::remove(hold);
  const pid_t first = test::StartCalib({"run", "--quiet", "j/job.json", "--out", "out"},
                                       {"CALIB_TEST_HOLD_AT=write", "CALIB_TEST_HOLD_FILE=" + hold.string()},
                                       dir_,
                                       dir_ / "log.txt");
  ASSERT_TRUE(test::WaitForFile(hold, 60)) << "the first run never reached its write";
  const Output second = Run("out");
  EXPECT_EQ(second.code, 2) << second.text;  // a refused output place
  EXPECT_NE(second.text.find("another calib (pid " + std::to_string(first) + ") is writing this output now"),
            std::string::npos)
      << second.text;
  fs::remove(hold);  // lets the first go on
  EXPECT_EQ(test::WaitExit(first), 0) << ReadText(dir_ / "log.txt");
  fs::remove(dir_ / "log.txt");
  const nlohmann::json result = nlohmann::json::parse(ReadText(dir_ / "out/result.json"));
  EXPECT_TRUE(result.contains("parameters"));
  EXPECT_TRUE(Temporaries(dir_).empty());
  EXPECT_EQ(ReadText(dir_ / "sentinel.txt"), "irreplaceable measurements\n");
}

TEST_F(SignalTest, SigtermDuringTheSolveKeepsTheEarlierOutput) {
  MakeEarlierOutput();
  EXPECT_EQ(RunAndSignal("solve", SIGTERM), 143) << log_;
  EXPECT_NE(log_.find("interrupted by SIGTERM while solving"), std::string::npos) << log_;
  ExpectUntouched();  // the earlier out/ included
}

TEST_F(SignalTest, SighupWhileWritingLeavesNoTemporary) {
  MakeEarlierOutput();
  EXPECT_EQ(RunAndSignal("write", SIGHUP), 129) << log_;
  EXPECT_NE(log_.find("interrupted by SIGHUP while writing"), std::string::npos) << log_;
  ExpectUntouched();
}

TEST_F(SignalTest, CtrlCWhileThePlotsAreDrawnIsNotLost) {
  // SIGINT to the whole process group, as from a terminal, while the report's
  // plots are drawn (once a Python subprocess that ignored it; now drawn in
  // process, and the stop is still honoured).
  MakeEarlierOutput();
  EXPECT_EQ(RunAndSignal("plots", SIGINT), 130) << log_;
  EXPECT_NE(log_.find("interrupted by SIGINT while drawing the plots"), std::string::npos) << log_;
  ExpectUntouched();
}

TEST_F(SignalTest, AKilledRunsTemporaryIsRemovedByTheNextRunAndNothingElse) {
  MakeEarlierOutput();
  // Look-alikes the program did not make: no marker, or another target's tag.
  fs::create_directories(dir_ / ".calib-tmp-1-3ef54435");
  WriteFile(dir_ / ".calib-tmp-1-3ef54435" / "keep.txt", "not calib's\n");
  before_ = Snapshot(dir_);
  EXPECT_EQ(RunAndSignal("write", SIGKILL), 128 + SIGKILL);
  std::vector<std::string> left = Temporaries(dir_);
  EXPECT_EQ(left.size(), 2u);  // the look-alike and the killed run's
  const Output next = Run("out");
  ASSERT_EQ(next.code, 0) << next.text;
  EXPECT_NE(next.text.find("left by a killed run"), std::string::npos) << next.text;
  left = Temporaries(dir_);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0], ".calib-tmp-1-3ef54435");
  fs::remove_all(dir_ / left[0]);  // ours to clean, for ExpectUntouched
  before_.erase(".calib-tmp-1-3ef54435/keep.txt");
  before_.erase("out/result.json");  // rewritten by the next run (timings)
  before_.erase("out/report.md");
  before_.erase("out/report.html");
  before_.erase("out/.calib-output.json");
  ExpectUntouched();
}

// A kill at any instant of making the temporary (the folder made, its marker
// not yet or half written) leaves a folder that the next run recognises by its
// name and removes, as it removes a marked one.
TEST_F(SignalTest, AKillWhileTheTemporaryIsMadeLeavesOneTheNextRunRemoves) {
  MakeEarlierOutput();
  // What the killed run left: nothing yet, or the first bytes of its marker
  // (removed), or a file of that name with other bytes (kept: not calib's).
  const std::vector<std::pair<std::string, bool>> leftovers = {
      {"", true}, {"{\n \"program\": \"cal", true}, {"my notes\n", false}};
  for (const auto& [marker, removed] : leftovers) {
    SCOPED_TRACE("marker '" + marker + "'");
    EXPECT_EQ(RunAndSignal("temporary", SIGKILL), 128 + SIGKILL) << log_;
    const std::vector<std::string> left = Temporaries(dir_);
    ASSERT_EQ(left.size(), 1u);
    EXPECT_TRUE(fs::is_empty(dir_ / left[0]));  // killed before the marker
    if (!marker.empty()) WriteFile(dir_ / left[0] / ".calib-partial.json", marker);
    const Output next = Run("out");
    ASSERT_EQ(next.code, 0) << next.text;
    const bool said = next.text.find("removed " + (dir_ / left[0]).string() + " left by a killed run") != std::string::npos;
    EXPECT_EQ(said, removed) << next.text;
    EXPECT_EQ(Temporaries(dir_).empty(), removed);
    if (!removed) {
      EXPECT_EQ(ReadText(dir_ / left[0] / ".calib-partial.json"), marker);
      fs::remove_all(dir_ / left[0]);  // made by this test
    }
  }
  for (const char* f : {"out/result.json", "out/report.md", "out/report.html", "out/.calib-output.json"}) {
    before_.erase(f);  // rewritten by the next runs (timings)
  }
  ExpectUntouched();
}

// A full disk: the message says so and names the output, not the temporary
// (gone by then); exit 1 (a failure, not bad input); nothing is left. Needs a
// small tmpfs, so root (CI runs as root); skipped otherwise.
TEST_F(OutputSafetyTest, AFullDiskSaysSoAndLeavesNothing) {
  const fs::path small = dir_ / "small";
  fs::create_directories(small);
  if (test::RunShell("mount -t tmpfs -o size=24k calib_test_full " + small.string()).code != 0) {
    fs::remove(small);
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root)";
  }
  // Filled during the write (24 kB hold the marker, not the outputs), then
  // full before the run starts (a filler file takes every block).
  for (const bool full_before : {false, true}) {
    SCOPED_TRACE(full_before ? "full before the run" : "filled while writing");
    if (full_before) test::RunShell("cat /dev/zero > " + (small / "filler").string() + " 2> /dev/null");
    const Output out = Run("small/out");
    EXPECT_EQ(out.code, 1) << out.text;
    EXPECT_NE(out.text.find("No space left on device"), std::string::npos) << out.text;
    EXPECT_NE(out.text.find((small / "out").string()), std::string::npos) << out.text;
    EXPECT_EQ(out.text.find(".calib-tmp"), std::string::npos) << out.text;
    EXPECT_TRUE(Temporaries(small).empty());
    EXPECT_FALSE(fs::exists(small / "out"));
  }
  test::RunShell("umount " + small.string());
  fs::remove(small);
  ExpectUntouched();
}

// An empty folder given as --out (a shared, sticky one: 1777) is written into
// and keeps its permissions; it is not called an earlier output.
TEST_F(OutputSafetyTest, AnEmptyFolderKeepsItsPermissions) {
  fs::create_directories(dir_ / "shared");
  ASSERT_EQ(::chmod((dir_ / "shared").c_str(), 01777), 0);
  const Output out = Run("shared");
  ASSERT_EQ(out.code, 0) << out.text;
  struct stat st {};
  ASSERT_EQ(::stat((dir_ / "shared").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 01777u);
  EXPECT_NE(out.text.find("wrote into the empty folder"), std::string::npos) << out.text;
  EXPECT_EQ(out.text.find("earlier output"), std::string::npos) << out.text;
  EXPECT_TRUE(fs::exists(dir_ / "shared" / "result.json"));
  fs::remove_all(dir_ / "shared");  // ours, for ExpectUntouched
  ExpectUntouched();
}

// --- calib correct -------------------------------------------------------

class CorrectTest : public OutputSafetyTest {
 protected:
  void SetUp() override {
    OutputSafetyTest::SetUp();
    // A calibrated robot of the hand-eye kind is not needed: a saved map is,
    // so use the camera model route with the arms robot on raw measurements.
    WriteFile(dir_ / "points.csv",
              "neck_pan1,neck_tilt1,neck_pan2,neck_tilt2,camera_x,camera_y,camera_z\n0,0,0,0,0.1,0.0,1.0\n");
    before_ = Snapshot(dir_);
  }
  Output Correct(const std::string& out, const std::string& more = "") const {
    return test::RunShell("cd " + dir_.string() + " && " + CALIB_BINARY + " correct --points points.csv --robot " +
                          Source("models/robots/arms_robot.json") + " --out '" + out + "' " + more);
  }
};

TEST_F(CorrectTest, WritesANewFile) {
  const Output out = Correct("corrected.csv");
  ASSERT_EQ(out.code, 0) << out.text;
  EXPECT_NE(ReadText(dir_ / "corrected.csv").find("corrected_x"), std::string::npos);
  ExpectUntouched();
}

TEST_F(CorrectTest, NeverOverwritesItsInput) {
  for (const std::string more : {"", "--overwrite"}) {
    ExpectRefused(Correct("points.csv", more), "is an input of this command");
  }
  ExpectUntouched();
}

TEST_F(CorrectTest, ReplacesAnExistingFileOnlyWhenAsked) {
  ExpectRefused(Correct("sentinel.txt"), "pass --overwrite");
  ExpectUntouched();
  WriteFile(dir_ / "old.csv", "old\n");
  ASSERT_EQ(Correct("old.csv", "--overwrite").code, 0);
  EXPECT_NE(ReadText(dir_ / "old.csv").find("corrected_x"), std::string::npos);
}

TEST_F(CorrectTest, AFolderIsNotAnOutputFile) {
  fs::create_directories(dir_ / "folder");
  for (const std::string out_dir : {"folder", "folder/", "/tmp"}) {
    const Output out = Correct(out_dir);
    EXPECT_EQ(out.code, 2) << out_dir << ": " << out.text;
  }
  EXPECT_FALSE(fs::exists("/tmp.tmp"));
  EXPECT_TRUE(fs::is_empty(dir_ / "folder"));
  ExpectUntouched();
}

// --- the simulator and hostile values -------------------------------------

TEST_F(OutputSafetyTest, TheHandEyeScenarioRefusesARobotWithoutArmNeckAndCamera) {
  const Output out =
      test::RunShell("cd " + dir_.string() + " && " + CALIB_BINARY + " simulate --scenario hand_eye --robot " +
                     Source("models/robots/icub_v1.json") + " --out sim");
  ExpectRefused(out, "does not fit the hand_eye scenario");
  EXPECT_FALSE(fs::exists(dir_ / "sim"));
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, FlagsOfAnotherScenarioAndOutOfRangeValuesAreRefused) {
  const std::string robot = " --robot " + Source("models/robots/icub_v1.json");
  for (const std::string& flags : std::vector<std::string>{"--scenario hand_eye --samples 5",
                                                           "--scenario hand_eye --stretch_factor -5",
                                                           "--scenario hand_eye --compliance_factor nan",
                                                           "--samples 2147483647" + robot,
                                                           "--samples 99999999999" + robot,
                                                           "--encoder_sigma_deg inf" + robot,
                                                           "--held_out -1" + robot,
                                                           "--activation_radius_m 0" + robot,
                                                           "--samples" + robot}) {
    const Output out =
        test::RunShell("cd " + dir_.string() + " && " + CALIB_BINARY + " simulate " + flags + " --out sim");
    EXPECT_EQ(out.code, 2) << flags << ": " << out.text;
    EXPECT_NE(out.text.find("--"), std::string::npos) << out.text;  // names the flag
  }
  EXPECT_FALSE(fs::exists(dir_ / "sim"));
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, HostileValuesInDataAndJobsAreRefusedByName) {
  // The first sample row with one cell replaced.
  const std::string csv = ReadText(dir_ / "j" / "data" / "samples.csv");
  const size_t header = csv.find("torso_pitch");
  const size_t first_row = csv.find('\n', header) + 1;
  const size_t end_row = csv.find('\n', first_row);
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
    return out;
  };
  const std::vector<std::string> names = cells(csv.substr(header, first_row - 1 - header));
  const std::vector<std::string> row = cells(csv.substr(first_row, end_row - first_row));
  const size_t taxels = std::find(names.begin(), names.end(), "taxels") - names.begin();
  ASSERT_LT(taxels, row.size());
  auto with = [&](size_t column, const std::string& value) {
    std::string line;
    for (size_t i = 0; i < row.size(); ++i) line += (i ? "," : "") + (i == column ? value : row[i]);
    return line;
  };
  const std::string first_id = row[taxels].substr(0, row[taxels].find(';'));
  struct Case {
    std::string row, message;
  };
  const std::vector<Case> cases = {
      {with(taxels, "4294967297"), "integers from 0 to 2147483647"},
      {with(taxels, first_id + ";" + first_id), "is listed twice"},
      {with(taxels, first_id + ";"), "separated by ';'"},
      {with(0, "0x1p-3"), "expected a decimal number, got '0x1p-3'"},
      {with(0, "nan"), "expected a finite number"},
  };
  for (const Case& c : cases) {
    fs::create_directories(dir_ / "bad");
    for (const char* f : {"dataset.json", "held_out.csv", "truth.json"}) {
      fs::copy_file(dir_ / "j" / "data" / f, dir_ / "bad" / f, fs::copy_options::overwrite_existing);
    }
    WriteFile(dir_ / "bad" / "samples.csv", csv.substr(0, first_row) + c.row + csv.substr(end_row));
    Job("bad/dataset.json").Write(dir_, "bad.json");
    const Output out = Run("out", "bad.json");
    EXPECT_EQ(out.code, 2) << c.row << ": " << out.text;
    EXPECT_NE(out.text.find("samples.csv: line "), std::string::npos) << out.text;
    EXPECT_NE(out.text.find(c.message), std::string::npos) << out.text;
  }
  const std::string job_head = R"({"accept_implausible": true, "robot": ")" + Source("models/robots/icub_v1.json") +
                               R"(", "datasets": [{"kind": "skin_touch", "path": "j/data/dataset.json"}], )";
  const std::vector<Case> jobs = {
      {R"("parameters": {"free": ["r_elbow"]}, "solver": {"max_iterations": 10, "max_iterations": 20}})",
       "solver.max_iterations: key given twice"},
      {R"("parameters": {"free": ["r_elbow"]}, "perturbation": {"fraction": 0.1, "trials": 1000000000}})",
       "perturbation.trials: expected an integer in [1, 1000]"},
      {R"("parameters": {"free": ["r_elbow"]}, "solver": {"function_tolerance": 1e400}})",
       "solver.function_tolerance: number overflow"},
  };
  for (const Case& c : jobs) {
    WriteFile(dir_ / "bad.json", job_head + c.row);
    const Output out = Run("out", "bad.json");
    EXPECT_EQ(out.code, 2) << c.row << ": " << out.text;
    EXPECT_NE(out.text.find("bad.json: " + c.message), std::string::npos) << out.text;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  ExpectUntouched();
}

TEST_F(OutputSafetyTest, FewerResidualsThanParametersAreReported) {
  // One sample (3 residuals) for the 58 values of the seed-like chain.
  const std::string csv = ReadText(dir_ / "j" / "data" / "samples.csv");
  const size_t first_row = csv.find('\n', csv.find("torso_pitch")) + 1;
  fs::create_directories(dir_ / "one");
  for (const char* f : {"dataset.json", "held_out.csv", "truth.json"}) {
    fs::copy_file(dir_ / "j" / "data" / f, dir_ / "one" / f);
  }
  WriteFile(dir_ / "one" / "samples.csv", csv.substr(0, csv.find('\n', first_row) + 1));
  test::IcubSkinTouchJob("one/dataset.json")
      .Free({"r_*", "l_shoulder_*", "l_elbow", "l_wrist_prosup"})
      .Fixed({"r_eye_*"})
      .Write(dir_, "one.json");
  ExpectRefused(Run("out", "one.json"), "give 3 residuals for 58 free parameters");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  const Output analyze =
      test::RunShell("cd " + dir_.string() + " && " + CALIB_BINARY + " analyze --quiet one.json --out an");
  ASSERT_EQ(analyze.code, 0) << analyze.text;
  EXPECT_NE(analyze.text.find("only 3 residuals for 58 free parameters"), std::string::npos) << analyze.text;
  nlohmann::json id = nlohmann::json::parse(ReadText(dir_ / "an" / "identifiability.json"));
  EXPECT_LE(id["rank"].get<int>(), 3);
  EXPECT_EQ(id["singular_values"].size(), 58u);
  ExpectUntouched();
}

}  // namespace
}  // namespace calib
