#include "models/camera_model.h"

#include <cmath>

#include "models/base/errors.h"

namespace calib {

const NameTable<CameraProjection>& CameraProjectionNames() {
  static const NameTable<CameraProjection> names{{CameraProjection::kPinhole, "pinhole"},
                                                 {CameraProjection::kFisheye, "fisheye"}};
  return names;
}

int DistortionSize(CameraProjection projection) { return projection == CameraProjection::kPinhole ? 8 : 4; }

std::vector<std::string> DistortionNames(CameraProjection projection) {
  if (projection == CameraProjection::kPinhole) return {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  return {"k1", "k2", "k3", "k4"};
}

std::vector<double> CameraIntrinsics::Distortion() const {
  std::vector<double> d = distortion;
  d.resize(DistortionSize(projection), 0.0);
  return d;
}

bool ProjectPoint(const CameraIntrinsics& camera, const Eigen::Vector3d& X, Eigen::Vector2d* uv) {
  const std::vector<double> k = camera.Focal(), d = camera.Distortion();
  return ProjectPoint<double>(camera.projection, k.data(), d.data(), X.data(), uv->data());
}

void CheckIntrinsics(const CameraIntrinsics& camera, const std::string& where) {
  auto fail = [&](const std::string& what) { throw InputError(where + ": " + what); };
  if (!(camera.width > 0) || !(camera.height > 0)) fail("the image size must be above 0 px");
  if (!(camera.fx > 0) || !(camera.fy > 0) || !std::isfinite(camera.fx) || !std::isfinite(camera.fy)) {
    fail("the focal lengths fx, fy must be finite and above 0 px");
  }
  if (!(camera.cx >= 0 && camera.cx <= camera.width) || !(camera.cy >= 0 && camera.cy <= camera.height)) {
    fail("the principal point (cx, cy) must lie in the " + std::to_string(camera.width) + " x " +
         std::to_string(camera.height) + " px image");
  }
  const int n = DistortionSize(camera.projection);
  if (!camera.distortion.empty() && static_cast<int>(camera.distortion.size()) != n &&
      !(camera.projection == CameraProjection::kPinhole && camera.distortion.size() == 5)) {
    fail("a " + std::string(CameraProjectionNames().Name(camera.projection)) + " camera has " + std::to_string(n) +
         (camera.projection == CameraProjection::kPinhole ? " (or OpenCV's plain 5)" : "") +
         " distortion coefficients, got " + std::to_string(camera.distortion.size()));
  }
  for (double v : camera.distortion) {
    if (!std::isfinite(v)) fail("a distortion coefficient is not a finite number");
  }
}

}  // namespace calib
