// Builder for "skin_touch" datasets (seed 000): one point residual per
// self-touch, from the touched link's frame along the floating-base chain to
// the touching fingertip.
#pragma once

#include "datasets/skin_touch/skin_touch_dataset.h"
#include "problems/point/point_path_builder.h"

namespace calib {

class SkinTouchBuilder : public PointPathBuilder {
 public:
  SkinTouchBuilder(const DatasetSpec& spec, const RobotModel& model);
  const std::string& kind() const override { return kind_; }
  nlohmann::json metadata() const override { return data_.common.metadata; }
  void WriteSubset(const RobotModel& model,
                   const std::vector<int>& indices,
                   const std::filesystem::path& dir,
                   const std::string& description) const override;
  const SkinTouchDataset& data() const { return data_; }

 private:
  std::string kind_ = "skin_touch";
  SkinTouchDataset data_;
};

}  // namespace calib
