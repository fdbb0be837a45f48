// The `calib` command line: run calibration jobs, simulate datasets, print the
// seed's tables. Flags live here only; the library never reads FLAGS_.
// Exit codes: 0 success, 1 a run that did not converge or failed, 2 bad input
// or a refused output place, 128 + n a signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP).
#include <gflags/gflags.h>
#include <glog/logging.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "calib/analysis/compensation.h"
#include "calib/analysis/plan.h"
#include "calib/analysis/pose_selection.h"
#include "calib/analysis/settings_bench.h"
#include "calib/analysis/validation.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "calib/report/bench_report.h"
#include "calib/report/montecarlo_report.h"
#include "calib/report/output.h"
#include "calib/report/plan_report.h"
#include "calib/seeds/correction.h"
#include "calib/seeds/hand_eye_evaluation.h"
#include "calib/seeds/seed_tables.h"
#include "datasets/camera_arm/camera_arm_dataset.h"
#include "datasets/dataset.h"
#include "datasets/io/csv.h"
#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/urdf_io.h"
#include "datasets/scenario.h"
#include "datasets/simulators/hand_eye_simulator.h"
#include "datasets/simulators/self_touch_simulator.h"
#include "models/base/interrupt.h"
#include "models/base/plausible.h"

DEFINE_string(out,
              "",
              "Output folder: a new or empty folder, or an earlier output of calib (replaced only once the new one is "
              "complete).");
DEFINE_bool(quiet, false, "No progress on stderr.");
DEFINE_bool(plots, true, "run, analyze: draw the report's plots (SVG, in plots/ and inlined in report.html).");
// simulate
DEFINE_string(
    scenario,
    "self_touch",
    "Simulation scenario: self_touch (seed 000), hand_eye (seed 002: cube placements), planar (plane touches) or "
    "tracker (a laser tracker measuring a reflector on the flange).");
DEFINE_double(compliance_factor, 2.0, "hand_eye: size of the gravity compliance of the true arm (0: none).");
DEFINE_double(stretch_factor, 1.0, "hand_eye: size of the cable stretch of the true arm (0: none).");
DEFINE_string(robot,
              "",
              "simulate: the nominal robot model (default per scenario: models/robots/icub_v1.json for self_touch, "
              "arms_robot.json for hand_eye, ur5_probe.json for planar, ur5_tracker.json for tracker); correct: the "
              "calibrated robot.json of a run.");
DEFINE_string(options,
              "",
              "simulate: JSON file of a registered scenario's own options (planar, tracker; see docs/formats.md).");
DEFINE_string(poses,
              "",
              "simulate --scenario tracker: a CSV of joint configurations to measure (one column per joint variable, "
              "e.g. a plan's poses/poses_NNN.csv) instead of drawing --samples of them.");
DEFINE_int32(samples, 300, "Successful self-touches kept for calibration.");
DEFINE_int32(held_out, 200, "Further self-touches kept for held-out evaluation.");
DEFINE_uint64(seed, 1, "Random seed of the simulation (truth, touches, noise).");
DEFINE_double(length_perturbation_m, 0.002, "Truth: each a, d moved by U[-x, x] [m].");
DEFINE_double(angle_perturbation_deg, 1.0, "Truth: each alpha, offset moved by U[-x, x] [deg].");
DEFINE_double(encoder_sigma_deg, 0.1, "Gaussian encoder noise on recorded joint angles [deg].");
DEFINE_double(activation_radius_m, 0.008, "Taxels within this distance of the contact fire [m].");
DEFINE_double(contact_offset_m, 0.004, "Contact point: a taxel plus a uniform offset in a disc of this radius [m].");
DEFINE_double(outlier_fraction,
              0.0,
              "self_touch: fraction of calibration samples with a wrong contact (the taxels around another taxel "
              "2-6 cm away); their indices go into dataset.json's simulation.outliers.");
DEFINE_string(touched_link, "l_wrist_prosup", "Joint whose frame carries the touched skin.");
DEFINE_string(touching_frame, "r_index_tip", "Frame that touches (fingertip).");
// correct
DEFINE_string(points, "", "CSV of points to correct (see calib correct --help).");
DEFINE_string(targets, "", "correct: CSV of joint targets taught with the nominal model, or of wanted x, y, z.");
DEFINE_string(nominal,
              "",
              "correct --targets: the nominal robot model (robot.json or URDF) the targets were taught with.");
DEFINE_string(frame, "", "correct --targets: the frame that must reach the targets (the tool, the flange).");
DEFINE_double(max_change_rad,
              0.05,
              "correct --targets: a compensation that moves a joint by more than this [rad] is flagged large_change.");
DEFINE_string(register,
              "",
              "evaluate: set-up frames to fit again before judging the model, comma-separated names or patterns "
              "as a job's free list (e.g. tracker: a tracker set up anew for a second campaign); the robot is held.");
DEFINE_string(map, "", "kNN map written by a seed-002 run (knn_map.json or hybrid_map.json).");
DEFINE_string(camera_frame, "camera", "Frame the camera measurements are in.");
DEFINE_bool(overwrite, false, "correct: replace an existing --out file (never one of the inputs).");
// select-poses
DEFINE_int32(count, 30, "Number of samples to choose.");
DEFINE_string(draw, "simulator",
              "montecarlo: simulator (whole datasets drawn again from the dataset's simulator: is the noise model "
              "right?) or model (the model's own noise on fixed poses: the Cramér-Rao check).");
DEFINE_int32(draws, 20, "montecarlo: simulated datasets (or noise draws) K.");
DEFINE_int32(threads, 2, "montecarlo: draws made concurrently (the result does not depend on it).");
DEFINE_string(criterion,
              "O1",
              "Observability index to maximise: O1 (D-optimal), O3 (E-optimal), O4 (noise amplification).");

// bench
DEFINE_string(settings, "", "bench: a JSON file of settings to time (replaces the job's \"bench\" block).");
DEFINE_int32(repeats, 0, "bench: timed solves per setting (0: the bench block's, default 5).");

namespace {

struct Command {
  const char* usage;
  const char* summary;
  std::vector<const char*> flags;
  int (*run)(const std::vector<std::string>& args);
};

void PrintFlags(const std::vector<const char*>& flags) {
  for (const char* name : flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(name, &info)) continue;
    std::printf("  --%-24s %s (default: %s)\n",
                name,
                info.description.c_str(),
                info.default_value.empty() ? "\"\"" : info.default_value.c_str());
  }
}

void PrintNotes(const std::vector<std::string>& notes) {
  for (const std::string& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());
}

// Whether a flag was given on the command line (rather than left at its default).
bool Given(const char* flag) { return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default; }

// Range check of a numeric flag: finite and in [lo, hi].
void RequireRange(const char* flag, double value, double lo, double hi, const char* unit) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    char msg[200];
    std::snprintf(msg,
                  sizeof msg,
                  "--%s: expected a number in [%.10g, %.10g]%s%s, got %.10g",
                  flag,
                  lo,
                  hi,
                  *unit ? " " : "",
                  unit,
                  value);
    throw calib::InputError(msg);
  }
}

// Progress on stderr unless --quiet; warnings always.
class StderrReporter : public calib::Reporter {
 public:
  void Progress(const std::string& line) override {
    if (!FLAGS_quiet) std::fprintf(stderr, "%s\n", line.c_str());
  }
  void Warning(const std::string& text) override { std::fprintf(stderr, "%s\n", text.c_str()); }
};

