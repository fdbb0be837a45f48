#include "datasets/planar/planar_dataset.h"

#include <cmath>

#include "models/base/plausible.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

std::vector<PlanarTouch> ReadTouches(const std::filesystem::path& file,
                                     const RobotModel& model,
                                     const std::vector<int>& required,
                                     const std::vector<Plane>& planes) {
  const CsvTable table = ReadCsv(file);
  std::vector<std::string> data;
  for (const char* c : {"plane", "distance_m"}) {
    if (table.Column(c) >= 0) data.push_back(c);
  }
  const JointRows rows = ReadJointRows(table, model, required, data);
  const int plane_col = table.Column("plane"), distance_col = table.Column("distance_m");
  if (plane_col < 0 && planes.size() > 1) {
    throw InputError(table.file + ": missing column 'plane' (the dataset has " + std::to_string(planes.size()) +
                     " planes)");
  }
  std::vector<PlanarTouch> touches;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    PlanarTouch t = JointSample<PlanarTouch>(rows, r);
    if (plane_col >= 0) {
      const std::string& name = table.rows[r][plane_col];
      t.plane = -1;
      for (size_t p = 0; p < planes.size(); ++p) {
        if (planes[p].name == name) t.plane = static_cast<int>(p);
      }
      if (t.plane < 0) table.Fail(r, plane_col, "unknown plane '" + name + "' (not in the dataset's \"planes\")");
    }
    if (distance_col >= 0) t.distance_m = table.NumberIn(r, distance_col, -10, 10, "m");
    touches.push_back(std::move(t));
  }
  return touches;
}

}  // namespace

std::vector<Plane> ReadPlanes(JsonObject& meta, const std::string& key) {
  std::vector<Plane> planes;
  for (JsonObject& p : meta.Objects(key)) {
    Plane plane;
    plane.name = p.String("name");
    if (plane.name.empty() || plane.name.find('.') != std::string::npos) {
      p.Fail("name", "a plane needs a name without '.' (it prefixes the plane's parameter names)");
    }
    if (const std::string problem = plausible::NameProblem(plane.name); !problem.empty()) {
      p.Fail("name", "the plane name holds " + problem);
    }
    const std::vector<double> n = p.Numbers("normal", 3);
    const Eigen::Vector3d normal(n[0], n[1], n[2]);
    if (!(normal.norm() > 1e-9)) p.Fail("normal", "expected a nonzero vector");
    plane.normal = normal.normalized();
    plane.offset_m = p.NumberIn("offset_m", -plausible::kLength_m, plausible::kLength_m, "m");
    p.Finish();
    for (const Plane& other : planes) {
      if (other.name == plane.name) p.Fail("name", "two planes are named '" + plane.name + "'");
    }
    planes.push_back(plane);
  }
  if (planes.empty()) meta.Fail(key, "expected at least one plane");
  return planes;
}

namespace {

// The kind's own keys of the metadata, checked against `model`; returns the
// reader of its sample files.
SampleReader<PlanarTouch> ReadPlanarKeys(JsonObject& meta, const RobotModel& model, PlanarDataset* ds) {
  ds->frame = meta.String("frame");
  ds->reference_frame = meta.String("reference_frame", ds->reference_frame);
  std::shared_ptr<const KinematicPath> path;
  try {
    path = FramePath(model, ds->reference_frame, ds->frame);
  } catch (const InputError& e) {
    meta.Fail("frame", e.what());
  }
  ds->planes = ReadPlanes(meta, "planes");
  if (meta.Has("plane_truth")) {
    ds->plane_truth = ReadPlanes(meta, "plane_truth");
    bool same = ds->plane_truth.size() == ds->planes.size();
    for (size_t p = 0; same && p < ds->planes.size(); ++p) same = ds->plane_truth[p].name == ds->planes[p].name;
    if (!same) meta.Fail("plane_truth", "expected the planes of \"planes\", in the same order");
  }
  return [&model, variables = path->Variables(), planes = ds->planes](const std::filesystem::path& csv) {
    return ReadTouches(csv, model, variables, planes);
  };
}

nlohmann::json OwnKeys(const PlanarDataset& ds) {
  nlohmann::json meta = {{"kind", "planar"},
                         {"frame", ds.frame},
                         {"reference_frame", ds.reference_frame},
                         {"planes", PlanesJson(ds.planes)}};
  if (!ds.plane_truth.empty()) meta["plane_truth"] = PlanesJson(ds.plane_truth);
  return meta;
}

}  // namespace

// The plane column holds the plane's name.
SampleColumns<PlanarTouch> PlanarColumns(const std::vector<Plane>& planes) {
  return {{"plane", "distance_m"}, [planes](const PlanarTouch& s, std::vector<std::string>* row) {
            row->push_back(planes.at(s.plane).name);
            row->push_back(FormatNumber(s.distance_m, "%.9f"));
          }};
}

PlanarDataset LoadPlanarDataset(const std::filesystem::path& file, const RobotModel& model) {
  return ReadDatasetFile<PlanarDataset>(file, "planar", model, ReadPlanarKeys);
}

nlohmann::json PlanesJson(const std::vector<Plane>& planes) {
  nlohmann::json out = nlohmann::json::array();
  for (const Plane& p : planes) {
    out.push_back({{"name", p.name}, {"normal", {p.normal.x(), p.normal.y(), p.normal.z()}}, {"offset_m", p.offset_m}});
  }
  return out;
}

namespace {

// The noise is that of the measured distance along the normal: the job's
// sigma_m, else the dataset's position_sigma_m.
Dataset LoadPlanar(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  auto ds = std::make_shared<const PlanarDataset>(LoadPlanarDataset(spec.path, model));
  const NoiseModel point = ChooseNoise(spec, ds->common, reporter);
  const NoiseModel noise = point.stated() ? NoiseModel::Isotropic(point.EquivalentSigma(), 1) : NoiseModel::Unstated(1);
  std::vector<PlaneSample> samples;
  for (const PlanarTouch& t : ds->samples) samples.push_back({t.q, t.plane, t.distance_m, t.weight, noise});
  Dataset d = LoadedDataset(
      ds,
      model,
      MakePlanarBuilder(FramePath(model, ds->reference_frame, ds->frame), ds->planes, std::move(samples), spec.loss),
      OwnKeys(*ds),
      PlanarColumns(ds->planes));
  for (const Plane& p : ds->plane_truth) {
    d.own_truth.push_back({p.normal.x(), p.normal.y(), p.normal.z()});
    d.own_truth.push_back({p.offset_m});
  }
  return d;
}

const bool kPlanarDatasetRegistered = RegisterDatasetKind("planar", LoadPlanar);

}  // namespace
}  // namespace calib
