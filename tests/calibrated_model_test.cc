// A calibrated model judged as a user would: every frame they command, over
// configurations the fit did not see, against the simulated truth, with the
// calibrated URDF read by urdfdom (not by the engine) for the robot's frames.
// The README's laser-tracker recipe gives a tool0 within 0.3 mm of the truth
// and never worse than nominal; a Panda's hand is no worse than nominal in
// position and orientation on ten seeds; the ROS UR5 and UR10 descriptions
// (origins at pitch = pi/2) calibrate at full rank with errors in the
// directions roll, pitch and yaw lose there; an implausible set-up or misfit
// stops the run; the workflow closes (nominal_robot.json, compensated
// targets, a tracker set up anew); plans are poses a robot can run, and a
// plan's poses measured give what the plan predicts; a fit inside a small
// cube at one orientation predicts its own error over the workspace.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>

#include "datasets/io/csv.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/sample_io.h"
#include "datasets/position/tracker_simulator.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "models/kinematic_path.h"
#include "problems/point/point_kind.h"
#include "tests/test_util.h"
#include "tests/urdfdom_fk.h"

namespace calib {
namespace {

namespace fs = std::filesystem;
using test::Calib;
using test::Output;
using test::ReadText;
using test::Source;
using test::UrdfdomFk;
using test::WriteFile;


Eigen::Matrix4d Fk(const RobotModel& m, const std::string& frame, const std::vector<double>& q) {
  Attachment a;
  EXPECT_TRUE(m.FrameAttachment(frame, &a)) << frame;
  return KinematicPath(m, Attachment(), a).Evaluate(m, q.data());
}

struct PoseError {
  double position_m = 0, orientation_rad = 0;
};

// The rms error of link `link` of a URDF (urdfdom) against the truth's frame
// of that name, both in the tracker frame of their own model, over `configs`.
PoseError LinkError(const RobotModel& truth,
                    const std::string& urdf_text,
                    const RobotModel& with_tracker,
                    const std::string& link,
                    const std::vector<std::vector<double>>& configs) {
  const urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(urdf_text);
  EXPECT_TRUE(u);
  const Eigen::Matrix4d T_root_tracker = with_tracker.frames[with_tracker.FrameIndex("tracker")].T_parent_frame();
  const Eigen::Matrix4d T_root_tracker_true = truth.frames[truth.FrameIndex("tracker")].T_parent_frame();
  double sp = 0, sr = 0;
  for (const std::vector<double>& q : configs) {
    const Eigen::Matrix4d A = T_root_tracker_true.inverse() * Fk(truth, link, q);
    const Eigen::Matrix4d B = T_root_tracker.inverse() * UrdfdomFk(*u, link, test::ByName(truth, q));
    sp += (A.topRightCorner<3, 1>() - B.topRightCorner<3, 1>()).squaredNorm();
    const double angle = Eigen::AngleAxisd(Eigen::Matrix3d(A.topLeftCorner<3, 3>().transpose() * B.topLeftCorner<3, 3>())).angle();
    sr += angle * angle;
  }
  return {std::sqrt(sp / configs.size()), std::sqrt(sr / configs.size())};
}

// Joint configurations of a CSV (a dataset's held_out.csv with its x, y, z, or a plan's poses).
std::vector<std::vector<double>> Configurations(const fs::path& csv, const RobotModel& model) {
  const CsvTable table = ReadCsv(csv);
  const bool points = table.Column("x") >= 0;
  return ReadJointRows(table, model, {}, points ? std::vector<std::string>{"x", "y", "z"} : std::vector<std::string>{}).q;
}

// A laser-tracker job on `robot` (a URDF), the reflector on `parent`.
nlohmann::json TrackerJob(const std::string& robot, const std::string& parent, const fs::path& data, const std::string& free) {
  return {{"robot", robot},
          {"frames",
           {{{"name", "reflector"}, {"parent", parent}, {"transform", {{"xyz", {0.03, 0.02, 0.05}}}}},
            {{"name", "tracker"}, {"parent", "root"}}}},
          {"datasets", {{{"name", "tracker"}, {"kind", "position"}, {"path", (data / "dataset.json").string()}}}},
          {"parameters", {{"free", {free, "tracker", "reflector.tx", "reflector.ty", "reflector.tz"}}}},
          {"identifiability", {{"auto_fix", true}}},
          {"analysis", {{"prefer", {"tracker.*"}}}}};
}

void Simulate(const std::string& robot, const nlohmann::json& options, int seed, const fs::path& out,
              const std::string& extra = "") {
  WriteFile(out.string() + ".options.json", options.dump());
  const Output o = Calib("simulate --quiet --scenario tracker --robot " + robot + " --options " + out.string() +
                         ".options.json --seed " + std::to_string(seed) + " --out " + out.string() + " " + extra);
  ASSERT_EQ(o.code, 0) << o.text;
}

nlohmann::json ScenarioUrdf() { return nlohmann::json::parse(ReadText(Source("examples/tracker/scenario_urdf.json"))); }

// One seed of the URDF tracker workflow: simulate, calibrate, and the error of
// `link` (nominal URDF and calibrated robot.urdf) on the held-out configurations.
struct Outcome {
  PoseError nominal, calibrated;
  nlohmann::json result;
};
Outcome RunSeed(const fs::path& dir, const std::string& robot, const std::string& parent, const std::string& free,
                const nlohmann::json& options, int seed, const std::string& link) {
  Outcome out;
  const fs::path data = dir / ("data" + std::to_string(seed));
  Simulate(robot, options, seed, data);
  const fs::path job = dir / ("job" + std::to_string(seed) + ".json");
  WriteFile(job, TrackerJob(robot, parent, data, free).dump());
  const fs::path run = dir / ("run" + std::to_string(seed));
  out.result = test::RunJobResult(job, run);
  if (out.result.empty()) return out;
  const RobotModel truth = LoadRobotModel(data / "truth.json");
  const std::vector<std::vector<double>> held_out = Configurations(data / "held_out.csv", truth);
  out.nominal = LinkError(truth, ReadText(robot), LoadRobotModel(run / "nominal_robot.json"), link, held_out);
  out.calibrated = LinkError(truth, ReadText(run / "robot.urdf"), LoadRobotModel(run / "robot.json"), link, held_out);
  return out;
}

const nlohmann::json* FrameEntry(const nlohmann::json& result, const std::string& name) {
  for (const nlohmann::json& f : result["frame_accuracy"]["frames"]) {
    if (f["name"] == name) return &f;
  }
  return nullptr;
}

// README, "Your own robot in five minutes" (and docs/tracker.md): steps 1-3 as written (seed 3).
TEST(CalibratedModel, TheReadmeRecipeGivesATool0WithinAThirdOfAMillimetre) {
  const fs::path dir = test::ScratchDir("readme");
  const Outcome o = RunSeed(dir, Source("models/robots/ur5.urdf"), "wrist_3_joint", "*_joint", ScenarioUrdf(), 3, "tool0");
  ASSERT_FALSE(o.result.empty());
  std::printf("tool0 (tracker frame, held-out): nominal %.4f mm %.4f mrad, calibrated %.4f mm %.4f mrad\n",
              1e3 * o.nominal.position_m, 1e3 * o.nominal.orientation_rad, 1e3 * o.calibrated.position_m,
              1e3 * o.calibrated.orientation_rad);
  EXPECT_LT(o.calibrated.position_m, 3e-4);
  EXPECT_LT(o.calibrated.position_m, o.nominal.position_m);
  EXPECT_LT(o.calibrated.orientation_rad, o.nominal.orientation_rad);
  // The run states it itself (engine FK on the same configurations).
  const nlohmann::json* tool0 = FrameEntry(o.result, "tool0");
  ASSERT_NE(tool0, nullptr);
  EXPECT_NEAR((*tool0)["measured_region"]["truth"]["calibrated_position_rms_m"].get<double>(), o.calibrated.position_m, 1e-9);
  EXPECT_NEAR((*tool0)["measured_region"]["truth"]["nominal_position_rms_m"].get<double>(), o.nominal.position_m, 1e-9);
  // The reflector offset and the last origin form an unseen combination: the
  // reflector takes it and tool0 is reported as not determined along it.
  EXPECT_FALSE((*tool0)["position_determined"].get<bool>());
  EXPECT_FALSE((*tool0)["unseen"].empty());
  const nlohmann::json* reflector = FrameEntry(o.result, "reflector");
  ASSERT_NE(reflector, nullptr);
  EXPECT_TRUE((*reflector)["position_determined"].get<bool>());
  bool held = false;
  for (const nlohmann::json& name : o.result["identifiability"]["auto_fixed"]) held |= name == "wrist_3_joint.y";
  EXPECT_TRUE(held) << "the robot value, not the reflector's, is held";
}

TEST(CalibratedModel, Tool0IsNoWorseThanNominalOnOtherSeeds) {
  const fs::path dir = test::ScratchDir("seeds");
  for (int seed : {1, 2, 4, 5, 6}) {
    const Outcome o =
        RunSeed(dir, Source("models/robots/ur5.urdf"), "wrist_3_joint", "*_joint", ScenarioUrdf(), seed, "tool0");
    ASSERT_FALSE(o.result.empty()) << seed;
    std::printf("seed %d tool0: %.4f -> %.4f mm, %.4f -> %.4f mrad\n", seed, 1e3 * o.nominal.position_m,
                1e3 * o.calibrated.position_m, 1e3 * o.nominal.orientation_rad, 1e3 * o.calibrated.orientation_rad);
    EXPECT_LT(o.calibrated.position_m, o.nominal.position_m) << seed;
    EXPECT_LT(o.calibrated.orientation_rad, o.nominal.orientation_rad) << seed;
  }
}

// A Panda (franka_description's layout), the reflector on panda_joint7, the
// job of the README's shape: the hand's TCP in position and orientation.
TEST(CalibratedModel, ThePandasHandIsNoWorseThanNominalOnTenSeeds) {
  const fs::path dir = test::ScratchDir("panda");
  nlohmann::json options = ScenarioUrdf();
  options["reflector_parent"] = "panda_joint7";
  for (int seed = 1; seed <= 10; ++seed) {
    const Outcome o = RunSeed(dir, Source("models/robots/panda.urdf"), "panda_joint7", "panda_joint*", options, seed,
                              "panda_hand_tcp");
    ASSERT_FALSE(o.result.empty()) << seed;
    std::printf("seed %2d hand TCP: %.4f -> %.4f mm, %.4f -> %.4f mrad\n", seed, 1e3 * o.nominal.position_m,
                1e3 * o.calibrated.position_m, 1e3 * o.nominal.orientation_rad, 1e3 * o.calibrated.orientation_rad);
    EXPECT_LT(o.calibrated.position_m, o.nominal.position_m) << seed;
    EXPECT_LT(o.calibrated.orientation_rad, o.nominal.orientation_rad) << seed;
  }
}

// The rotation directions (in the origin's own frame) that changes of roll,
// pitch and yaw reach at `rpy`, and the unit direction they miss (zero
// vector when they reach all three).
Eigen::Vector3d LostDirection(const Eigen::Vector3d& rpy) {
  const double zero[3] = {0, 0, 0};
  const Eigen::Matrix3d R = XyzRpyMatrix<double>(zero, rpy.data()).topLeftCorner<3, 3>();
  Eigen::Matrix3d W;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d a = rpy, b = rpy;
    a[i] += 1e-7;
    b[i] -= 1e-7;
    const Eigen::Matrix3d dR = (XyzRpyMatrix<double>(zero, a.data()) - XyzRpyMatrix<double>(zero, b.data()))
                                   .topLeftCorner<3, 3>() / 2e-7;
    const Eigen::Matrix3d w = R.transpose() * dR;
    W.col(i) << w(2, 1), w(0, 2), w(1, 0);
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(W, Eigen::ComputeFullU);
  if (svd.singularValues()[2] > 1e-6) return Eigen::Vector3d::Zero();
  return svd.matrixU().col(2);
}

// The ROS descriptions' origins at pitch = pi/2 (shoulder_lift_joint and
// wrist_1_joint): the truth is tilted 1 mrad in exactly the direction roll,
// pitch and yaw cannot reach there (axis 2 against axis 1, axis 4 against 3)
// on top of the scenario's perturbation, without compliance: the complete
// model reaches rank 27 of 51 and the noise (variance factor ~1), and the
// reflector's held-out error is what the covariance predicts.
TEST(OriginChart, RosUrdfsCalibrateAtFullRankWithErrorsInTheDirectionsRpyLoses) {
  const fs::path dir = test::ScratchDir("ros");
  for (const char* name : {"ur5_ros.urdf", "ur10_ros.urdf", "ur5.urdf"}) {
    SCOPED_TRACE(name);
    const std::string robot = Source(std::string("models/robots/") + name);
    nlohmann::json options = ScenarioUrdf();
    options.erase("compliance_rad_per_nm");
    TrackerScenario s;
    s.reflector_xyz = {0.03, 0.02, 0.05};
    s.reflector_parent = "wrist_3_joint";
    nlohmann::json added;
    RobotModel truth = WithTrackerFrames(LoadRobotModel(robot), s, &added);
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int tilted = 0;
    for (Joint& j : truth.joints) {
      PerturbJoint(5e-4, 1e-3, [&](double x) { return x * u(rng); }, &j);
      const Eigen::Vector3d lost = LostDirection(RollPitchYaw(j.origin_rotation));
      if (lost.norm() == 0) continue;
      ++tilted;
      for (int i = 0; i < 3; ++i) j.p[kOriginRotation + i] += 1e-3 * lost[i];
    }
    EXPECT_EQ(tilted, std::string(name) == "ur5.urdf" ? 0 : 2);
    SaveRobotModel(truth, dir / (std::string(name) + ".truth.json"));
    options["truth"] = (dir / (std::string(name) + ".truth.json")).string();
    const fs::path data = dir / (std::string(name) + ".data");
    Simulate(robot, options, 4, data);
    WriteFile(dir / "job.json", TrackerJob(robot, "wrist_3_joint", data, "*_joint").dump());
    const nlohmann::json result = test::RunJobResult(dir / "job.json", dir / (std::string(name) + ".run"));
    ASSERT_FALSE(result.empty());
    const nlohmann::json ident = nlohmann::json::parse(ReadText(dir / (std::string(name) + ".run/identifiability.json")));
    EXPECT_EQ(ident["rank"], 27);
    EXPECT_EQ(ident["num_parameters"], 51);
    const nlohmann::json& best = result["trials"][result["best_trial"].get<int>()];
    const double vf = best["variance_factor"].get<double>();
    EXPECT_GT(vf, 0.8);
    EXPECT_LT(vf, 1.25);
    const double held_out = best["after"]["held_out"]["rms_m"].get<double>();
    const double predicted = (*FrameEntry(result, "reflector"))["measured_region"]["predicted_position_std_m"].get<double>();
    std::printf("%s: rank %d, variance factor %.3f, held-out reflector %.4f mm (predicted %.4f mm)\n", name,
                ident["rank"].get<int>(), vf, 1e3 * held_out, 1e3 * predicted);
    EXPECT_LT(held_out, 2 * predicted);
    EXPECT_GT(held_out, 0.5 * predicted);
  }
}

// A reflector offset written in millimetres: the run stops with exit 1 and
// the reason, robot.urdf withheld; accept_implausible takes it.
TEST(Plausibility, AReflectorOffsetInMillimetresStopsTheRun) {
  const fs::path dir = test::ScratchDir("mm");
  const fs::path data = dir / "data";
  Simulate(Source("models/robots/ur5.urdf"), ScenarioUrdf(), 3, data);
  nlohmann::json job = TrackerJob(Source("models/robots/ur5.urdf"), "wrist_3_joint", data, "*_joint");
  job["frames"][0]["transform"]["xyz"] = {30, 20, 50};
  WriteFile(dir / "job.json", job.dump());
  const Output refused = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(refused.code, 1) << refused.text;
  EXPECT_NE(refused.text.find("set-up frame 'reflector' lies"), std::string::npos) << refused.text;
  EXPECT_NE(refused.text.find("millimetres"), std::string::npos) << refused.text;
  EXPECT_FALSE(fs::exists(dir / "out/robot.urdf"));
  const nlohmann::json result = nlohmann::json::parse(ReadText(dir / "out/result.json"));
  EXPECT_FALSE(result["plausibility"]["ok"].get<bool>());
  EXPECT_FALSE(result["robot_urdf"]["written"].get<bool>());
  job["accept_implausible"] = true;
  WriteFile(dir / "accepted.json", job.dump());
  const Output accepted =
      Calib("run --quiet " + (dir / "accepted.json").string() + " --out " + (dir / "accepted").string());
  EXPECT_EQ(accepted.code, 0) << accepted.text;
  EXPECT_TRUE(fs::exists(dir / "accepted/robot.urdf"));
}

// A model that cannot hold the data (the probe's mounting alone, the arm's DH
// errors left out): its variance factor stops the run.
TEST(Plausibility, AModelMisfitStopsTheRun) {
  const fs::path dir = test::ScratchDir("misfit");
  nlohmann::json job = nlohmann::json::parse(ReadText(Source("examples/planar/table.json")));
  job.erase("accept_implausible");
  job["robot"] = Source("models/robots/ur5_probe.json");
  job["datasets"][0]["path"] = Source("examples/planar/data_table/dataset.json");
  WriteFile(dir / "job.json", job.dump());
  const Output o = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.code, 1) << o.text;
  EXPECT_NE(o.text.find("Variance factor"), std::string::npos) << o.text;
}

// README step 4 with files the earlier steps wrote: the plan's poses taught
// with the nominal model (nominal_robot.json), compensated through the
// calibrated one, bring the true robot's tool0 closer to where the nominal
// model meant it.
TEST(Workflow, CompensatedPlanPosesBringTheTrueToolCloser) {
  const fs::path dir = test::ScratchDir("step4");
  const Output plan = Calib("plan --quiet " + Source("examples/tracker/plan_urdf.json") + " --out " + (dir / "plan").string());
  ASSERT_EQ(plan.code, 0) << plan.text;
  const Outcome o = RunSeed(dir, Source("models/robots/ur5.urdf"), "wrist_3_joint", "*_joint", ScenarioUrdf(), 3, "tool0");
  ASSERT_FALSE(o.result.empty());
  const fs::path run = dir / "run3", out = dir / "compensated.csv";
  const Output c = Calib("correct --targets " + (dir / "plan/poses/poses_030.csv").string() + " --robot " +
                         (run / "robot.json").string() + " --nominal " + (run / "nominal_robot.json").string() +
                         " --frame tool0 --out " + out.string());
  ASSERT_EQ(c.code, 0) << c.text;
  const CsvTable table = ReadCsv(out);
  for (const char* column : {"ok", "max_change_rad", "conditioning", "flag"}) EXPECT_GE(table.Column(column), 0) << column;
  const RobotModel truth = LoadRobotModel(dir / "data3/truth.json");
  const RobotModel nominal = LoadRobotModel(run / "nominal_robot.json");
  double before = 0, after = 0;
  int reached = 0;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    if (table.Number(r, table.Column("ok")) != 1) continue;
    std::vector<double> taught(truth.variables.size()), compensated(truth.variables.size());
    for (size_t v = 0; v < truth.variables.size(); ++v) {
      taught[v] = table.Number(r, table.Column(truth.variables[v].name));
      compensated[v] = table.Number(r, table.Column(truth.variables[v].name + "_compensated"));
    }
    const Eigen::Vector3d wanted = Fk(nominal, "tool0", taught).topRightCorner<3, 1>();
    before += (Fk(truth, "tool0", taught).topRightCorner<3, 1>() - wanted).squaredNorm();
    after += (Fk(truth, "tool0", compensated).topRightCorner<3, 1>() - wanted).squaredNorm();
    ++reached;
  }
  ASSERT_GT(reached, 20);
  std::printf("tool0 on the true robot at %d compensated targets: rms %.4f mm -> %.4f mm\n", reached,
              1e3 * std::sqrt(before / reached), 1e3 * std::sqrt(after / reached));
  EXPECT_LT(after, 0.25 * before);
}

