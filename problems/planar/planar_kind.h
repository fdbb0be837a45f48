// "planar" samples: the end effector or a probe touching a plane whose pose is
// unknown (a table, a fixture's faces). One point-on-plane residual per touch,
//
//   r = W (n . p(Phi, theta) - d - s)        [1, whitened, unitless]
//
// p: the probe point at the end of the path, in the path's start frame; the
// plane n . x = d in that frame; s: the measured signed distance of the probe
// from the plane (0 for a touch); W = sqrt(w) / sigma, sigma the noise of that
// distance along the normal [m]. Each plane is two blocks of the kind's own,
// its unit normal ("<plane>.normal", 3 values on ceres::SphereManifold<3>,
// tangent coordinates <plane>.n1, <plane>.n2 [rad]) and offset
// ("<plane>.offset", coordinate <plane>.d [m]). A plane sees only the probe's
// motion along its normal: motion within it and rotation about its normal are
// left to other planes (or to nothing).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/sample_builder.h"

namespace calib {

struct Plane {
  std::string name;                                   // prefix of the plane's parameter names
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // initial unit normal, start frame of the path
  double offset_m = 0;                                // initial offset: the plane is n . x = d
};

struct PlaneSample : SampleBase {
  PlaneSample() { noise = NoiseModel::Unstated(1); }  // of the distance, along the normal [m]
  PlaneSample(std::vector<double> q_, int plane_, double distance, double weight_, NoiseModel noise_)
      : SampleBase{std::move(q_), weight_, std::move(noise_), std::nullopt}, plane(plane_), distance_m(distance) {}
  int plane = 0;          // index into the kind's planes
  double distance_m = 0;  // measured signed distance of the probe from the plane (0: a touch)
};

struct PlanarKind : MeasurementKind {
  using Sample = PlaneSample;
  static constexpr int kResiduals = 1;
  static constexpr int kOwnValues = 4;  // the normal and the offset
  static constexpr auto kMeasured = &PlaneSample::distance_m;

  std::vector<Plane> planes;

  template <typename T>
  void Predict(const Sample&, const T* p, T const* const* own, T* h) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> n(own[0]), x(p);
    h[0] = n.dot(x) - own[1][0];  // n . p - d
  }
  std::vector<BlockInfo> OwnBlocks() const;
  ParameterValues OwnInitialValues() const;
  std::vector<int> OwnBlocksOf(const Sample& s) const { return {2 * s.plane, 2 * s.plane + 1}; }
};

using PlanarBuilder = SampleBuilder<PlanarKind>;
extern template class SampleBuilder<PlanarKind>;

// Throws InputError for a plane without a unit normal, duplicate plane
// names, or a sample naming no plane.
std::unique_ptr<PlanarBuilder> MakePlanarBuilder(std::shared_ptr<const KinematicPath> path,
                                                 std::vector<Plane> planes,
                                                 std::vector<PlaneSample> samples,
                                                 LossOptions loss);

}  // namespace calib