// The seed-002 evaluation block, checked before the fit.
std::optional<calib::HandEyeEvaluationOptions> ReadEvaluation(const calib::CalibrationProblem& job) {
  if (job.evaluation.is_null()) return std::nullopt;
  calib::HandEyeEvaluationOptions options =
      calib::ReadHandEyeEvaluation(job.evaluation, job.file.string(), job.file.parent_path());
  if (job.datasets.at(0).spec.kind != "camera_arm") {
    throw calib::InputError(job.file.string() + ": evaluation: needs a camera_arm dataset first in \"datasets\"");
  }
  return options;
}

// Seed 002's test touches after the fit: the result goes into result.json
// ("evaluation") and the maps into their own files.
void Evaluate(const calib::CalibrationProblem& job,
              const calib::ParameterValues& solution,
              const calib::HandEyeEvaluationOptions& options,
              calib::Reporter& reporter,
              nlohmann::json* extra,
              std::vector<std::pair<std::string, nlohmann::json>>* files) {
  const calib::CameraArmDataset placements = calib::LoadCameraArmDataset(job.datasets[0].spec.path, *job.model);
  const calib::HandEyeEvaluation e =
      calib::EvaluateHandEye(placements, *job.model, calib::ModelWithValues(job, solution), options, reporter);
  (*extra)["evaluation"] = calib::ToJson(e);
  *files = {{"knn_map.json", e.knn_map}, {"hybrid_map.json", e.hybrid_map}};
  std::printf(
      "%s: mean touch error over %d tests (%d dropped): uncalibrated %.4f m, kNN map %.4f m, "
      "parametric %.4f m, hybrid %.4f m\n",
      options.protocol.c_str(),
      e.tests,
      e.failures,
      e.uncalibrated_m,
      e.knn_m,
      e.parametric_m,
      e.hybrid_m);
}

void PrintRunSummary(const calib::CalibrationProblem& job,
                     const calib::AnalyzedRun& analyzed,
                     const std::filesystem::path& out) {
  const calib::RunResult& result = analyzed.run;
  const calib::TrialResult& best = result.trials[result.best];
  std::printf("%s: mean error %.5f m -> %.5f m over %d samples",
              job.name.c_str(),
              best.before.all.mean_m,
              best.after.all.mean_m,
              best.after.all.count);
  if (best.after.has_held_out) {
    std::printf("; held-out vs truth %.5f m -> %.5f m", best.before.held_out.mean_m, best.after.held_out.mean_m);
  }
  const calib::Identifiability& id = analyzed.at_solution.identifiability;
  const std::string fixed = analyzed.auto_fixed.empty()
                                ? std::string()
                                : ", " + std::to_string(analyzed.auto_fixed.size()) + " dependent values fixed";
  std::string files;
  for (const char* f : {"result.json",
                        "robot.json",
                        "nominal_robot.json",
                        "robot.urdf",
                        "joint_table.csv",
                        "dh_table.csv",
                        "robot_dh.json",
                        "identifiability.json",
                        "residuals.csv",
                        "report.md",
                        "report.html"}) {
    if (std::filesystem::exists(out / f)) files += (files.empty() ? "" : ",") + std::string(f);
  }
  std::printf(
      " (best of %zu starts, %d iterations, %.3f s)\nidentifiability: rank %d of %zu free parameters%s\n"
      "wrote %s/{%s}\n",
      result.trials.size(),
      best.iterations,
      best.time_s,
      id.rank,
      id.columns.size(),
      fixed.c_str(),
      out.c_str(),
      files.c_str());
}

// Arguments a command cannot run with: the message, the usage, exit 2.
int UsageError(const std::string& problem, const char* usage) {
  std::fprintf(stderr, "error: %s\nusage: %s\n", problem.c_str(), usage);
  return 2;
}

// What is wrong with a command's arguments (empty: nothing): the number of
// files named (`what`, between `min` and `max`) and the flags it needs.
std::string ArgumentProblem(const std::vector<std::string>& args,
                            size_t min,
                            size_t max,
                            const char* what,
                            std::initializer_list<std::pair<const char*, const std::string*>> required) {
  std::string missing;
  for (const auto& [flag, value] : required) {
    if (value->empty()) missing += (missing.empty() ? "" : ", ") + std::string(flag);
  }
  if (!missing.empty()) return missing + (missing.find(',') == std::string::npos ? " is" : " are") + " missing";
  if (args.size() < min || args.size() > max) {
    std::string given;
    for (const std::string& a : args) given += (given.empty() ? "'" : ", '") + a + "'";
    const std::string count = min == max ? std::to_string(min) : max > 1000 ? std::to_string(min) + " or more"
                                                                           : std::to_string(min) + " to " + std::to_string(max);
    return "expected " + count + " " + what + ", got " + std::to_string(args.size()) +
           (given.empty() ? std::string() : " (" + given + ")");
  }
  return "";
}

int RunJob(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 1, 1, "job file", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib run JOB.json --out DIR [--quiet]");
  }
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  const std::optional<calib::HandEyeEvaluationOptions> evaluation = ReadEvaluation(job);
  reporter.Progress("job '" + job.name + "': robot " + job.model->name + ", " +
                    std::to_string(job.parameters.NumFree()) + " free parameters, " +
                    std::to_string(job.perturbation.trials) + " start(s)");
  calib::OutputFolder out(FLAGS_out, "run");  // refused now (inputs read), not after the solve
  const calib::AnalyzedRun analyzed = calib::RunAndAnalyze(job, reporter);
  const calib::RunResult& result = analyzed.run;
  if (result.best < 0) {
    std::fprintf(stderr, "error: %s: no start converged. Nothing written.\n", args[0].c_str());
    for (size_t k = 0; k < result.trials.size(); ++k) {
      const calib::TrialResult& t = result.trials[k];
      std::fprintf(stderr,
                   "  start %zu: %s after %d iterations (%s)%s%s\n",
                   k + 1,
                   t.termination.c_str(),
                   t.iterations,
                   t.message.c_str(),
                   t.diagnosis.empty() ? "" : ": ",
                   t.diagnosis.c_str());
    }
    return 1;
  }
  nlohmann::json extra = nlohmann::json::object();
  std::vector<std::pair<std::string, nlohmann::json>> files;
  if (evaluation) Evaluate(job, result.trials[result.best].final, *evaluation, reporter, &extra, &files);
  std::optional<calib::ValidationResult> validation;
  if (job.validation.enabled()) {
    validation = calib::Validate(job, job.validation, reporter);
    for (const calib::HeldOutStats& h : validation->datasets) {
      char line[200];
      std::snprintf(line,
                    sizeof line,
                    "  held out '%s': %d samples, rms %.3f mm (covariance predicts %.3f mm)",
                    h.dataset.c_str(),
                    h.samples,
                    1e3 * h.rms_m,
                    1e3 * h.predicted_rms_m);
      reporter.Progress(line);
    }
  }
  calib::RunOutputNotes notes;
  out.Write([&](const std::filesystem::path& dir) {
    notes = calib::WriteRunOutputs(job, analyzed, dir, extra, files, FLAGS_plots, validation ? &*validation : nullptr);
  });
  PrintNotes(out.notes());
  for (const std::string& w : notes.warnings) reporter.Warning("warning: " + w);
  for (const std::string& line : notes.frames) std::printf("%s\n", line.c_str());
  PrintRunSummary(job, analyzed, out.path());
  if (!notes.plausibility.ok()) {
    std::string text = notes.plausibility.accepted ? "implausible result, accepted by the job (accept_implausible):"
                                                   : "error: implausible result (robot.urdf not written; the job's "
                                                     "\"accept_implausible\": true accepts it):";
    for (const std::string& r : notes.plausibility.reasons) text += "\n  - " + r;
    reporter.Warning(text);
    if (!notes.plausibility.accepted) return 1;
  }
  return 0;
}

