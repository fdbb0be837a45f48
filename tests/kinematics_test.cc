// Kinematics: the seed's rDH matrix is the inverse of dDH, the floating-base
// path agrees with the two forward chains, autodiff Jacobians match numeric
// differences.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>

#include "datasets/io/robot_io.h"
#include "models/kinematic_path.h"
#include "models/transform.h"
#include "tests/path_costs.h"

namespace calib {
namespace {

RobotModel Icub() { return LoadRobotModel(std::string(CALIB_SOURCE_DIR) + "/models/robots/icub_v1.json"); }

TEST(Transform, ReversedDhIsInverseOfDh) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> len(-0.3, 0.3), ang(-M_PI, M_PI);
  for (int i = 0; i < 1000; ++i) {
    const double a = len(rng), d = len(rng), alpha = ang(rng), theta = ang(rng);
    const Eigen::Matrix4d forward = DhMatrix(a, d, alpha, theta);
    const Eigen::Matrix4d reversed = ReversedDhMatrix(-a, -d, -alpha, -theta);
    EXPECT_LT((reversed - forward.inverse()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((reversed * forward - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(Transform, DhMatchesItsDefinition) {
  // A = Rz(theta) Tz(d) Tx(a) Rx(alpha), built from elementary transforms.
  const double a = 0.1, d = -0.2, alpha = 0.7, theta = -1.3;
  Eigen::Affine3d e = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d) *
                      Eigen::Translation3d(a, 0, 0) * Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX());
  EXPECT_LT((DhMatrix(a, d, alpha, theta) - e.matrix()).cwiseAbs().maxCoeff(), 1e-15);
}

// The other conventions against their definitions, from Eigen's elementary
// transforms, at random values.
TEST(Transform, EveryConventionMatchesItsDefinition) {
  using Eigen::AngleAxisd;
  using Eigen::Translation3d;
  using Eigen::Vector3d;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> len(-0.3, 0.3), ang(-M_PI, M_PI);
  for (int i = 0; i < 200; ++i) {
    const double a = len(rng), d = len(rng), alpha = ang(rng), theta = ang(rng), beta = ang(rng);
    const Eigen::Affine3d mdh = AngleAxisd(alpha, Vector3d::UnitX()) * Translation3d(a, 0, 0) *
                                AngleAxisd(theta, Vector3d::UnitZ()) * Translation3d(0, 0, d);
    EXPECT_LT((ModifiedDhMatrix(a, d, alpha, theta) - mdh.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    const Eigen::Affine3d hayati = AngleAxisd(theta, Vector3d::UnitZ()) * Translation3d(0, 0, d) *
                                   Translation3d(a, 0, 0) * AngleAxisd(alpha, Vector3d::UnitX()) *
                                   AngleAxisd(beta, Vector3d::UnitY());
    EXPECT_LT((HayatiMatrix(a, d, alpha, theta, beta) - hayati.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    // A URDF origin: T(xyz) Rz(yaw) Ry(pitch) Rx(roll), then the joint about its axis.
    const double xyz[3] = {len(rng), len(rng), len(rng)}, rpy[3] = {ang(rng), ang(rng) / 2, ang(rng)};
    const Vector3d axis = Vector3d(len(rng), len(rng), len(rng)).normalized();
    const Eigen::Affine3d origin = Translation3d(xyz[0], xyz[1], xyz[2]) * AngleAxisd(rpy[2], Vector3d::UnitZ()) *
                                   AngleAxisd(rpy[1], Vector3d::UnitY()) * AngleAxisd(rpy[0], Vector3d::UnitX());
    const Eigen::Affine3d revolute = origin * AngleAxisd(theta, axis);
    EXPECT_LT((XyzRpyMatrix(xyz, rpy) * AxisRotation(axis, theta) - revolute.matrix()).cwiseAbs().maxCoeff(), 1e-14);
    // The engine's chart of it: R0 (the file's rotation) times Exp(r), r a
    // rotation vector about the origin frame's own axes.
    PathStep s;
    s.kind = PathStep::kLink;
    s.convention = Convention::kOrigin;
    s.type = JointType::kPrismatic;
    s.axis = axis;
    s.origin_rotation = origin.rotation();
    const Vector3d r = Vector3d(len(rng), len(rng), len(rng));
    const double p[7] = {xyz[0], xyz[1], xyz[2], r[0], r[1], r[2], 0.01};
    const Eigen::Affine3d charted = origin * AngleAxisd(r.norm(), r.normalized());
    const Eigen::Affine3d prismatic = charted * Translation3d((d + 0.01) * axis);
    EXPECT_LT((KinematicPath::LinkTransform<double>(s, p, d) - prismatic.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    s.reversed = true;
    EXPECT_LT((KinematicPath::LinkTransform<double>(s, p, d) - prismatic.inverse().matrix()).cwiseAbs().maxCoeff(),
              1e-14);
  }
}

Eigen::Matrix4d ForwardFk(const RobotModel& m, const Attachment& a, const std::vector<double>& q) {
  return KinematicPath(m, Attachment(), a).Evaluate(m, q.data());
}

TEST(KinematicPath, FloatingBaseChainMatchesTwoForwardChains) {
  RobotModel m = Icub();
  std::mt19937_64 rng(3);
  const Attachment forearm = m.JointAttachment(m.JointIndex("l_wrist_prosup"));
  Attachment tip;
  ASSERT_TRUE(m.FrameAttachment("r_index_tip", &tip));
  const KinematicPath path(m, forearm, tip);
  // Torso pitch and roll are shared and cancel: the path reads 5 + 2 + 7 joints
  // and the fingertip frame's translation and rotation.
  EXPECT_EQ(path.blocks().size(), 16u);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> q;
    for (const Variable& v : m.variables) q.push_back(std::uniform_real_distribution<double>(v.lower, v.upper)(rng));
    const Eigen::Matrix4d expected = ForwardFk(m, forearm, q).inverse() * ForwardFk(m, tip, q);
    EXPECT_LT((path.Evaluate(m, q.data()) - expected).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(KinematicPath, ForearmFrameHasElbowOnMinusY) {
  // docs/reference.md §2: in the frame after wrist prosup the forearm axis is y and
  // the elbow lies at y = -0.1373 m.
  RobotModel m = Icub();
  const int prosup = m.JointIndex("l_wrist_prosup");
  const Attachment forearm = m.JointAttachment(prosup);
  const Attachment elbow = m.JointAttachment(m.JointIndex("l_elbow"));
  std::vector<double> q(m.variables.size(), 0.3);
  const Eigen::Matrix4d T = KinematicPath(m, forearm, elbow).Evaluate(m, q.data());
  EXPECT_NEAR(T(0, 3), 0.0, 1e-12);
  EXPECT_NEAR(T(1, 3), -0.1373, 1e-12);
  EXPECT_NEAR(T(2, 3), 0.0, 1e-12);
}

// A full (stereo-like) square-root information, so the test covers the matrix.
Eigen::Matrix3d Whitening() {
  Eigen::Matrix3d W;
  W << 500, 20, 0, 0, 400, 10, 0, 0, 300;
  return W;
}

TEST(PointResidual, AutodiffJacobianMatchesNumericDifferences) {
  RobotModel m = Icub();
  Attachment tip;
  m.FrameAttachment("r_index_tip", &tip);
  auto path = std::make_shared<KinematicPath>(m, m.JointAttachment(m.JointIndex("l_wrist_prosup")), tip);
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> q;
    for (const Variable& v : m.variables) {
      // trial 0 at zero angles (clamped into the limits), the others random
      const double x = trial == 0 ? 0.0 : std::uniform_real_distribution<double>(v.lower, v.upper)(rng);
      q.push_back(std::clamp(x, v.lower, v.upper));
    }
    const auto cost =
        test::PointCost(path, q, Eigen::Vector3d(0.01, -0.05, 0.03), Whitening(), Derivatives::kChainAutodiff);
    std::vector<const double*> blocks;
    for (int b : path->blocks()) blocks.push_back(m.BlockData(b));
    double scale = 0, worst = 0;
    const ceres::GradientChecker::ProbeResults results = test::ProbeAgainstNumeric(*cost, blocks, &scale, &worst);
    ASSERT_EQ(results.jacobians.size(), path->blocks().size());
    EXPECT_GT(scale, 1.0);
    EXPECT_LT(worst, 1e-6 * scale) << results.error_log;
  }
}

}  // namespace
}  // namespace calib
