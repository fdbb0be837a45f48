#include "problems/camera/pixel_kind.h"

#include <cmath>

#include "models/base/errors.h"

namespace calib {

template class SampleBuilder<PixelKind>;

std::unique_ptr<PixelBuilder> MakePixelBuilder(std::shared_ptr<const KinematicPath> path,
                                               std::string camera,
                                               CameraIntrinsics intrinsics,
                                               std::vector<PixelSample> samples,
                                               LossOptions loss,
                                               double correction_sigma_rad) {
  if (camera.empty()) throw InputError("pixel: the camera needs a name (the prefix of its intrinsics)");
  CheckIntrinsics(intrinsics, "pixel: camera '" + camera + "'");
  for (size_t i = 0; i < samples.size(); ++i) {
    const PixelSample& s = samples[i];
    const std::string where = "pixel: camera '" + camera + "', sample " + std::to_string(i + 1);
    if (!s.pixel.allFinite() || !s.point.allFinite()) throw InputError(where + ": a pixel or point is not finite");
    if (s.noise.dim() != 2) {
      throw InputError(where + ": the pixel noise must be 2-dimensional, got " + std::to_string(s.noise.dim()));
    }
  }
  PixelKind kind;
  kind.camera = std::move(camera);
  kind.intrinsics = std::move(intrinsics);
  return std::make_unique<PixelBuilder>(
      "pixel", std::move(kind), std::move(path), std::move(samples), std::move(loss), correction_sigma_rad);
}

std::vector<BlockInfo> PixelKind::OwnBlocks() const {
  BlockInfo focal;
  focal.name = camera + ".focal";
  focal.size = 4;
  for (const char* c : {"fx", "fy", "cx", "cy"}) {
    focal.coordinates.push_back(camera + "." + c);
    focal.units.push_back(Unit::kPixel);
  }
  BlockInfo distortion;
  distortion.name = camera + ".distortion";
  distortion.size = DistortionSize(intrinsics.projection);
  for (const std::string& c : DistortionNames(intrinsics.projection)) {
    distortion.coordinates.push_back(camera + "." + c);
    distortion.units.push_back(Unit::kUnitless);
  }
  return {focal, distortion};
}

ParameterValues PixelKind::OwnInitialValues() const { return {intrinsics.Focal(), intrinsics.Distortion()}; }

std::vector<int> UnprojectedSamples(const PixelBuilder& builder, const ConstBlocks& values) {
  std::vector<int> out;
  const std::vector<PixelSample>& samples = builder.samples();
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!builder.Predicted(values, samples[i]).allFinite()) out.push_back(static_cast<int>(i));
  }
  return out;
}

}  // namespace calib
