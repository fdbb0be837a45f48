// What a person reads in report.md: units that fit each table, implausible
// estimates flagged with the direction that let them drift, a variance factor
// far from 1 called a misfit, and the seed-002 evaluation table.
#include <gtest/gtest.h>

#include "calib/report/output.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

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
  const std::string md = test::ReadText(dir / "out/report.md");
  EXPECT_NE(md.find("Model misfit: variance factor 26."), std::string::npos);
  EXPECT_NE(md.find("neck_pan2.d ⚠"), std::string::npos);
  EXPECT_NE(md.find("neck_pan2.d moved 1."), std::string::npos);
  EXPECT_NE(md.find("it drifted along a direction the data hardly see: moving"), std::string::npos);
  EXPECT_NE(md.find("## End-effector error [mm]"), std::string::npos);
  EXPECT_NE(md.find("Hand-eye evaluation (seed 002 protocol)"), std::string::npos);
  for (const char* row : {"| uncalibrated |", "| kNN map |", "| parametric |", "| hybrid |"}) {
    EXPECT_NE(md.find(row), std::string::npos) << row;
  }
  const std::string html = test::ReadText(dir / "out/report.html");
  EXPECT_NE(html.find("Hand-eye evaluation (seed 002 protocol)"), std::string::npos);
  EXPECT_NE(html.find("<td>hybrid</td>"), std::string::npos);
}

// The tracker example fits to its noise: no misfit, no flag; lengths in the
// unit of their changes.
TEST(ReportContent, AFitToTheNoiseIsNotCalledAMisfit) {
  const std::filesystem::path dir = test::ScratchDir("tracker");
  const nlohmann::json result = test::RunJobResult(Source("examples/tracker/ur5_urdf.json"), dir / "out");
  EXPECT_FALSE(result.contains("implausible_estimates"));
  const std::string md = test::ReadText(dir / "out/report.md");
  EXPECT_EQ(md.find("misfit"), std::string::npos);
  EXPECT_EQ(md.find("⚠"), std::string::npos);
  EXPECT_NE(md.find("Lengths [mm]"), std::string::npos);
  EXPECT_NE(md.find("End-effector error [µm]"), std::string::npos);
  EXPECT_EQ(md.find("Hand-eye evaluation"), std::string::npos);
}

}  // namespace
}  // namespace calib
