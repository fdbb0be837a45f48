#include "datasets/camera_arm/camera_arm_dataset.h"

#include "models/kinematic_path.h"
#include "problems/point/point_kind.h"

namespace calib {
namespace {

std::vector<CameraArmSample> ReadSamples(const std::filesystem::path& file,
                                         const RobotModel& model,
                                         const std::vector<int>& required) {
  const CsvTable table = ReadCsv(file);
  std::vector<std::string> data = {"camera_x", "camera_y", "camera_z"};
  const bool has_grasp = table.Column("grasp") >= 0, has_yaw = table.Column("yaw_rad") >= 0;
  if (has_grasp) data.push_back("grasp");
  if (has_yaw) data.push_back("yaw_rad");
  const JointRows rows = ReadJointRows(table, model, required, data);
  const int x = table.Column("camera_x"), y = table.Column("camera_y"), z = table.Column("camera_z");
  std::vector<CameraArmSample> samples;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    CameraArmSample s = JointSample<CameraArmSample>(rows, r);
    s.p_camera = PointAt(table, r, x, y, z);
    if (!(s.p_camera.z() > 0)) table.Fail(r, z, "the cube must be in front of the sensor (camera_z > 0)");
    if (has_grasp) {
      s.grasp = table.rows[r][table.Column("grasp")];
      if (s.grasp != "top" && s.grasp != "side")
        table.Fail(r, table.Column("grasp"), "expected top or side, got \"" + s.grasp + "\"");
    }
    if (has_yaw) s.yaw_rad = table.NumberIn(r, table.Column("yaw_rad"), -2 * M_PI, 2 * M_PI, "rad");
    samples.push_back(std::move(s));
  }
  return samples;
}

// The kind's own keys of the metadata, checked against `model`; returns the
// reader of its sample files.
SampleReader<CameraArmSample> ReadCameraArmKeys(JsonObject& meta, const RobotModel& model, CameraArmDataset* ds) {
  ds->hand_frame = meta.String("hand_frame", ds->hand_frame);
  ds->camera_frame = meta.String("camera_frame", ds->camera_frame);
  Attachment from, to;
  if (!model.FrameAttachment(ds->camera_frame, &from)) {
    meta.Fail("camera_frame", "robot '" + model.name + "' has no frame '" + ds->camera_frame + "'");
  }
  if (!model.FrameAttachment(ds->hand_frame, &to)) {
    meta.Fail("hand_frame", "robot '" + model.name + "' has no frame '" + ds->hand_frame + "'");
  }
  if (meta.Has("encoder_sigma_rad")) ds->encoder_sigma_rad = meta.Sigma("encoder_sigma_rad", 0.1, "rad");
  if (meta.Has("stereo")) {
    JsonObject st = meta.Object("stereo");
    ds->has_stereo = true;
    ds->stereo.focal_px = st.Positive("focal_px", 1e6, "px");
    ds->stereo.baseline_m = st.Positive("baseline_m", 10, "m");
    ds->stereo.pixel_sigma = st.Sigma("pixel_sigma", 100, "px");
    if (!(ds->stereo.focal_px > 0 && ds->stereo.baseline_m > 0 && ds->stereo.pixel_sigma > 0)) {
      st.Fail("pixel_sigma", "focal_px, baseline_m and pixel_sigma must be positive");
    }
    st.Finish();
  }
  const std::vector<int> variables = KinematicPath(model, from, to).Variables();
  return [&model, variables](const std::filesystem::path& csv) { return ReadSamples(csv, model, variables); };
}

nlohmann::json OwnKeys(const CameraArmDataset& ds) {
  nlohmann::json meta = {{"kind", "camera_arm"}, {"hand_frame", ds.hand_frame}, {"camera_frame", ds.camera_frame}};
  if (ds.has_stereo) meta["stereo"] = StereoJson(ds.stereo);
  if (ds.encoder_sigma_rad) meta["encoder_sigma_rad"] = *ds.encoder_sigma_rad;
  return meta;
}

}  // namespace

