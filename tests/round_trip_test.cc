// What the engine writes it reads: robot.json (also truth.json and
// nominal_robot.json), the calibrated URDF and the standard DH table and
// model read back with the same kinematics (every joint frame and frame) and
// the same limits, for every bundled robot and the ROS-layout URDFs (2 pi
// written as 6.28318530718), as a calibration leaves them (every value moved).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>
#include <sstream>

#include "datasets/io/robot_io.h"
#include "datasets/io/urdf_io.h"
#include "models/dh_conversion.h"
#include "models/kinematic_path.h"
#include "models/transform.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

const char* kRobots[] = {"icub_v1.json",     "arms_robot.json", "ur5_tracker.json", "ur5_hayati.json",
                         "ur5.urdf",         "ur5_ros.urdf",    "ur10_ros.urdf",    "panda.urdf"};

// Every value moved as a calibration would move it, the frames too.
RobotModel Calibrated(RobotModel m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Joint& j : m.joints) PerturbJoint(1e-3, 2e-3, [&](double x) { return x * u(rng); }, &j);
  for (Frame& f : m.frames) {
    Eigen::Matrix4d T = f.T_parent_frame();
    T.topRightCorner<3, 1>() += 1e-3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    T.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>() * Eigen::AngleAxisd(2e-3, Eigen::Vector3d(u(rng), u(rng), 1).normalized()).matrix();
    f.SetTransform(T);
  }
  return m;
}

std::vector<double> Angles(const RobotModel& m, std::mt19937_64* rng) {
  std::vector<double> q;
  for (const Variable& v : m.variables) q.push_back(std::uniform_real_distribution<double>(v.lower, v.upper)(*rng));
  return q;
}

