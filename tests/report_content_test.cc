// What a person reads in report.md: units that fit each table, implausible
// estimates flagged with the direction that let them drift, a variance factor
// far from 1 called a misfit, and the seed-002 evaluation table.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "calib/report/output.h"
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
  ExpectFound(md, {"Lengths [mm]", "End-effector error [µm]"});
}

}  // namespace
}  // namespace calib
