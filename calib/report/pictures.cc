#include "calib/report/pictures.h"

#include <algorithm>
#include <cmath>

#include "calib/report/output.h"
#include "calib/report/svg.h"
#include "datasets/io/json_reader.h"
#include "models/base/format.h"
#include "models/base/interrupt.h"
#include "models/base/quantity.h"

namespace calib {
namespace {

// A name for a file and an id: letters, digits, '-' and '_' kept, the rest '_'.
std::string Safe(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return out.empty() ? "unnamed" : out;
}

double LargestAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

std::vector<double> Scaled(std::vector<double> v, double scale) {
  for (double& x : v) x *= scale;
  return v;
}

// The two orthogonal views of the root frame: from above (x-y) and from the side (x-z).
struct View {
  int a, b;
  const char* name;
};
constexpr View kViews[] = {{0, 1, "top view (x-y)"}, {0, 2, "side view (x-z)"}};

// A view of `points` [m] coloured by `values` (already in their unit).
svg::DotPanel ViewPanel(const std::string& title,
                        const View& view,
                        const std::vector<Eigen::Vector3d>& points,
                        const std::vector<double>& values,
                        const std::string& value_label) {
  double largest = 0;
  for (const Eigen::Vector3d& p : points) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  const DisplayUnit u = LengthUnit(std::max(largest, 1e-9));
  const char* axis[] = {"x", "y", "z"};
  svg::DotPanel panel;
  panel.title = title + ", " + view.name;
  panel.x_label = std::string(axis[view.a]) + " [" + u.name + "]";
  panel.y_label = std::string(axis[view.b]) + " [" + u.name + "]";
  panel.value_label = value_label;
  for (const Eigen::Vector3d& p : points) {
    panel.x.push_back(p[view.a] * u.scale);
    panel.y.push_back(p[view.b] * u.scale);
  }
  panel.value = values;
  return panel;
}

// Values [m] in the unit their largest fits, and the label "<what> [unit]".
std::pair<std::vector<double>, std::string> InUnit(const std::vector<double>& metres, const std::string& what) {
  const DisplayUnit u = LengthUnit(std::max(LargestAbs(metres), 1e-12));
  return {Scaled(metres, u.scale), what + " [" + u.name + "]"};
}

// The drawing of every picture: writes plots/<name>.svg and lists it.
struct Drawer {
  std::filesystem::path dir;
  std::vector<Picture>* pictures;
  void Write(const std::string& name, const std::string& text, const std::string& caption) {
    ThrowIfInterrupted("drawing the pictures");
    WriteTextFile(dir / "plots" / (name + ".svg"), text);
    pictures->push_back({"plots/" + name + ".svg", "plot-" + name, caption});
  }
};

// Samples [first, first + n) that have a place.
std::vector<int> LocatedSamples(const RunFindings& f, int first, int n) {
  std::vector<int> out;
  for (int k = first; k < first + n && k < static_cast<int>(f.places.size()); ++k) {
    if (f.places[k].located) out.push_back(k);
  }
  return out;
}

void DrawErrorMap(const std::string& dataset, const RunFindings& f, const std::vector<int>& samples, Drawer* d) {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> before, after;
  for (int k : samples) {
    points.push_back(f.places[k].position_m);
    before.push_back(f.residuals[k].before_m);
    after.push_back(f.residuals[k].after_m);
  }
  const auto [b, b_label] = InUnit(before, "error before");
  const auto [a, a_label] = InUnit(after, "error after");
  std::vector<svg::DotPanel> panels;
  for (const View& v : kViews) {
    panels.push_back(ViewPanel("before", v, points, b, b_label));
    panels.push_back(ViewPanel("after", v, points, a, a_label));
  }
  d->Write("error_map_" + Safe(dataset),
           svg::DotPanels("Error per sample where it was taken: " + dataset, panels, 2),
           "Each sample of " + dataset + " at its measured point in the robot's root frame, coloured by its error "
           "before (left) and after (right) calibration, each on its own colour scale; from above (x-y) and from "
           "the side (x-z). " + std::to_string(samples.size()) + " samples.");
}

void DrawLeverage(const CalibrationProblem& job, const RunFindings& f, int rank, Drawer* d) {
  if (f.leverage.empty() || rank <= 0) return;
  const double mean = static_cast<double>(rank) / static_cast<double>(f.leverage.size());
  d->Write("leverage",
           svg::Stems("Leverage of each sample (they sum to the rank, " + std::to_string(rank) + ")",
                      "sample (dataset order)", "leverage h_i", f.leverage, mean,
                      "mean: rank / samples = " + SignificantDigits(mean)),
           "Each sample's share of the information: its leverage h_i, the trace of its rows of the hat matrix of "
           "the whitened Jacobian at the solution on the identifiable set. A sample near its number of residuals "
           "decides directions alone (a pose to keep or to repeat); one near 0 repeats what the others say.");
  int first = 0;
  for (const Dataset& ds : job.datasets) {
    const int n = ds.builder->num_samples();
    const std::vector<int> samples = LocatedSamples(f, first, n);
    first += n;
    if (samples.empty()) continue;
    std::vector<Eigen::Vector3d> points;
    std::vector<double> h;
    for (int k : samples) points.push_back(f.places[k].position_m), h.push_back(f.leverage[k]);
    std::vector<svg::DotPanel> panels;
    for (const View& v : kViews) panels.push_back(ViewPanel("leverage", v, points, h, "leverage h_i"));
    d->Write("leverage_map_" + Safe(ds.spec.name),
             svg::DotPanels("Where the informative samples are: " + ds.spec.name, panels, 2),
             "Each sample of " + ds.spec.name + " at its measured point in the root frame, coloured by its leverage.");
  }
}

void DrawPredicted(const RunFindings& f, Drawer* d) {
  for (const WorkspacePrediction& w : f.workspace) {
    if (!w.predicted || w.position_std_m.empty()) continue;
    const auto [sigma, label] = InUnit(w.position_std_m, "predicted 1σ position error");
    std::vector<svg::DotPanel> panels;
    for (const View& v : kViews) panels.push_back(ViewPanel(w.frame, v, w.position_m, sigma, label));
    double sum = 0;
    for (double s : w.position_std_m) sum += s * s;
    d->Write("predicted_accuracy_" + Safe(w.frame),
             svg::DotPanels("Predicted accuracy of " + w.frame + " over the workspace after calibration", panels, 2),
             "The calibrated model's predicted 1σ position error of " + w.frame + " (sqrt of the trace of its "
             "position covariance) at each of the workspace's " + std::to_string(w.position_m.size()) +
             " configurations (" + f.frames.workspace_source + "), where the frame sits there in the root frame; rms " +
             Length(std::sqrt(sum / static_cast<double>(w.position_std_m.size()))) + "." +
             (w.complete ? "" : " The data do not determine all of the frame's position: this is the part they see."));
  }
}

// A dataset's skin patches or planes: a row each, before and after.
void DrawSurfaces(const std::string& dataset, const std::vector<const SurfaceMap*>& maps, Drawer* d) {
  const bool plane = maps.front()->plane;
  std::vector<double> all_before, all_after;
  double largest = 0;
  for (const SurfaceMap* m : maps) {
    all_before.insert(all_before.end(), m->before_m.begin(), m->before_m.end());
    all_after.insert(all_after.end(), m->after_m.begin(), m->after_m.end());
    for (const Eigen::Vector2d& p : m->place_m) largest = std::max(largest, p.cwiseAbs().maxCoeff());
    for (const Eigen::Vector2d& p : m->taxels) largest = std::max(largest, p.cwiseAbs().maxCoeff());
  }
  const char* what = plane ? "signed distance" : "error";
  const DisplayUnit pos = LengthUnit(std::max(largest, 1e-9));
  const DisplayUnit ub = LengthUnit(std::max(LargestAbs(all_before), 1e-12));
  const DisplayUnit ua = LengthUnit(std::max(LargestAbs(all_after), 1e-12));
  std::vector<svg::DotPanel> panels;
  for (const SurfaceMap* m : maps) {
    for (int after = 0; after < 2; ++after) {
      const DisplayUnit& u = after ? ua : ub;
      svg::DotPanel p;
      p.title = m->name + (after ? ", after" : ", before");
      p.x_label = std::string(plane ? "u in the plane" : "along the patch") + " [" + pos.name + "]";
      p.y_label = std::string(plane ? "v in the plane" : "across the patch") + " [" + pos.name + "]";
      p.value_label = std::string(what) + (after ? " after" : " before") + " [" + u.name + "]";
      p.diverging = plane;
      for (const Eigen::Vector2d& x : m->place_m) p.x.push_back(x[0] * pos.scale), p.y.push_back(x[1] * pos.scale);
      for (const Eigen::Vector2d& x : m->taxels) p.back_x.push_back(x[0] * pos.scale), p.back_y.push_back(x[1] * pos.scale);
      p.value = Scaled(after ? m->after_m : m->before_m, u.scale);
      panels.push_back(p);
    }
  }
  d->Write(std::string(plane ? "planes_" : "skin_") + Safe(dataset),
           svg::DotPanels(std::string(plane ? "Signed distance over each plane: " : "Error over the skin patches: ") +
                              dataset,
                          panels, 2),
           plane ? "Each touch of " + dataset + " at its probe point within its plane (two axes in the plane, "
                   "calibrated values), coloured by its signed distance from the plane before (left) and after "
                   "(right) calibration (red: on the normal's side, blue: behind)."
                 : "Each touch of " + dataset + " at its measured point (the activated taxels' mean) on the "
                   "patch (along its two principal axes; grey: the patch's taxels), coloured by its error before "
                   "(left) and after (right) calibration.");
}

}  // namespace

std::vector<Picture> DrawRunPictures(const CalibrationProblem& job,
                                     const AnalyzedRun& run,
                                     const RunFindings& f,
                                     const std::filesystem::path& dir,
                                     std::vector<std::string>* notes) {
  std::vector<Picture> pictures;
  Drawer d{dir, &pictures};
  std::filesystem::create_directories(dir / "plots");
  int first = 0;
  for (const Dataset& ds : job.datasets) {
    const int n = ds.builder->num_samples();
    const std::vector<int> samples = LocatedSamples(f, first, n);
    first += n;
    if (samples.empty()) {
      notes->push_back(ds.spec.name + ": its samples measure no frame at the end of a path, so they have no place "
                                      "in the workspace to draw");
      continue;
    }
    DrawErrorMap(ds.spec.name, f, samples, &d);
  }
  DrawLeverage(job, f, run.at_solution.identifiability.rank, &d);
  DrawPredicted(f, &d);
  for (const Dataset& ds : job.datasets) {
    std::vector<const SurfaceMap*> maps;
    for (const SurfaceMap& m : f.surfaces) {
      if (m.dataset == ds.spec.name) maps.push_back(&m);
    }
    if (!maps.empty()) DrawSurfaces(ds.spec.name, maps, &d);
  }
  return pictures;
}

Report PicturesSection(const std::vector<Picture>& pictures, const std::vector<std::string>& notes) {
  Report r("");
  if (pictures.empty() && notes.empty()) return r;
  r.Heading(1, kPicturesHeading);
  for (const Picture& p : pictures) {
    r.Image(p.id, p.file, p.caption);
    r.Paragraph(p.caption);
  }
  if (!notes.empty()) r.List(notes);
  return r;
}

}  // namespace calib
