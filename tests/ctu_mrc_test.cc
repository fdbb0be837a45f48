// External check against ../shared/external/ctu_mrc: 8000 simulated iCub
// palm-to-palm configurations from the CTU MRC toolbox. The icub_v1 model must
// put both palms on the logged targets where the palms meet, and the
// floating-base path from one palm to the other must close there.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calib/analysis/analysis.h"
#include "calib/engine/calibration_problem.h"
#include "calib/engine/parameters.h"
#include "calib/engine/solve.h"
#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "models/kinematic_path.h"
#include "problems/closed_loop/closed_loop_kind.h"

namespace calib {
namespace {

const std::string kLog = std::string(CALIB_SHARED_DIR) + "/external/ctu_mrc/icub/selfTouchConfigs_IROS2018.log";

struct Row {
  Eigen::Vector3d target;
  std::vector<double> q;  // model variables [rad]
};

// Columns (README): 1-3 target, 4-13 left chain (torso pitch, roll, yaw, 7 arm),
// 14-23 right chain (same torso, 7 arm), 24-29 head [deg].
std::vector<Row> ReadLog(const RobotModel& m) {
  std::ifstream in(kLog);
  std::vector<Row> rows;
  const char* arm[] = {
      "shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw"};
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<double> c;
    double x;
    while (ss >> x) c.push_back(x);
    if (c.size() != 29) continue;
    Row r;
    r.target = Eigen::Vector3d(c[0], c[1], c[2]);
    r.q.assign(m.variables.size(), 0.0);
    const double deg = M_PI / 180;
    r.q[m.VariableIndex("torso_pitch")] = c[3] * deg;
    r.q[m.VariableIndex("torso_roll")] = c[4] * deg;
    r.q[m.VariableIndex("torso_yaw")] = c[5] * deg;
    for (int k = 0; k < 7; ++k) {
      r.q[m.VariableIndex(std::string("l_") + arm[k])] = c[6 + k] * deg;
      r.q[m.VariableIndex(std::string("r_") + arm[k])] = c[16 + k] * deg;
    }
    rows.push_back(r);
  }
  return rows;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(CtuMrc, IcubModelReproducesPalmTargets) {
  if (!std::filesystem::exists(kLog)) GTEST_SKIP() << "external dataset not found: " << kLog;
  const RobotModel m = LoadRobotModel(std::string(CALIB_SOURCE_DIR) + "/models/robots/icub_v1.json");
  const std::vector<Row> rows = ReadLog(m);
  ASSERT_EQ(rows.size(), 8000u);
  const Attachment left = m.JointAttachment(m.JointIndex("l_wrist_yaw"));
  const Attachment right = m.JointAttachment(m.JointIndex("r_wrist_yaw"));
  const KinematicPath fk_left(m, Attachment(), left), fk_right(m, Attachment(), right);
  const KinematicPath palm_to_palm(m, left, right);  // reversed left arm, forward right arm
  std::vector<double> errors, closure;
  int meeting = 0;
  for (const Row& r : rows) {
    const Eigen::Vector3d pl = fk_left.Evaluate(m, r.q.data()).topRightCorner<3, 1>();
    const Eigen::Vector3d pr = fk_right.Evaluate(m, r.q.data()).topRightCorner<3, 1>();
    if ((pl - pr).norm() >= 1e-5) continue;  // palms do not meet: not a self-touch row
    ++meeting;
    errors.push_back((pl - r.target).norm());
    errors.push_back((pr - r.target).norm());
    closure.push_back(palm_to_palm.Evaluate(m, r.q.data()).topRightCorner<3, 1>().norm());
  }
  // README: |p_left - p_right| < 1e-5 m in 5464 rows; we count 5465 (one row
  // sits within round-off of the threshold).
  EXPECT_NEAR(meeting, 5464, 2);
  EXPECT_LT(Median(errors), 1e-5);
  EXPECT_LT(*std::max_element(closure.begin(), closure.end()), 1e-5);
}

// The palm-to-palm rows as a closed-loop dataset (one contact held: the
// right palm on the left palm): with the model held, the contact point is
// found at the left palm's origin and every loop closes; the analysis names
// what an unknown contact hides (the touched link's a and d with the contact).
TEST(CtuMrc, PalmToPalmRowsAreAClosedLoopThatTheModelCloses) {
  if (!std::filesystem::exists(kLog)) GTEST_SKIP() << "external dataset not found: " << kLog;
  auto m = std::make_shared<RobotModel>(LoadRobotModel(std::string(CALIB_SOURCE_DIR) + "/models/robots/icub_v1.json"));
  const auto path = std::make_shared<KinematicPath>(
      *m, m->JointAttachment(m->JointIndex("l_wrist_yaw")), m->JointAttachment(m->JointIndex("r_wrist_yaw")));
  std::vector<ContactSample> samples;
  for (const Row& r : ReadLog(*m)) {
    if (path->Evaluate(*m, r.q.data()).topRightCorner<3, 1>().norm() >= 1e-5) continue;
    ContactSample s;
    s.q = r.q;
    s.noise = NoiseModel::Isotropic(1e-3);
    samples.push_back(s);
  }
  ASSERT_NEAR(static_cast<int>(samples.size()), 5464, 2);
  ContactGroup palms;
  palms.name = "palms";
  palms.point = Eigen::Vector3d(0.01, -0.02, 0.015);  // a start 2.7 cm off
  std::vector<Dataset> datasets;
  datasets.push_back(InMemoryDataset(
      "ctu_palms",
      MakeClosedLoopBuilder(path, std::vector<ContactGroup>{palms}, samples, LossOptions())));
  CalibrationProblem p = MakeProblem(m, std::move(datasets));
  ASSERT_EQ(p.parameters.NumFree(), 3);  // the contact, free by default
  const RunResult r = calib::Run(p, p.parameters, SilentReporter());
  ASSERT_GE(r.best, 0);
  const TrialResult& t = r.trials[r.best];
  EXPECT_LT(t.after.all.max_m, 1e-5);
  EXPECT_LT(Eigen::Map<const Eigen::Vector3d>(t.final.back().data()).norm(), 1e-5);
  // Both arms free with the contact: a and d of the touched link (left wrist
  // yaw) move with the contact unseen. The seed's chain stops at the left
  // wrist's prosupination; the wrist's pitch and yaw complete that arm.
  std::vector<std::string> both_arms = IcubSelfTouchJoints();
  both_arms.insert(both_arms.end(), {"l_wrist_pitch", "l_wrist_yaw"});
  for (const std::string& j : both_arms) {
    for (const Coordinate& c : MatchParameters(p.layout, j)) p.parameters.free[c.block][c.index] = true;
  }
  const Analysis a = AnalyzeAt(p, p.initial, p.parameters);
  int touched_with_contact = 0;
  for (const Combination& c : a.identifiability.unidentifiable) {
    bool touched = false, contact = false;
    for (const Term& term : c.terms) {
      touched |= term.name == "l_wrist_yaw.a" || term.name == "l_wrist_yaw.d";
      contact |= term.name.rfind("palms.", 0) == 0;
    }
    touched_with_contact += touched && contact;
  }
  EXPECT_EQ(touched_with_contact, 2) << a.identifiability.unidentifiable.size() << " combinations";
}

}  // namespace
}  // namespace calib