int Analyze(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 1, 1, "job file", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib analyze JOB.json --out DIR [--quiet]");
  }
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::OutputFolder out(FLAGS_out, "analyze");
  const calib::Analysis analysis = calib::AnalyzeAt(job, job.initial, job.parameters);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteAnalysisOutputs(job, analysis, dir, FLAGS_plots); });
  PrintNotes(out.notes());
  const calib::Identifiability& id = analysis.identifiability;
  if (id.num_residuals < static_cast<int>(id.columns.size())) {
    std::printf("%s: only %d residuals for %zu free parameters: at most %d combinations can be identified\n",
                job.name.c_str(),
                id.num_residuals,
                id.columns.size(),
                id.num_residuals);
  }
  std::printf(
      "%s: %zu free parameters, rank %d; %zu not identifiable, %zu weakly identifiable; O1 %.4g (identifiable set)\n",
      job.name.c_str(),
      id.columns.size(),
      id.rank,
      id.unidentifiable.size(),
      id.weakly_identifiable.size(),
      id.observability_base.O1);
  for (const auto& c : id.unidentifiable) std::printf("  - %s\n", c.words.c_str());
  std::printf("wrote %s/{identifiability.json,report.md,report.html}\n", out.path().c_str());
  return 0;
}

// A robot the program ships (`relative` to the source tree's root), wherever
// calib is run from: the source tree it was built from, then the installed copy.
std::string BundledRobot(const std::filesystem::path& relative) {
  for (const char* root_dir : {CALIB_SOURCE_DIR, CALIB_DATA_DIR}) {
    const std::filesystem::path root(root_dir);
    std::error_code ec;
    if (std::filesystem::is_regular_file(root / relative, ec)) return (root / relative).string();
  }
  throw calib::InputError("the default robot " + relative.string() + " is in neither " + CALIB_SOURCE_DIR + " nor " +
                          CALIB_DATA_DIR + ": give one with --robot FILE");
}

// Seed 002: cube placements by the WAM arm, sensed by the stereo head.
int SimulateHandEye() {
  const std::string robot = FLAGS_robot.empty() ? BundledRobot("models/robots/arms_robot.json") : FLAGS_robot;
  RequireRange("compliance_factor", FLAGS_compliance_factor, 0, 100, "");
  RequireRange("stretch_factor", FLAGS_stretch_factor, 0, 100, "");
  const calib::RobotModel nominal = calib::LoadRobotModel(robot);
  calib::OutputFolder out(FLAGS_out, "simulate", /*dataset=*/true);
  calib::HandEyeScenario sc;
  sc.seed = FLAGS_seed;
  sc.compliance_factor = FLAGS_compliance_factor;
  sc.stretch_factor = FLAGS_stretch_factor;
  calib::HandEyeSystem system(nominal, sc);
  int attempts = 0;
  const std::vector<calib::HandEyeSystem::Placement> placements = system.CollectCalibration(&attempts);
  if (placements.empty()) {
    std::fprintf(stderr, "error: no placement reachable and visible in %d attempts; nothing written\n", attempts);
    return 1;
  }
  out.Write([&](const std::filesystem::path& dir) {
    calib::WriteHandEyeDataset(dir, out.path(), robot, system, placements, attempts);
    calib::ReadBackDatasets(dir);
  });
  PrintNotes(out.notes());
  int top = 0;
  for (const auto& p : placements) top += p.sample.grasp == "top";
  std::printf("%zu cube placements of %d grid positions x orientations (%d top-down, %zu side); wrote %s\n",
              placements.size(),
              attempts,
              top,
              placements.size() - top,
              out.path().c_str());
  return 0;
}

// A scenario registered by the datasets library (planar, ...): generic flags
// and its own options from --options FILE.json.
// `counts`: the samples and held-out counts always from their flags (their
// defaults too); else only when given.
int SimulateRegistered(const std::string& name,
                       const nlohmann::json& options,
                       const std::string& options_file,
                       bool counts) {
  const calib::Scenario& scenario = *calib::FindScenario(name);
  StderrReporter reporter;
  calib::ScenarioOptions o;
  o.seed = FLAGS_seed;
  if (counts || Given("samples")) o.samples = FLAGS_samples;
  if (counts || Given("held_out")) o.held_out = FLAGS_held_out;
  o.options = options;
  o.options_file = options_file;
  if (!FLAGS_poses.empty()) {
    if (Given("samples")) throw calib::InputError("--poses: the poses file gives the samples; leave out --samples");
    o.poses_file = FLAGS_poses;
  }
  o.robot_file = FLAGS_robot.empty() ? BundledRobot(scenario.default_robot) : FLAGS_robot;
  const calib::RobotModel nominal = calib::LoadRobotModel(o.robot_file);
  calib::OutputFolder out(FLAGS_out, "simulate", /*dataset=*/true);
  reporter.Progress("simulating scenario '" + name + "' on " + nominal.name);
  const calib::SimulatedData data = calib::RunScenario(name, nominal, o, reporter);
  out.Write([&](const std::filesystem::path& dir) {
    data.write(dir, out.path());
    calib::ReadBackDatasets(dir);
  });
  PrintNotes(out.notes());
  std::printf("%s; wrote %s\n", data.summary.c_str(), out.path().c_str());
  return 0;
}

// Flags of another scenario are refused rather than silently ignored.
void CheckScenarioFlags() {
  std::map<std::string, std::vector<std::string>> own = {{"self_touch",
                                                          {"samples",
                                                           "held_out",
                                                           "length_perturbation_m",
                                                           "angle_perturbation_deg",
                                                           "encoder_sigma_deg",
                                                           "activation_radius_m",
                                                           "contact_offset_m",
                                                           "outlier_fraction",
                                                           "touched_link",
                                                           "touching_frame"}},
                                                         {"hand_eye", {"compliance_factor", "stretch_factor"}}};
  for (const std::string& name : calib::RegisteredScenarios()) own.emplace(name, std::vector<std::string>{"samples", "held_out", "options"});
  if (own.count("tracker")) own["tracker"].push_back("poses");
  if (own.count(FLAGS_scenario) == 0) {
    std::string known;
    for (const auto& [name, flags] : own) known += (known.empty() ? "" : ", ") + name;
    throw calib::InputError("--scenario: unknown scenario '" + FLAGS_scenario + "' (known: " + known + ")");
  }
  const std::vector<std::string>& mine = own[FLAGS_scenario];
  for (const auto& [scenario, flags] : own) {
    for (const std::string& f : flags) {
      if (Given(f.c_str()) && std::find(mine.begin(), mine.end(), f) == mine.end()) {
        throw calib::InputError("--" + f + " applies to --scenario " + scenario + ", not to " + FLAGS_scenario +
                                " (see calib simulate --help)");
      }
    }
  }
}

