// The bench suite in quick mode (small sizes, single repeats): every section
// runs and writes its part, and what it compares agrees where it must — the
// numpy/scipy peer, IPOPT, the numeric-difference baseline and the analytic
// floor reach the engine's final cost; the peer's analytic Jacobian matches its
// own differences; Monte Carlo gives the same NEES on 1 and 2 threads. No
// timing is checked here (bench_suite without --quick gives the figures).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace calib {
namespace {

using test::ReadText;
using test::RunShell;
using test::ScratchDir;

TEST(BenchSuite, QuickRunAgreesWhereItMust) {
  const auto dir = ScratchDir("bench_suite");
  const test::Output out =
      RunShell(std::string(CALIB_BENCH_SUITE) + " --quick --out " + (dir / "suite").string() + " 2>&1");
  ASSERT_EQ(out.code, 0) << out.text;
  for (const char* f : {"suite.json",
                        "suite.md",
                        "suite.html",
                        "settings/bench.json",
                        "tracker/seed_1/dataset.json",
                        "plots/scaling_time.svg",
                        "plots/scaling_memory.svg",
                        "peer/problem.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "suite" / f)) << f;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "suite" / "runs")) << "the whole-run outputs are the suite's scratch";
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir / "suite" / "suite.json"));
  ASSERT_TRUE(j["skipped"].empty()) << j["skipped"].dump();  // CI installs scipy and IPOPT
  const nlohmann::json& s = j["sections"];
  const double engine = s["peer"]["engine_final_cost"];
  auto rel = [&](double c) { return std::abs(c - engine) / engine; };
  EXPECT_LT(rel(s["peer"]["scipy_fd_final_cost"]), 1e-8);
  EXPECT_LT(rel(s["peer"]["scipy_analytic_final_cost"]), 1e-9);
  EXPECT_LT(rel(s["ipopt"]["ipopt"]["final_cost"]), 1e-9);
  EXPECT_LT(rel(s["settings_floor_solve"]["final_cost"]), 1e-9);
  const nlohmann::json& check = s["peer"]["peer_jacobian_check"];
  EXPECT_LT(check["jacobian_max_abs_difference"].get<double>(), 1e-6 * check["jacobian_max_abs"].get<double>());
  for (const nlohmann::json& r : s["settings"]["results"]) {
    if (r["setting"]["derivatives"] == "numeric") {
      EXPECT_TRUE(r["agrees"].get<bool>());
    }
  }
  const nlohmann::json& mc = s["monte_carlo"]["runs"];
  ASSERT_EQ(mc.size(), 2u);
  EXPECT_EQ(mc[0]["nees"], mc[1]["nees"]);
  // Scaling: every case converged and the held-out error fell to the noise.
  for (const nlohmann::json& c : s["scaling"]["cases"]) {
    EXPECT_EQ(c["termination"], "CONVERGENCE") << c.dump();
    EXPECT_LT(c["rms_error_after_m"].get<double>(), 1e-4) << c.dump();
    EXPECT_GT(c["peak_rss_kb"].get<long>(), 0);
  }
  EXPECT_NE(ReadText(dir / "suite" / "suite.md").find("## Targets"), std::string::npos);
}

TEST(BenchSuite, UnknownSectionIsAnError) {
  const auto dir = ScratchDir("bench_suite_bad");
  const test::Output out =
      RunShell(std::string(CALIB_BENCH_SUITE) + " --sections flor --out " + (dir / "o").string() + " 2>&1");
  EXPECT_EQ(out.code, 1);
  EXPECT_NE(out.text.find("unknown section 'flor'"), std::string::npos) << out.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "o"));
}

}  // namespace
}  // namespace calib
