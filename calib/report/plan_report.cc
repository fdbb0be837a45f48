#include "calib/report/plan_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "calib/report/output.h"
#include "calib/report/svg.h"
#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"

namespace calib {
namespace {

nlohmann::json Number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

std::string Text(const char* format, double x) {
  if (!std::isfinite(x)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

std::string Length(const DisplayUnit& u, double m) { return Text(u.format, u.scale * m); }

std::string Ratio(double a, double b) {
  return std::isfinite(a) && std::isfinite(b) && b > 0 ? Text("%.3f", a / b) : "–";
}

std::string PosesFile(int poses) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "poses/poses_%03d.csv", poses);
  return buf;
}

// The largest |Monte Carlo / predicted - 1| over the rows that have both.
double WorstAgreement(const Plan& plan, int* rows) {
  double worst = 0;
  *rows = 0;
  for (const PlanRow& r : plan.rows) {
    if (!std::isfinite(r.monte_carlo_rms_m) || !std::isfinite(r.predicted_rms_m)) continue;
    ++*rows;
    worst = std::max(worst, std::abs(r.monte_carlo_rms_m / r.predicted_rms_m - 1));
  }
  return worst;
}

}  // namespace

int RecommendedPoses(const Plan& plan) {
  for (const PlanRow& r : plan.rows) {
    const double wanted = plan.options.target_rms_m > 0 ? plan.options.target_rms_m : 2 * plan.predicted_all_rms_m;
    if (std::isfinite(r.predicted_rms_m) && r.predicted_rms_m <= wanted) return r.poses;
  }
  return 0;
}

nlohmann::json PlanJson(const Plan& plan, const std::string& plan_file) {
  const PlanOptions& o = plan.options;
  nlohmann::json rows = nlohmann::json::array();
  for (const PlanRow& r : plan.rows) {
    rows.push_back({{"poses", r.poses},
                    {"identifiable", r.identifiable},
                    {"index", Number(r.index)},
                    {"index_random_mean", Number(r.index_random)},
                    {"predicted_rms_m", Number(r.predicted_rms_m)},
                    {"predicted_max_m", Number(r.predicted_max_m)},
                    {"random_predicted_rms_median_m", Number(r.random_predicted_rms_m)},
                    {"random_identifiable", r.random_identifiable},
                    {"monte_carlo_rms_m", Number(r.monte_carlo_rms_m)},
                    {"monte_carlo_draws", r.monte_carlo_draws},
                    {"monte_carlo_converged",
                     r.monte_carlo_message.empty() ? nlohmann::json(r.monte_carlo_converged) : nlohmann::json(nullptr)},
                    {"monte_carlo_message", r.monte_carlo_message},
                    {"poses_file", PosesFile(r.poses)},
                    {"candidates", r.indices}});
  }
  int checked = 0;
  const double worst = WorstAgreement(plan, &checked);
  return {{"plan", plan_file},
          {"robot", plan.robot},
          {"frame", plan.frame},
          {"reference_frame", plan.reference_frame},
          {"criterion", PoseCriterionNames().Name(o.criterion)},
          {"candidates", o.candidates},
          {"candidates_file", o.candidates_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.candidates_file.string())},
          {"candidates_given", o.candidates_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.candidates_given)},
          {"candidates_dropped", o.candidates_dropped},
          {"test_configurations", o.test_configurations},
          {"random_subsets", o.random_subsets},
          {"seed", o.seed},
          {"scenario", o.scenario.ToJson()},
          {"sigma_m", plan.sigma_m},
          {"mean_range_m", plan.mean_range_m},
          {"free_parameters", plan.free_parameters},
          {"identifiable_parameters", plan.base_parameters},
          {"dependent", plan.dependent},
          {"index_all_candidates", plan.index_all},
          {"predicted_rms_all_candidates_m", Number(plan.predicted_all_rms_m)},
          {"target_rms_m", o.target_rms_m > 0 ? Number(o.target_rms_m) : nlohmann::json(nullptr)},
          {"recommended_poses", RecommendedPoses(plan)},
          {"monte_carlo_worst_relative_difference", checked ? Number(worst) : nlohmann::json(nullptr)},
          {"rows", rows}};
}

