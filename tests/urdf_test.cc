// URDF in and out: the tree read into joints, frames and chains; forward
// kinematics against urdfdom's own poses and against the published DH model;
// a calibrated model written back into the text, read again, with the same
// kinematics to 1e-12 and nothing else of the text changed; bad URDFs named.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <random>
#include <sstream>

#include "datasets/io/robot_io.h"
#include "datasets/io/urdf_io.h"
#include "models/base/errors.h"
#include "models/dh_conversion.h"
#include "models/kinematic_path.h"
#include "models/transform.h"
#include "problems/point/point_kind.h"
#include "tests/test_util.h"
#include "tests/urdfdom_fk.h"

namespace calib {
namespace {

using test::Source;
using test::UrdfdomFk;

std::string Ur5Text() { return test::ReadText(Source("models/robots/ur5.urdf")); }

std::vector<double> RandomAngles(const RobotModel& m, std::mt19937_64* rng) {
  std::vector<double> q;
  for (const Variable& v : m.variables) q.push_back(std::uniform_real_distribution<double>(v.lower, v.upper)(*rng));
  return q;
}

Eigen::Matrix4d Fk(const RobotModel& m, const std::string& frame, const std::vector<double>& q) {
  return FramePath(m, "root", frame)->Evaluate(m, q.data());
}

TEST(Urdf, TheTreeBecomesJointsFramesAndAChain) {
  const RobotModel m = LoadRobotModel(Source("models/robots/ur5.urdf"));
  EXPECT_EQ(m.name, "ur5");
  ASSERT_EQ(m.joints.size(), 6u);
  for (const Joint& j : m.joints) {
    EXPECT_EQ(j.convention, Convention::kOrigin) << j.name;
    EXPECT_EQ(j.type, JointType::kRevolute) << j.name;
    EXPECT_EQ(j.variable, j.name);
    EXPECT_EQ(j.Size(), 7);
  }
  EXPECT_EQ(m.joints[2].name, "elbow_joint");
  EXPECT_DOUBLE_EQ(m.joints[2].p[kOriginX], -0.425);
  EXPECT_DOUBLE_EQ(m.joints[2].lower, -M_PI);
  ASSERT_EQ(m.chains.size(), 1u);
  EXPECT_EQ(m.chains[0].name, "wrist_3_link");
  ASSERT_EQ(m.frames.size(), 2u);
  EXPECT_EQ(m.frames[0].name, "flange");
  EXPECT_EQ(m.frames[1].name, "tool0");
  EXPECT_EQ(m.frames[1].parent_joint, m.JointIndex("wrist_3_joint"));
  EXPECT_EQ(m.CoordinateName(m.JointBlock(0), 3), "shoulder_pan_joint.rx");
  EXPECT_EQ(m.CoordinateName(m.JointBlock(0), 6), "shoulder_pan_joint.offset");
}


TEST(Urdf, KinematicsMatchUrdfdomsPosesAndThePublishedDh) {
  const RobotModel m = LoadRobotModel(Source("models/robots/ur5.urdf"));
  const RobotModel dh = LoadRobotModel(Source("models/robots/ur5_tracker.json"));
  const urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(Ur5Text());
  ASSERT_TRUE(u);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 50; ++i) {
    const std::vector<double> q = RandomAngles(m, &rng);
    const Eigen::Matrix4d T = Fk(m, "tool0", q);
    EXPECT_LT((T - UrdfdomFk(*u, "tool0", test::ByName(m, q))).cwiseAbs().maxCoeff(), 1e-12);
    // The DH chain's end frame is the flange of the URDF.
    const Eigen::Matrix4d T_dh = KinematicPath(dh, Attachment(), dh.JointAttachment(5)).Evaluate(dh, q.data());
    EXPECT_LT((Fk(m, "flange", q) - T_dh).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// A calibrated model: every origin value and offset moved, the frames too.
RobotModel Calibrated(RobotModel m, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Joint& j : m.joints)
    PerturbJoint(
        0.002, 0.01, [&](double x) { return x * u(*rng); }, &j);
  for (Frame& f : m.frames) {
    Eigen::Matrix4d T = f.T_parent_frame();
    T.topRightCorner<3, 1>() += 0.003 * Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
    T.topLeftCorner<3, 3>() =
        T.topLeftCorner<3, 3>() * Eigen::AngleAxisd(0.02, Eigen::Vector3d(u(*rng), u(*rng), 1).normalized()).matrix();
    f.SetTransform(T);
  }
  return m;
}

TEST(Urdf, ACalibratedModelWrittenBackReadsAsTheSameKinematics) {
  const std::string text = Ur5Text();
  const RobotModel nominal = RobotModelFromUrdf(text, "ur5.urdf");
  std::mt19937_64 rng(9);
  const RobotModel calibrated = Calibrated(nominal, &rng);
  const std::string written = CalibratedUrdf(text, "ur5.urdf", calibrated);
  const RobotModel back = RobotModelFromUrdf(written, "written.urdf");
  ASSERT_EQ(back.joints.size(), calibrated.joints.size());
  double worst = 0;
  for (int i = 0; i < 100; ++i) {
    const std::vector<double> q = RandomAngles(nominal, &rng);
    for (const char* frame : {"flange", "tool0"}) {
      worst = std::max(worst, (Fk(back, frame, q) - Fk(calibrated, frame, q)).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-12);
  // The offsets went into the origins: the URDF has no offset to carry.
  for (const Joint& j : back.joints) EXPECT_EQ(j.p[kOriginOffset], 0.0) << j.name;
  // Far from the nominal robot: the check above is not a check of nothing.
  EXPECT_GT((Fk(back, "tool0", std::vector<double>(6, 0.3)) - Fk(nominal, "tool0", std::vector<double>(6, 0.3)))
                .cwiseAbs()
                .maxCoeff(),
            1e-3);
}

TEST(Urdf, OnlyTheOriginsOfTheTextChange) {
  std::string text = Ur5Text();
  // Things a real URDF has that must come through untouched.
  text.insert(text.find("  <link name=\"base_link\"/>"),
              "  <!-- <joint name=\"shoulder_pan_joint\"><origin xyz=\"9 9 9\"/></joint> -->\n"
              "  <transmission name=\"t1\"><joint name=\"elbow_joint\"><origin xyz='7 7 7'/></joint></transmission>\n");
  const RobotModel nominal = RobotModelFromUrdf(text, "ur5.urdf");
  std::mt19937_64 rng(2);
  const std::string written = CalibratedUrdf(text, "ur5.urdf", Calibrated(nominal, &rng));
  std::istringstream a(text), b(written);
  std::string la, lb;
  int changed = 0, lines = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    ++lines;
    if (la == lb) continue;
    ++changed;
    EXPECT_NE(la.find("<origin "), std::string::npos) << "changed: " << la;
    EXPECT_EQ(la.find("<!--"), std::string::npos) << la;
    EXPECT_EQ(la.find("transmission"), std::string::npos) << la;
  }
  EXPECT_FALSE(std::getline(b, lb)) << "the written text is longer";
  EXPECT_EQ(changed, 8);  // six joints, the flange and tool0
  EXPECT_GT(lines, 50);
}

TEST(Urdf, ARoundTripThroughRobotJsonKeepsTheKinematics) {
  const RobotModel m = LoadRobotModel(Source("models/robots/ur5.urdf"));
  const RobotModel back = RobotModelFromJson(RobotModelToJson(m), "ur5.json");
  std::mt19937_64 rng(4);
  for (int i = 0; i < 20; ++i) {
    const std::vector<double> q = RandomAngles(m, &rng);
    EXPECT_LT((Fk(back, "tool0", q) - Fk(m, "tool0", q)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Urdf, PrismaticFixedAndMimicJointsAndRefusals) {
  const std::string robot = R"(<robot name="r">
    <link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="tip"/>
    <joint name="fixed_base" type="fixed"><parent link="a"/><child link="b"/>
      <origin xyz="0 0 0.5" rpy="0 0 0.3"/></joint>
    <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/>
      <axis xyz="1 0 0"/><limit lower="-0.2" upper="0.4" effort="1" velocity="1"/></joint>
    <joint name="turn" type="continuous"><parent link="c"/><child link="d"/>
      <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/></joint>
    <joint name="tip_joint" type="fixed"><parent link="d"/><child link="tip"/><origin xyz="0 0 0.2"/></joint>
  </robot>)";
  const RobotModel m = RobotModelFromUrdf(robot, "r.urdf");
  ASSERT_EQ(m.joints.size(), 3u);
  EXPECT_EQ(m.joints[0].type, JointType::kFixed);
  EXPECT_EQ(m.joints[0].Size(), 6);
  EXPECT_EQ(m.joints[1].type, JointType::kPrismatic);
  EXPECT_TRUE(m.joints[1].IsLength(kOriginOffset));
  EXPECT_DOUBLE_EQ(m.joints[1].upper, 0.4);
  EXPECT_DOUBLE_EQ(m.joints[2].lower, -M_PI);  // continuous
  ASSERT_EQ(m.variables.size(), 2u);
  const std::vector<double> q = {0.1, M_PI / 2};
  // z 0.5, turned 0.3 about z, slide 0.1 along x, 0.1 further, then a quarter
  // turn about y takes the tip's 0.2 along z to +x.
  const Eigen::Vector3d expect =
      Eigen::Vector3d(0, 0, 0.5) + Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(0.4, 0, 0);
  EXPECT_LT((Fk(m, "tip", q).topRightCorner<3, 1>() - expect).norm(), 1e-12);

  auto refused = [](const std::string& xml) {
    try {
      RobotModelFromUrdf(xml, "bad.urdf");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused("<robot name='x'><link name='a'/>").find("bad.urdf: not a valid URDF"), std::string::npos);
  EXPECT_NE(refused("<robot name='x'><link name='a'/><link name='b'/><joint name='f' type='floating'><parent "
                    "link='a'/><child link='b'/></joint></robot>")
                .find("joint 'f': floating and planar joints are not supported"),
            std::string::npos);
  EXPECT_NE(refused("<robot name='x'><link name='a'/><link name='b'/><link name='c'/><joint name='j' "
                    "type='revolute'><parent link='a'/><child link='b'/><limit lower='-1' upper='1' effort='1' "
                    "velocity='1'/></joint><joint name='m' type='revolute'><parent link='b'/><child link='c'/><limit "
                    "lower='-1' upper='1' effort='1' velocity='1'/><mimic joint='j' multiplier='2'/></joint></robot>")
                .find("joint 'm': mimic multiplier 2"),
            std::string::npos);
  EXPECT_NE(refused("<robot name='x'><link name='a'/><link name='b'/><joint name='f' type='fixed'><parent "
                    "link='a'/><child link='b'/></joint></robot>")
                .find("has no revolute, continuous or prismatic joint"),
            std::string::npos);
}

TEST(Urdf, AMimicJointSharesItsLeadersVariable) {
  const std::string robot = R"(<robot name="g">
    <link name="a"/><link name="b"/><link name="c"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="m" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
      <limit lower="-2" upper="2" effort="1" velocity="1"/><mimic joint="j" multiplier="1" offset="0.25"/></joint>
  </robot>)";
  const RobotModel m = RobotModelFromUrdf(robot, "g.urdf");
  ASSERT_EQ(m.variables.size(), 1u);
  EXPECT_EQ(m.joints[1].variable, "j");
  EXPECT_DOUBLE_EQ(m.joints[1].p[kOriginOffset], 0.25);
  // Written back, the mimic offset stays in its tag and the origin keeps its rotation.
  const RobotModel back = RobotModelFromUrdf(CalibratedUrdf(robot, "g.urdf", m), "g2.urdf");
  const std::vector<double> q = {0.4};
  const KinematicPath path(m, Attachment(), m.JointAttachment(1));
  EXPECT_LT((path.Evaluate(back, q.data()) - path.Evaluate(m, q.data())).cwiseAbs().maxCoeff(), 1e-14);
}

// A mimic of a mimic follows the chain to the joint that has the variable
// (once it got a variable of its own), the offsets adding up; cycles and a
// joint mimicking itself are refused.
TEST(Urdf, AMimicOfAMimicSharesTheFirstLeadersVariable) {
  const std::string robot = R"(<robot name="g">
    <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="m1" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
      <limit lower="-2" upper="2" effort="1" velocity="1"/><mimic joint="j" offset="0.25"/></joint>
    <joint name="m2" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
      <limit lower="-2" upper="2" effort="1" velocity="1"/><mimic joint="m1" offset="0.5"/></joint>
  </robot>)";
  const RobotModel m = RobotModelFromUrdf(robot, "g.urdf");
  ASSERT_EQ(m.variables.size(), 1u);
  EXPECT_EQ(m.joints[2].variable, "j");
  EXPECT_DOUBLE_EQ(m.joints[2].p[kOriginOffset], 0.75);
  // The third frame turns by q + 0.25 + (q + 0.75) about z after two 0.1 m steps.
  const std::vector<double> q = {0.3};
  const Eigen::Matrix4d T = KinematicPath(m, Attachment(), m.JointAttachment(2)).Evaluate(m, q.data());
  EXPECT_NEAR(std::atan2(T(1, 0), T(0, 0)), 0.3 + 0.55 + 1.05, 1e-12);
  // Written back, each offset stays in its own <mimic> tag: the same kinematics.
  std::string why;
  const std::string written = CheckedCalibratedUrdf(robot, "g.urdf", m, &why);
  ASSERT_FALSE(written.empty()) << why;
  const RobotModel back = RobotModelFromUrdf(written, "g2.urdf");
  EXPECT_LT((KinematicPath(back, Attachment(), back.JointAttachment(2)).Evaluate(back, q.data()) - T).cwiseAbs().maxCoeff(),
            1e-14);
  EXPECT_NE(written.find("<mimic joint=\"m1\" offset=\"0.5\"/>"), std::string::npos);
  auto refusal = [](const std::string& mimics) {
    try {
      RobotModelFromUrdf(R"(<robot name="g"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/>)" + mimics.substr(0, mimics.find('|')) + R"(</joint>
        <joint name="k" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/>)" + mimics.substr(mimics.find('|') + 1) + R"(</joint>
        </robot>)", "g.urdf");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal("<mimic joint='k'/>|<mimic joint='j'/>").find("the mimic joints form a cycle (j -> k -> j)"),
            std::string::npos);
  EXPECT_NE(refusal("|<mimic joint='k'/>").find("cycle (k -> k)"), std::string::npos);
}

TEST(Urdf, WritingIntoAnotherRobotsUrdfIsRefused) {
  const RobotModel dh = LoadRobotModel(Source("models/robots/ur5_tracker.json"));
  try {
    CalibratedUrdf(Ur5Text(), "ur5.urdf", dh);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ur5.urdf: joint "), std::string::npos) << e.what();
  }
}

// The laser-tracker workflow from a URDF: the scenario adds the reflector and
// the tracker (3 m away, its pose unknown: identity in the model), the job
// lists them under "frames", the registration is guessed from the nominal
// model, and the run writes the calibrated URDF, whose kinematics are those of
// the run's robot.json.
TEST(Urdf, ATrackerCalibrationFromAUrdfEndsInACalibratedUrdf) {
  const std::filesystem::path dir = test::ScratchDir("tracker");
  test::WriteFile(dir / "scenario.json",
                  R"({"tracker_distance_m": 3.0, "workspace_min": [0.2, -0.3, 0.2], "workspace_max": [0.6, 0.3, 0.6],
                      "reflector_xyz": [0.03, 0.02, 0.05]})");
  const test::Output sim =
      test::Calib("simulate --scenario tracker --robot " + Source("models/robots/ur5.urdf") + " --options " +
                  (dir / "scenario.json").string() + " --seed 3 --out " + (dir / "sim").string());
  ASSERT_EQ(sim.code, 0) << sim.text;
  EXPECT_NE(sim.text.find("the robot has no frame 'tracker': added on root"), std::string::npos) << sim.text;
  const nlohmann::json meta = nlohmann::json::parse(test::ReadText(dir / "sim/dataset.json"));
  ASSERT_EQ(meta["setup_frames"].size(), 2u);
  const nlohmann::json job = {
      {"robot", Source("models/robots/ur5.urdf")},
      {"frames", meta["setup_frames"]},
      {"datasets", {{{"name", "tracker"}, {"kind", "position"}, {"path", (dir / "sim/dataset.json").string()}}}},
      {"parameters", {{"free", {"*_joint", "tracker", "reflector.tx", "reflector.ty", "reflector.tz"}}}},
      {"identifiability", {{"auto_fix", true}}}};
  test::WriteFile(dir / "job.json", job.dump(1));
  const nlohmann::json result = test::RunJobResult(dir / "job.json", dir / "out");
  ASSERT_TRUE(result.contains("initial_guesses")) << result.dump().substr(0, 500);
  EXPECT_NE(result["initial_guesses"][0].get<std::string>().find("frame 'tracker' registered"), std::string::npos);
  // Position-only data of a 6R arm with the registration: 27 identifiable values.
  const nlohmann::json ident = nlohmann::json::parse(test::ReadText(dir / "out/identifiability.json"));
  EXPECT_EQ(ident["rank"], 27);
  // The held-out reflector error reaches the tracker's noise (35 um at 3 m).
  const double before = result["trials"][0]["before"]["held_out"]["mean_m"].get<double>();
  const double after = result["trials"][0]["after"]["held_out"]["mean_m"].get<double>();
  EXPECT_GT(before, 1e-3);
  EXPECT_LT(after, 3.5e-5);
  // No compliance here: the held-out error is what the covariance predicts
  // from the noise, within a factor of 2.
  const double predicted = ident["covariance"]["position_std_m"]["mean"].get<double>();
  const double held_out_rms = result["trials"][0]["after"]["held_out"]["rms_m"].get<double>();
  EXPECT_LT(held_out_rms, 2 * predicted);
  EXPECT_GT(held_out_rms, 0.5 * predicted);
  // robot.urdf plus the job's frames is robot.json.
  const RobotModel from_json = LoadRobotModel(dir / "out/robot.json");
  const RobotModel from_urdf = LoadRobotModel(dir / "out/robot.urdf");
  std::mt19937_64 rng(6);
  for (int i = 0; i < 20; ++i) {
    const std::vector<double> q = RandomAngles(from_urdf, &rng);
    EXPECT_LT((Fk(from_urdf, "tool0", q) - Fk(from_json, "tool0", q)).cwiseAbs().maxCoeff(), 1e-12);
  }
  const std::string table = test::ReadText(dir / "out/joint_table.csv");
  EXPECT_EQ(table.rfind("element,convention,parameter,unit,nominal,calibrated,change\n", 0), 0u);
  EXPECT_NE(table.find("elbow_joint,origin,x,mm,-425.000000000000,"), std::string::npos) << table.substr(0, 800);
  // The same model as standard DH (a controller's table): the same kinematics
  // for every frame, the published nominal lengths in mm.
  // The axes 2-4, parallel in the URDF, are tilted now: DH puts their common
  // normals far away (named in result.json); robot_dh.json holds them.
  EXPECT_TRUE(std::filesystem::exists(dir / "out/robot_dh.json"));
  ASSERT_EQ(result["dh_table"]["near_parallel"].size(), 2u);
  for (const nlohmann::json& p : result["dh_table"]["near_parallel"]) {
    EXPECT_GT(p["common_normal_distance_m"].get<double>(), 1.0);
  }
  const DhConversion converted = ConvertToDh(from_json);
  ASSERT_TRUE(converted.ok) << converted.reason;
  const RobotModel& from_dh = converted.model;
  for (const Joint& j : from_dh.joints) EXPECT_EQ(j.convention, Convention::kDh);
  for (int i = 0; i < 20; ++i) {
    const std::vector<double> q = RandomAngles(from_json, &rng);
    for (const char* frame : {"tool0", "reflector", "tracker"}) {
      EXPECT_LT((Fk(from_dh, frame, q) - Fk(from_json, frame, q)).cwiseAbs().maxCoeff(), 1e-7) << frame;
    }
  }
  const std::string dh = test::ReadText(dir / "out/dh_table.csv");
  EXPECT_NE(dh.find("shoulder_pan_joint,dh,d,mm,89.159000000000,"), std::string::npos) << dh.substr(0, 800);
  EXPECT_NE(dh.find("shoulder_lift_joint,dh,a,mm,425.000000000000,"), std::string::npos) << dh.substr(0, 800);
  EXPECT_TRUE(result["dh_table"]["written"].get<bool>());
  // The report says what the analysis made of the over-complete origins.
  const std::string report = test::ReadText(dir / "out/report.md");
  EXPECT_NE(report.find("Over-complete parameters: 6 joints are URDF origins"), std::string::npos);
  EXPECT_NE(report.find("determine 27 combinations"), std::string::npos);
}

// Found by fuzz_urdf: urdfdom reads a declaration that ends in "?." (TinyXML
// stops at '>'); writing back must read the text the same way, not refuse it.
TEST(Urdf, WhatUrdfdomReadsWritesBack) {
  std::string text = Ur5Text();
  text.replace(0, text.find('\n'), "<?xml version=\"1.0\"?.");
  const RobotModel m = RobotModelFromUrdf(text, "odd.urdf");
  const RobotModel back = RobotModelFromUrdf(CalibratedUrdf(text, "odd.urdf", m), "back.urdf");
  const std::vector<double> q(6, 0.4);
  EXPECT_LT((Fk(back, "tool0", q) - Fk(m, "tool0", q)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Urdf, RollPitchYawInvertsTheUrdfRotation) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  const double zero[3] = {0, 0, 0};
  for (int i = 0; i < 500; ++i) {
    double rpy[3] = {u(rng), u(rng) / 2, u(rng)};
    if (i == 0) rpy[1] = M_PI / 2;                                                                      // gimbal lock
    if (i >= 1 && i <= 8) rpy[1] = (i % 2 ? 1 : -1) * (M_PI / 2 - std::pow(10.0, -3.0 * (i + 1) / 2));  // near it
    const Eigen::Matrix3d R = XyzRpyMatrix<double>(zero, rpy).topLeftCorner<3, 3>();
    const Eigen::Vector3d back = RollPitchYaw(R);
    const Eigen::Matrix3d R2 = XyzRpyMatrix<double>(zero, back.data()).topLeftCorner<3, 3>();
    EXPECT_LT((R - R2).cwiseAbs().maxCoeff(), 1e-14) << i;
  }
}

// urdfdom's getRPY snaps a pitch within 0.26 degrees of 90 degrees to 90
// (up to 4.5 mrad off): the reader takes the rotation itself, and writes its
// roll, pitch and yaw from the matrix.
// Found by the writer's check of its own output (a run's robot.urdf refused).
TEST(Urdf, APitchNearNinetyDegreesIsReadExactly) {
  std::string text = Ur5Text();
  const std::string lift = "<origin xyz=\"0 0 0.089159\" rpy=\"1.5707963267948966 0 0\"/>";
  ASSERT_NE(text.find(lift), std::string::npos);
  text.replace(text.find(lift), lift.size(), "<origin xyz=\"0 0 0.089159\" rpy=\"0.3 1.5685 -0.2\"/>");
  const RobotModel m = RobotModelFromUrdf(text, "pitch.urdf");
  const Joint& lift_joint = m.joints[m.JointIndex("shoulder_lift_joint")];
  EXPECT_NEAR(RollPitchYaw(lift_joint.OriginMatrix().topLeftCorner<3, 3>())[1], 1.5685, 1e-12);
  const urdf::ModelInterfaceSharedPtr u = urdf::parseURDF(text);
  ASSERT_TRUE(u);
  std::mt19937_64 rng(9);
  for (int i = 0; i < 20; ++i) {
    const std::vector<double> q = RandomAngles(m, &rng);
    EXPECT_LT((Fk(m, "tool0", q) - UrdfdomFk(*u, "tool0", test::ByName(m, q))).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// fuzz_urdf's second finding: markup the parser reads past ('<' before white
// space, an unclosed quote in that text) stopped the writer. It is text for
// both now; the checked writer reads its output back.
TEST(Urdf, TextThatOpensNoElementIsKeptAndTheOutputChecked) {
  std::string text = Ur5Text();
  const std::string lift = "<origin xyz=\"0 0 0.089159\" rpy=\"1.5707963267948966 0 0\"/>";
  text.replace(text.find(lift), lift.size(), "<   origin xyz=\"0 0 0.089159 rpy=\"1.5707963267948966 0 0\"/>");
  RobotModel m = RobotModelFromUrdf(text, "odd.urdf");
  std::mt19937_64 rng(4);
  m = Calibrated(m, &rng);
  std::string why;
  const std::string written = CheckedCalibratedUrdf(text, "odd.urdf", m, &why);
  ASSERT_FALSE(written.empty()) << why;
  EXPECT_NE(written.find("<   origin xyz=\"0 0 0.089159 rpy="), std::string::npos);  // kept as it was
  const RobotModel back = RobotModelFromUrdf(written, "back.urdf");
  const std::vector<double> q(6, 0.4);
  EXPECT_LT((Fk(back, "tool0", q) - Fk(m, "tool0", q)).cwiseAbs().maxCoeff(), 1e-12);
}

// TinyXML reads '<' before anything but a name as an unknown node up to the
// first '>': an <origin> inside it is not the joint's, and the writer must
// neither edit it nor count it (it adds the joint's own origin instead).
TEST(Urdf, AnOriginInsideAnUnknownNodeIsNotTheJoints) {
  std::string text = Ur5Text();
  const std::string lift = "<origin xyz=\"0 0 0.089159\" rpy=\"1.5707963267948966 0 0\"/>";
  const std::string hidden = "< x " + lift + " >";
  text.replace(text.find(lift), lift.size(), hidden);
  RobotModel m = RobotModelFromUrdf(text, "hidden.urdf");
  EXPECT_EQ(m.joints[m.JointIndex("shoulder_lift_joint")].p[kOriginX + 2], 0.0);  // urdfdom saw no origin
  std::mt19937_64 rng(8);
  m = Calibrated(m, &rng);
  std::string why;
  const std::string written = CheckedCalibratedUrdf(text, "hidden.urdf", m, &why);
  ASSERT_FALSE(written.empty()) << why;
  EXPECT_NE(written.find(hidden), std::string::npos);  // left as it was
  const RobotModel back = RobotModelFromUrdf(written, "back.urdf");
  const std::vector<double> q(6, -0.7);
  EXPECT_LT((Fk(back, "tool0", q) - Fk(m, "tool0", q)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Urdf, TheCheckedWriterRefusesWithAReason) {
  const RobotModel dh = LoadRobotModel(Source("models/robots/ur5_tracker.json"));
  std::string why;
  EXPECT_TRUE(CheckedCalibratedUrdf(Ur5Text(), "ur5.urdf", dh, &why).empty());
  EXPECT_NE(why.find("ur5.urdf: joint "), std::string::npos) << why;
}

}  // namespace
}  // namespace calib
