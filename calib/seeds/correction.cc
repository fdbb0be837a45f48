#include "calib/seeds/correction.h"

#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/sample_io.h"
#include "datasets/camera_arm/hand_eye_simulator.h"
#include "models/base/plausible.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

// Three columns of row r as a point [m].
Eigen::Vector3d PointAt(const CsvTable& table, size_t r, const char* x, const char* y, const char* z) {
  return Eigen::Vector3d(table.NumberIn(r, table.Column(x), -plausible::kLength_m, plausible::kLength_m, "m"),
                         table.NumberIn(r, table.Column(y), -plausible::kLength_m, plausible::kLength_m, "m"),
                         table.NumberIn(r, table.Column(z), -plausible::kLength_m, plausible::kLength_m, "m"));
}

// Raw camera measurements through the calibrated model into the root frame.
std::vector<Eigen::Vector3d> CameraPointsInRoot(const CorrectionInputs& in, const CsvTable& table) {
  Attachment cam;
  if (!in.robot->FrameAttachment(in.camera_frame, &cam)) {
    throw InputError("correct: robot '" + in.robot->name + "' has no frame '" + in.camera_frame + "'");
  }
  const KinematicPath path(*in.robot, Attachment(), cam);
  std::vector<std::string> data = {"camera_x", "camera_y", "camera_z"};
  for (const char* c : {"grasp", "yaw_rad", "x", "y", "z"}) {
    if (table.Column(c) >= 0) data.push_back(c);
  }
  const JointRows rows = ReadJointRows(table, *in.robot, path.Variables(), data);
  std::vector<Eigen::Vector3d> positions(table.rows.size());
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const Eigen::Vector3d p = PointAt(table, r, "camera_x", "camera_y", "camera_z");
    const Eigen::Matrix4d T = path.Evaluate(*in.robot, rows.q[r].data());
    positions[r] = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
  }
  return positions;
}

// Positions sensed with the nominal model (root frame), for the map alone.
std::vector<Eigen::Vector3d> SensedPoints(const CsvTable& table) {
  for (const char* c : {"x", "y", "z"}) {
    if (table.Column(c) < 0)
      throw InputError(table.file + ": missing column '" + c + "' (sensed position, root frame)");
  }
  for (const std::string& c : table.header) {
    if (c != "x" && c != "y" && c != "z" && c != "grasp" && c != "yaw_rad") {
      throw InputError(table.file + ": unknown column '" + c +
                       "' (with --map alone: x, y, z, optional grasp and yaw_rad; joint angles and camera_x, "
                       "camera_y, camera_z need --robot)");
    }
  }
  std::vector<Eigen::Vector3d> positions(table.rows.size());
  for (size_t r = 0; r < table.rows.size(); ++r) positions[r] = PointAt(table, r, "x", "y", "z");
  return positions;
}

// The map's correction of row r's position at its wrist orientation.
Eigen::Vector3d MapCorrected(const KnnMap& map, const CsvTable& table, size_t r, const Eigen::Vector3d& position) {
  const int grasp_col = table.Column("grasp"), yaw_col = table.Column("yaw_rad");
  const std::string grasp = grasp_col >= 0 ? table.rows[r][grasp_col] : "top";
  if (grasp != "top" && grasp != "side") table.Fail(r, grasp_col, "expected top or side");
  const double yaw = yaw_col >= 0 ? table.NumberIn(r, yaw_col, -2 * M_PI, 2 * M_PI, "rad") : 0.0;
  Eigen::Vector3d corrected = position;
  if (!map.Correct(position, GraspOrientation(grasp, yaw), &corrected)) {
    table.Fail(r,
               grasp_col >= 0 ? grasp_col : 0,
               "no calibration sample within the map's orientation window of this wrist orientation");
  }
  return corrected;
}

}  // namespace

int CorrectPoints(const CorrectionInputs& in, const std::filesystem::path& points, const std::filesystem::path& out) {
  if (!in.map && !in.robot) throw InputError("correct: give --map, --robot or both");
  const CsvTable table = ReadCsv(points);
  if (table.rows.empty()) throw InputError(table.file + ": no points");
  const std::vector<Eigen::Vector3d> positions = in.robot ? CameraPointsInRoot(in, table) : SensedPoints(table);
  std::vector<std::string> header = table.header;
  for (const char* c : {"corrected_x", "corrected_y", "corrected_z"}) header.push_back(c);
  std::vector<std::vector<std::string>> rows;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const Eigen::Vector3d corrected = in.map ? MapCorrected(*in.map, table, r, positions[r]) : positions[r];
    std::vector<std::string> row = table.rows[r];
    for (int i = 0; i < 3; ++i) row.push_back(FormatNumber(corrected[i], "%.6f"));
    rows.push_back(std::move(row));
  }
  WriteCsv(out, header, rows, "corrected by calib correct");
  return static_cast<int>(rows.size());
}

}  // namespace calib
