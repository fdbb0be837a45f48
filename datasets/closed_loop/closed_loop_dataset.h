// Closed-loop contact datasets (`"kind": "closed_loop"`): joint angles recorded
// while a contact is held, in contact groups (docs/formats.md). The touched
// frame is a link (`touched_link`, the frame after it: a skin patch, the other
// hand) or a frame (`touched_frame`; "root" for a point fixed in the world).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "datasets/io/sample_io.h"
#include "models/robot_model.h"
#include "problems/closed_loop/closed_loop_kind.h"

namespace calib {

struct ClosedLoopRow {
  std::vector<double> q;  // every model variable [rad]
  int group = 0;          // index into the dataset's groups
  double weight = 1.0;
};

struct ClosedLoopDataset {
  DatasetCommon common;
  std::string touched_link;  // one of these two names the touched frame
  std::string touched_frame;
  std::string touching_frame;
  std::vector<ContactGroup> groups;            // initial / known points
  std::vector<Eigen::Vector3d> contact_truth;  // simulated true points, groups order (empty: unknown)
  std::vector<ClosedLoopRow> samples;
  std::vector<std::vector<double>> held_out;  // configurations only
};

// The path from the touched frame to the touching frame.
std::shared_ptr<const KinematicPath> ClosedLoopPath(const RobotModel& model,
                                                    const std::string& touched_link,
                                                    const std::string& touched_frame,
                                                    const std::string& touching_frame);

// Groups the metadata does not list (or lists without a point) start at the
// mean over their samples of the touching point under the nominal model.
ClosedLoopDataset LoadClosedLoopDataset(const std::filesystem::path& file, const RobotModel& model);

// The samples CSV's own column, `group` (WriteSampleCsv writes the joint columns before
// it and `weight` after it).
SampleColumns<ClosedLoopRow> ClosedLoopColumns(const std::vector<ContactGroup>& groups);
nlohmann::json ContactGroupsJson(const std::vector<ContactGroup>& groups);
// The dataset's metadata keys of its own (touched and touching frames, groups, contact_truth).
nlohmann::json ClosedLoopMetadata(const ClosedLoopDataset& ds);

}  // namespace calib
