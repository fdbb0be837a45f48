#include "datasets/simulators/truth_perturbation.h"

#include <Eigen/Geometry>

namespace calib {

void PerturbFrame(
    const std::string& name, double translation_m, double rotation_rad, std::mt19937_64* rng, RobotModel* model) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Frame& f = model->frames[model->FrameIndex(name)];
  Eigen::Matrix4d T = f.T_parent_frame();
  for (int i = 0; i < 3; ++i) T(i, 3) += translation_m * u(*rng);
  // (The order in which the compiler draws the three is its own; kept as the
  // planar scenario has always drawn them, so that its seeds give the same data.)
  const Eigen::Vector3d axis = Eigen::Vector3d(u(*rng), u(*rng), u(*rng)).normalized();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(rotation_rad, axis).toRotationMatrix() * T.topLeftCorner<3, 3>();
  f.SetTransform(T);
}

}  // namespace calib
