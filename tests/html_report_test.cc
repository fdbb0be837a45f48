// The HTML report renders in headless Chromium (Debian's chromium package) with
// no network: its tables are there and every plot image decodes. Skipped, with
// a message, where chromium is not installed; CI installs it.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "calib/report/report.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Calib;
using test::Output;
using test::RenderDom;
using test::RunShell;
using test::ScratchDir;
using test::Source;

int Attribute(const std::string& dom, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(dom, m, std::regex(name + "=\"(\\d+)\""))) return -1;
  return std::stoi(m[1]);
}

TEST(HtmlReport, RunAndAnalyzeReportsShowTablesAndPlots) {
  if (RunShell("command -v chromium").code != 0) GTEST_SKIP() << "chromium is not installed";
  const auto dir = ScratchDir("html");
  const Output sim = Calib("simulate --quiet --samples 60 --held_out 20 --seed 8 --robot " +
                           Source("models/robots/icub_v1.json") + " --out " + (dir / "data").string());
  ASSERT_EQ(sim.code, 0) << sim.text;
  test::IcubSkinTouchJob("data/dataset.json")
      .Free({"r_elbow", "r_wrist_prosup", "l_elbow"})
      .Set("solver", {{"max_iterations", 200}})
      .Write(dir);
  for (const char* command : {"run", "analyze"}) {
    const auto out = dir / command;
    const Output r = Calib(std::string(command) + " --quiet " + (dir / "job.json").string() + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.text;
    ASSERT_TRUE(std::filesystem::exists(out / "report.html"));
    const Output dom = RenderDom(out / "report.html", dir / (std::string("profile_") + command));
    ASSERT_EQ(dom.code, 0) << dom.text.substr(0, 2000);
    // Histogram, singular values, correlation (and after a fit the skin's
    // residuals by region and the pictures: errors where the samples were
    // taken, leverage over the samples and there, predicted accuracy over the
    // workspace, errors over the skin): all decode in the browser.
    const int images = std::string(command) == "run" ? 9 : 3;
    EXPECT_EQ(Attribute(dom.text, "data-images"), images) << command;
    EXPECT_EQ(Attribute(dom.text, "data-images-loaded"), images) << command;
    EXPECT_GE(Attribute(dom.text, "data-tables"), 3) << command;
    EXPECT_NE(dom.text.find("Identifiability"), std::string::npos);
    EXPECT_NE(dom.text.find("r_elbow.offset"), std::string::npos);
    // Self-contained: no reference to another file or the network.
    std::ifstream in(out / "report.html");
    std::stringstream html;
    html << in.rdbuf();
    EXPECT_EQ(html.str().find("src=\"plots/"), std::string::npos);
    EXPECT_EQ(html.str().find("http"), std::string::npos);
  }
}

TEST(HtmlReport, MarkdownReportShowsItsSvgPlots) {
  // report.md links the plots as images; they are SVG files drawn in process.
  const auto dir = ScratchDir("md");
  test::IcubSkinTouchJob().Free({"r_elbow"}).Write(dir);
  const Output r = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.text;
  std::ifstream in(dir / "out" / "report.md");
  std::stringstream md;
  md << in.rdbuf();
  for (const char* plot : {"errors.svg", "singular_values.svg", "correlation.svg"}) {
    EXPECT_NE(md.str().find(std::string("(plots/") + plot + ")"), std::string::npos) << plot;
    std::ifstream file(dir / "out" / "plots" / plot);
    std::string first;
    std::getline(file, first);
    EXPECT_EQ(first.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u) << plot << ": " << first;
  }
}

TEST(HtmlReport, TheBrowserProbeSeesABrokenImage) {
  // A negative control for the check above: an image that does not decode
  // is counted as not loaded.
  if (RunShell("command -v chromium").code != 0) GTEST_SKIP() << "chromium is not installed";
  const auto dir = ScratchDir("broken");
  test::WriteFile(dir / "bad.png", "this is not a PNG");
  Report r("broken");
  r.Table({"a"}, {{"1"}});
  r.Image("bad", "bad.png", "broken image");
  test::WriteFile(dir / "report.html", r.Html(dir));
  const Output dom = RenderDom(dir / "report.html", dir / "profile");
  ASSERT_EQ(dom.code, 0);
  EXPECT_EQ(Attribute(dom.text, "data-images"), 1);
  EXPECT_EQ(Attribute(dom.text, "data-images-loaded"), 0);
  EXPECT_EQ(Attribute(dom.text, "data-tables"), 1);
}

TEST(Report, Base64MatchesKnownEncodings) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
}

}  // namespace
}  // namespace calib