// Seed 000: self-touches on the iCub, the registered self_touch scenario with
// its options from the flags.
int SimulateSelfTouch() {
  RequireRange("samples", FLAGS_samples, 1, calib::SelfTouchOptions::kMaxSamples, "");
  RequireRange("held_out", FLAGS_held_out, 0, calib::SelfTouchOptions::kMaxSamples, "");
  RequireRange("length_perturbation_m", FLAGS_length_perturbation_m, 0, 0.1, "m");
  RequireRange("angle_perturbation_deg", FLAGS_angle_perturbation_deg, 0, 28, "deg");
  RequireRange("encoder_sigma_deg", FLAGS_encoder_sigma_deg, 0, 5, "deg");
  RequireRange("activation_radius_m", FLAGS_activation_radius_m, 1e-6, 0.1, "m");
  RequireRange("contact_offset_m", FLAGS_contact_offset_m, 0, 0.1, "m");
  RequireRange("outlier_fraction", FLAGS_outlier_fraction, 0, 0.5, "");
  nlohmann::json options = {{"touched_link", FLAGS_touched_link},
                            {"touching_frame", FLAGS_touching_frame},
                            {"length_perturbation_m", FLAGS_length_perturbation_m},
                            {"angle_perturbation_rad", FLAGS_angle_perturbation_deg * M_PI / 180},
                            {"encoder_sigma_rad", FLAGS_encoder_sigma_deg * M_PI / 180},
                            {"activation_radius_m", FLAGS_activation_radius_m},
                            {"contact_offset_m", FLAGS_contact_offset_m},
                            {"outlier_fraction", FLAGS_outlier_fraction}};
  return SimulateRegistered("self_touch", options, "the flags", /*counts=*/true);
}

int Simulate(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 0, 0, "files", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib simulate --out DIR [--scenario NAME] [--robot FILE] [options]");
  }
  CheckScenarioFlags();
  if (FLAGS_scenario == "self_touch") return SimulateSelfTouch();
  if (FLAGS_scenario == "hand_eye") return SimulateHandEye();
  const nlohmann::json options = FLAGS_options.empty() ? nlohmann::json::object() : calib::ReadJsonFile(FLAGS_options);
  return SimulateRegistered(FLAGS_scenario, options, FLAGS_options.empty() ? "--options" : FLAGS_options, false);
}

// Monte Carlo validation of jobs' covariance: whole datasets drawn again from
// the simulator (default), or the model's own noise on fixed poses.
int MonteCarloCommand(const std::vector<std::string>& args) {
  const char* usage = "calib montecarlo JOB.json [JOB.json...] --out DIR [--draw simulator|model] [--draws K] "
                      "[--seed S] [--threads N] [--quiet]";
  if (const std::string problem = ArgumentProblem(args, 1, 100000, "job files", {{"--out", &FLAGS_out}});
      !problem.empty()) {
    return UsageError(problem, usage);
  }
  if (FLAGS_draw != "simulator" && FLAGS_draw != "model") {
    return UsageError("--draw: expected simulator or model, got '" + FLAGS_draw + "'", usage);
  }
  RequireRange("draws", FLAGS_draws, 2, 100000, "");
  RequireRange("threads", FLAGS_threads, 1, 256, "");
  StderrReporter reporter;
  nlohmann::json result;
  std::string table;
  if (FLAGS_draw == "model") {
    if (args.size() != 1) return UsageError("--draw model validates one job, got " + std::to_string(args.size()), usage);
    const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
    calib::OutputFolder out(FLAGS_out, "montecarlo");
    calib::MonteCarloOptions o;
    o.draws = FLAGS_draws;
    o.seed = FLAGS_seed;
    o.threads = FLAGS_threads;
    // The study perturbs every dataset's angles alike: by the noise they all carry.
    o.encoder_sigma_rad = job.datasets.at(0).encoder_sigma_rad;
    for (const calib::Dataset& d : job.datasets) {
      if (d.encoder_sigma_rad != o.encoder_sigma_rad) {
        throw calib::InputError(args[0] + ": --draw model perturbs every dataset's angles by one encoder noise; "
                                "the datasets '" + job.datasets[0].spec.name + "' and '" + d.spec.name +
                                "' carry different ones (build/bin/cramer_rao --encoder_sigma_deg chooses one)");
      }
    }
    const calib::MonteCarloResult r = calib::RunMonteCarlo(job, o, reporter);
    table = calib::MonteCarloTable(r);
    result = calib::ToJson(r);
    out.Write([&](const std::filesystem::path& dir) { calib::WriteMonteCarloOutputs(dir, result, table); });
    PrintNotes(out.notes());
    std::printf("%swrote %s/{montecarlo.json,montecarlo.md}\n", table.c_str(), out.path().c_str());
    return 0;
  }
  std::vector<std::filesystem::path> jobs(args.begin(), args.end());
  calib::OutputFolder out(FLAGS_out, "montecarlo");
  calib::SimulatorDrawOptions o;
  o.draws = FLAGS_draws;
  o.first_seed = FLAGS_seed;
  o.threads = FLAGS_threads;
  reporter.Progress(std::to_string(o.draws) + " datasets drawn again from the simulator, seeds " +
                    std::to_string(o.first_seed) + "-" + std::to_string(o.first_seed + o.draws - 1));
  const calib::SimulatorDrawResult r = calib::RunSimulatorDraws(jobs, o, reporter);
  table = calib::SimulatorDrawTable(r);
  for (const calib::JobHonesty& h : r.jobs) {
    if (h.runs < 2) {
      std::fprintf(stderr,
                   "%s\nerror: %s: %d of %d draws gave a truth check (see above); nothing written\n",
                   table.c_str(),
                   h.job.c_str(),
                   h.runs,
                   o.draws);
      return 1;
    }
  }
  result = calib::ToJson(r);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteMonteCarloOutputs(dir, result, table); });
  PrintNotes(out.notes());
  std::printf("%swrote %s/{montecarlo.json,montecarlo.md}\n", table.c_str(), out.path().c_str());
  return 0;
}

