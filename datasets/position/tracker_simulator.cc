#include "datasets/position/tracker_simulator.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <random>

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/simulators/truth_perturbation.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"
#include "problems/point/point_path_builder.h"
#include "problems/position/position_builder.h"

namespace calib {
namespace {

RobotModel TrueRobot(const RobotModel& nominal, const TrackerScenario& s, std::mt19937_64* rng) {
  RobotModel truth = nominal;
  truth.name = nominal.name + "_truth";
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  if (!s.truth_file.empty()) {
    const RobotModel given = LoadRobotModel(s.truth_file);
    bool same = given.joints.size() == nominal.joints.size() && given.frames.size() == nominal.frames.size();
    for (size_t k = 0; same && k < nominal.joints.size(); ++k) same = given.joints[k].name == nominal.joints[k].name;
    for (size_t k = 0; same && k < nominal.frames.size(); ++k) same = given.frames[k].name == nominal.frames[k].name;
    if (!same) {
      throw InputError(s.truth_file + ": truth: the robot '" + given.name +
                       "' does not have the nominal robot's joints and frames (in the same order)");
    }
    truth = given;
    RechartOrigins(nominal, &truth);
  }
  for (Joint& j : truth.joints) {
    if (!s.truth_file.empty()) break;
    PerturbJoint(
        s.length_perturbation_m, s.angle_perturbation_rad, [&](double x) { return x * u(*rng); }, &j);
  }
  if (s.tracker_distance_m > 0) {
    const double bearing = std::uniform_real_distribution<double>(0, 2 * M_PI)(*rng);
    const double height = std::uniform_real_distribution<double>(0.3, 1.5)(*rng);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topRightCorner<3, 1>() << s.tracker_distance_m * std::cos(bearing), s.tracker_distance_m * std::sin(bearing),
        height;
    T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(bearing + M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    truth.frames[truth.FrameIndex(s.reference_frame)].SetTransform(T);
  }
  PerturbFrame(s.reference_frame, s.registration_translation_m, s.registration_rotation_rad, rng, &truth);
  PerturbFrame(s.frame, s.reflector_offset_m, 0.0, rng, &truth);
  return truth;
}

// The angles the compliant true robot sits at when commanded to `q`: each
// joint turned by compliance * its gravity torque, tau_j = -m g dz/dq_j of the
// reflector's height (central differences), the same for every convention.
std::vector<double> Deflected(const KinematicPath& root_to_reflector,
                              const RobotModel& truth,
                              const TrackerScenario& s,
                              const std::vector<double>& q) {
  if (s.compliance_rad_per_nm <= 0 || s.payload_kg <= 0) return q;
  constexpr double kGravity = 9.81, kStep = 1e-6;
  std::vector<double> out = q, probe = q;
  for (int v : root_to_reflector.Variables()) {
    probe[v] = q[v] + kStep;
    const double up = root_to_reflector.Evaluate(truth, probe.data())(2, 3);
    probe[v] = q[v] - kStep;
    const double down = root_to_reflector.Evaluate(truth, probe.data())(2, 3);
    probe[v] = q[v];
    const double torque = -s.payload_kg * kGravity * (up - down) / (2 * kStep);
    out[v] = q[v] + s.compliance_rad_per_nm * torque;
  }
  return out;
}

bool InWorkspace(const TrackerScenario& s, const Eigen::Vector3d& p_root) {
  for (int i = 0; i < 3; ++i) {
    if (p_root[i] < s.workspace_min[i] || p_root[i] > s.workspace_max[i]) return false;
  }
  return true;
}

std::vector<double> BoxCorner(JsonObject& j, const char* key, const std::vector<double>& fallback) {
  if (!j.Has(key)) return fallback;
  const std::vector<double> v = j.Numbers(key, 3);
  for (double x : v) {
    if (!(std::abs(x) <= 10)) j.Fail(key, "expected three numbers in [-10, 10] m");
  }
  return v;
}

}  // namespace

TrackerScenario TrackerScenario::FromOptions(const ScenarioOptions& o) {
  TrackerScenario s;
  s.seed = o.seed;
  if (o.samples) s.samples = *o.samples;
  if (o.held_out) s.held_out = *o.held_out;
  JsonObject j(o.options, o.options_file, o.options_path);
  s.frame = j.String("frame", s.frame);
  s.reference_frame = j.String("reference_frame", s.reference_frame);
  s.reflector_parent = j.String("reflector_parent", s.reflector_parent);
  s.reflector_xyz = BoxCorner(j, "reflector_xyz", s.reflector_xyz);
  if (j.Has("truth")) {
    s.truth_file = (std::filesystem::path(o.options_file).parent_path() / j.String("truth")).string();
  }
  s.noise_m = j.NumberIn("noise_m", s.noise_m, 0, 0.01, "m");
  s.noise_per_m = j.NumberIn("noise_per_m", s.noise_per_m, 0, 0.001, "m/m");
  s.tracker_distance_m = j.NumberIn("tracker_distance_m", s.tracker_distance_m, 0, 50, "m");
  s.registration_translation_m = j.NumberIn("registration_translation_m", s.registration_translation_m, 0, 1, "m");
  s.registration_rotation_rad = j.NumberIn("registration_rotation_rad", s.registration_rotation_rad, 0, 0.5, "rad");
  s.reflector_offset_m = j.NumberIn("reflector_offset_m", s.reflector_offset_m, 0, 0.1, "m");
  s.length_perturbation_m = j.NumberIn("length_perturbation_m", s.length_perturbation_m, 0, 0.1, "m");
  s.angle_perturbation_rad = j.NumberIn("angle_perturbation_rad", s.angle_perturbation_rad, 0, 0.5, "rad");
  s.encoder_sigma_rad = j.NumberIn("encoder_sigma_rad", s.encoder_sigma_rad, 0, 0.1, "rad");
  s.compliance_rad_per_nm = j.NumberIn("compliance_rad_per_nm", s.compliance_rad_per_nm, 0, 0.01, "rad/(N m)");
  s.payload_kg = j.NumberIn("payload_kg", s.payload_kg, 0, 1000, "kg");
  s.workspace_min = BoxCorner(j, "workspace_min", s.workspace_min);
  s.workspace_max = BoxCorner(j, "workspace_max", s.workspace_max);
  for (int i = 0; i < 3; ++i) {
    if (!(s.workspace_min[i] < s.workspace_max[i]))
      j.Fail("workspace_max", "expected above workspace_min on every axis");
  }
  j.Finish();
  if (s.noise_m + s.noise_per_m <= 0) throw InputError(o.options_file + ": noise_m and noise_per_m are both 0");
  if (s.samples < 1 || s.samples > 100000 || s.held_out < 0 || s.held_out > 100000) {
    throw InputError("tracker scenario: samples must lie in [1, 100000] and held_out in [0, 100000]");
  }
  return s;
}

nlohmann::json TrackerScenario::ToJson() const {
  nlohmann::json out = {{"seed", seed},
                        {"frame", frame},
                        {"reference_frame", reference_frame},
                        {"reflector_xyz", reflector_xyz},
                        {"noise_m", noise_m},
                        {"noise_per_m", noise_per_m},
                        {"tracker_distance_m", tracker_distance_m},
                        {"registration_translation_m", registration_translation_m},
                        {"registration_rotation_rad", registration_rotation_rad},
                        {"reflector_offset_m", reflector_offset_m},
                        {"length_perturbation_m", length_perturbation_m},
                        {"angle_perturbation_rad", angle_perturbation_rad},
                        {"encoder_sigma_rad", encoder_sigma_rad},
                        {"compliance_rad_per_nm", compliance_rad_per_nm},
                        {"payload_kg", payload_kg},
                        {"workspace_min", workspace_min},
                        {"workspace_max", workspace_max}};
  if (!truth_file.empty()) out["truth"] = truth_file;
  return out;
}

RobotModel WithTrackerFrames(const RobotModel& nominal, const TrackerScenario& s, nlohmann::json* added) {
  RobotModel m = nominal;
  *added = nlohmann::json::array();
  if (m.FrameIndex(s.frame) < 0) {
    int parent = -1;
    if (!s.reflector_parent.empty()) {
      parent = m.JointIndex(s.reflector_parent);
      if (parent < 0) {
        throw InputError("tracker scenario: reflector_parent: robot '" + m.name + "' has no joint '" +
                         s.reflector_parent + "'");
      }
    } else {
      size_t longest = 0;
      for (const Chain& c : m.chains) {
        if (c.joints.size() > longest) {
          longest = c.joints.size();
          parent = c.joints.back();
        }
      }
    }
    Frame f;
    f.name = s.frame;
    f.parent_joint = parent;
    f.translation = {s.reflector_xyz[0], s.reflector_xyz[1], s.reflector_xyz[2]};
    m.frames.push_back(f);
    added->push_back({{"name", f.name},
                      {"parent", parent < 0 ? std::string("root") : m.joints[parent].name},
                      {"transform", {{"xyz", s.reflector_xyz}}}});
  }
  if (m.FrameIndex(s.reference_frame) < 0) {
    Frame f;
    f.name = s.reference_frame;
    m.frames.push_back(f);
    added->push_back({{"name", f.name}, {"parent", "root"}});
  }
  std::string error;
  if (!m.Finalize(&error)) throw InputError("tracker scenario: " + error);
  return m;
}

TrackerSimulation SimulateTracker(const RobotModel& nominal, const TrackerScenario& s, Reporter& reporter) {
  for (const std::string& f : {s.frame, s.reference_frame}) {
    if (nominal.FrameIndex(f) < 0) {
      throw InputError("robot '" + nominal.name + "' does not fit the tracker scenario: it has no frame '" + f +
                       "' (a reflector frame on the flange and a tracker frame attached to the root)");
    }
  }
  if (s.tracker_distance_m > 0 && nominal.frames[nominal.FrameIndex(s.reference_frame)].parent_joint != -1) {
    throw InputError("tracker scenario: tracker_distance_m places frame '" + s.reference_frame +
                     "' about the root, but it is attached to a link");
  }
  const std::shared_ptr<const KinematicPath> root_to_reflector = FramePath(nominal, "root", s.frame);
  const std::shared_ptr<const KinematicPath> tracker_to_reflector = FramePath(nominal, s.reference_frame, s.frame);
  if (root_to_reflector->Variables().empty()) {
    throw InputError("tracker scenario: no joint moves frame '" + s.frame + "'");
  }
  TrackerSimulation sim;
  std::mt19937_64 rng(s.seed);
  sim.truth = TrueRobot(nominal, s, &rng);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto random_q = [&] {
    std::vector<double> q(nominal.variables.size(), 0.0);
    for (int v : root_to_reflector->Variables()) {
      q[v] = std::uniform_real_distribution<double>(nominal.variables[v].lower, nominal.variables[v].upper)(rng);
    }
    return q;
  };
  // A configuration whose true reflector lies in the workspace box.
  auto draw = [&](PositionSample* out) {
    for (;;) {
      ThrowIfInterrupted("simulating tracker measurements");
      if (++sim.attempts > 1000 * (s.samples + s.held_out)) {
        throw InputError("tracker scenario: too few configurations put frame '" + s.frame +
                         "' inside the workspace box: widen workspace_min / workspace_max");
      }
      out->q = random_q();
      const std::vector<double> q = Deflected(*root_to_reflector, sim.truth, s, out->q);
      if (!InWorkspace(s, root_to_reflector->Evaluate(sim.truth, q.data()).topRightCorner<3, 1>())) continue;
      out->p = tracker_to_reflector->Evaluate(sim.truth, q.data()).topRightCorner<3, 1>();
      return;
    }
  };
  std::vector<double> sigma;
  double sum_sq = 0, sum_range = 0;
  sim.samples.resize(s.samples);
  for (PositionSample& m : sim.samples) {
    draw(&m);
    const double range = m.p.norm();
    sigma.push_back(s.noise_m + s.noise_per_m * range);
    for (int i = 0; i < 3; ++i) m.p[i] += sigma.back() * gauss(rng);
    for (int v : root_to_reflector->Variables()) m.q[v] += s.encoder_sigma_rad * gauss(rng);
    sum_sq += sigma.back() * sigma.back();
    sum_range += range;
    if (sim.samples.size() >= 500 && (&m - sim.samples.data() + 1) % 500 == 0) {
      reporter.Progress("  " + std::to_string(&m - sim.samples.data() + 1) + "/" + std::to_string(s.samples) +
                        " poses");
    }
  }
  sim.position_sigma_m = std::sqrt(sum_sq / s.samples);
  sim.mean_range_m = sum_range / s.samples;
  // Each measurement weighted by its own stated sigma: residual / sigma_i.
  for (size_t i = 0; i < sim.samples.size(); ++i) {
    sim.samples[i].weight = std::pow(sim.position_sigma_m / sigma[i], 2);
  }
  sim.held_out.resize(s.held_out);
  for (PositionSample& m : sim.held_out) draw(&m);
  return sim;
}

Dataset TrackerDataset(const RobotModel& nominal,
                       const TrackerScenario& s,
                       const TrackerSimulation& sim,
                       const std::string& name) {
  const NoiseModel noise = NoiseModel::Isotropic(sim.position_sigma_m);
  std::vector<PointSample> samples;
  for (const PositionSample& m : sim.samples) samples.push_back({m.q, m.p, m.weight, noise, std::nullopt});
  Dataset d = InMemoryDataset(name, MakePositionBuilder(nominal, s.frame, s.reference_frame, std::move(samples)));
  d.truth = std::make_shared<const RobotModel>(sim.truth);
  for (const PositionSample& m : sim.held_out) d.held_out.push_back(m.q);
  d.metadata = {{"kind", "position"},
                {"frame", s.frame},
                {"reference_frame", s.reference_frame},
                {"position_sigma_m", sim.position_sigma_m},
                {"simulation", {{"scenario", "tracker"}, {"options", s.ToJson()}, {"mean_range_m", sim.mean_range_m}}}};
  return d;
}

namespace {

void WriteTracker(const std::filesystem::path& dir,
                  const std::filesystem::path& final_dir,
                  const std::filesystem::path& robot_file,
                  const RobotModel& nominal,
                  const TrackerScenario& s,
                  const TrackerSimulation& sim,
                  const nlohmann::json& added) {
  namespace fs = std::filesystem;
  SaveRobotModel(sim.truth, dir / "truth.json");
  WritePositionSamples(dir / "samples.csv",
                       nominal,
                       sim.samples,
                       "laser-tracker measurements: joint angles [rad] (recorded), reflector position in the tracker "
                       "frame [m], weight (sigma / sigma_i)^2");
  WritePositionSamples(
      dir / "held_out.csv", nominal, sim.held_out, "held-out configurations (true angles and positions)");
  nlohmann::json meta = {{"kind", "position"},
                         {"description", "Simulated laser-tracker measurements of " + nominal.name},
                         {"robot", fs::relative(fs::absolute(robot_file), fs::absolute(final_dir)).string()},
                         {"frame", s.frame},
                         {"reference_frame", s.reference_frame},
                         {"samples", "samples.csv"},
                         {"held_out", "held_out.csv"},
                         {"truth", "truth.json"},
                         {"position_sigma_m", sim.position_sigma_m},
                         {"simulation",
                          {{"scenario", "tracker"},
                           {"options", s.ToJson()},
                           {"attempts", sim.attempts},
                           {"mean_range_m", sim.mean_range_m}}}};
  if (!added.empty()) meta["setup_frames"] = added;
  WriteTextFile(dir / "dataset.json", meta.dump(1) + "\n");
}

SimulatedData RunTracker(const RobotModel& robot, const ScenarioOptions& options, Reporter& reporter) {
  const TrackerScenario s = TrackerScenario::FromOptions(options);
  nlohmann::json added;
  const RobotModel nominal = WithTrackerFrames(robot, s, &added);
  for (const nlohmann::json& f : added) {
    reporter.Progress("the robot has no frame '" + f["name"].get<std::string>() + "': added on " +
                      f["parent"].get<std::string>() +
                      " (a job lists it under \"frames\": see setup_frames in dataset.json)");
  }
  auto sim = std::make_shared<TrackerSimulation>(SimulateTracker(nominal, s, reporter));
  SimulatedData out;
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%zu tracker measurements (%d configurations drawn), %zu held-out; mean range %.2f m, sigma %.1f um",
                sim->samples.size(),
                sim->attempts,
                sim->held_out.size(),
                sim->mean_range_m,
                sim->position_sigma_m * 1e6);
  out.summary = line;
  const std::filesystem::path robot_path = options.robot_file;
  auto model = std::make_shared<RobotModel>(nominal);
  out.write = [sim, s, robot_file = robot_path, model, added](const std::filesystem::path& dir,
                                                              const std::filesystem::path& final_dir) {
    WriteTracker(dir, final_dir, robot_file, *model, s, *sim, added);
  };
  return out;
}

const bool kRegistered = RegisterScenario(
    "tracker",
    {"a laser tracker a few metres away measuring a reflector on the flange, its registration and the "
     "reflector offset unknown; options: frame, reference_frame, reflector_parent, reflector_xyz, noise_m, "
     "noise_per_m, tracker_distance_m, "
     "registration_translation_m, registration_rotation_rad, reflector_offset_m, length_perturbation_m, "
     "angle_perturbation_rad, encoder_sigma_rad, compliance_rad_per_nm, payload_kg, workspace_min, workspace_max",
     "models/robots/ur5_tracker.json",
     RunTracker});

}  // namespace
}  // namespace calib
