// Seed 002's calibration map M(x_sensed, alpha') -> x_arm: the k nearest
// calibration samples to a sensed position among those whose wrist
// orientation is within 45 degrees of the desired one, and their
// distance-weighted mean offset x_arm - x_sensed added to x_sensed. Nearest
// neighbours come from nanoflann (Debian libnanoflann-dev), one k-d tree per
// wrist orientation.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "models/base/name_table.h"

namespace calib {

// How the k neighbours' corrections are averaged.
enum class KnnWeighting { kInverseDistance, kUniform };
const NameTable<KnnWeighting>& KnnWeightingNames();  // inverse_distance | uniform

struct KnnMapOptions {
  int k = 3;
  KnnWeighting weighting = KnnWeighting::kInverseDistance;
  double orientation_window_rad = M_PI / 4;    // samples within this of the desired orientation
  double epsilon_m = 1e-4;                     // 1 / (d + eps): a sample at the query does not divide by 0
  bool IsValid(std::string* error) const;
};

struct MapSample {
  Eigen::Vector3d sensed = Eigen::Vector3d::Zero();           // x_sensed (perception, base frame)
  Eigen::Vector3d arm = Eigen::Vector3d::Zero();              // x_arm (arm FK of the placement)
  Eigen::Matrix3d orientation = Eigen::Matrix3d::Identity();  // wrist orientation of the placement
};

class KnnMap {
 public:
  KnnMap(std::vector<MapSample> samples, KnnMapOptions options);
  ~KnnMap();
  KnnMap(KnnMap&&) noexcept;

  // x_sensed + weighted mean offset of the k nearest eligible samples; false
  // (and *corrected = sensed) when no sample is within the orientation window.
  bool Correct(const Eigen::Vector3d& sensed,
               const Eigen::Matrix3d& orientation,
               Eigen::Vector3d* corrected,
               std::vector<int>* neighbours = nullptr) const;

  const std::vector<MapSample>& samples() const { return samples_; }
  const KnnMapOptions& options() const { return options_; }
  nlohmann::json ToJson() const;
  // Throws InputError naming `file` for a malformed map.
  static KnnMap FromJson(const nlohmann::json& json, const std::string& file);

 private:
  struct Group;
  std::vector<MapSample> samples_;
  KnnMapOptions options_;
  std::vector<std::unique_ptr<Group>> groups_;  // samples sharing an orientation
};

// Angle of the rotation between two orientations [rad].
double OrientationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace calib
