#include "datasets/position/position_dataset.h"

#include "models/kinematic_path.h"
#include "problems/position/position_builder.h"

namespace calib {
namespace {

std::vector<PositionSample> ReadSamples(const std::filesystem::path& file,
                                        const RobotModel& model,
                                        const std::vector<int>& required) {
  const CsvTable table = ReadCsv(file);
  const JointRows rows = ReadJointRows(table, model, required, {"x", "y", "z"});
  const int x = table.Column("x"), y = table.Column("y"), z = table.Column("z");
  std::vector<PositionSample> samples;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    PositionSample s = JointSample<PositionSample>(rows, r);
    s.p = PointAt(table, r, x, y, z);
    samples.push_back(std::move(s));
  }
  return samples;
}

constexpr const char* kSetupHint =
    " (it is one of the dataset's setup_frames: a job lists them under \"frames\"; calib evaluate needs a robot "
    "file that has them, such as a run's robot.json)";

// The kind's own keys of the metadata, checked against `model`; returns the
// reader of its sample files.
SampleReader<PositionSample> ReadPositionKeys(JsonObject& meta, const RobotModel& model, PositionDataset* ds) {
  ds->frame = meta.String("frame");
  ds->reference_frame = meta.String("reference_frame", "root");
  Attachment from, to;
  if (!model.FrameAttachment(ds->reference_frame, &from)) {
    meta.Fail("reference_frame",
              "robot '" + model.name + "' has no frame '" + ds->reference_frame + "'" +
                  (meta.Has("setup_frames") ? kSetupHint : ""));
  }
  // The frames a simulation had to add to the robot, for the job's "frames".
  const bool setup = meta.Has("setup_frames");
  if (!model.FrameAttachment(ds->frame, &to)) {
    meta.Fail("frame", "robot '" + model.name + "' has no frame '" + ds->frame + "'" + (setup ? kSetupHint : ""));
  }
  const std::vector<int> variables = KinematicPath(model, from, to).Variables();
  return [&model, variables](const std::filesystem::path& csv) { return ReadSamples(csv, model, variables); };
}

nlohmann::json OwnKeys(const PositionDataset& ds) {
  return {{"kind", "position"}, {"frame", ds.frame}, {"reference_frame", ds.reference_frame}};
}

}  // namespace

SampleColumns<PositionSample> PositionColumns() {
  return {{"x", "y", "z"}, [](const PositionSample& s, std::vector<std::string>* row) {
            for (int i = 0; i < 3; ++i) row->push_back(FormatNumber(s.p[i], "%.12f"));
          }};
}

PositionDataset LoadPositionDataset(const std::filesystem::path& file, const RobotModel& model) {
  return ReadDatasetFile<PositionDataset>(file, "position", model, ReadPositionKeys);
}

namespace {

Dataset LoadPosition(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  auto ds = std::make_shared<const PositionDataset>(LoadPositionDataset(spec.path, model));
  const NoiseModel noise = ChooseNoise(spec, ds->common, reporter);
  std::vector<PointSample> samples;
  for (const PositionSample& s : ds->samples) samples.push_back({s.q, s.p, s.weight, noise});
  return LoadedDataset(ds,
                       model,
                       MakePositionBuilder(model, ds->frame, ds->reference_frame, std::move(samples), spec.loss),
                       OwnKeys(*ds),
                       PositionColumns());
}

const bool kPositionDatasetRegistered = RegisterDatasetKind("position", LoadPosition);

}  // namespace

}  // namespace calib
