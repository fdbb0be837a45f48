#include <ceres/sphere_manifold.h>

#include <cmath>
#include <set>

#include "models/base/errors.h"
#include "problems/planar/planar_kind.h"

namespace calib {

template class SampleBuilder<PlanarKind>;

std::unique_ptr<PlanarBuilder> MakePlanarBuilder(std::shared_ptr<const KinematicPath> path,
                                                 std::vector<Plane> planes,
                                                 std::vector<PlaneSample> samples,
                                                 LossOptions loss) {
  std::set<std::string> names;
  for (const Plane& p : planes) {
    if (!names.insert(p.name).second) throw InputError("planar: two planes are named '" + p.name + "'");
    if (!(std::abs(p.normal.norm() - 1.0) < 1e-9)) {
      throw InputError("planar: plane '" + p.name + "': the normal must be a unit vector");
    }
  }
  for (const PlaneSample& s : samples) {
    if (s.plane < 0 || s.plane >= static_cast<int>(planes.size())) {
      throw InputError("planar: a sample names plane " + std::to_string(s.plane) + " of " +
                       std::to_string(planes.size()));
    }
  }
  PlanarKind kind;
  kind.planes = std::move(planes);
  return std::make_unique<PlanarBuilder>(
      "planar", std::move(kind), std::move(path), std::move(samples), std::move(loss));
}

std::vector<BlockInfo> PlanarKind::OwnBlocks() const {
  std::vector<BlockInfo> blocks;
  for (const Plane& p : planes) {
    BlockInfo normal;
    normal.name = p.name + ".normal";
    normal.size = 3;
    normal.coordinates = {p.name + ".n1", p.name + ".n2"};
    normal.units = {Unit::kRadian, Unit::kRadian};
    normal.euclidean = false;
    const std::string name = p.name;
    normal.manifold = [name](const std::vector<int>& fixed) -> ceres::Manifold* {
      if (!fixed.empty()) {
        throw InputError("plane '" + name + "': the normal's two directions are free together or fixed together");
      }
      return new ceres::SphereManifold<3>();
    };
    BlockInfo offset;
    offset.name = p.name + ".offset";
    offset.size = 1;
    offset.coordinates = {p.name + ".d"};
    offset.units = {Unit::kMetre};
    blocks.push_back(std::move(normal));
    blocks.push_back(std::move(offset));
  }
  return blocks;
}

ParameterValues PlanarKind::OwnInitialValues() const {
  ParameterValues v;
  for (const Plane& p : planes) {
    v.push_back({p.normal.x(), p.normal.y(), p.normal.z()});
    v.push_back({p.offset_m});
  }
  return v;
}

}  // namespace calib
