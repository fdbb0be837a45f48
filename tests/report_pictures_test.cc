// The run's pictures (calib/report/pictures.h) for an example of every kind:
// rendered in headless Chromium (Debian's chromium; skipped, with a message,
// where it is not installed), each picture decodes, paints (pixels that are
// not white) and draws a mark per sample (per workspace configuration for the
// predicted accuracy). And what they draw: the predicted sigma's rms is the
// frame-accuracy figure, every touch of a plane or a patch is placed.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "calib/analysis/findings.h"
#include "calib/engine/job.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Calib;
using test::Output;
using test::RunShell;
using test::ScratchDir;
using test::Source;

// After load, per plot image: its id, the marks of class "s" in its SVG,
// its painted pixels drawn on a canvas, and the canvas' size.
constexpr const char* kProbe = R"(<script>window.addEventListener('load',function(){
var im=document.images,out=[];
for(var i=0;i<im.length;i++){var e=im[i];if(e.id.indexOf('plot-')!==0)continue;
var src=e.getAttribute('src'),k=src.indexOf('base64,');
var doc=new DOMParser().parseFromString(atob(src.substring(k+7)),'image/svg+xml');
var c=document.createElement('canvas');c.width=e.naturalWidth;c.height=e.naturalHeight;
var ink=-1;try{var g=c.getContext('2d');g.drawImage(e,0,0);var d=g.getImageData(0,0,c.width,c.height).data;ink=0;
for(var p=0;p<d.length;p+=4){if(d[p]<230||d[p+1]<230||d[p+2]<230)ink++;}}catch(x){ink=-2;}
out.push(e.id+' '+doc.querySelectorAll('.s').length+' '+ink+' '+c.width*c.height);}
var pre=document.createElement('pre');pre.id='probe';pre.textContent=out.join(';');document.body.appendChild(pre);});
</script>)";

struct Drawn {
  int marks = 0, ink = 0, area = 0;
};

// The report rendered with the probe: id -> what it drew.
std::map<std::string, Drawn> Render(const std::filesystem::path& out, const std::filesystem::path& scratch) {
  std::string html = test::ReadText(out / "report.html");
  const size_t end = html.rfind("</body>");
  if (end == std::string::npos) return {};
  html.insert(end, kProbe);
  // Without the correlation heatmap (tests/html_report_test.cc renders it):
  // a closed loop's 135 x 135 cells take Chromium most of a minute.
  const size_t heatmap = html.find("<img id=\"plot-correlation\"");
  if (heatmap != std::string::npos) html.erase(heatmap, html.find('>', heatmap) + 1 - heatmap);
  std::filesystem::create_directories(scratch);
  test::WriteFile(scratch / "probed.html", html);
  const Output dom = test::RenderDom(scratch / "probed.html", scratch / "profile");
  std::map<std::string, Drawn> drawn;
  std::smatch m;
  if (dom.code != 0 || !std::regex_search(dom.text, m, std::regex("<pre id=\"probe\">([^<]*)</pre>"))) return drawn;
  std::stringstream items(m[1].str());
  std::string item;
  while (std::getline(items, item, ';')) {
    std::stringstream fields(item);
    std::string id;
    Drawn d;
    fields >> id >> d.marks >> d.ink >> d.area;
    drawn[id] = d;
  }
  return drawn;
}

// Per dataset: its samples, and those with a place (x_m given) in leverage.csv.
std::map<std::string, std::pair<int, int>> SamplesOf(const std::filesystem::path& out) {
  std::map<std::string, std::pair<int, int>> n;
  std::stringstream csv(test::ReadText(out / "leverage.csv"));
  std::string line;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("dataset,", 0) == 0) continue;
    std::vector<std::string> cells;
    std::stringstream row(line);
    std::string cell;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    ++n[cells[0]].first;
    n[cells[0]].second += cells.size() > 3 && !cells[3].empty();
  }
  return n;
}

struct Example {
  const char* job;
  std::vector<std::string> surfaces;  // ids of the skin or plane pictures, with their dataset
};

