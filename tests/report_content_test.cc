// What a person reads in report.md: a verdict first (what improved, how far
// to trust it, what the data could not determine, warnings by what they
// cost), units that fit each table, implausible estimates flagged with the
// direction that let them drift, a variance factor far from 1 called a
// misfit, the seed-002 evaluation table, and no internal message.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "calib/analysis/findings.h"
#include "calib/engine/job.h"
#include "calib/report/output.h"
#include "models/base/quantity.h"
#include "models/base/reporter.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

// Every one of `parts` is in `text` (ExpectFound), or none is (ExpectNotFound).
void ExpectFound(const std::string& text, const std::vector<std::string>& parts) {
  for (const std::string& part : parts) EXPECT_NE(text.find(part), std::string::npos) << part;
}
void ExpectNotFound(const std::string& text, const std::vector<std::string>& parts) {
  for (const std::string& part : parts) EXPECT_EQ(text.find(part), std::string::npos) << part;
}

TEST(ReportContent, UnitsFitTheirTables) {
  EXPECT_STREQ(LengthUnit(3e-5).name, "µm");
  EXPECT_STREQ(LengthUnit(0.004).name, "mm");
  EXPECT_STREQ(LengthUnit(1.3).name, "m");
  EXPECT_STREQ(AngleUnit(0.002).name, "mrad");
  EXPECT_STREQ(AngleUnit(0.2).name, "deg");
  EXPECT_DOUBLE_EQ(AngleUnit(0.2).scale, 180.0 / M_PI);
}

// Seed 002, Exp 1: its report used to print neck_pan2.d at -1.32 m and a
// variance factor of 26.3 without comment.
TEST(ReportContent, TheSeed2ReportFlagsItsDriftAndItsMisfitAndShowsTheEvaluation) {
  const std::filesystem::path dir = test::ScratchDir("seed2");
  const nlohmann::json result = test::RunJobResult(Source("examples/seed2/exp1.json"), dir / "out");
  ASSERT_TRUE(result.contains("implausible_estimates"));
  EXPECT_NE(result["implausible_estimates"].dump().find("neck_pan2.d moved 1."), std::string::npos);
  ExpectFound(test::ReadText(dir / "out/report.md"),
              {"Model misfit: variance factor 26.",
               "neck_pan2.d ⚠",
               "neck_pan2.d moved 1.",
               "it drifted along a direction the data hardly see: moving",
               "## End-effector error [mm]",
               "Hand-eye evaluation (protocol of the JPL ARM-S study)",
               // the evaluation table's rows
               "| uncalibrated |",
               "| kNN map |",
               "| parametric |",
               "| hybrid |"});
  const std::string html = test::ReadText(dir / "out/report.html");
  EXPECT_NE(html.find("Hand-eye evaluation (protocol of the JPL ARM-S study)"), std::string::npos);
  EXPECT_NE(html.find("<td>hybrid</td>"), std::string::npos);
}

// The tracker example fits to its noise: no misfit, no flag; lengths in the
// unit of their changes.
TEST(ReportContent, AFitToTheNoiseIsNotCalledAMisfit) {
  const std::filesystem::path dir = test::ScratchDir("tracker");
  const nlohmann::json result = test::RunJobResult(Source("examples/tracker/ur5_urdf.json"), dir / "out");
  EXPECT_FALSE(result.contains("implausible_estimates"));
  const std::string md = test::ReadText(dir / "out/report.md");
  ExpectNotFound(md, {"misfit", "⚠", "Hand-eye evaluation"});
  // Before 8.86 mm, after 54.4 µm rms: one unit for the table, the one of its largest figure.
  ExpectFound(md, {"Lengths [mm]", "End-effector error [mm]"});
}

// The text of report.md's section `heading` ("## Verdict"), up to the next section.
std::string Section(const std::string& md, const std::string& heading) {
  const size_t at = md.find(heading + "\n");
  if (at == std::string::npos) return {};
  const size_t end = md.find("\n## ", at + heading.size());
  return md.substr(at, end == std::string::npos ? std::string::npos : end - at);
}

size_t Position(const std::string& text, const std::string& part) {
  const size_t at = text.find(part);
  EXPECT_NE(at, std::string::npos) << part;
  return at;
}

