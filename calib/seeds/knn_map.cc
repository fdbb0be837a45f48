#include "calib/seeds/knn_map.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

#include "datasets/io/json_reader.h"

namespace calib {

// nanoflann's dataset interface over the sensed positions of one group.
struct KnnMap::Group {
  Eigen::Matrix3d orientation;
  std::vector<int> members;  // indices into samples_
  std::vector<Eigen::Vector3d> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return points[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Group>, Group, 3>;
  std::unique_ptr<Tree> tree;
};

double OrientationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(a.transpose() * b)).angle();
}

const NameTable<KnnWeighting>& KnnWeightingNames() {
  static const NameTable<KnnWeighting> names = {{KnnWeighting::kInverseDistance, "inverse_distance"},
                                                {KnnWeighting::kUniform, "uniform"}};
  return names;
}

bool KnnMapOptions::IsValid(std::string* error) const {
  if (k < 1) {
    *error = "k must be >= 1";
    return false;
  }
  if (!(orientation_window_rad >= 0) || !(epsilon_m > 0)) {
    *error = "orientation_window_rad must be >= 0 and epsilon_m > 0";
    return false;
  }
  return true;
}

KnnMap::KnnMap(std::vector<MapSample> samples, KnnMapOptions options)
    : samples_(std::move(samples)), options_(std::move(options)) {
  for (size_t i = 0; i < samples_.size(); ++i) {
    Group* g = nullptr;
    for (auto& group : groups_) {
      if (OrientationAngle(group->orientation, samples_[i].orientation) < 1e-6) g = group.get();
    }
    if (!g) {
      groups_.push_back(std::make_unique<Group>());
      g = groups_.back().get();
      g->orientation = samples_[i].orientation;
    }
    g->members.push_back(static_cast<int>(i));
    g->points.push_back(samples_[i].sensed);
  }
  for (auto& g : groups_) {
    g->tree = std::make_unique<Group::Tree>(3, *g, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    g->tree->buildIndex();
  }
}

KnnMap::~KnnMap() = default;
KnnMap::KnnMap(KnnMap&&) noexcept = default;

bool KnnMap::Correct(const Eigen::Vector3d& sensed,
                     const Eigen::Matrix3d& orientation,
                     Eigen::Vector3d* corrected,
                     std::vector<int>* neighbours) const {
  // The k nearest over every group within the orientation window.
  std::vector<std::pair<double, int>> found;  // (squared distance, sample)
  const size_t k = static_cast<size_t>(options_.k);
  for (const auto& g : groups_) {
    if (OrientationAngle(g->orientation, orientation) > options_.orientation_window_rad + 1e-9) continue;
    std::vector<unsigned int> index(k);
    std::vector<double> dist2(k);
    const size_t n = g->tree->knnSearch(sensed.data(), k, index.data(), dist2.data());
    for (size_t i = 0; i < n; ++i) found.emplace_back(dist2[i], g->members[index[i]]);
  }
  *corrected = sensed;
  if (found.empty()) return false;
  std::sort(found.begin(), found.end());
  if (found.size() > k) found.resize(k);
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double total = 0;
  if (neighbours) neighbours->clear();
  for (const auto& [d2, i] : found) {
    const double w = options_.weighting == KnnWeighting::kUniform ? 1.0 : 1.0 / (std::sqrt(d2) + options_.epsilon_m);
    offset += w * (samples_[i].arm - samples_[i].sensed);
    total += w;
    if (neighbours) neighbours->push_back(i);
  }
  *corrected = sensed + offset / total;
  return true;
}

nlohmann::json KnnMap::ToJson() const {
  nlohmann::json s = nlohmann::json::array();
  for (const MapSample& m : samples_) {
    nlohmann::json R = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) R.push_back({m.orientation(r, 0), m.orientation(r, 1), m.orientation(r, 2)});
    s.push_back({{"sensed", {m.sensed.x(), m.sensed.y(), m.sensed.z()}},
                 {"arm", {m.arm.x(), m.arm.y(), m.arm.z()}},
                 {"orientation", R}});
  }
  return {{"kind", "knn_map"},
          {"k", options_.k},
          {"weighting", KnnWeightingNames().Name(options_.weighting)},
          {"orientation_window_rad", options_.orientation_window_rad},
          {"epsilon_m", options_.epsilon_m},
          {"samples", s}};
}

KnnMap KnnMap::FromJson(const nlohmann::json& json, const std::string& file) {
  JsonObject top(json, file, "");
  if (top.String("kind") != "knn_map") top.Fail("kind", "expected \"knn_map\"");
  KnnMapOptions o;
  o.k = top.Int("k", 1, 1000);
  o.weighting = top.Choice("weighting", o.weighting, KnnWeightingNames());
  o.orientation_window_rad = top.Positive("orientation_window_rad", o.orientation_window_rad, M_PI, "rad");
  o.epsilon_m = top.Positive("epsilon_m", o.epsilon_m, 1, "m");
  std::string error;
  if (!o.IsValid(&error)) top.Fail("k", error);
  std::vector<MapSample> samples;
  for (JsonObject s : top.Objects("samples")) {
    MapSample m;
    const std::vector<double> a = s.Numbers("sensed", 3), b = s.Numbers("arm", 3);
    m.sensed = Eigen::Vector3d(a[0], a[1], a[2]);
    m.arm = Eigen::Vector3d(b[0], b[1], b[2]);
    const nlohmann::json& R = s.Raw("orientation");
    if (!R.is_array() || R.size() != 3) s.Fail("orientation", "expected a 3x3 rotation matrix");
    for (int r = 0; r < 3; ++r) {
      if (!R[r].is_array() || R[r].size() != 3) s.Fail("orientation", "expected a 3x3 rotation matrix");
      for (int c = 0; c < 3; ++c) {
        if (!R[r][c].is_number()) s.Fail("orientation", "expected a 3x3 rotation matrix of numbers");
        m.orientation(r, c) = R[r][c].get<double>();
      }
    }
    if (!(m.orientation.transpose() * m.orientation).isIdentity(1e-6)) s.Fail("orientation", "not a rotation matrix");
    s.Finish();
    samples.push_back(m);
  }
  if (samples.empty()) top.Fail("samples", "a map needs at least one sample");
  top.Finish();
  return KnnMap(std::move(samples), o);
}

}  // namespace calib