int SelectPosesCommand(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 1, 1, "job file", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib select-poses JOB.json --count N --criterion O1|O3|O4 --out DIR");
  }
  RequireRange("count", FLAGS_count, 1, 1000000, "");
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::OutputFolder out(FLAGS_out, "select-poses", /*dataset=*/true);
  calib::PoseSelectionOptions o;
  o.count = FLAGS_count;
  o.criterion = FLAGS_criterion;
  int n = 0;
  const std::vector<Eigen::MatrixXd> blocks = calib::SampleBlocks(job, &n);
  std::string error;
  if (!o.IsValid(static_cast<int>(blocks.size()), &error)) throw calib::InputError(error);
  reporter.Progress("selecting " + std::to_string(o.count) + " of " + std::to_string(blocks.size()) + " samples by " +
                    o.criterion + " over " + std::to_string(n) + " identifiable parameters");
  const calib::PoseSelection sel = calib::SelectPoses(blocks, o);
  char summary[512];
  std::snprintf(summary,
                sizeof summary,
                "%s of %d poses: all %zu samples %.5g; random %d (mean of %d) %.5g; greedy %.5g; after %d exchanges "
                "in %d passes %.5g",
                o.criterion.c_str(),
                o.count,
                blocks.size(),
                sel.index_all,
                o.count,
                o.random_subsets,
                sel.index_random,
                sel.index_greedy,
                sel.exchanges,
                sel.passes,
                sel.index_after);
  out.Write([&](const std::filesystem::path& dir) {
    const std::string description = std::string("Selected by calib select-poses from ") + args[0] + ": " + summary;
    job.datasets[0].write_subset(*job.model, sel.indices, dir, description);
    const nlohmann::json report = {{"job", args[0]},
                                   {"criterion", o.criterion},
                                   {"count", o.count},
                                   {"num_candidates", blocks.size()},
                                   {"num_parameters", sel.num_parameters},
                                   {"indices", sel.indices},
                                   {"index",
                                    {{"all_samples", sel.index_all},
                                     {"random_mean", sel.index_random},
                                     {"random_subsets", o.random_subsets},
                                     {"greedy", sel.index_greedy},
                                     {"after_exchange", sel.index_after}}},
                                   {"exchanges", sel.exchanges},
                                   {"passes", sel.passes}};
    calib::WriteJsonFile(dir / "selection.json", report);
  });
  PrintNotes(out.notes());
  std::printf("%s\nwrote %s/{dataset.json,samples.csv,selection.json}\n", summary, out.path().c_str());
  return 0;
}

int PlanCommand(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 1, 1, "plan file", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib plan PLAN.json --out DIR [--quiet]");
  }
  StderrReporter reporter;
  calib::PlanOptions options;
  std::vector<std::vector<double>> candidates;
  const calib::CalibrationProblem problem = calib::LoadPlan(args[0], reporter, &options, &candidates);
  calib::OutputFolder out(FLAGS_out, "plan");
  const calib::Plan plan = calib::MakePlan(problem, options, candidates, reporter);
  out.Write([&](const std::filesystem::path& dir) { calib::WritePlanOutputs(plan, args[0], dir, FLAGS_plots); });
  PrintNotes(out.notes());
  std::printf("%s: %d free values, %d identifiable; %d candidates, %d test configurations\n",
              problem.name.c_str(),
              plan.free_parameters,
              plan.base_parameters,
              options.candidates,
              options.test_configurations);
  std::printf("  poses  predicted rms [mm]  random [mm]  Monte Carlo [mm]\n");
  for (const calib::PlanRow& r : plan.rows) {
    std::printf("  %5d  %18.4f  %11.4f  %16.4f\n",
                r.poses,
                1e3 * r.predicted_rms_m,
                1e3 * r.random_predicted_rms_m,
                1e3 * r.monte_carlo_rms_m);
  }
  std::printf("  all %d candidates: %.4f mm\n", options.candidates, 1e3 * plan.predicted_all_rms_m);
  const int recommended = calib::RecommendedPoses(plan);
  const std::string wanted = options.target_rms_m > 0 ? "the target" : "within twice that";
  if (recommended > 0) {
    std::printf("  fewest poses listed that predict %s: %d\n", wanted.c_str(), recommended);
  } else {
    std::printf("  no number of poses listed predicts %s: plan more\n", wanted.c_str());
  }
  std::printf("wrote %s/{plan.json,plan.csv,plan.md,plan.html%s,test_configurations.csv,poses/}\n",
              out.path().c_str(),
              std::filesystem::exists(out.path() / "plan.svg") ? ",plan.svg" : "");
  return 0;
}

// `calib correct --targets`: compensated joint targets through the calibrated model.
int CompensateTargets() {
  std::string problem = ArgumentProblem(
      {}, 0, 0, "files", {{"--robot", &FLAGS_robot}, {"--nominal", &FLAGS_nominal}, {"--frame", &FLAGS_frame}, {"--out", &FLAGS_out}});
  if (problem.empty() && (!FLAGS_points.empty() || !FLAGS_map.empty())) {
    problem = std::string(!FLAGS_points.empty() ? "--points" : "--map") +
              " does not go with --targets (--targets compensates joint targets; --points corrects measured points)";
  }
  if (!problem.empty()) {
    return UsageError(problem,
        "calib correct --targets FILE.csv --robot CALIBRATED --nominal NOMINAL --frame FRAME --out OUT.csv "
        "[--overwrite]");
  }
  calib::CheckInputFile(FLAGS_targets);
  const calib::RobotModel calibrated = calib::LoadRobotModel(FLAGS_robot);
  const calib::RobotModel nominal = calib::LoadRobotModel(FLAGS_nominal);
  calib::OutputFile out(FLAGS_out, FLAGS_overwrite);
  RequireRange("max_change_rad", FLAGS_max_change_rad, 1e-6, 3.2, "rad");
  calib::CompensationLimits limits;
  limits.max_change_rad = FLAGS_max_change_rad;
  calib::CompensationSummary s;
  out.Write([&](const std::filesystem::path& file) {
    s = calib::CompensateTargets(nominal, calibrated, FLAGS_frame, FLAGS_targets, file, limits);
  });
  PrintNotes(out.notes());
  if (s.failed > 0) {
    std::fprintf(stderr,
                 "WARNING: %d target(s) not reached (ok = 0 in the output; CSV lines %s): beyond a joint limit or "
                 "out of reach of the calibrated robot\n",
                 s.failed,
                 s.failed_lines.c_str());
  }
  if (s.flagged > 0) {
    std::fprintf(stderr,
                 "WARNING: %d target(s) reached but suspect (column flag; CSV lines %s): a joint moves by more than "
                 "%.3g rad (large_change) or the pose is near a singularity, conditioning below %.3g "
                 "(near_singularity), where a small error takes a large joint motion: check them before commanding\n",
                 s.flagged,
                 s.flagged_lines.c_str(),
                 limits.max_change_rad,
                 limits.min_conditioning);
  }
  std::printf("compensated %d targets of frame '%s' (%d not reached); largest residual %.2e m",
              s.targets,
              FLAGS_frame.c_str(),
              s.failed,
              s.max_residual_m);
  if (s.mean_uncompensated_m > 0)
    std::printf("; uncompensated, the robot would miss by %.3e m on average", s.mean_uncompensated_m);
  std::printf("; wrote %s\n", out.path().c_str());
  return 0;
}

int Correct(const std::vector<std::string>& args) {
  if (args.empty() && !FLAGS_targets.empty()) return CompensateTargets();
  std::string problem = ArgumentProblem(args, 0, 0, "files", {{"--points (or --targets)", &FLAGS_points}, {"--out", &FLAGS_out}});
  if (!FLAGS_targets.empty() && problem.empty()) problem = "--targets takes no further arguments";
  if (!problem.empty()) {
    return UsageError(problem,
        "calib correct --points FILE.csv --out OUT.csv [--map MAP.json] [--robot ROBOT.json] [--overwrite]");
  }
  calib::CheckInputFile(FLAGS_points);
  calib::CorrectionInputs in;
  in.camera_frame = FLAGS_camera_frame;
  if (!FLAGS_map.empty()) {
    in.map = std::make_unique<calib::KnnMap>(calib::KnnMap::FromJson(calib::ReadJsonFile(FLAGS_map), FLAGS_map));
  }
  if (!FLAGS_robot.empty()) in.robot = std::make_unique<calib::RobotModel>(calib::LoadRobotModel(FLAGS_robot));
  calib::OutputFile out(FLAGS_out, FLAGS_overwrite);
  int n = 0;
  out.Write([&](const std::filesystem::path& file) { n = calib::CorrectPoints(in, FLAGS_points, file); });
  PrintNotes(out.notes());
  std::printf("corrected %d points (%s); wrote %s\n",
              n,
              in.map && in.robot ? "calibrated model, then kNN map"
              : in.map           ? "kNN map"
                                 : "calibrated model",
              out.path().c_str());
  return 0;
}