// The tracker example: the verdict is the first section and states the
// before -> after of result.json's metrics, the measured and the tool frames'
// predicted accuracy, the frames not determined; the DH export's notes come
// after every warning about the result, and no internal message shows.
TEST(ReportContent, TheVerdictComesFirstAndSaysWhatImprovedWhatToTrustAndWhatNot) {
  const std::filesystem::path dir = test::ScratchDir("verdict");
  const nlohmann::json result = test::RunJobResult(Source("examples/tracker/ur5_urdf.json"), dir / "out");
  ASSERT_FALSE(result.empty());
  const std::string md = test::ReadText(dir / "out/report.md");
  EXPECT_EQ(md.find("\n## "), md.find("\n## Verdict\n")) << md.substr(0, 400);
  const std::string verdict = Section(md, "## Verdict");
  const nlohmann::json& m = result["metrics"];
  ExpectFound(verdict,
              {"Calibration improved the reflector's position error over the 150 samples",
               "from " + Length(m["before"]["rms_m"]) + " to " + Length(m["after"]["rms_m"]) + " rms",
               "from " + Length(m["before"]["held_out"]["rms_m"]) + " to " + Length(m["after"]["held_out"]["rms_m"]),
               "reflector (measured): ",
               "tool0",
               "Variance factor ",
               "No sample judged an outlier",
               "Status: usable with care"});
  int undetermined = 0;
  for (const nlohmann::json& f : result["frame_accuracy"]["frames"]) {
    if (!f["moved_by_free_values"] || (f["position_determined"] && f["orientation_determined"])) continue;
    ++undetermined;
    EXPECT_NE(verdict.find(f["name"].get<std::string>()), std::string::npos) << f["name"];
  }
  EXPECT_GT(undetermined, 0);
  EXPECT_NE(verdict.find(std::to_string(undetermined) + " frames are not determined"), std::string::npos);
  EXPECT_NE(verdict.find("[Accuracy of every frame](#accuracy-of-every-frame)"), std::string::npos);
  // What the console says: 51 free values, rank 27, the rest held by auto_fix.
  const nlohmann::json& id = result["identifiability"];
  const int free = id["num_parameters"], rank = id["rank"];
  EXPECT_NE(md.find(std::to_string(free) + " free values, " + std::to_string(rank) + " determined by the data, " +
                    std::to_string(id["auto_fixed"].size()) + " held at their initial values by auto_fix"),
            std::string::npos);
  // Warnings by cost: the frames not determined before the optional DH export,
  // whose details (not red) come after the identifiability.
  EXPECT_LT(Position(verdict, "frames are not determined by these data"),
            Position(verdict, "Optional standard-DH export"));
  EXPECT_LT(Position(md, "## Identifiability"), Position(md, "standard DH puts their common normal"));
  ExpectNotFound(md, {"**The axes of", "expected a number in", "got number"});
  // report.html: the verdict's links reach the headings they name.
  const std::string html = test::ReadText(dir / "out/report.html");
  ExpectFound(html,
              {"<h2 id=\"verdict\">Verdict</h2>",
               "<a href=\"#accuracy-of-every-frame\">",
               "<h2 id=\"accuracy-of-every-frame\">",
               "class=\"status caution\""});
}

// Cross-validation is part of the verdict and its section comes before the outliers and parameters.
TEST(ReportContent, TheVerdictCarriesTheValidationAndItsSectionComesEarly) {
  const std::filesystem::path dir = test::ScratchDir("verdict_cv");
  const nlohmann::json result = test::RunJobResult(Source("examples/fusion/ur5.json"), dir / "out");
  ASSERT_TRUE(result.contains("validation"));
  const std::string md = test::ReadText(dir / "out/report.md");
  const nlohmann::json& all = result["validation"]["all"];
  const double measured = all["rms_m"], predicted = all["predicted_rms_m"];
  char ratio[32];
  std::snprintf(ratio, sizeof ratio, "%.2f", measured / predicted);
  ExpectFound(Section(md, "## Verdict"),
              {"5-fold cross-validation: held-out rms " + Length(measured),
               "measured / predicted " + std::string(ratio),
               "per dataset tracker "});
  EXPECT_LT(Position(md, "## Held-out validation"), Position(md, "## Samples judged outliers"));
  EXPECT_LT(Position(md, "## Held-out validation"), Position(md, "## Parameters"));
}

// An implausible result is not usable, whatever the job accepts: it leads the verdict's warnings, in red.
TEST(ReportContent, AnImplausibleResultIsNotUsableAndLeadsTheWarnings) {
  const std::filesystem::path dir = test::ScratchDir("verdict_implausible");
  const nlohmann::json result = test::RunJobResult(Source("examples/seed2/exp1.json"), dir / "out");
  ASSERT_TRUE(result.contains("implausible_estimates"));
  const std::string verdict = Section(test::ReadText(dir / "out/report.md"), "## Verdict");
  ExpectFound(verdict, {"Status: not usable: implausible result", "**Implausible result, accepted by the job"});
  EXPECT_LT(Position(verdict, "**Implausible result"), Position(verdict, "frames are not determined by these data"));
}

// Why robot_dh.json is not written, in a user's terms: the reader's own
// message (a value out of a robot file's range) never reaches the report.
TEST(ReportContent, AnUnwrittenDhModelIsExplainedNotQuoted) {
  const CalibrationProblem job = LoadJob(Source("examples/tracker/ur5_urdf.json"), SilentReporter());
  const AnalyzedRun run = RunAndAnalyze(job, SilentReporter(), false);
  const RunFindings findings = ComputeFindings(job, run);
  const nlohmann::json extra = {{"robot_urdf", {{"written", true}, {"file", "robot.urdf"}, {"reason", ""}}},
                                {"dh_table",
                                 {{"written", true},
                                  {"check_error", 2e-13},
                                  {"reason", ""},
                                  {"robot_dh_json_not_written",
                                   "robot_dh.json: joints[1].d: expected a number in [-100, 100 m], got number 323.43"},
                                  {"near_parallel",
                                   {{{"joints", {"shoulder_lift_joint", "elbow_joint"}},
                                     {"angle_rad", 0.00113},
                                     {"common_normal_distance_m", 322.4}},
                                    {{"joints", {"elbow_joint", "wrist_1_joint"}},
                                     {"angle_rad", 0.00078},
                                     {"common_normal_distance_m", 626.1}}}}}}};
  const std::string md = RunReport(job, run, ReportPlots{}, findings, extra).Markdown();
  ExpectFound(md,
              {"robot_dh.json is not written: the standard-DH form of this robot puts common normals up to 626 m away",
               "dh_table.csv has the values; robot.json and robot.urdf are the models to use.",
               "robot_dh.json is not written; dh_table.csv is ill-conditioned (common normals up to 626 m away)"});
  ExpectNotFound(md, {"expected a number in", "joints[1]", "323.43"});
}

}  // namespace
}  // namespace calib