TEST(ReportPictures, EveryExampleShowsItsPicturesInTheBrowser) {
  if (RunShell("command -v chromium").code != 0) GTEST_SKIP() << "chromium is not installed";
  const std::vector<Example> examples = {{"examples/tracker/ur5_urdf.json", {}},
                                         {"examples/seed1/exp1.json", {"skin_selftouch:selftouch"}},
                                         {"examples/planar/table.json", {"planes_table:table"}},
                                         {"examples/closed_loop/closed.json", {}},
                                         {"examples/seed2/exp1.json", {}},
                                         {"examples/fusion/ur5.json", {"planes_planes:planes"}}};
  const auto dir = ScratchDir("pictures");
  for (size_t e = 0; e < examples.size(); ++e) {
    const std::string name = std::to_string(e);
    const auto out = dir / ("out" + name);
    const Output r = Calib(std::string("run --quiet ") + Source(examples[e].job) + " --out " + out.string());
    ASSERT_EQ(r.code == 0 || r.code == 1, true) << examples[e].job << ": " << r.text;  // 1: an implausible result
    const std::map<std::string, Drawn> drawn = Render(out, dir / ("render" + name));
    ASSERT_FALSE(drawn.empty()) << examples[e].job;
    auto expect = [&](const std::string& id, int marks) {
      const auto it = drawn.find("plot-" + id);
      ASSERT_NE(it, drawn.end()) << examples[e].job << ": no picture " << id;
      if (marks >= 0) {
        EXPECT_EQ(it->second.marks, marks) << examples[e].job << ": " << id;
      } else {
        EXPECT_GT(it->second.marks, 0) << examples[e].job << ": " << id;
      }
      // Painted: at least 2 % of its pixels not white (a blank or broken image has none).
      EXPECT_GT(it->second.ink, it->second.area / 50) << examples[e].job << ": " << id;
      EXPECT_TRUE(std::filesystem::exists(out / "plots" / (id + ".svg"))) << id;
    };
    expect("errors", -1);
    const std::map<std::string, std::pair<int, int>> samples = SamplesOf(out);
    int total = 0;
    for (const auto& [dataset, n] : samples) {
      total += n.first;
      ASSERT_EQ(n.second, n.first) << examples[e].job << ": " << dataset << " has samples without a place";
      expect("error_map_" + dataset, 4 * n.first);  // two views, before and after
      expect("leverage_map_" + dataset, 2 * n.first);
    }
    expect("leverage", total);
    int predicted = 0;
    for (const auto& [id, d] : drawn) {
      if (id.rfind("plot-predicted_accuracy_", 0) != 0) continue;
      ++predicted;
      expect(id.substr(5), -1);
      EXPECT_EQ(d.marks % 2, 0) << id;  // the same configurations in both views
    }
    EXPECT_GE(predicted, 1) << examples[e].job;
    for (const std::string& s : examples[e].surfaces) {
      const std::string id = s.substr(0, s.find(':')), dataset = s.substr(s.find(':') + 1);
      expect(id, 2 * samples.at(dataset).first);  // every touch, before and after
    }
  }
}

TEST(ReportPictures, NoPlotsDrawsNone) {
  const auto dir = ScratchDir("noplots");
  const Output r = Calib("run --quiet --noplots " + Source("examples/planar/table.json") + " --out " +
                         (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "plots"));
  EXPECT_EQ(test::ReadText(dir / "out" / "report.html").find("<img"), std::string::npos);
}

TEST(ReportPictures, PredictedSigmaIsTheFrameAccuracyOverTheWorkspace) {
  const CalibrationProblem job = LoadJob(Source("examples/fusion/ur5.json"), SilentReporter());
  const AnalyzedRun run = RunAndAnalyze(job, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  const RunFindings f = ComputeFindings(job, run);
  ASSERT_EQ(f.workspace.size(), 2u);  // the reflector and the probe
  for (const WorkspacePrediction& w : f.workspace) {
    ASSERT_TRUE(w.predicted) << w.frame;
    ASSERT_EQ(w.position_std_m.size(), w.position_m.size()) << w.frame;
    double sum = 0;
    for (double s : w.position_std_m) sum += s * s;
    const double rms = std::sqrt(sum / static_cast<double>(w.position_std_m.size()));
    bool found = false;
    for (const FrameAccuracy& a : f.frames.frames) {
      if (a.name != w.frame) continue;
      found = true;
      EXPECT_NEAR(rms, a.root.workspace.position_std_m, 1e-9 * rms) << w.frame;
      EXPECT_EQ(static_cast<int>(w.position_m.size()), a.root.workspace.configurations) << w.frame;
    }
    EXPECT_TRUE(found) << w.frame;
  }
  // Every touch of the planes is on one of them, placed within it; the
  // signed distances after the fit are the residuals' sizes.
  int placed = 0;
  for (const SurfaceMap& m : f.surfaces) {
    ASSERT_TRUE(m.plane);
    ASSERT_EQ(m.samples.size(), m.after_m.size());
    for (size_t i = 0; i < m.samples.size(); ++i) {
      EXPECT_NEAR(std::abs(m.after_m[i]), f.residuals[m.samples[i]].after_m, 1e-12);
      EXPECT_NEAR(std::abs(m.before_m[i]), f.residuals[m.samples[i]].before_m, 1e-12);
    }
    placed += static_cast<int>(m.samples.size());
  }
  EXPECT_EQ(placed, job.datasets[1].builder->num_samples());
}

}  // namespace
}  // namespace calib