int Bench(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 1, 1, "job file", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib bench JOB.json --out DIR [--settings FILE.json] [--repeats N] [--quiet]");
  }
  RequireRange("repeats", FLAGS_repeats, 0, 1000, "");
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::BenchOptions options =
      FLAGS_settings.empty() ? calib::ReadBenchOptions(job, job.bench, args[0], "bench")
                             : calib::ReadBenchOptions(job, calib::ReadJsonFile(FLAGS_settings), FLAGS_settings, "");
  if (FLAGS_repeats > 0) options.repeats = FLAGS_repeats;
  reporter.Progress("job '" + job.name + "': " + std::to_string(options.settings.size()) + " settings, " +
                    std::to_string(options.warmup) + " warm-up and " + std::to_string(options.repeats) +
                    " timed solves each");
  calib::OutputFolder out(FLAGS_out, "bench");
  const calib::BenchReport bench = calib::RunSettingsBench(job, options, reporter);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteBenchOutputs(bench, dir, FLAGS_plots); });
  PrintNotes(out.notes());
  const calib::BenchResult& ref = bench.results[0];
  std::printf("%s: reference (%s, %s) median %.3f ms, %d iterations, %s\n",
              job.name.c_str(),
              ref.setting.linear_solver.c_str(),
              ref.setting.trust_region.c_str(),
              ref.median_s * 1e3,
              ref.iterations,
              ref.termination.c_str());
  if (bench.fastest_agreeing >= 0) {
    const calib::BenchResult& f = bench.results[bench.fastest_agreeing];
    std::printf("fastest agreeing setting: %s, median %.3f ms (%.2fx the reference)\n",
                f.setting.name.c_str(),
                f.median_s * 1e3,
                ref.median_s / f.median_s);
  } else {
    std::printf("no setting agrees with the reference (it did not converge: %s)\n", ref.message.c_str());
  }
  std::printf("wrote %s/{bench.json,bench.md,bench.html}\n", out.path().c_str());
  return bench.fastest_agreeing >= 0 ? 0 : 1;
}

// `calib evaluate MODEL.json DATASET.json...`: a calibrated model scored on
// new measurements (each dataset's kind from its own file).
int EvaluateCommand(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 2, 100000, "files (the model, then datasets)", {{"--out", &FLAGS_out}}); !problem.empty()) {
    return UsageError(problem, "calib evaluate MODEL.json DATASET.json [DATASET.json...] --out DIR [--register FRAMES] [--quiet]");
  }
  StderrReporter reporter;
  auto model = std::make_shared<calib::RobotModel>(calib::LoadRobotModel(args[0]));
  std::vector<calib::Dataset> datasets;
  for (size_t i = 1; i < args.size(); ++i) {
    calib::DatasetSpec spec;
    spec.path = args[i];
    // Named after its folder; a name taken (a/data, b/data) or unusable gets
    // the argument's position, so that every dataset stays an entry of its own.
    const auto taken = [&](const std::string& name) {
      return std::any_of(datasets.begin(), datasets.end(), [&](const calib::Dataset& d) { return d.spec.name == name; });
    };
    std::string base = std::filesystem::path(args[i]).parent_path().filename().string();
    if (base.empty() || base == "." || base == ".." || !calib::plausible::NameProblem(base).empty()) base = "dataset";
    spec.name = base;
    for (int k = 2; taken(spec.name); ++k) spec.name = base + "_" + std::to_string(k);
    const nlohmann::json meta = calib::ReadJsonFile(spec.path);
    if (!meta.is_object() || !meta.contains("kind") || !meta["kind"].is_string()) {
      throw calib::InputError(args[i] + ": kind: expected the dataset's kind (a string)");
    }
    spec.kind = meta["kind"];
    reporter.Progress("loading dataset '" + spec.name + "' (" + args[i] + ")");
    datasets.push_back(calib::LoadDataset(spec, *model, reporter));
  }
  calib::CalibrationProblem p = calib::MakeProblem(model, std::move(datasets));
  p.name = "evaluate";
  p.file = args[0];
  std::vector<std::string> registered;
  if (!FLAGS_register.empty()) {
    std::stringstream list(FLAGS_register);
    for (std::string pattern; std::getline(list, pattern, ',');) {
      const std::vector<calib::Coordinate> matches = calib::MatchParameters(p.layout, pattern);
      if (matches.empty()) {
        std::string frames;
        for (const calib::Frame& f : model->frames) frames += (frames.empty() ? "" : ", ") + f.name;
        throw calib::InputError("--register: '" + pattern + "' matches no frame of robot '" + model->name +
                                "' (its frames: " + frames + ")");
      }
      for (const calib::Coordinate& c : matches) {
        if (c.block < p.layout.num_model_blocks() && model->Block(c.block).kind == calib::ParameterBlock::kJoint) {
          throw calib::InputError("--register: " + c.name +
                                  " is a value of the robot; evaluate re-fits set-up frames only (the model is what "
                                  "it judges)");
        }
        p.parameters.free[c.block][c.index] = true;
        registered.push_back(c.name);
      }
    }
    calib::GuessInitialValues(&p, reporter);
  }
  calib::OutputFolder out(FLAGS_out, "evaluate");
  const calib::ModelEvaluation e = calib::EvaluateModel(p, reporter);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteEvaluationOutputs(p, e, args[0], dir); });
  PrintNotes(out.notes());
  std::printf("%s on %d samples: mean error %.5f m, rms %.5f m, max %.5f m",
              model->name.c_str(),
              e.metrics.all.count,
              e.metrics.all.mean_m,
              e.metrics.all.rms_m,
              e.metrics.all.max_m);
  if (e.metrics.has_held_out) std::printf("; held-out vs truth %.5f m", e.metrics.held_out.mean_m);
  if (!registered.empty()) std::printf("; %zu set-up values fitted again (--register)", registered.size());
  if (registered.empty() && e.noise_stated && e.variance_factor > 100) {
    std::string setup;
    for (size_t f = 0; f < model->frames.size(); ++f) {
      if (p.setup[model->TranslationBlock(static_cast<int>(f))]) setup += (setup.empty() ? "" : ",") + model->frames[f].name;
    }
    if (!setup.empty()) {
      reporter.Warning("warning: the residuals are " + std::to_string(static_cast<long long>(std::sqrt(e.variance_factor))) +
                       "x the stated noise: if the set-up moved since the fit (a tracker set up anew, a reflector "
                       "remounted), --register " + setup + " fits it again before judging the model");
    }
  }
  std::printf("; variance factor %.3f\nwrote %s/{evaluation.json,residuals.csv,report.md}\n",
              e.variance_factor,
              out.path().c_str());
  return 0;
}

