// The `calib` command line: run calibration jobs, simulate datasets, print the
// seed's tables. Flags live here only; the library never reads FLAGS_.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "calib/correction.h"
#include "calib/hand_eye_evaluation.h"
#include "calib/job.h"
#include "calib/json_util.h"
#include "calib/output.h"
#include "calib/pose_selection.h"
#include "calib/robot_io.h"
#include "calib/seed_tables.h"
#include "calib/solve.h"
#include "datasets/hand_eye_simulator.h"
#include "datasets/self_touch_simulator.h"

DEFINE_string(out, "", "Output folder; written complete or not at all (replaces an older one).");
DEFINE_bool(quiet, false, "No progress on stderr.");
DEFINE_string(python, "", "Python interpreter for the report plots (needs matplotlib); empty: /usr/bin/python3, then python3.");
// simulate
DEFINE_string(scenario, "self_touch", "Simulation scenario: self_touch (seed 000) or hand_eye (seed 002: cube placements).");
DEFINE_double(compliance_factor, 2.0, "hand_eye: size of the gravity compliance of the true arm (0: none).");
DEFINE_double(stretch_factor, 1.0, "hand_eye: size of the cable stretch of the true arm (0: none).");
DEFINE_string(robot, "models/robots/icub_v1.json", "Nominal robot model file.");
DEFINE_int32(samples, 300, "Successful self-touches kept for calibration.");
DEFINE_int32(held_out, 200, "Further self-touches kept for held-out evaluation.");
DEFINE_uint64(seed, 1, "Random seed of the simulation (truth, touches, noise).");
DEFINE_double(length_perturbation_m, 0.002, "Truth: each a, d moved by U[-x, x] [m].");
DEFINE_double(angle_perturbation_deg, 1.0, "Truth: each alpha, offset moved by U[-x, x] [deg].");
DEFINE_double(encoder_sigma_deg, 0.1, "Gaussian encoder noise on recorded joint angles [deg].");
DEFINE_double(activation_radius_m, 0.008, "Taxels within this distance of the contact fire [m].");
DEFINE_double(contact_offset_m, 0.004, "Contact point: a taxel plus a uniform offset in a disc of this radius [m].");
DEFINE_string(touched_link, "l_wrist_prosup", "Joint whose frame carries the touched skin.");
DEFINE_string(touching_frame, "r_index_tip", "Frame that touches (fingertip).");
// correct
DEFINE_string(points, "", "CSV of points to correct (see calib correct --help).");
DEFINE_string(map, "", "kNN map written by a seed-002 run (knn_map.json or hybrid_map.json).");
DEFINE_string(camera_frame, "camera", "Frame the camera measurements are in.");
// select-poses
DEFINE_int32(count, 30, "Number of samples to choose.");
DEFINE_string(criterion, "O1", "Observability index to maximise: O1 (D-optimal), O3 (E-optimal), O4 (noise amplification).");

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
    std::printf("  --%-24s %s (default: %s)\n", name, info.description.c_str(),
                info.default_value.empty() ? "\"\"" : info.default_value.c_str());
  }
}

void Progress(int done, int wanted) { std::fprintf(stderr, "  %d/%d self-touches\n", done, wanted); }