namespace {

// The candidates: how many, where, measured how; what the data can identify.
void AddPlanSetup(Report* r, const Plan& plan, const std::string& plan_file) {
  const PlanOptions& o = plan.options;
  const TrackerScenario& s = o.scenario;
  char line[1600];
  std::snprintf(line,
                sizeof line,
                "From %s: %d candidate configurations within the joint limits that put frame '%s' inside the "
                "workspace box [%.3g, %.3g, %.3g] .. [%.3g, %.3g, %.3g] m, measured in frame '%s' (a tracker at "
                "%.2f m mean range, sigma %.1f µm rms: %.3g m + %.3g m/m of range). %d free values, %d of them "
                "identifiable from all candidates; the other %zu are combinations of those (held at nominal).",
                plan_file.c_str(),
                o.candidates,
                plan.frame.c_str(),
                s.workspace_min[0],
                s.workspace_min[1],
                s.workspace_min[2],
                s.workspace_max[0],
                s.workspace_max[1],
                s.workspace_max[2],
                plan.reference_frame.c_str(),
                plan.mean_range_m,
                1e6 * plan.sigma_m,
                s.noise_m,
                s.noise_per_m,
                plan.free_parameters,
                plan.base_parameters,
                plan.dependent.size());
  r->Paragraph(line);
}

// What the cell allows, and where the candidates come from.
void AddCellLimits(Report* r, const PlanOptions& o) {
  const TrackerScenario& s = o.scenario;
  char line[1600];
  std::snprintf(line,
                sizeof line,
                "Every candidate and test configuration is one the cell allows, on the simulated true robot: each "
                "joint %.3g rad inside its limits, every joint frame and the reflector at or above the floor z = "
                "%.3g m, the tracker within %.0f deg of the reflector's axis and its line of sight clear of the arm "
                "(links as capsules of radius %.3g m between consecutive joint frames).",
                s.joint_margin_rad,
                s.floor_z_m,
                s.reflector_cone_deg,
                s.link_radius_m);
  std::string cell = line;
  if (!o.candidates_file.empty()) {
    cell += " The candidates are the " + std::to_string(o.candidates_given) + " configurations of " +
            o.candidates_file.string() + "; " + std::to_string(o.candidates_dropped) + " of them the cell does not "
            "allow and are left out.";
  }
  r->Paragraph(cell);
}

// How the poses are chosen and judged.
void AddPoseChoice(Report* r, const PlanOptions& o) {
  char line[1600];
  std::snprintf(line,
                sizeof line,
                "For each number of poses, the poses are chosen by greedy addition and exchange on %s; the "
                "predicted accuracy is the rms over %d test configurations of the same workspace of the frame's "
                "position error after calibration, sqrt(tr(J C J^T)) with C the covariance of the identifiable "
                "values (measurement noise not included: the error of the calibrated model). Random choices of "
                "the same number (%d each, median) stand beside it. The Monte Carlo column checks the prediction: "
                "%d draws of fresh noise on the chosen poses of a simulated true robot, one calibration per draw, "
                "the rms error at the test configurations against the truth.",
                o.criterion == PoseCriterion::kAccuracy
                    ? "O1, then exchange on the predicted accuracy itself (I-optimal: the mean predicted squared error "
                      "over the test configurations)"
                    : PoseCriterionNames().Name(o.criterion),
                o.test_configurations,
                o.random_subsets,
                o.draws);
  r->Paragraph(line);
}

// The table of predicted accuracy against the number of poses, in a unit
// chosen from its largest value (returned, for the notes).
DisplayUnit AddPlanTable(Report* r, const Plan& plan) {
  const PlanOptions& o = plan.options;
  double largest = plan.predicted_all_rms_m;
  for (const PlanRow& row : plan.rows) {
    for (double x : {row.predicted_rms_m, row.random_predicted_rms_m, row.monte_carlo_rms_m}) {
      if (std::isfinite(x)) largest = std::isfinite(largest) ? std::max(largest, x) : x;
    }
  }
  const DisplayUnit u = LengthUnit(std::isfinite(largest) ? largest : 1e-3);
  const std::string un = u.name;
  std::vector<std::vector<std::string>> rows;
  for (const PlanRow& row : plan.rows) {
    rows.push_back({std::to_string(row.poses),
                    Text("%.4g", row.index),
                    Text("%.4g", row.index_random),
                    row.identifiable ? Length(u, row.predicted_rms_m) : "not identifiable",
                    Length(u, row.predicted_max_m),
                    Length(u, row.random_predicted_rms_m) + " (" + std::to_string(row.random_identifiable) + "/" +
                        std::to_string(o.random_subsets) + ")",
                    std::isfinite(row.monte_carlo_rms_m)
                        ? Length(u, row.monte_carlo_rms_m) + " (" + std::to_string(row.monte_carlo_converged) + ")"
                        : (row.monte_carlo_message.empty() ? "–" : "not run (see below)"),
                    Ratio(row.monte_carlo_rms_m, row.predicted_rms_m),
                    PosesFile(row.poses)});
  }
  std::vector<std::string> header = {"poses",
                                     PoseCriterionNames().Name(o.criterion) + std::string(" chosen"),
                                     PoseCriterionNames().Name(o.criterion) + std::string(" random (mean)"),
                                     "predicted rms [" + un + "]",
                                     "predicted max [" + un + "]",
                                     "random: predicted rms [" + un + "] (identifiable)",
                                     "Monte Carlo rms [" + un + "] (converged)",
                                     "Monte Carlo / predicted",
                                     "joint targets"};
  if (o.criterion == PoseCriterion::kAccuracy) {  // its index is the predicted rms itself
    header.erase(header.begin() + 1, header.begin() + 3);
    for (std::vector<std::string>& row : rows) row.erase(row.begin() + 1, row.begin() + 3);
  }
  r->Heading(2, "Predicted accuracy against the number of poses");
  r->Table(header, rows);
  return u;
}

// What the table means: the recommendation, the Monte Carlo check, what it covers.
std::vector<std::string> PlanNotes(const Plan& plan, const DisplayUnit& u) {
  const PlanOptions& o = plan.options;
  const TrackerScenario& s = o.scenario;
  const std::string un = u.name;
  std::vector<std::string> notes;
  notes.push_back("All " + std::to_string(o.candidates) + " candidates measured: predicted rms " +
                  Length(u, plan.predicted_all_rms_m) + " " + un + ".");
  const int recommended = RecommendedPoses(plan);
  const std::string wanted = o.target_rms_m > 0 ? "the target rms of " + Length(u, o.target_rms_m) + " " + un
                                                : "at most twice the error of all candidates";
  if (recommended > 0) {
    notes.push_back("Fewest poses listed that predict " + wanted + ": **" + std::to_string(recommended) + "** (" +
                    PosesFile(recommended) + ").");
  } else {
    notes.push_back("No number of poses listed predicts " + wanted + ": plan more poses (pose_counts, candidates).");
  }
  int checked = 0;
  const double worst = WorstAgreement(plan, &checked);
  if (checked > 0) {
    notes.push_back("Monte Carlo against the prediction: largest difference " + Text("%.1f", 100 * worst) + " % over " +
                    std::to_string(checked) + " rows" +
                    (worst <= 0.2 ? " (within 20 %: the covariance describes what these poses give)."
                                  : " (beyond 20 %: the linearisation does not hold for the smallest sets)."));
  }
  notes.push_back(
      "What the check covers: the measurement noise and the nonlinearity of the model, on a true robot "
      "whose kinematic values differ from the nominal ones (the draws are its kinematics plus noise, the "
      "values the data cannot separate held at its own). Errors no kinematic model holds (joint "
      "compliance, backlash, a warm robot) come on top, on the robot as in a calibration run.");
  for (const PlanRow& row : plan.rows) {
    if (!row.monte_carlo_message.empty()) {
      notes.push_back("Monte Carlo check of " + std::to_string(row.poses) + " poses: " + row.monte_carlo_message + ".");
    }
  }
  if (s.compliance_rad_per_nm > 0) {
    notes.push_back(
        "compliance_rad_per_nm is set: the candidates' simulation bends the true robot, but the Monte "
        "Carlo draws (its kinematics plus noise) do not; a run on such data ends above the prediction.");
  }
  if (!plan.dependent.empty()) {
    std::string names;
    for (size_t k = 0; k < plan.dependent.size() && k < 12; ++k) names += (k ? ", " : "") + plan.dependent[k];
    if (plan.dependent.size() > 12) names += ", …";
    notes.push_back("Held at nominal (not separable from the others by position data): " + names + ".");
  }
  notes.push_back(
      "Joint targets in poses/ are in radians, one column per model variable, in candidate order "
      "(measure them in any order); give them to the robot with the nominal model.");
  return notes;
}

}  // namespace