int Tables(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, 1, 100000, "run folders", {}); !problem.empty()) {
    return UsageError(problem, "calib tables RUN_DIR...");
  }
  std::vector<std::filesystem::path> dirs(args.begin(), args.end());
  std::printf("%s", calib::SeedTables(dirs).c_str());
  return 0;
}

const std::map<std::string, Command>& Commands() {
  static const std::map<std::string, Command> commands = {
      {"run",
       {"calib run JOB.json --out DIR [--quiet]",
        "Run a calibration job: load the robot and datasets, check identifiability (a loud "
        "warning when rank-deficient; \"identifiability\": {\"auto_fix\": true} fixes the "
        "dependent values), solve from every start, analyse the solution, write "
        "DIR/result.json, DIR/robot.json, DIR/identifiability.json and DIR/report.md. Exits "
        "non-zero, writing nothing, on bad input or when no start converges.",
        {"out", "quiet", "plots"},
        RunJob}},
      {"analyze",
       {"calib analyze JOB.json --out DIR [--quiet]",
        "Observability and identifiability of the job's free parameters at its initial values, "
        "before any fit: singular values, rank, indices O1-O5, the combinations the data cannot "
        "see, a base parameter set and the covariance of the identifiable part. Writes "
        "DIR/identifiability.json and DIR/report.md.",
        {"out", "quiet", "plots"},
        Analyze}},
      {"simulate",
       {"calib simulate --out DIR [--robot FILE] [options]",
        "Simulate a dataset from a true robot perturbed from the nominal one. --scenario "
        "self_touch (seed 000): the self-touch solver, noisy encoders and activated-taxel "
        "positions; hand_eye (seed 002): cube placements sensed by the stereo head; planar: a "
        "probe touching planes; tracker: a laser tracker measuring a reflector on the flange (with "
        "--poses FILE.csv, exactly those configurations, e.g. a plan's); closed_loop: contacts held "
        "while the arms move (the registered scenarios take their own options in --options FILE.json). "
        "Writes DIR/dataset.json, samples.csv, held_out.csv and truth.json.",
        {"out",
         "quiet",
         "scenario",
         "robot",
         "samples",
         "held_out",
         "seed",
         "length_perturbation_m",
         "angle_perturbation_deg",
         "encoder_sigma_deg",
         "activation_radius_m",
         "contact_offset_m",
         "outlier_fraction",
         "touched_link",
         "touching_frame",
         "compliance_factor",
         "stretch_factor",
         "options",
         "poses"},
        Simulate}},
      {"correct",
       {"calib correct --points FILE.csv --out OUT.csv [--map MAP.json] [--robot ROBOT.json] [--overwrite]",
        "Apply a seed-002 calibration to new sensed points (objects, obstacles): --map applies a kNN "
        "map (knn_map.json of a run) to positions x, y, z sensed with the nominal model; --robot "
        "(a calibrated robot.json) turns raw measurements (neck angles, camera_x, camera_y, "
        "camera_z) into root-frame positions; both give the hybrid (use hybrid_map.json). Columns "
        "grasp (top | side) and yaw_rad give the wrist orientation. Writes the input columns plus "
        "corrected_x, corrected_y, corrected_z. An existing OUT.csv is replaced only with --overwrite, "
        "and never when it is one of the inputs. With --targets FILE.csv --robot CALIBRATED --nominal NOMINAL "
        "--frame FRAME: compensated joint targets, what to command so that the real robot puts FRAME where "
        "the nominal model would (joint columns, taught with the nominal model: position and orientation) "
        "or at x, y, z (root frame, position only; joint columns then give the posture to stay near), by "
        "inverse kinematics through the calibrated model; adds <joint>_compensated, "
        "uncompensated_error_m, residual_m (the predicted residual), orientation_residual_rad, ok "
        "(0: not reached within the limits, also listed in a warning), max_change_rad, conditioning and flag "
        "(large_change beyond --max_change_rad, default 0.05; near_singularity below 0.01), listed in a warning.",
        {"out", "points", "map", "robot", "camera_frame", "overwrite", "targets", "nominal", "frame", "max_change_rad"},
        Correct}},
      {"montecarlo",
       {"calib montecarlo JOB.json [JOB.json...] --out DIR [--draw simulator|model] [--draws K] [--seed S] "
        "[--threads N] [--quiet]",
        "Is the covariance the jobs report honest? --draw simulator (default): whole datasets drawn again from "
        "the simulator that made the jobs' one dataset (seeds S .. S+K-1: a new truth, poses, the sensors' own "
        "errors; the dataset.json records its simulation recipe), each calibrated as the job says; per job the "
        "pooled rms z of every estimate against its truth-equivalent, the count beyond 3 sigma, the mean NEES "
        "with its band and the values biased across draws. It checks the noise model itself. --draw model: "
        "one job, the model's own noise on its fixed poses around the truth (the Cramer-Rao check: the "
        "estimator and the covariance formula given the noise model; it cannot see a wrong noise model). "
        "Writes DIR/montecarlo.json and montecarlo.md.",
        {"out", "quiet", "draw", "draws", "seed", "threads"},
        MonteCarloCommand}},
      {"select-poses",
       {"calib select-poses JOB.json --count N --criterion O1|O3|O4 --out DIR",
        "Choose N of the job's dataset samples that maximise an observability index of the "
        "identifiable parameters (greedy addition, then exchange; determinant-lemma and "
        "Woodbury updates for O1). Writes the subset as a dataset (DIR/dataset.json, "
        "samples.csv) and DIR/selection.json with the index of all samples, of random "
        "subsets, after greedy and after exchange.",
        {"out", "quiet", "count", "criterion"},
        SelectPosesCommand}},
      {"plan",
       {"calib plan PLAN.json --out DIR [--quiet]",
        "How many poses, and which, before touching the robot: candidate configurations within the joint "
        "limits and the plan's workspace box (simulated measurements of the plan's tracker scenario), the "
        "identifiable parameters of the plan's free set, for each of the plan's numbers of poses a greedy and "
        "exchange selection on an observability index (or on the predicted accuracy itself: criterion "
        "\"accuracy\"), and the predicted accuracy of the calibrated model "
        "(the identifiable parameters' covariance propagated to the measured frame over test configurations), "
        "beside random choices and checked by a Monte Carlo study. A plan file is a job file with a \"plan\" "
        "block instead of \"datasets\" (docs/formats.md). Writes DIR/plan.json, plan.csv, plan.md, plan.html, "
        "plan.svg and poses/poses_N.csv (joint targets, rad).",
        {"out", "quiet", "plots"},
        PlanCommand}},
      {"bench",
       {"calib bench JOB.json --out DIR [--settings FILE.json] [--repeats N] [--quiet]",
        "Time the job's solve under a matrix of solver settings: linear solver and its dense or sparse "
        "backend, trust region (Levenberg-Marquardt, dogleg traditional and subspace), Jacobi scaling, "
        "threads, loss, and derivatives (the engine's chain rule, autodiff of the whole chain, numeric "
        "central differences). Each setting: warm-up, then repeats; median and min-max time, iterations, "
        "final cost and whether it agrees with the reference (the job's own settings). The matrix comes "
        "from the job's \"bench\" block or --settings (docs/formats.md). Writes DIR/bench.json, bench.md, "
        "bench.html and plots/bench.svg, and names the fastest setting that agrees.",
        {"out", "quiet", "plots", "settings", "repeats"},
        Bench}},
      {"evaluate",
       {"calib evaluate MODEL.json DATASET.json [DATASET.json...] --out DIR [--register FRAMES] [--quiet]",
        "Score a (calibrated) robot model, e.g. a run's robot.json, on measurements it was not fitted to: "
        "each dataset's kind from its own file, the model held; a dataset's own unknowns (a closed loop's "
        "contact points) are fitted first. Writes DIR/evaluation.json (error statistics per dataset, held-out "
        "error against a simulated truth, variance factor), DIR/residuals.csv and DIR/report.md. --register "
        "tracker (names or patterns, comma-separated) fits those set-up frames again first, the robot held: data "
        "of another campaign, the tracker set up anew.",
        {"out", "quiet", "register"},
        EvaluateCommand}},
      {"tables",
       {"calib tables RUN_DIR...",
        "Print the seed's Table II (end-effector error before/after, mean ± std over "
        "starts, plus held-out and parameter error against the simulated truth) and "
        "Table I (DH parameters, reversed links negated) from run folders.",
        {},
        Tables}},
  };
  return commands;
}

