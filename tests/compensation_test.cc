// Compensated joint targets (calib correct --targets) checked on the robot
// they are for: the simulated truth of the URDF tracker example. Its base
// frame is where the calibration holds it (the tracker carries the
// registration), so the truth is compared through the tracker, the one frame
// both share: G = F_tracker(calibrated) F_tracker(truth)^-1 takes the true
// robot's root into the calibrated one's. The reflector is the calibrated
// point (a tool elsewhere on the flange is not seen by one reflector).
#include "calib/analysis/compensation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <sstream>

#include "calib/engine/job.h"
#include "datasets/io/csv.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/sample_io.h"
#include "models/base/reporter.h"
#include "models/dh_conversion.h"
#include "models/kinematic_path.h"
#include "problems/point/point_kind.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

struct Fixture {
  std::filesystem::path dir;
  RobotModel nominal, calibrated, truth;
  Eigen::Matrix4d G;                   // true root -> calibrated root
  std::vector<std::vector<double>> q;  // taught joint targets (held-out configurations)
};

Eigen::Vector3d Reflector(const RobotModel& m, const std::vector<double>& q) {
  return FramePath(m, "root", "reflector")->Evaluate(m, q.data()).topRightCorner<3, 1>();
}

Fixture Prepare(const std::string& name) {
  Fixture f;
  f.dir = test::ScratchDir(name);
  test::RunJobResult(Source("examples/tracker/ur5_urdf.json"), f.dir / "run");
  // The nominal model as the job has it: the URDF and the job's frames.
  f.nominal = *LoadJob(Source("examples/tracker/ur5_urdf.json"), SilentReporter()).model;
  SaveRobotModel(f.nominal, f.dir / "nominal.json");
  f.calibrated = LoadRobotModel(f.dir / "run/robot.json");
  f.truth = LoadRobotModel(Source("examples/tracker/data_urdf/truth.json"));
  const int tc = f.calibrated.FrameIndex("tracker"), tt = f.truth.FrameIndex("tracker");
  f.G = f.calibrated.frames[tc].T_parent_frame() * f.truth.frames[tt].T_parent_frame().inverse();
  const CsvTable held = ReadCsv(Source("examples/tracker/data_urdf/held_out.csv"));
  for (size_t r = 0; r < 40; ++r) {
    std::vector<double> q;
    for (const Variable& v : f.nominal.variables) q.push_back(std::stod(held.rows[r][held.Column(v.name)]));
    f.q.push_back(q);
  }
  return f;
}

// The real robot's reflector, in the calibrated model's root frame.
Eigen::Vector3d Real(const Fixture& f, const std::vector<double>& q) {
  return (f.G * Reflector(f.truth, q).homogeneous()).head<3>();
}

test::Output Correct(const Fixture& f, const std::string& targets) {
  return test::Calib("correct --targets " + targets + " --robot " + (f.dir / "run/robot.json").string() +
                     " --nominal " + (f.dir / "nominal.json").string() + " --frame reflector --out " +
                     (f.dir / "compensated.csv").string());
}

std::vector<double> Compensated(const Fixture& f, const CsvTable& out, size_t r) {
  std::vector<double> qc;
  for (const Variable& v : f.nominal.variables)
    qc.push_back(std::stod(out.rows[r][out.Column(v.name + "_compensated")]));
  return qc;
}

TEST(Compensation, TaughtJointTargetsReachTheirPointOnTheTrueRobot) {
  const Fixture f = Prepare("joints");
  std::ostringstream csv;
  for (size_t v = 0; v < f.nominal.variables.size(); ++v) csv << (v ? "," : "") << f.nominal.variables[v].name;
  csv << "\n";
  for (const std::vector<double>& q : f.q) {
    for (size_t v = 0; v < q.size(); ++v) csv << (v ? "," : "") << FormatNumber(q[v], "%.12f");
    csv << "\n";
  }
  test::WriteFile(f.dir / "targets.csv", csv.str());
  const test::Output o = Correct(f, (f.dir / "targets.csv").string());
  ASSERT_EQ(o.code, 0) << o.text;
  const CsvTable out = ReadCsv(f.dir / "compensated.csv");
  ASSERT_EQ(out.rows.size(), f.q.size());
  double before = 0, after = 0;
  int reached = 0;
  for (size_t r = 0; r < out.rows.size(); ++r) {
    if (out.rows[r][out.Column("ok")] != "1") continue;
    const Eigen::Vector3d wanted = Reflector(f.nominal, f.q[r]);
    before += (Real(f, f.q[r]) - wanted).norm();
    after += (Real(f, Compensated(f, out, r)) - wanted).norm();
    ++reached;
  }
  ASSERT_GE(reached, 30);  // a few taught targets lie at a joint limit the compensation would pass
  before /= reached;
  after /= reached;
  std::printf(
      "compensation: %d of %zu taught targets reached; mean reflector error on the true robot %.3f mm -> %.4f mm\n",
      reached,
      out.rows.size(),
      before * 1e3,
      after * 1e3);
  EXPECT_GT(before, 2e-3);  // millimetres off uncompensated
  EXPECT_LT(after, 1e-4);   // the calibration's accuracy (the truth's geometry; compliance aside)
  EXPECT_LT(after, 0.05 * before);
}

