#include "calib/seeds/correction.h"

#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/sample_io.h"
#include "datasets/simulators/hand_eye_simulator.h"
#include "models/base/plausible.h"
#include "models/kinematic_path.h"

namespace calib {

int CorrectPoints(const CorrectionInputs& in, const std::filesystem::path& points, const std::filesystem::path& out) {
  if (!in.map && !in.robot) throw InputError("correct: give --map, --robot or both");
  const CsvTable table = ReadCsv(points);
  if (table.rows.empty()) throw InputError(table.file + ": no points");
  const int grasp_col = table.Column("grasp"), yaw_col = table.Column("yaw_rad");
  std::vector<Eigen::Vector3d> positions(table.rows.size());
  if (in.robot) {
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
    for (size_t r = 0; r < table.rows.size(); ++r) {
      const Eigen::Vector3d p(table.NumberIn(r, table.Column("camera_x"), -plausible::kLength_m, plausible::kLength_m, "m"),
                              table.NumberIn(r, table.Column("camera_y"), -plausible::kLength_m, plausible::kLength_m, "m"),
                              table.NumberIn(r, table.Column("camera_z"), -plausible::kLength_m, plausible::kLength_m, "m"));
      const Eigen::Matrix4d T = path.Evaluate(*in.robot, rows.q[r].data());
      positions[r] = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
    }
  } else {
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
    for (size_t r = 0; r < table.rows.size(); ++r) {
      positions[r] = Eigen::Vector3d(table.NumberIn(r, table.Column("x"), -plausible::kLength_m, plausible::kLength_m, "m"),
                                     table.NumberIn(r, table.Column("y"), -plausible::kLength_m, plausible::kLength_m, "m"),
                                     table.NumberIn(r, table.Column("z"), -plausible::kLength_m, plausible::kLength_m, "m"));
    }
  }
  std::vector<std::string> header = table.header;
  for (const char* c : {"corrected_x", "corrected_y", "corrected_z"}) header.push_back(c);
  std::vector<std::vector<std::string>> rows;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    Eigen::Vector3d corrected = positions[r];
    if (in.map) {
      const std::string grasp = grasp_col >= 0 ? table.rows[r][grasp_col] : "top";
      if (grasp != "top" && grasp != "side") table.Fail(r, grasp_col, "expected top or side");
      const double yaw = yaw_col >= 0 ? table.NumberIn(r, yaw_col, -2 * M_PI, 2 * M_PI, "rad") : 0.0;
      if (!in.map->Correct(positions[r], GraspOrientation(grasp, yaw), &corrected)) {
        table.Fail(r,
                   grasp_col >= 0 ? grasp_col : 0,
                   "no calibration sample within the map's orientation window of this wrist orientation");
      }
    }
    std::vector<std::string> row = table.rows[r];
    for (int i = 0; i < 3; ++i) row.push_back(FormatNumber(corrected[i], "%.6f"));
    rows.push_back(std::move(row));
  }
  WriteCsv(out, header, rows, "corrected by calib correct");
  return static_cast<int>(rows.size());
}

}  // namespace calib