// Near the UR5's wrist singularity (wrist_2 = 0: axes 4 and 6 in line) a
// compensation is flagged; a target away from it is not.
TEST(Workflow, ACompensationNearASingularityIsFlagged) {
  const fs::path dir = test::ScratchDir("singular");
  const RobotModel nominal = LoadRobotModel(Source("models/robots/ur5.urdf"));
  RobotModel calibrated = nominal;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Joint& j : calibrated.joints) PerturbJoint(5e-4, 1e-3, [&](double x) { return x * u(rng); }, &j);
  SaveRobotModel(nominal, dir / "nominal.json");
  SaveRobotModel(calibrated, dir / "calibrated.json");
  WriteFile(dir / "targets.csv",
            "shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint\n"
            "0.3,-1.2,1.4,-0.8,1.2,0.4\n"
            "0.3,-1.2,1.4,-0.8,0.0005,0.4\n");
  const Output o = Calib("correct --targets " + (dir / "targets.csv").string() + " --robot " +
                         (dir / "calibrated.json").string() + " --nominal " + (dir / "nominal.json").string() +
                         " --frame tool0 --out " + (dir / "out.csv").string());
  ASSERT_EQ(o.code, 0) << o.text;
  EXPECT_NE(o.text.find("suspect"), std::string::npos) << o.text;
  const CsvTable t = ReadCsv(dir / "out.csv");
  EXPECT_EQ(t.rows[0][t.Column("flag")], "");
  EXPECT_NE(t.rows[1][t.Column("flag")].find("near_singularity"), std::string::npos);
  EXPECT_LT(t.Number(1, t.Column("conditioning")), 0.01);
}

