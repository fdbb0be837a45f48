// The hand-derived DH Jacobian that calib bench uses as its floor
// (bench/analytic_dh.h) equals autodiff of the whole chain, on the seed's
// self-touch chain (reversed and forward links) at random angles and values.
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "bench/analytic_dh.h"
#include "datasets/io/robot_io.h"
#include "tests/path_costs.h"
#include "problems/skin_touch/skin_touch_builder.h"
#include "tests/test_util.h"

namespace calib {
namespace {

TEST(AnalyticDh, EqualsAutodiffOnTheSelfTouchChain) {
  const RobotModel icub = LoadRobotModel(test::Source("models/robots/icub_v1.json"));
  const auto path = SkinTouchPath(icub, "l_wrist_prosup", "r_index_tip");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-1.5, 1.5), change(-0.05, 0.05);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> q(icub.variables.size());
    for (double& x : q) x = angle(rng);
    std::vector<std::vector<double>> values = path->BlockValues(icub);
    for (size_t k = 0; k < values.size(); ++k) {
      if (icub.Block(path->blocks()[k]).kind == ParameterBlock::kJoint) {
        for (double& x : values[k]) x += change(rng);
      }
    }
    std::vector<const double*> params;
    for (const auto& v : values) params.push_back(v.data());
    const auto reference =
        test::PointCost(path, q, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Derivatives::kChainAutodiff);
    std::vector<std::vector<double>> ja(values.size()), jb(values.size());
    std::vector<double*> pa, pb;
    for (size_t k = 0; k < values.size(); ++k) {
      const bool link = icub.Block(path->blocks()[k]).kind == ParameterBlock::kJoint;
      ja[k].assign(3 * values[k].size(), 0.0);
      jb[k].assign(3 * values[k].size(), 0.0);
      pa.push_back(link ? ja[k].data() : nullptr);
      pb.push_back(jb[k].data());
    }
    double rb[3];
    const std::vector<double> q_local = path->LocalAngles(q);
    const Eigen::Vector3d p = bench::AnalyticDhJacobians(*path, params.data(), q_local.data(), pa.data());
    ASSERT_TRUE(reference->Evaluate(params.data(), rb, pb.data()));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], rb[i], 1e-12);
    for (size_t k = 0; k < values.size(); ++k) {
      if (!pa[k]) continue;
      for (size_t i = 0; i < ja[k].size(); ++i) EXPECT_NEAR(ja[k][i], jb[k][i], 1e-12) << "block " << k << " entry " << i;
    }
  }
}

}  // namespace
}  // namespace calib
