// The seed-002 k-nearest-neighbour map: neighbours equal a brute-force search
// within the orientation window, offsets are averaged with the stated weights,
// and the map survives a JSON round trip.
#include "calib/seeds/knn_map.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "datasets/io/json_reader.h"

namespace calib {
namespace {

Eigen::Matrix3d Yaw(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

std::vector<MapSample> RandomSamples(int n, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const double yaws[3] = {0.0, M_PI / 2, -M_PI / 2};
  std::vector<MapSample> s;
  for (int i = 0; i < n; ++i) {
    MapSample m;
    m.sensed = Eigen::Vector3d(u(*rng), u(*rng), 0.1 * u(*rng));
    m.arm = m.sensed + Eigen::Vector3d(0.05 * u(*rng), 0.05 * u(*rng), 0.01);
    m.orientation = Yaw(yaws[i % 3]);
    s.push_back(m);
  }
  return s;
}

TEST(KnnMap, NeighboursMatchBruteForceWithinTheOrientationWindow) {
  std::mt19937_64 rng(4);
  const std::vector<MapSample> samples = RandomSamples(60, &rng);
  KnnMapOptions o;
  o.k = 4;
  const KnnMap map(samples, o);
  std::uniform_real_distribution<double> u(-0.5, 0.5), yaw(-M_PI / 2, M_PI / 2);
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector3d x(u(rng), u(rng), 0.0);
    const Eigen::Matrix3d R = Yaw(yaw(rng));
    std::vector<std::pair<double, int>> brute;
    for (size_t i = 0; i < samples.size(); ++i) {
      if (OrientationAngle(samples[i].orientation, R) <= M_PI / 4 + 1e-9) {
        brute.emplace_back((samples[i].sensed - x).norm(), static_cast<int>(i));
      }
    }
    std::sort(brute.begin(), brute.end());
    Eigen::Vector3d corrected;
    std::vector<int> found;
    const bool ok = map.Correct(x, R, &corrected, &found);
    ASSERT_EQ(ok, !brute.empty());
    if (!ok) continue;
    ASSERT_EQ(found.size(), std::min<size_t>(4, brute.size()));
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    double total = 0;
    for (size_t i = 0; i < found.size(); ++i) {
      EXPECT_EQ(found[i], brute[i].second);
      const double w = 1.0 / (brute[i].first + o.epsilon_m);
      offset += w * (samples[found[i]].arm - samples[found[i]].sensed);
      total += w;
    }
    EXPECT_LT((corrected - (x + offset / total)).norm(), 1e-12);
  }
}

TEST(KnnMap, ConstantOffsetIsReproducedAndOrientationsAreKeptApart) {
  std::vector<MapSample> samples;
  for (int i = 0; i < 5; ++i) {
    MapSample top;
    top.sensed = Eigen::Vector3d(0.1 * i, 0, 0);
    top.arm = top.sensed + Eigen::Vector3d(0.02, -0.01, 0.0);
    samples.push_back(top);
    MapSample side = top;
    side.arm = side.sensed + Eigen::Vector3d(-0.03, 0.0, 0.01);
    side.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    samples.push_back(side);
  }
  KnnMapOptions o;
  o.weighting = KnnWeighting::kUniform;
  const KnnMap map(samples, o);
  Eigen::Vector3d c;
  ASSERT_TRUE(map.Correct(Eigen::Vector3d(0.23, 0.05, 0), Eigen::Matrix3d::Identity(), &c));
  EXPECT_LT((c - Eigen::Vector3d(0.25, 0.04, 0)).norm(), 1e-12);
  // 90 degrees away from both groups' neighbours in a different axis: none eligible.
  EXPECT_FALSE(map.Correct(
      Eigen::Vector3d(0, 0, 0), Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(), &c));
}

TEST(KnnMap, JsonRoundTripAndErrors) {
  std::mt19937_64 rng(5);
  KnnMapOptions o;
  o.k = 2;
  const KnnMap map(RandomSamples(9, &rng), o);
  const KnnMap back = KnnMap::FromJson(map.ToJson(), "map.json");
  Eigen::Vector3d a, b;
  map.Correct(Eigen::Vector3d(0.1, 0.2, 0), Eigen::Matrix3d::Identity(), &a);
  back.Correct(Eigen::Vector3d(0.1, 0.2, 0), Eigen::Matrix3d::Identity(), &b);
  EXPECT_LT((a - b).norm(), 1e-15);
  nlohmann::json bad = map.ToJson();
  bad["k"] = 0;
  try {
    KnnMap::FromJson(bad, "map.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map.json: k"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace calib