SampleColumns<CameraArmSample> CameraArmColumns() {
  return {{"camera_x", "camera_y", "camera_z", "grasp", "yaw_rad"},
          [](const CameraArmSample& s, std::vector<std::string>* row) {
            for (int i = 0; i < 3; ++i) row->push_back(FormatNumber(s.p_camera[i], "%.9f"));
            row->push_back(s.grasp);
            row->push_back(FormatNumber(s.yaw_rad, "%.6f"));
          }};
}

nlohmann::json StereoJson(const StereoCamera& s) {
  return {{"focal_px", s.focal_px}, {"baseline_m", s.baseline_m}, {"pixel_sigma", s.pixel_sigma}};
}

CameraArmDataset LoadCameraArmDataset(const std::filesystem::path& file, const RobotModel& model) {
  return ReadDatasetFile<CameraArmDataset>(file, "camera_arm", model, ReadCameraArmKeys);
}

namespace {

// Noise: the job's sigma_m, else the stereo model's covariance of each point,
// else the dataset's position_sigma_m.
Dataset LoadCameraArm(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  auto ds = std::make_shared<const CameraArmDataset>(LoadCameraArmDataset(spec.path, model));
  if (!ds->has_stereo && !spec.sigma_m && !ds->common.position_sigma_m) {
    throw InputError(spec.path.string() + ": give a stereo model (\"stereo\") or position_sigma_m for the noise");
  }
  const NoiseModel noise = ds->has_stereo && !spec.sigma_m ? NoiseModel() : ChooseNoise(spec, ds->common, reporter);
  std::vector<PointSample> samples;
  for (const CameraArmSample& s : ds->samples) {
    const bool stereo = ds->has_stereo && !spec.sigma_m;
    samples.push_back({s.q,
                       s.p_camera,
                       s.weight,
                       stereo ? NoiseModel::FromCovariance(ds->stereo.Covariance(s.p_camera)) : noise});
  }
  const std::optional<double> encoder = spec.encoder_sigma_rad ? spec.encoder_sigma_rad : ds->encoder_sigma_rad;
  if (spec.joint_corrections) {
    throw InputError(spec.entry + ": joint_corrections: the camera_arm kind propagates the encoders' noise into "
                                  "each point instead (encoder_sigma_rad); leave joint_corrections out");
  }
  const bool propagated = encoder && ds->has_stereo && !spec.sigma_m;
  if (propagated) {
    // The encoders' share of each point's error, to first order at the nominal model.
    const std::shared_ptr<const KinematicPath> path = FramePath(model, ds->camera_frame, ds->hand_frame);
    const std::vector<std::vector<double>> values = path->BlockValues(model);
    std::vector<const double*> pointers;
    for (const std::vector<double>& v : values) pointers.push_back(v.data());
    AddEncoderNoise(*path, pointers, *encoder, &samples);
  }
  Dataset d = LoadedDataset(
      ds,
      model,
      // A point kind with nothing of its own in problems/: one point residual per
      // placement, r = W (T_camera_hand(Phi, q_neck, q_arm) * 0 - p_camera), the cube
      // centre predicted in the camera frame through the reversed neck chain (camera
      // -> head -> root) and the forward arm chain (root -> hand), against the stereo
      // measurement; W = chol(Sigma_stereo(p_camera))^-1, each sample with its own
      // noise model. With a camera frame fixed to the root (an external sensor) the
      // path has no neck.
      std::make_unique<PointPathBuilder>(
          "camera_arm", PointKind(), FramePath(model, ds->camera_frame, ds->hand_frame), std::move(samples), spec.loss),
      OwnKeys(*ds),
      CameraArmColumns());
  d.reads_encoder_noise = true;
  d.encoder_sigma_rad = propagated ? *encoder : 0.0;  // what the model carries, what a redraw perturbs
  return d;
}

const bool kCameraArmDatasetRegistered = RegisterDatasetKind("camera_arm", LoadCameraArm);

}  // namespace

}  // namespace calib
