// Planar-contact datasets: a probe (a frame of the robot) touching planes of
// unknown or known pose; each sample is the joint angles, the plane touched
// and the probe's measured signed distance from it (0 for a touch). The planes
// and their initial values are listed in the metadata file; a simulation also
// records the true planes. Format: docs/formats.md.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "datasets/io/sample_io.h"
#include "models/robot_model.h"
#include "problems/planar/planar_kind.h"

namespace calib {

struct PlanarTouch {
  std::vector<double> q;  // every model variable [rad]
  int plane = 0;          // index into PlanarDataset::planes
  double distance_m = 0;  // measured signed distance from the plane
  double weight = 1.0;
};

struct PlanarDataset : SampleFiles<PlanarTouch> {
  std::string frame;                     // the probe
  std::string reference_frame = "root";  // the frame the planes are given in
  std::vector<Plane> planes;             // initial values
  std::vector<Plane> plane_truth;        // simulated true planes (empty: unknown)
};

// CSV columns: joint variables [rad], plane (a plane's name; optional with
// one plane), optional distance_m [m] and weight.
PlanarDataset LoadPlanarDataset(const std::filesystem::path& file, const RobotModel& model);

// The planes listed under `key` of `meta` (at least one; names unique,
// without '.', usable as CSV cells; offsets within 100 m).
std::vector<Plane> ReadPlanes(JsonObject& meta, const std::string& key);

nlohmann::json PlanesJson(const std::vector<Plane>& planes);
// The CSV columns of its samples after the joint columns (WriteSampleCsv, weight last).
SampleColumns<PlanarTouch> PlanarColumns(const std::vector<Plane>& planes);

}  // namespace calib