void PrintUsage() {
  std::printf("calib: kinematic calibration engine (Ceres)\n\nusage: calib <command> [args] [flags]\n\n");
  for (const auto& [name, c] : Commands()) std::printf("  %-12s %s\n", name.c_str(), c.usage);
  std::printf(
      "\n`calib <command> --help` documents the command and its flags.\n"
      "Exit codes: 0 success, 1 a run that did not converge or failed, 2 bad input or a refused output "
      "place, 128+n a signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP).\n");
}

// First SIGINT/SIGTERM/SIGHUP: ask the work to stop (it unwinds, removes its
// temporaries and keeps older outputs). A second one, a second or more later
// (supervisors such as timeout(1) deliver one signal twice), ends the process
// at once, unless an output is being swapped into place; the next run into
// the same place removes what is left.
struct timespec g_first_signal_time;

extern "C" void OnStopSignal(int signal) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
  if (calib::PendingSignal() == 0) g_first_signal_time = now;
  const bool repeated = now.tv_sec - g_first_signal_time.tv_sec >= 2;
  if (calib::PendingSignal() != 0 && repeated && !calib::CommitInProgress()) {
    static const char kMessage[] = "\ncalib: second signal: stopping now\n";
    (void)!write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
    _exit(128 + signal);
  }
  calib::RequestStop(signal);
}

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return with EINTR
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

// Sets the command's flags from argv[2..] and returns the positional
// arguments. Unlike gflags' parser, a bad value or an unknown flag is an
// input error (exit 2) rather than an exit(1) from inside the library.
std::vector<std::string> ParseFlags(const std::string& name, const Command& command, int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      args.push_back(arg);
      continue;
    }
    std::string flag = arg.substr(2), value;
    const size_t eq = flag.find('=');
    const bool has_value = eq != std::string::npos;
    if (has_value) {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
    }
    bool negated = false;
    auto known = [&](const std::string& f) {
      for (const char* c : command.flags) {
        if (f == c) return true;
      }
      return false;
    };
    if (!known(flag) && flag.rfind("no", 0) == 0 && known(flag.substr(2))) {
      flag = flag.substr(2);
      negated = true;
    }
    if (!known(flag)) {
      throw calib::InputError("calib " + name + ": unknown flag --" + flag + " (see calib " + name + " --help)");
    }
    const bool is_bool = gflags::GetCommandLineFlagInfoOrDie(flag.c_str()).type == "bool";
    if (negated) {
      if (!is_bool || has_value) throw calib::InputError("--no" + flag + ": only boolean flags can be negated");
      value = "false";
    } else if (!has_value) {
      if (is_bool) {
        value = "true";
      } else if (i + 1 < argc) {
        value = argv[++i];
      } else {
        throw calib::InputError("--" + flag + ": missing value");
      }
    }
    // Numbers as the readers take them everywhere: plain decimals, no blanks,
    // no hex (gflags alone takes "0x10" and " 5").
    const std::string type = gflags::GetCommandLineFlagInfoOrDie(flag.c_str()).type;
    double number = 0;
    long long integer = 0;
    const bool bad_number = (type == "double" && !calib::ParseDecimal(value, &number)) ||
                            ((type == "int32" || type == "int64" || type == "uint32" || type == "uint64") &&
                             !calib::ParseInteger(value, LLONG_MIN, LLONG_MAX, &integer));
    if (bad_number) {
      throw calib::InputError("--" + flag + ": invalid value '" + value + "' (expected " +
                              (type == "double" ? "a plain decimal number" : "a whole number in decimal digits") +
                              ")");
    }
    if (gflags::SetCommandLineOption(flag.c_str(), value.c_str()).empty()) {
      throw calib::InputError("--" + flag + ": invalid value '" + value + "' (expected " +
                              gflags::GetCommandLineFlagInfoOrDie(flag.c_str()).type + ")");
    }
  }
  return args;
}

int RunCommand(const std::string& name, const Command& command, int argc, char** argv) {
  try {
    const std::vector<std::string> args = ParseFlags(name, command, argc, argv);
    const int code = command.run(args);
    if (code == 0 && calib::PendingSignal() != 0) {
      // The signal came while the finished output was swapped into place.
      std::fprintf(stderr,
                   "calib %s: %s arrived after the output was complete; it holds the new results\n",
                   name.c_str(),
                   calib::SignalName(calib::PendingSignal()).c_str());
      return 128 + calib::PendingSignal();
    }
    return code;
  } catch (const calib::Interrupted& e) {
    std::fprintf(
        stderr, "calib %s: %s; nothing was written and any earlier output is unchanged\n", name.c_str(), e.what());
    return 128 + e.signal();
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // The path and the system's reason, not the library's wording. A path the
    // user named that cannot be (too long, missing, not a folder, not allowed)
    // is bad input; anything else a failure.
    const int code = e.code().value();
    std::string where = e.path1().string();
    if (!e.path2().empty()) where += " -> " + e.path2().string();
    std::fprintf(stderr, "error: %s: %s\n", where.c_str(), e.code().message().c_str());
    const bool named_badly =
        code == ENAMETOOLONG || code == ENOENT || code == ENOTDIR || code == EACCES || code == ELOOP || code == EROFS;
    return named_badly ? 2 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  // Ceres' own log lines ("Error in evaluating the ResidualBlock", "Terminating:
  // ...") are not the program's messages: what they say comes back in the
  // solver summary, which the run reports in its own words. Only a fatal check
  // prints; GLOG_minloglevel=0 in the environment shows them all.
  if (std::getenv("GLOG_minloglevel") == nullptr) FLAGS_minloglevel = google::GLOG_FATAL;
  InstallStopHandlers();
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    PrintUsage();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  auto it = Commands().find(name);
  if (it == Commands().end()) {
    std::fprintf(stderr, "calib: unknown command '%s'\n\n", name.c_str());
    PrintUsage();
    return 2;
  }
  const Command& command = it->second;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf("usage: %s\n\n%s\n\nflags:\n", command.usage, command.summary);
      PrintFlags(command.flags);
      return 0;
    }
  }
  return RunCommand(name, command, argc, argv);
}