int RunJob(const std::vector<std::string>& args) {
  if (args.size() != 1 || FLAGS_out.empty()) {
    std::fprintf(stderr, "usage: calib run JOB.json --out DIR [--quiet]\n");
    return 2;
  }
  const calib::Job job = calib::LoadJob(args[0]);
  if (!FLAGS_quiet) {
    std::fprintf(stderr, "job '%s': robot %s, %d free parameters, %d start(s)\n", job.name.c_str(),
                 job.nominal.name.c_str(), job.parameters.NumFree(), job.perturbation.trials);
  }
  const calib::Calibration calibration(job, !FLAGS_quiet);
  const calib::AnalyzedRun analyzed = calib::RunAndAnalyze(calibration, !FLAGS_quiet);
  const calib::RunResult& result = analyzed.run;
  if (result.best < 0) {
    std::fprintf(stderr, "error: %s: no start converged (", args[0].c_str());
    for (const auto& t : result.trials) std::fprintf(stderr, " %s: %s;", t.termination.c_str(), t.message.c_str());
    std::fprintf(stderr, " ); raise solver.max_iterations or check the data. Nothing written.\n");
    return 1;
  }
  nlohmann::json extra = nlohmann::json::object();
  std::vector<std::pair<std::string, nlohmann::json>> files;
  if (job.has_evaluation) {
    const calib::HandEyeEvaluationOptions options =
        calib::ReadHandEyeEvaluation(job.evaluation, job.file.string(), job.file.parent_path());
    const calib::HandEyeEvaluation e =
        calib::EvaluateHandEye(calibration, calibration.WithValues(result.trials[result.best].final), options);
    extra["evaluation"] = calib::ToJson(e);
    files = {{"knn_map.json", e.knn_map}, {"hybrid_map.json", e.hybrid_map}};
    std::printf("%s: mean touch error over %d tests (%d dropped): uncalibrated %.4f m, kNN map %.4f m, "
                "parametric %.4f m, hybrid %.4f m\n",
                options.protocol.c_str(), e.tests, e.failures, e.uncalibrated_m, e.knn_m, e.parametric_m, e.hybrid_m);
  }
  calib::WriteRunOutputs(calibration, analyzed, FLAGS_out, FLAGS_python, extra, files);
  const calib::TrialResult& best = result.trials[result.best];
  std::printf("%s: mean error %.5f m -> %.5f m over %d samples", job.name.c_str(), best.before.all.mean_m,
              best.after.all.mean_m, best.after.all.count);
  if (best.after.has_held_out) {
    std::printf("; held-out vs truth %.5f m -> %.5f m", best.before.held_out.mean_m, best.after.held_out.mean_m);
  }
  const calib::Identifiability& id = analyzed.at_solution.identifiability;
  std::printf(" (best of %zu starts, %d iterations, %.3f s)\nidentifiability: rank %d of %zu free parameters%s\n"
              "wrote %s/{result.json,robot.json,identifiability.json,report.md,report.html}\n",
              result.trials.size(), best.iterations, best.time_s, id.rank, id.columns.size(),
              analyzed.auto_fixed.empty() ? "" : (", " + std::to_string(analyzed.auto_fixed.size()) + " dependent values fixed").c_str(),
              FLAGS_out.c_str());
  return 0;
}

int Analyze(const std::vector<std::string>& args) {
  if (args.size() != 1 || FLAGS_out.empty()) {
    std::fprintf(stderr, "usage: calib analyze JOB.json --out DIR [--quiet]\n");
    return 2;
  }
  const calib::Job job = calib::LoadJob(args[0]);
  const calib::Calibration calibration(job, !FLAGS_quiet);
  const calib::Analysis analysis = calib::AnalyzeAt(calibration, job.nominal, job.parameters);
  calib::WriteAnalysisOutputs(calibration, analysis, FLAGS_out, FLAGS_python);
  const calib::Identifiability& id = analysis.identifiability;
  std::printf("%s: %zu free parameters, rank %d; %zu not identifiable, %zu weakly identifiable; O1 %.4g (identifiable set)\n",
              job.name.c_str(), id.columns.size(), id.rank, id.unidentifiable.size(), id.weakly_identifiable.size(),
              id.observability_base.O1);
  for (const auto& c : id.unidentifiable) std::printf("  - %s\n", c.words.c_str());
  std::printf("wrote %s/{identifiability.json,report.md,report.html}\n", FLAGS_out.c_str());
  return 0;
}