Report PlanReport(const Plan& plan, const std::string& plan_file, bool with_plot) {
  Report r("Pose plan: " + plan.robot);
  AddPlanSetup(&r, plan, plan_file);
  AddCellLimits(&r, plan.options);
  AddPoseChoice(&r, plan.options);
  const DisplayUnit u = AddPlanTable(&r, plan);
  r.List(PlanNotes(plan, u));
  if (with_plot) r.Image("plan", "plan.svg", "predicted accuracy against the number of poses");
  return r;
}

namespace {

// plan.csv: a row per number of poses, full precision.
void WritePlanCsv(const Plan& plan, const std::filesystem::path& dir) {
  std::vector<std::vector<std::string>> table;
  auto cell = [](double x) { return Text("%.9g", x); };
  for (const PlanRow& r : plan.rows) {
    table.push_back({std::to_string(r.poses),
                     cell(r.index),
                     cell(r.index_random),
                     cell(r.predicted_rms_m),
                     cell(r.predicted_max_m),
                     cell(r.random_predicted_rms_m),
                     std::to_string(r.random_identifiable),
                     cell(r.monte_carlo_rms_m),
                     std::to_string(r.monte_carlo_converged)});
  }
  for (std::vector<std::string>& row : table) {
    for (std::string& c : row) {
      if (c == "–") c = "nan";
    }
  }
  WriteCsv(dir / "plan.csv",
           {"poses",
            "index",
            "index_random_mean",
            "predicted_rms_m",
            "predicted_max_m",
            "random_predicted_rms_median_m",
            "random_identifiable",
            "monte_carlo_rms_m",
            "monte_carlo_converged"},
           table,
           "calib plan: " + std::string(PoseCriterionNames().Name(plan.options.criterion)) + " selection; predicted and Monte Carlo held-out rms [m]");
}

// poses/poses_N.csv (the chosen joint targets) and test_configurations.csv.
void WritePoseFiles(const Plan& plan, const std::filesystem::path& dir) {
  std::filesystem::create_directory(dir / "poses");
  for (const PlanRow& r : plan.rows) {
    std::vector<std::vector<std::string>> q;
    for (int i : r.indices) {
      std::vector<std::string> row;
      for (double x : plan.candidate_configurations.at(i)) row.push_back(Text("%.12g", x));
      q.push_back(row);
    }
    WriteCsv(dir / PosesFile(r.poses),
             plan.variable_names,
             q,
             "calib plan: " + std::to_string(r.poses) + " poses of " + plan.robot + " chosen by " +
                 PoseCriterionNames().Name(plan.options.criterion) + std::string(" (joint angles [rad])"));
  }
  std::vector<std::vector<std::string>> tests;
  for (const std::vector<double>& q : plan.test_configurations) {
    std::vector<std::string> row;
    for (double x : q) row.push_back(Text("%.12g", x));
    tests.push_back(row);
  }
  WriteCsv(dir / "test_configurations.csv",
           plan.variable_names,
           tests,
           "calib plan: the test configurations the accuracy is predicted over (joint angles [rad]); a job's "
           "\"workspace\": {\"file\": ...} states every frame's accuracy over them");
}

// plan.svg: predicted (chosen, random) and Monte Carlo accuracy against the number of poses.
void DrawPlanPlot(const Plan& plan, const std::filesystem::path& dir) {
  svg::Line chosen{"chosen poses (predicted)", {}, {}}, random{"random poses (predicted, median)", {}, {}},
      mc{"chosen poses (Monte Carlo)", {}, {}};
  for (const PlanRow& r : plan.rows) {
    auto add = [&](svg::Line* l, double y) {
      if (std::isfinite(y) && y > 0) {
        l->x.push_back(r.poses);
        l->y.push_back(1e3 * y);
      }
    };
    add(&chosen, r.predicted_rms_m);
    add(&random, r.random_predicted_rms_m);
    add(&mc, r.monte_carlo_rms_m);
  }
  std::vector<svg::Line> lines = {chosen, random};
  if (!mc.x.empty()) lines.push_back(mc);
  WriteTextFile(dir / "plan.svg",
                svg::Lines("Predicted accuracy at the test configurations",
                           "number of poses",
                           "rms position error [mm]",
                           lines,
                           true,
                           true));
}

}  // namespace

void WritePlanOutputs(const Plan& plan, const std::string& plan_file, const std::filesystem::path& dir, bool plots) {
  WriteJsonFile(dir / "plan.json", PlanJson(plan, plan_file));
  WritePlanCsv(plan, dir);
  WritePoseFiles(plan, dir);
  if (plots) DrawPlanPlot(plan, dir);
  const Report report = PlanReport(plan, plan_file, plots);
  WriteTextFile(dir / "plan.md", report.Markdown());
  WriteTextFile(dir / "plan.html", report.Html(dir));
}

}  // namespace calib