TEST(Compensation, WantedPositionsAreReachedOnTheTrueRobot) {
  const Fixture f = Prepare("positions");
  std::ostringstream csv;
  csv << "x,y,z\n";
  std::vector<Eigen::Vector3d> wanted;
  for (size_t r = 0; r < 10; ++r) {
    wanted.push_back(Reflector(f.nominal, f.q[r]));
    csv << FormatNumber(wanted.back()[0], "%.9f") << "," << FormatNumber(wanted.back()[1], "%.9f") << ","
        << FormatNumber(wanted.back()[2], "%.9f") << "\n";
  }
  test::WriteFile(f.dir / "targets.csv", csv.str());
  const test::Output o = Correct(f, (f.dir / "targets.csv").string());
  ASSERT_EQ(o.code, 0) << o.text;
  const CsvTable out = ReadCsv(f.dir / "compensated.csv");
  int reached = 0;
  double after = 0;
  for (size_t r = 0; r < out.rows.size(); ++r) {
    if (out.rows[r][out.Column("ok")] != "1") continue;
    after += (Real(f, Compensated(f, out, r)) - wanted[r]).norm();
    EXPECT_LT(std::stod(out.rows[r][out.Column("residual_m")]), 1e-6);
    ++reached;
  }
  ASSERT_GE(reached, 8);
  EXPECT_LT(after / reached, 1e-4);
}

// The calibrated robot in another convention (the run's standard-DH version
// of the URDF model): the same compensated joints, each model solved through
// its own structure.
TEST(Compensation, ACalibratedModelInAnotherConventionGivesTheSameJoints) {
  const Fixture f = Prepare("conventions");
  std::ostringstream csv;  // taught joint targets: a pose each, so one solution near the start
  for (size_t v = 0; v < f.nominal.variables.size(); ++v) csv << (v ? "," : "") << f.nominal.variables[v].name;
  csv << "\n";
  for (size_t r = 0; r < 10; ++r) {
    for (size_t v = 0; v < f.q[r].size(); ++v) csv << (v ? "," : "") << FormatNumber(f.q[r][v], "%.12f");
    csv << "\n";
  }
  test::WriteFile(f.dir / "targets.csv", csv.str());
  const DhConversion dh = ConvertToDh(f.calibrated);
  ASSERT_TRUE(dh.ok) << dh.reason;
  CompensateTargets(f.nominal, f.calibrated, "reflector", f.dir / "targets.csv", f.dir / "origin.csv");
  CompensateTargets(f.nominal, dh.model, "reflector", f.dir / "targets.csv", f.dir / "dh.csv");
  const CsvTable a = ReadCsv(f.dir / "origin.csv"), b = ReadCsv(f.dir / "dh.csv");
  ASSERT_EQ(a.rows.size(), b.rows.size());
  int compared = 0;
  for (size_t r = 0; r < a.rows.size(); ++r) {
    if (a.rows[r][a.Column("ok")] != "1") continue;
    EXPECT_EQ(b.rows[r][b.Column("ok")], "1") << r;
    const std::vector<double> qa = Compensated(f, a, r), qb = Compensated(f, b, r);
    for (size_t v = 0; v < qa.size(); ++v) EXPECT_NEAR(qa[v], qb[v], 1e-6) << r << " " << v;
    ++compared;
  }
  EXPECT_GE(compared, 6);
}

TEST(Compensation, MistakesAreNamed) {
  const std::filesystem::path dir = test::ScratchDir("bad");
  test::WriteFile(dir / "targets.csv", "a,b\n1,2\n");
  const std::string common = " --robot " + Source("models/robots/ur5.urdf") + " --nominal " +
                             Source("models/robots/ur5.urdf") + " --out " + (dir / "out.csv").string();
  test::Output o = test::Calib("correct --targets " + (dir / "targets.csv").string() + common + " --frame tool0");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.text.find("expected the joint columns of the path to 'tool0'"), std::string::npos) << o.text;
  o = test::Calib("correct --targets " + (dir / "targets.csv").string() + common + " --frame nowhere");
  EXPECT_NE(o.code, 0);
  EXPECT_NE(o.text.find("has no frame 'nowhere'"), std::string::npos) << o.text;
  o = test::Calib("correct --targets " + (dir / "targets.csv").string() + common);
  EXPECT_EQ(o.code, 2) << o.text;  // --frame missing
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
}

}  // namespace
}  // namespace calib