// Seed 002: cube placements by the WAM arm, sensed by the stereo head.
int SimulateHandEye() {
  const bool default_robot = gflags::GetCommandLineFlagInfoOrDie("robot").is_default;
  const std::string robot = default_robot ? "models/robots/arms_robot.json" : FLAGS_robot;
  const calib::RobotModel nominal = calib::LoadRobotModel(robot);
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
  calib::WriteFolderAtomically(FLAGS_out, [&](const std::filesystem::path& dir) {
    calib::WriteHandEyeDataset(dir, std::filesystem::absolute(FLAGS_out), robot, system, placements, attempts);
  });
  int top = 0;
  for (const auto& p : placements) top += p.sample.grasp == "top";
  std::printf("%zu cube placements of %d grid positions x orientations (%d top-down, %zu side); wrote %s\n",
              placements.size(), attempts, top, placements.size() - top, FLAGS_out.c_str());
  return 0;
}

int Simulate(const std::vector<std::string>& args) {
  if (!args.empty() || FLAGS_out.empty()) {
    std::fprintf(stderr, "usage: calib simulate --out DIR [--robot FILE] [options]\n");
    return 2;
  }
  if (FLAGS_scenario == "hand_eye") return SimulateHandEye();
  if (FLAGS_scenario != "self_touch") {
    throw calib::InputError("--scenario: unknown scenario '" + FLAGS_scenario + "' (known: self_touch, hand_eye)");
  }
  const calib::RobotModel nominal = calib::LoadRobotModel(FLAGS_robot);
  calib::SelfTouchOptions o;
  o.num_samples = FLAGS_samples;
  o.num_held_out = FLAGS_held_out;
  o.seed = FLAGS_seed;
  o.length_perturbation_m = FLAGS_length_perturbation_m;
  o.angle_perturbation_rad = FLAGS_angle_perturbation_deg * M_PI / 180;
  o.encoder_sigma_rad = FLAGS_encoder_sigma_deg * M_PI / 180;
  o.activation_radius_m = FLAGS_activation_radius_m;
  o.contact_offset_m = FLAGS_contact_offset_m;
  o.touched_link = FLAGS_touched_link;
  o.touching_frame = FLAGS_touching_frame;
  std::string error;
  if (!o.IsValid(nominal, &error)) throw calib::InputError("simulate: " + error);
  if (!FLAGS_quiet) std::fprintf(stderr, "simulating %d + %d self-touches on a perturbed %s\n",
                                 o.num_samples, o.num_held_out, nominal.name.c_str());
  const calib::SelfTouchSimulation sim = calib::SimulateSelfTouch(nominal, o, FLAGS_quiet ? nullptr : Progress);
  const double rate = sim.attempts ? static_cast<double>(sim.successes) / sim.attempts : 0.0;
  if (static_cast<int>(sim.samples.size()) < o.num_samples || static_cast<int>(sim.held_out.size()) < o.num_held_out) {
    std::fprintf(stderr, "error: only %d of %d self-touches succeeded in %d attempts; nothing written\n",
                 sim.successes, o.num_samples + o.num_held_out, sim.attempts);
    return 1;
  }
  calib::WriteFolderAtomically(FLAGS_out, [&](const std::filesystem::path& dir) {
    calib::WriteSelfTouchDataset(dir, std::filesystem::absolute(FLAGS_out), FLAGS_robot, nominal, o, sim);
  });
  std::printf("%d self-touches in %d attempts (success rate %.1f %%); position sigma %.4f m; wrote %s\n",
              sim.successes, sim.attempts, 100 * rate, sim.position_sigma_m, FLAGS_out.c_str());
  return 0;
}