// A second campaign: the tracker set up anew and the reflector remounted. The
// calibrated model, judged on it as it is, looks metres off; with the set-up
// fitted again (--register) it is at the noise.
TEST(Workflow, EvaluateRegistersASetUpMadeAnew) {
  const fs::path dir = test::ScratchDir("register");
  const Outcome o = RunSeed(dir, Source("models/robots/ur5.urdf"), "wrist_3_joint", "*_joint", ScenarioUrdf(), 3, "tool0");
  ASSERT_FALSE(o.result.empty());
  nlohmann::json second = ScenarioUrdf();
  second["truth"] = (dir / "data3/truth.json").string();
  Simulate(Source("models/robots/ur5.urdf"), second, 11, dir / "second");
  const std::string model = (dir / "run3/robot.json").string(), data = (dir / "second/dataset.json").string();
  // Not --quiet: the warning that suggests --register is what is checked.
  const Output as_is = Calib("evaluate " + model + " " + data + " --out " + (dir / "as_is").string());
  ASSERT_EQ(as_is.code, 0) << as_is.text;
  EXPECT_NE(as_is.text.find("--register"), std::string::npos) << as_is.text;
  const Output registered = Calib("evaluate --quiet " + model + " " + data +
                                  " --register tracker,reflector.tx,reflector.ty,reflector.tz --out " +
                                  (dir / "registered").string());
  ASSERT_EQ(registered.code, 0) << registered.text;
  const nlohmann::json a = nlohmann::json::parse(ReadText(dir / "as_is/evaluation.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadText(dir / "registered/evaluation.json"));
  EXPECT_GT(a["metrics"]["rms_m"].get<double>(), 0.01);
  EXPECT_LT(b["metrics"]["rms_m"].get<double>(), 2e-4);
  EXPECT_EQ(b["registered"].size(), 9u);
  const Output joint = Calib("evaluate --quiet " + model + " " + data + " --register elbow_joint --out " +
                             (dir / "joint").string());
  EXPECT_EQ(joint.code, 2) << joint.text;
}

// A plan's poses are poses the cell allows, on the same simulated truth that
// `calib simulate` then measures them on; the run on them reaches what the
// plan predicts.
TEST(Plan, PlannedPosesAreRunnableAndGiveThePredictedAccuracy) {
  const fs::path dir = test::ScratchDir("plan");
  nlohmann::json plan = nlohmann::json::parse(ReadText(Source("examples/tracker/plan_urdf.json")));
  plan["robot"] = Source("models/robots/ur5.urdf");
  plan["plan"]["candidates"] = 300;
  plan["plan"]["test_configurations"] = 100;
  plan["plan"]["pose_counts"] = {30};
  plan["plan"]["monte_carlo_draws"] = 10;
  // The reflector where the plan's job has it, for `calib simulate` to add it there.
  plan["plan"]["options"]["reflector_xyz"] = {0.03, 0.02, 0.05};
  plan["plan"]["options"]["reflector_parent"] = "wrist_3_joint";
  WriteFile(dir / "plan.json", plan.dump());
  ASSERT_EQ(Calib("plan --quiet " + (dir / "plan.json").string() + " --out " + (dir / "p").string()).code, 0);
  const nlohmann::json made = nlohmann::json::parse(ReadText(dir / "p/plan.json"));
  const double predicted = made["rows"][0]["predicted_rms_m"].get<double>();
  // The plan's scenario and seed: the same true robot and tracker.
  Simulate(Source("models/robots/ur5.urdf"), plan["plan"]["options"], plan["plan"]["seed"].get<int>(), dir / "measured",
           "--poses " + (dir / "p/poses/poses_030.csv").string());
  const RobotModel truth = LoadRobotModel(dir / "measured/truth.json");
  const TrackerScenario s = TrackerScenario::FromOptions(
      ScenarioOptions{1, std::nullopt, std::nullopt, plan["plan"]["options"], "plan.json", "", {}, {}});
  const std::vector<std::vector<double>> poses = Configurations(dir / "p/poses/poses_030.csv", truth);
  ASSERT_EQ(poses.size(), 30u);
  int runnable = 0;
  std::string why;
  for (const std::vector<double>& q : poses) runnable += RunnablePose(truth, s, q, &why);
  EXPECT_EQ(runnable, 30) << why;
  WriteFile(dir / "job.json", TrackerJob(Source("models/robots/ur5.urdf"), "wrist_3_joint", dir / "measured", "*_joint").dump());
  const nlohmann::json result = test::RunJobResult(dir / "job.json", dir / "run");
  ASSERT_FALSE(result.empty());
  const double achieved = result["trials"][result["best_trial"].get<int>()]["after"]["held_out"]["rms_m"].get<double>();
  std::printf("30 planned poses: predicted %.4f mm, achieved %.4f mm on the held-out configurations\n",
              1e3 * predicted, 1e3 * achieved);
  EXPECT_LT(achieved, 2 * predicted);
  EXPECT_GT(achieved, 0.5 * predicted);
  // The same plan without the cell's checks: how many of its poses a real cell would refuse.
  plan["plan"]["options"]["reflector_cone_deg"] = 180;
  plan["plan"]["options"]["floor_z_m"] = -100;
  plan["plan"]["options"]["joint_margin_rad"] = 0;
  plan["plan"]["options"]["link_radius_m"] = 0;
  WriteFile(dir / "unchecked.json", plan.dump());
  ASSERT_EQ(Calib("plan --quiet " + (dir / "unchecked.json").string() + " --out " + (dir / "u").string()).code, 0);
  int unchecked_runnable = 0;
  const std::vector<std::vector<double>> loose = Configurations(dir / "u/poses/poses_030.csv", truth);
  for (const std::vector<double>& q : loose) unchecked_runnable += RunnablePose(truth, s, q, &why);
  std::printf("planned poses the cell allows: %d of 30 with the checks, %d of 30 without\n", runnable,
              unchecked_runnable);
}

// Measured only in a 0.3 m cube at one orientation (the reflector facing the
// tracker; the reflector's offset known, so that the study is the robot's),
// judged over the whole joint space where tool0 is commanded. Without priors
// the run warns that the data determine the model only near where they were
// taken and marks the prediction as the seen part only; with the robot's
// tolerances as priors the prediction is whole and within 2x of the error
// over the workspace, and the calibrated model is no worse than nominal there
// in position and orientation, in the tracker's frame and the root frame.
TEST(Generalisation, ACubeAtOneOrientationPredictsItsWorkspaceError) {
  const fs::path dir = test::ScratchDir("cube");
  const std::string robot = Source("models/robots/ur5.urdf");
  TrackerScenario s;
  s.reflector_xyz = {0.03, 0.02, 0.05};
  s.reflector_parent = "wrist_3_joint";
  nlohmann::json added;
  const RobotModel nominal = WithTrackerFrames(LoadRobotModel(robot), s, &added);
  const std::shared_ptr<const KinematicPath> to_reflector = FramePath(nominal, "root", "reflector");
  // The reflector's axis along +x (towards the tracker, which faces the work).
  Eigen::Matrix3d R;
  R << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  std::vector<double> start = {M_PI, -1.2, 1.6, -0.4, 1.57, 0.0};
  IkOptions ik;
  std::string csv = "shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint\n";
  int poses = 0;
  for (double x : {0.3, 0.4, 0.5, 0.6}) {
    for (double y : {-0.15, -0.05, 0.05, 0.15}) {
      for (double z : {0.2, 0.3, 0.4, 0.5}) {
        const IkResult r =
            SolvePose(nominal, {*to_reflector, to_reflector->Variables(), start}, Eigen::Vector3d(x, y, z), R, ik);
        if (!r.success) continue;
        start = r.q;
        for (size_t v = 0; v < r.q.size(); ++v) csv += (v ? "," : "") + FormatNumber(r.q[v]);
        csv += "\n";
        ++poses;
      }
    }
  }
  ASSERT_GE(poses, 40);
  WriteFile(dir / "cube.csv", csv);
  nlohmann::json options = ScenarioUrdf();
  options["reflector_offset_m"] = 0.0;
  for (int seed : {3, 7, 8}) {
    SCOPED_TRACE(seed);
    const fs::path data = dir / ("data" + std::to_string(seed));
    Simulate(robot, options, seed, data, "--poses " + (dir / "cube.csv").string());
    nlohmann::json job = TrackerJob(robot, "wrist_3_joint", data, "*_joint");
    job["parameters"]["free"] = {"*_joint", "tracker"};
    for (bool priors : {false, true}) {
      if (priors) job["parameters"]["priors"] = {{"length_m", 5e-4}, {"angle_rad", 1e-3}};
      const std::string name = std::string(priors ? "priors" : "plain") + std::to_string(seed);
      WriteFile(dir / (name + ".json"), job.dump());
      // Not --quiet: the extrapolation warning is what is checked.
      const Output o = Calib("run " + (dir / (name + ".json")).string() + " --out " + (dir / name).string());
      ASSERT_EQ(o.code, 0) << o.text;
      EXPECT_NE(o.text.find("only near where they were taken"), std::string::npos) << o.text;
      const nlohmann::json result = nlohmann::json::parse(ReadText(dir / name / "result.json"));
      const nlohmann::json& tool0 = *FrameEntry(result, "tool0");
      for (const nlohmann::json* view : {&tool0, &tool0["in_root_frame"]}) {
        const nlohmann::json& w = (*view)["workspace"];
        const double predicted = w["predicted_position_std_m"].get<double>();
        const double measured = w["truth"]["calibrated_position_rms_m"].get<double>();
        const double nominal_error = w["truth"]["nominal_position_rms_m"].get<double>();
        const double measured_rot = w["truth"]["calibrated_orientation_rms_rad"].get<double>();
        const double nominal_rot = w["truth"]["nominal_orientation_rms_rad"].get<double>();
        const char* frame = view == &tool0 ? "tracker" : "root";
        std::printf("seed %d %-6s tool0 in %-7s over the workspace: predicted %.4f mm%s, measured %.4f mm (nominal "
                    "%.4f mm); %.4f mrad (nominal %.4f mrad)\n",
                    seed, priors ? "priors" : "plain", frame, 1e3 * predicted,
                    (*view)["prediction_complete"].get<bool>() ? "" : " (seen part)", 1e3 * measured,
                    1e3 * nominal_error, 1e3 * measured_rot, 1e3 * nominal_rot);
        EXPECT_FALSE((*view)["position_determined"].get<bool>()) << frame;
        EXPECT_EQ((*view)["prediction_complete"].get<bool>(), priors) << frame;
        if (!priors) continue;
        EXPECT_LT(measured, 2 * predicted) << frame;
        EXPECT_GT(measured, 0.5 * predicted) << frame;
        EXPECT_LT(measured, nominal_error) << frame;
        EXPECT_LT(measured_rot, nominal_rot) << frame;
      }
    }
  }
}

}  // namespace
}  // namespace calib
