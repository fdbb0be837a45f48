// Builder for "position" datasets: one point residual per measured position
// of a frame in a reference frame (laser tracker, probe, fixed sensor).
#include "datasets/position/position_dataset.h"
#include "problems/point/point_path_builder.h"

namespace calib {
namespace {

class PositionBuilder : public PointPathBuilder {
 public:
  PositionBuilder(const DatasetSpec& spec, const RobotModel& model)
      : data_(LoadPositionDataset(spec.path, model)) {
    Attachment from, to;
    model.FrameAttachment(data_.reference_frame, &from);
    model.FrameAttachment(data_.frame, &to);
    Init(spec, model, from, to, data_.common.position_sigma_m, data_.common.truth_file);
    for (const PositionSample& s : data_.samples) samples_.push_back({s.q, s.p, s.weight});
    for (const PositionSample& s : data_.held_out) held_out_q_.push_back(s.q);
  }
  const std::string& kind() const override { return kind_; }
  nlohmann::json metadata() const override { return data_.common.metadata; }
  void WriteSubset(const RobotModel& model,
                   const std::vector<int>& indices,
                   const std::filesystem::path& dir,
                   const std::string& description) const override {
    WritePositionSubset(data_, model, indices, dir, description);
  }

 private:
  std::string kind_ = "position";
  PositionDataset data_;
};

const bool kRegistered = RegisterBuilder("position", [](const DatasetSpec& spec, const RobotModel& model) {
  return std::unique_ptr<ProblemBuilder>(new PositionBuilder(spec, model));
});

}  // namespace
}  // namespace calib