int SelectPosesCommand(const std::vector<std::string>& args) {
  if (args.size() != 1 || FLAGS_out.empty()) {
    std::fprintf(stderr, "usage: calib select-poses JOB.json --count N --criterion O1|O3|O4 --out DIR\n");
    return 2;
  }
  const calib::Job job = calib::LoadJob(args[0]);
  const calib::Calibration calibration(job, !FLAGS_quiet);
  calib::PoseSelectionOptions o;
  o.count = FLAGS_count;
  o.criterion = FLAGS_criterion;
  int n = 0;
  const std::vector<Eigen::MatrixXd> blocks = calib::SampleBlocks(calibration, &n);
  std::string error;
  if (!o.IsValid(static_cast<int>(blocks.size()), &error)) throw calib::InputError(error);
  if (!FLAGS_quiet) {
    std::fprintf(stderr, "selecting %d of %zu samples by %s over %d identifiable parameters\n", o.count, blocks.size(),
                 o.criterion.c_str(), n);
  }
  const calib::PoseSelection sel = calib::SelectPoses(blocks, o);
  char summary[512];
  std::snprintf(summary, sizeof summary,
                "%s of %d poses: all %zu samples %.5g; random %d (mean of %d) %.5g; greedy %.5g; after %d exchanges "
                "in %d passes %.5g",
                o.criterion.c_str(), o.count, blocks.size(), sel.index_all, o.count, o.random_subsets,
                sel.index_random, sel.index_greedy, sel.exchanges, sel.passes, sel.index_after);
  calib::WriteFolderAtomically(FLAGS_out, [&](const std::filesystem::path& dir) {
    const std::string description = std::string("Selected by calib select-poses from ") + args[0] + ": " + summary;
    calibration.builders()[0]->WriteSubset(job.nominal, sel.indices, dir, description);
    const nlohmann::json report = {{"job", args[0]},
                                   {"criterion", o.criterion},
                                   {"count", o.count},
                                   {"num_candidates", blocks.size()},
                                   {"num_parameters", sel.num_parameters},
                                   {"indices", sel.indices},
                                   {"index", {{"all_samples", sel.index_all},
                                              {"random_mean", sel.index_random},
                                              {"random_subsets", o.random_subsets},
                                              {"greedy", sel.index_greedy},
                                              {"after_exchange", sel.index_after}}},
                                   {"exchanges", sel.exchanges},
                                   {"passes", sel.passes}};
    calib::WriteTextFile(dir / "selection.json", report.dump(1) + "\n");
  });
  std::printf("%s\nwrote %s/{dataset.json,samples.csv,selection.json}\n", summary, FLAGS_out.c_str());
  return 0;
}

int Correct(const std::vector<std::string>& args) {
  if (!args.empty() || FLAGS_out.empty() || FLAGS_points.empty()) {
    std::fprintf(stderr, "usage: calib correct --points FILE.csv --out OUT.csv [--map MAP.json] [--robot ROBOT.json]\n");
    return 2;
  }
  calib::CorrectionInputs in;
  in.camera_frame = FLAGS_camera_frame;
  if (!FLAGS_map.empty()) {
    in.map = std::make_unique<calib::KnnMap>(calib::KnnMap::FromJson(calib::ReadJsonFile(FLAGS_map), FLAGS_map));
  }
  if (!gflags::GetCommandLineFlagInfoOrDie("robot").is_default) {
    in.robot = std::make_unique<calib::RobotModel>(calib::LoadRobotModel(FLAGS_robot));
  }
  const int n = calib::CorrectPoints(in, FLAGS_points, FLAGS_out);
  std::printf("corrected %d points (%s); wrote %s\n", n,
              in.map && in.robot ? "calibrated model, then kNN map" : in.map ? "kNN map" : "calibrated model",
              FLAGS_out.c_str());
  return 0;
}

int Tables(const std::vector<std::string>& args) {
  if (args.empty()) {
    std::fprintf(stderr, "usage: calib tables RUN_DIR...\n");
    return 2;
  }
  std::vector<std::filesystem::path> dirs(args.begin(), args.end());
  std::printf("%s", calib::SeedTables(dirs).c_str());
  return 0;
}

