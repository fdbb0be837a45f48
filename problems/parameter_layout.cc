#include "problems/parameter_layout.h"

#include "problems/rotation_manifold.h"

namespace calib {

ParameterLayout::ParameterLayout(const RobotModel& model) {
  for (int b = 0; b < model.NumBlocks(); ++b) {
    BlockInfo info;
    const ParameterBlock k = model.Block(b);
    info.size = model.BlockSize(b);
    for (int c = 0; c < model.TangentSize(b); ++c) {
      info.coordinates.push_back(model.CoordinateName(b, c));
      const bool length = k.kind == ParameterBlock::kTranslation ||
                          (k.kind == ParameterBlock::kJoint && model.joints[k.owner].IsLength(c));
      info.units.push_back(length ? Unit::kMetre : Unit::kRadian);
    }
    switch (k.kind) {
      case ParameterBlock::kJoint:
        info.name = model.joints[k.owner].name;
        break;
      case ParameterBlock::kTranslation:
        info.name = model.frames[k.owner].name + ".translation";
        break;
      case ParameterBlock::kRotation:
        info.name = model.frames[k.owner].name + ".rotation";
        info.euclidean = false;
        info.manifold = [](const std::vector<int>& fixed) { return new RotationManifold(fixed); };
        break;
    }
    blocks_.push_back(std::move(info));
  }
  num_model_blocks_ = size();
}

int ParameterLayout::Add(BlockInfo block) {
  blocks_.push_back(std::move(block));
  return size() - 1;
}

int ParameterLayout::Find(const std::string& name) const {
  for (int b = 0; b < size(); ++b) {
    if (blocks_[b].name == name) return b;
  }
  return -1;
}

std::vector<double> TangentValues(const BlockInfo& block, const double* x, const double* reference) {
  if (block.euclidean) return std::vector<double>(x, x + block.size);
  const std::unique_ptr<ceres::Manifold> m(block.manifold({}));
  std::vector<double> out(m->TangentSize());
  m->Minus(x, reference, out.data());
  return out;
}

}  // namespace calib