// The largest difference of every joint frame (by joint name; not for a DH
// table, whose frames sit on the common normals) and frame (by name) of `a`
// and `b` over random configurations (by variable name).
double FkDifference(const RobotModel& a, const RobotModel& b, bool joint_frames = true) {
  std::mt19937_64 rng(3);
  double worst = 0;
  for (int i = 0; i < 30; ++i) {
    const std::vector<double> qa = Angles(a, &rng);
    std::vector<double> qb(b.variables.size(), 0.0);
    for (size_t v = 0; v < a.variables.size(); ++v) {
      const int k = b.VariableIndex(a.variables[v].name);
      EXPECT_GE(k, 0) << a.variables[v].name;
      if (k >= 0) qb[k] = qa[v];
    }
    auto pose = [](const RobotModel& m, const Attachment& at, const std::vector<double>& q) {
      return KinematicPath(m, Attachment(), at).Evaluate(m, q.data());
    };
    for (size_t j = 0; joint_frames && j < a.joints.size(); ++j) {
      const int k = b.JointIndex(a.joints[j].name);
      if (k < 0) continue;
      worst = std::max(worst, (pose(a, a.JointAttachment(static_cast<int>(j)), qa) - pose(b, b.JointAttachment(k), qb))
                                  .cwiseAbs()
                                  .maxCoeff());
    }
    for (const Frame& f : a.frames) {
      Attachment fa, fb;
      a.FrameAttachment(f.name, &fa);
      EXPECT_TRUE(b.FrameAttachment(f.name, &fb)) << f.name;
      worst = std::max(worst, (pose(a, fa, qa) - pose(b, fb, qb)).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

void ExpectSameLimits(const RobotModel& a, const RobotModel& b) {
  ASSERT_EQ(a.variables.size(), b.variables.size());
  for (size_t v = 0; v < a.variables.size(); ++v) {
    EXPECT_EQ(a.variables[v].name, b.variables[v].name);
    EXPECT_NEAR(a.variables[v].lower, b.variables[v].lower, 1e-12) << a.variables[v].name;
    EXPECT_NEAR(a.variables[v].upper, b.variables[v].upper, 1e-12) << a.variables[v].name;
  }
}

TEST(RoundTrip, RobotJsonReadsBackWithTheSameKinematicsAndLimits) {
  for (const char* name : kRobots) {
    SCOPED_TRACE(name);
    const RobotModel m = Calibrated(LoadRobotModel(Source(std::string("models/robots/") + name)), 5);
    const RobotModel back = RobotModelFromJson(RobotModelToJson(m), "robot.json");
    EXPECT_LT(FkDifference(m, back), 1e-12);
    ExpectSameLimits(m, back);
    // And again: a file read back writes a file of the same kinematics.
    EXPECT_LT(FkDifference(m, RobotModelFromJson(RobotModelToJson(back), "again")), 1e-12);
  }
}

TEST(RoundTrip, TheRosLimitsOfTwoPiReadBack) {
  const RobotModel m = LoadRobotModel(Source("models/robots/ur5_ros.urdf"));
  EXPECT_GT(m.variables[0].upper, 2 * M_PI);  // 6.28318530718, 4e-13 above
  const RobotModel back = RobotModelFromJson(RobotModelToJson(m), "robot.json");
  EXPECT_EQ(back.variables[0].upper, m.variables[0].upper);
  // Beyond round-off it is still refused.
  nlohmann::json j = RobotModelToJson(m);
  j["joints"][0]["limits"] = {-6.3, 6.3};
  EXPECT_THROW(RobotModelFromJson(j, "robot.json"), InputError);
}

TEST(RoundTrip, TheCalibratedUrdfReadsBackWithTheSameKinematics) {
  for (const char* name : {"ur5.urdf", "ur5_ros.urdf", "ur10_ros.urdf", "panda.urdf"}) {
    SCOPED_TRACE(name);
    const std::string file = Source(std::string("models/robots/") + name);
    const std::string text = test::ReadText(file);
    const RobotModel m = Calibrated(RobotModelFromUrdf(text, file), 7);
    std::string why;
    const std::string written = CheckedCalibratedUrdf(text, file, m, &why);
    ASSERT_FALSE(written.empty()) << why;
    const RobotModel back = RobotModelFromUrdf(written, "robot.urdf");
    EXPECT_LT(FkDifference(m, back), 1e-12);
    ExpectSameLimits(m, back);
  }
}

// dh_table.csv's calibrated column, read back into the DH model's structure.
RobotModel FromTable(RobotModel structure, const std::string& csv) {
  std::map<std::string, std::map<std::string, double>> value;  // element -> parameter -> value (mm, deg)
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    value[cells[0]][cells[2]] = std::stod(cells[5]);
  }
  auto transform = [&](const std::string& element) {
    const std::map<std::string, double>& v = value.at(element);
    const double xyz[3] = {v.at("x") / 1e3, v.at("y") / 1e3, v.at("z") / 1e3};
    const double rpy[3] = {v.at("roll") * M_PI / 180, v.at("pitch") * M_PI / 180, v.at("yaw") * M_PI / 180};
    return XyzRpyMatrix<double>(xyz, rpy);
  };
  for (Chain& c : structure.chains) {
    if (value.count(c.name)) c.T_root_base = transform(c.name);
  }
  for (Joint& j : structure.joints) {
    const std::map<std::string, double>& v = value.at(j.name);
    j.p[kDhA] = v.at("a") / 1e3;
    j.p[kDhD] = v.at("d") / 1e3;
    j.p[kDhAlpha] = v.at("alpha") * M_PI / 180;
    j.p[kDhOffset] = v.at("offset") * M_PI / 180;
  }
  for (Frame& f : structure.frames) f.SetTransform(transform(f.name));
  return structure;
}

// A calibrated model as standard DH, as a run writes it: robot_dh.json and
// dh_table.csv (mm, degrees) both reproduce its kinematics to 1e-9 m.
TEST(RoundTrip, TheDhTableAndModelReproduceTheKinematics) {
  for (const char* name : {"ur5.urdf", "ur5_ros.urdf", "ur10_ros.urdf", "panda.urdf", "ur5_hayati.json"}) {
    SCOPED_TRACE(name);
    const RobotModel nominal = LoadRobotModel(Source(std::string("models/robots/") + name));
    const RobotModel m = Calibrated(nominal, 11);
    const DhConversion dn = ConvertToDh(nominal), dc = ConvertToDh(m);
    ASSERT_TRUE(dn.ok && dc.ok) << dn.reason << dc.reason;
    const RobotModel json = RobotModelFromJson(RobotModelToJson(dc.model), "robot_dh.json");
    EXPECT_LT(FkDifference(m, json, false), 1e-9);
    const RobotModel table = FromTable(dc.model, JointTableCsv(dn.model, dc.model));
    EXPECT_LT(FkDifference(m, table, false), 1e-9);
  }
}

}  // namespace
}  // namespace calib