const std::map<std::string, Command>& Commands() {
  static const std::map<std::string, Command> commands = {
      {"run", {"calib run JOB.json --out DIR [--quiet]",
               "Run a calibration job: load the robot and datasets, check identifiability (a loud "
               "warning when rank-deficient; \"identifiability\": {\"auto_fix\": true} fixes the "
               "dependent values), solve from every start, analyse the solution, write "
               "DIR/result.json, DIR/robot.json, DIR/identifiability.json and DIR/report.md. Exits "
               "non-zero, writing nothing, on bad input or when no start converges.",
               {"out", "quiet", "python"}, RunJob}},
      {"analyze", {"calib analyze JOB.json --out DIR [--quiet]",
                   "Observability and identifiability of the job's free parameters at its initial values, "
                   "before any fit: singular values, rank, indices O1-O5, the combinations the data cannot "
                   "see, a base parameter set and the covariance of the identifiable part. Writes "
                   "DIR/identifiability.json and DIR/report.md.",
                   {"out", "quiet", "python"}, Analyze}},
      {"simulate", {"calib simulate --out DIR [--robot FILE] [options]",
                    "Simulate a self-touch dataset (seed 000): a true robot perturbed from the nominal "
                    "one, the self-touch solver, noisy encoders and activated-taxel positions. Writes "
                    "DIR/dataset.json, samples.csv, held_out.csv and truth.json.",
                    {"out", "quiet", "scenario", "robot", "samples", "held_out", "seed",
                     "length_perturbation_m", "angle_perturbation_deg", "encoder_sigma_deg",
                     "activation_radius_m", "contact_offset_m", "touched_link", "touching_frame",
                     "compliance_factor", "stretch_factor"},
                    Simulate}},
      {"correct", {"calib correct --points FILE.csv --out OUT.csv [--map MAP.json] [--robot ROBOT.json]",
                   "Apply a seed-002 calibration to new sensed points (objects, obstacles): --map applies a kNN "
                   "map (knn_map.json of a run) to positions x, y, z sensed with the nominal model; --robot "
                   "(a calibrated robot.json) turns raw measurements (neck angles, camera_x, camera_y, "
                   "camera_z) into root-frame positions; both give the hybrid (use hybrid_map.json). Columns "
                   "grasp (top | side) and yaw_rad give the wrist orientation. Writes the input columns plus "
                   "corrected_x, corrected_y, corrected_z.",
                   {"out", "points", "map", "robot", "camera_frame"}, Correct}},
      {"select-poses", {"calib select-poses JOB.json --count N --criterion O1|O3|O4 --out DIR",
                        "Choose N of the job's dataset samples that maximise an observability index of the "
                        "identifiable parameters (greedy addition, then exchange; determinant-lemma and "
                        "Woodbury updates for O1). Writes the subset as a dataset (DIR/dataset.json, "
                        "samples.csv) and DIR/selection.json with the index of all samples, of random "
                        "subsets, after greedy and after exchange.",
                        {"out", "quiet", "count", "criterion"}, SelectPosesCommand}},
      {"tables", {"calib tables RUN_DIR...",
                  "Print the seed's Table II (end-effector error before/after, mean ± std over "
                  "starts, plus held-out and parameter error against the simulated truth) and "
                  "Table I (DH parameters, reversed links negated) from run folders.",
                  {}, Tables}},
  };
  return commands;
}

void PrintUsage() {
  std::printf("calib: kinematic calibration engine (Ceres)\n\nusage: calib <command> [args] [flags]\n\n");
  for (const auto& [name, c] : Commands()) std::printf("  %-10s %s\n", name.c_str(), c.usage);
  std::printf("\n`calib <command> --help` documents the command and its flags.\n");
}

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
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
  // Flags of other commands are rejected rather than silently ignored.
  for (int i = 2; i < argc; ++i) {
    if (std::strncmp(argv[i], "--", 2) != 0) continue;
    std::string flag = argv[i] + 2;
    flag = flag.substr(0, flag.find('='));
    bool known = false;
    for (const char* f : command.flags) known |= flag == f || flag == std::string("no") + f;
    if (!known) {
      std::fprintf(stderr, "calib %s: unknown flag --%s (see calib %s --help)\n", name.c_str(), flag.c_str(),
                   name.c_str());
      return 2;
    }
  }
  int sub_argc = argc - 1;
  char** sub_argv = argv + 1;
  gflags::ParseCommandLineFlags(&sub_argc, &sub_argv, true);
  std::vector<std::string> args(sub_argv + 1, sub_argv + sub_argc);
  try {
    return command.run(args);
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
