#include "calib/seeds/hand_eye_evaluation.h"

#include <cstdio>
#include <mutex>

#include "calib/engine/job_blocks.h"
#include "datasets/io/json_reader.h"
#include "datasets/camera_arm/hand_eye_simulator.h"

namespace calib {

const NameTable<HandEyeProtocol>& HandEyeProtocolNames() {
  static const NameTable<HandEyeProtocol> names = {{HandEyeProtocol::kTopDown, "seed2_top_down"},
                                                   {HandEyeProtocol::kSide, "seed2_side"},
                                                   {HandEyeProtocol::kOutside, "seed2_outside"}};
  return names;
}

namespace {

struct TestTouch {
  Eigen::Vector3d world;
  std::string grasp;
  double yaw;
};

// Exp 1: 15 top-down locations at half the calibration spacing; Exp 2: one
// location touched from the side at 9 yaws from +90 to -90 degrees; and, not
// in the seed, top-down touches outside the calibration grid (extrapolation).
std::vector<TestTouch> Protocol(HandEyeProtocol protocol, const HandEyeScenario& s) {
  std::vector<TestTouch> t;
  const double z = s.table_z + s.cube_half_m;
  if (protocol == HandEyeProtocol::kTopDown) {
    for (double x : {0.5, 0.6, 0.7}) {
      for (double y : {-0.25, -0.125, 0.0, 0.125, 0.25}) t.push_back({Eigen::Vector3d(x, y, z), "top", 0.0});
    }
  } else if (protocol == HandEyeProtocol::kOutside) {
    for (const auto& [x, y] : std::vector<std::pair<double, double>>{{0.3, -0.3},
                                                                     {0.3, -0.15},
                                                                     {0.3, 0.0},
                                                                     {0.5, -0.45},
                                                                     {0.6, -0.45},
                                                                     {0.5, 0.45},
                                                                     {0.6, 0.45},
                                                                     {0.85, 0.0}}) {
      t.push_back({Eigen::Vector3d(x, y, z), "top", 0.0});
    }
  } else {
    for (int k = 0; k < 9; ++k) t.push_back({Eigen::Vector3d(0.7, -0.05, z), "side", (90.0 - 22.5 * k) * M_PI / 180});
  }
  return t;
}

// Map samples from the calibration placements, with positions as `model` computes them.
std::vector<MapSample> MapSamples(const CameraArmDataset& data, const HandEyeSystem& system, const RobotModel& model) {
  std::vector<MapSample> out;
  Attachment hand;
  model.FrameAttachment(data.hand_frame, &hand);
  const KinematicPath to_hand(model, Attachment(), hand);
  for (const CameraArmSample& s : data.samples) {
    MapSample m;
    m.arm = to_hand.Evaluate(model, s.q.data()).topRightCorner<3, 1>();
    m.sensed = system.SensedPosition(model, {s.q, s.p_camera});
    m.orientation = GraspOrientation(s.grasp, s.yaw_rad);
    out.push_back(m);
  }
  return out;
}

void WarnNotVisible(const TestTouch& t, Reporter& reporter) {
  char line[120];
  std::snprintf(line, sizeof line, "evaluation: test at (%.3f, %.3f) dropped: not visible", t.world.x(), t.world.y());
  reporter.Warning(line);
}

void WarnIkFailed(const TestTouch& t, Reporter& reporter) {
  char line[160];
  std::snprintf(line,
                sizeof line,
                "evaluation: test at (%.3f, %.3f) %s yaw %.1f deg dropped: IK failed for a method's command",
                t.world.x(),
                t.world.y(),
                t.grasp.c_str(),
                t.yaw * 180 / M_PI);
  reporter.Warning(line);
}

// The four methods' errors under their keys, a test's or their means [m].
nlohmann::json MethodErrors(double uncalibrated_m, double knn_m, double parametric_m, double hybrid_m) {
  return {{"uncalibrated_m", uncalibrated_m}, {"knn_m", knn_m}, {"parametric_m", parametric_m}, {"hybrid_m", hybrid_m}};
}

// Adds one completed test; `hand` is where each method's command put the real
// hand: uncalibrated, kNN map, parametric, hybrid. Sums until the caller averages.
void AddTest(const TestTouch& t, const Eigen::Vector3d hand[4], HandEyeEvaluation* e) {
  double err[4];
  for (int m = 0; m < 4; ++m) err[m] = (hand[m] - t.world).norm();
  e->uncalibrated_m += err[0];
  e->knn_m += err[1];
  e->parametric_m += err[2];
  e->hybrid_m += err[3];
  ++e->tests;
  nlohmann::json test = MethodErrors(err[0], err[1], err[2], err[3]);
  test.update({{"world", {t.world.x(), t.world.y(), t.world.z()}}, {"grasp", t.grasp}, {"yaw_rad", t.yaw}});
  e->per_test.push_back(std::move(test));
}

}  // namespace

HandEyeEvaluationOptions ReadHandEyeEvaluation(const nlohmann::json& json,
                                               const std::string& file,
                                               const std::filesystem::path& dir) {
  JsonObject obj(json, file, "evaluation");
  HandEyeEvaluationOptions o;
  // Required: the message lists the protocols when it is missing too.
  o.protocol = *HandEyeProtocolNames().Find(obj.Choice("protocol", "", HandEyeProtocolNames().Names()));
  o.scenario = dir / obj.String("scenario");
  if (obj.Has("knn")) {
    JsonObject k = obj.Object("knn");
    o.knn.k = k.Int("k", o.knn.k, 1, 1000);
    o.knn.weighting = k.Choice("weighting", o.knn.weighting, KnnWeightingNames());
    o.knn.orientation_window_rad = k.Positive("orientation_window_deg", 45.0, 180, "deg") * M_PI / 180;
    k.Finish();
  }
  obj.Finish();
  return o;
}

HandEyeEvaluation EvaluateHandEye(const CameraArmDataset& data,
                                  const RobotModel& nominal,
                                  const RobotModel& calibrated,
                                  const HandEyeEvaluationOptions& options,
                                  Reporter& reporter) {
  const HandEyeScenario scenario = HandEyeScenario::FromJson(ReadJsonFile(options.scenario), options.scenario.string());
  HandEyeSystem system(nominal, scenario);  // the same true robot, rebuilt from its seed
  const KnnMap knn(MapSamples(data, system, nominal), options.knn);
  const KnnMap hybrid(MapSamples(data, system, calibrated), options.knn);

  HandEyeEvaluation e;
  e.protocol = options.protocol;
  e.knn_map = knn.ToJson();
  e.hybrid_map = hybrid.ToJson();
  e.per_test = nlohmann::json::array();
  for (const TestTouch& t : Protocol(options.protocol, scenario)) {
    const Eigen::Matrix3d R = GraspOrientation(t.grasp, t.yaw);
    HandEyeSystem::Sensing s;
    if (!system.Sense(t.world, t.world, &s)) {
      ++e.failures;
      WarnNotVisible(t, reporter);
      continue;
    }
    const Eigen::Vector3d sensed = system.SensedPosition(nominal, s);
    const Eigen::Vector3d sensed_cal = system.SensedPosition(calibrated, s);
    Eigen::Vector3d via_knn, via_hybrid, hand[4];
    knn.Correct(sensed, R, &via_knn);
    hybrid.Correct(sensed_cal, R, &via_hybrid);
    const bool ok = system.Touch(nominal, sensed, R, &hand[0]) && system.Touch(nominal, via_knn, R, &hand[1]) &&
                    system.Touch(calibrated, sensed_cal, R, &hand[2]) &&
                    system.Touch(calibrated, via_hybrid, R, &hand[3]);
    if (!ok) {
      ++e.failures;
      WarnIkFailed(t, reporter);
      continue;
    }
    AddTest(t, hand, &e);
  }
  if (e.tests == 0) throw InputError(options.scenario.string() + ": no test touch could be completed");
  e.uncalibrated_m /= e.tests;
  e.knn_m /= e.tests;
  e.parametric_m /= e.tests;
  e.hybrid_m /= e.tests;
  return e;
}

nlohmann::json ToJson(const HandEyeEvaluation& e) {
  const bool top = e.protocol == HandEyeProtocol::kTopDown;
  nlohmann::json reference = nullptr;  // the seed has no extrapolation experiment
  if (e.protocol != HandEyeProtocol::kOutside) {
    reference = {{"uncalibrated_m", top ? 0.068 : 0.069}, {"knn_m", top ? 0.020 : 0.019}};
  }
  nlohmann::json out = MethodErrors(e.uncalibrated_m, e.knn_m, e.parametric_m, e.hybrid_m);
  out.update({{"protocol", HandEyeProtocolNames().Name(e.protocol)},
              {"tests", e.tests},
              {"failures", e.failures},
              {"seed_reference", reference},
              {"per_test", e.per_test}});
  return out;
}

namespace {

HandEyeEvaluationOptions CheckedEvaluation(const CalibrationProblem& job, const nlohmann::json& block) {
  HandEyeEvaluationOptions options = ReadHandEyeEvaluation(block, job.file.string(), job.file.parent_path());
  if (job.datasets.empty() || job.datasets[0].spec.kind != "camera_arm") {
    throw InputError(job.file.string() + ": evaluation: needs a camera_arm dataset first in \"datasets\"");
  }
  return options;
}

}  // namespace

void RegisterHandEyeEvaluationJobBlock() {
  static std::once_flag once;
  std::call_once(once, [] {
    RegisterJobBlock("evaluation", [](const CalibrationProblem& job, const nlohmann::json& block) {
      CheckedEvaluation(job, block);
    });
  });
}

std::optional<HandEyeEvaluationOptions> JobHandEyeEvaluation(const CalibrationProblem& job) {
  const nlohmann::json block = JobBlock(job, "evaluation");
  if (block.is_null()) return std::nullopt;
  return CheckedEvaluation(job, block);
}

}  // namespace calib
