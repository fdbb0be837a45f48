#include "datasets/position/tracker_simulator.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/sample_io.h"
#include "datasets/simulators/truth_perturbation.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"
#include "models/base/plausible.h"
#include "models/base/quantity.h"
#include "models/transform.h"
#include "problems/point/point_kind.h"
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
    // Facing the work: within 45 degrees of the workspace box's direction, as
    // a tracker is set up to see the reflector where the robot works.
    // (A box centred on the base has no direction: any bearing.)
    const double cx = 0.5 * (s.workspace_min[0] + s.workspace_max[0]), cy = 0.5 * (s.workspace_min[1] + s.workspace_max[1]);
    const bool centred = std::hypot(cx, cy) < 1e-6;
    const double spread = std::uniform_real_distribution<double>(-M_PI / 4, M_PI / 4)(*rng);
    const double bearing = centred ? 4 * spread : std::atan2(cy, cx) + spread;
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

// The distance between segments [p0, p1] and [q0, q1] (closest points,
// clamped to the segments).
double SegmentDistance(const Eigen::Vector3d& p0,
                       const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0,
                       const Eigen::Vector3d& q1) {
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-18 && e <= 1e-18) return r.norm();
  if (a <= 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p0 + s * d1 - (q0 + t * d2)).norm();
}

// The cell's checks of a configuration (TrackerScenario's limits margin,
// floor and line of sight), with the paths they need made once.
class CellChecks {
 public:
  CellChecks(const RobotModel& robot, const TrackerScenario& s) : s_(s) {
    to_reflector_ = FramePath(robot, "root", s.frame);
    to_tracker_ = FramePath(robot, "root", s.reference_frame);
    Attachment a;
    robot.FrameAttachment(s.frame, &a);
    if (a.chain >= 0) {
      for (int k = 0; k < a.num_links; ++k) {
        Attachment link;
        link.chain = a.chain;
        link.num_links = k + 1;
        links_.emplace_back(robot, Attachment(), link);
      }
    }
    for (int v : to_reflector_->Variables()) variables_.push_back(v);
    RobotModel arm = robot;
    arm.frames.clear();
    reach_ = RobotReach(arm);
  }

  bool Allows(const RobotModel& robot, const std::vector<double>& q, std::string* why) const {
    for (int v : variables_) {
      const Variable& var = robot.variables[v];
      const double margin = std::min(s_.joint_margin_rad, 0.25 * (var.upper - var.lower));
      if (q[v] < var.lower + margin || q[v] > var.upper - margin) {
        *why = "joint " + var.name + " within " + std::to_string(s_.joint_margin_rad) + " rad of its limits";
        return false;
      }
    }
    std::vector<Eigen::Vector3d> points = {Eigen::Vector3d::Zero()};
    for (const KinematicPath& link : links_) points.push_back(link.Evaluate(robot, q.data()).topRightCorner<3, 1>());
    const Eigen::Matrix4d reflector = to_reflector_->Evaluate(robot, q.data());
    const Eigen::Vector3d p = reflector.topRightCorner<3, 1>();
    points.push_back(p);
    for (size_t k = 1; k < points.size(); ++k) {
      if (points[k].z() < s_.floor_z_m) {
        *why = k + 1 < points.size() ? "a link frame below the floor" : "the reflector below the floor";
        return false;
      }
    }
    const Eigen::Vector3d tracker = to_tracker_->Evaluate(robot, q.data()).topRightCorner<3, 1>();
    const Eigen::Vector3d sight = tracker - p;
    const double range = sight.norm();
    if (tracker.norm() <= reach_) return true;  // not a tracker placed in the cell: no line of sight to judge
    if (range > 0 && s_.reflector_cone_deg < 180) {
      const double cosine = reflector.block<3, 1>(0, 2).dot(sight) / range;
      if (cosine < std::cos(s_.reflector_cone_deg * M_PI / 180)) {
        *why = "the reflector turned away from the tracker";
        return false;
      }
    }
    const double r = s_.link_radius_m;
    if (r > 0 && range > 2 * r) {
      const Eigen::Vector3d near_end = p + sight / range * (2 * r);
      for (size_t k = 0; k + 1 < points.size(); ++k) {
        if (SegmentDistance(tracker, near_end, points[k], points[k + 1]) < r) {
          *why = "the arm between the tracker and the reflector";
          return false;
        }
      }
    }
    return true;
  }

 private:
  const TrackerScenario& s_;
  std::shared_ptr<const KinematicPath> to_reflector_, to_tracker_;
  std::vector<KinematicPath> links_;
  std::vector<int> variables_;
  double reach_ = 0;
};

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
  JsonObject j = ReadFrameScenario(o, &s);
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
  s.joint_margin_rad = j.NumberIn("joint_margin_rad", s.joint_margin_rad, 0, 1, "rad");
  s.floor_z_m = j.NumberIn("floor_z_m", s.floor_z_m, -100, 10, "m");
  s.reflector_cone_deg = j.NumberIn("reflector_cone_deg", s.reflector_cone_deg, 1, 180, "deg");
  s.link_radius_m = j.NumberIn("link_radius_m", s.link_radius_m, 0, 0.5, "m");
  s.workspace_min = BoxCorner(j, "workspace_min", s.workspace_min);
  s.workspace_max = BoxCorner(j, "workspace_max", s.workspace_max);
  for (int i = 0; i < 3; ++i) {
    if (!(s.workspace_min[i] < s.workspace_max[i]))
      j.Fail("workspace_max", "expected above workspace_min on every axis");
  }
  j.Finish();
  if (s.noise_m + s.noise_per_m <= 0) throw InputError(o.options_file + ": noise_m and noise_per_m are both 0");
  if (s.noise_m + 0.1 * s.noise_per_m < plausible::kMinSigma) {
    char value[32];
    std::snprintf(value, sizeof value, "%g", s.noise_m + 0.1 * s.noise_per_m);
    throw InputError(o.options_file + ": noise_m + noise_per_m x 0.1 m is " + value + " m, " + plausible::SigmaRule());
  }
  CheckSampleCounts("tracker", s.samples, s.held_out);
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
                        {"workspace_max", workspace_max},
                        {"joint_margin_rad", joint_margin_rad},
                        {"floor_z_m", floor_z_m},
                        {"reflector_cone_deg", reflector_cone_deg},
                        {"link_radius_m", link_radius_m}};
  if (!poses.empty()) out["poses"] = static_cast<int>(poses.size());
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
    // The reflector faces along its joint's axis (a URDF joint may turn about
    // any axis; DH joints turn about z): its z is what reflector_cone_deg
    // measures from.
    nlohmann::json transform = {{"xyz", s.reflector_xyz}};
    if (parent >= 0 && m.joints[parent].convention == Convention::kOrigin) {
      Eigen::Matrix4d T = f.T_parent_frame();
      T.topLeftCorner<3, 3>() =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), m.joints[parent].axis).toRotationMatrix();
      f.SetTransform(T);
      const Eigen::Vector3d rpy = RollPitchYaw(T.topLeftCorner<3, 3>());
      if (!rpy.isZero(0)) transform["rpy"] = {rpy[0], rpy[1], rpy[2]};
    }
    m.frames.push_back(f);
    added->push_back({{"name", f.name},
                      {"parent", parent < 0 ? std::string("root") : m.joints[parent].name},
                      {"transform", transform}});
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

bool RunnablePose(const RobotModel& robot, const TrackerScenario& s, const std::vector<double>& q, std::string* why) {
  return CellChecks(robot, s).Allows(robot, q, why);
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
  // A configuration whose true reflector lies in the workspace box, that the
  // cell allows (limits margin, floor, line of sight).
  const CellChecks cell(sim.truth, s);
  std::string why;
  auto draw = [&](PositionSample* out) {
    for (;;) {
      ThrowIfInterrupted("simulating tracker measurements");
      if (++sim.attempts > 1000 * (s.samples + s.held_out)) {
        throw InputError("tracker scenario: too few configurations put frame '" + s.frame +
                         "' inside the workspace box where the cell allows them (limits margin, floor, line of "
                         "sight): widen workspace_min / workspace_max or reflector_cone_deg");
      }
      out->q = random_q();
      const std::vector<double> q = Deflected(*root_to_reflector, sim.truth, s, out->q);
      if (!InWorkspace(s, root_to_reflector->Evaluate(sim.truth, q.data()).topRightCorner<3, 1>())) continue;
      if (!cell.Allows(sim.truth, q, &why)) continue;
      out->p = tracker_to_reflector->Evaluate(sim.truth, q.data()).topRightCorner<3, 1>();
      return;
    }
  };
  // The given poses are measured as they are (the plan or the user checked them).
  auto measure = [&](const std::vector<double>& q_given, PositionSample* out) {
    out->q = q_given;
    const std::vector<double> q = Deflected(*root_to_reflector, sim.truth, s, out->q);
    out->p = tracker_to_reflector->Evaluate(sim.truth, q.data()).topRightCorner<3, 1>();
  };
  std::vector<std::vector<double>> given;
  for (const std::vector<double>& q : s.poses) {
    if (s.drop_unrunnable_poses && !cell.Allows(sim.truth, Deflected(*root_to_reflector, sim.truth, s, q), &why)) {
      ++sim.dropped_poses;
      continue;
    }
    given.push_back(q);
  }
  if (!s.poses.empty() && given.empty()) {
    throw InputError("tracker scenario: none of the " + std::to_string(s.poses.size()) +
                     " given poses is one the cell allows (limits margin, floor, line of sight)");
  }
  std::vector<double> sigma;
  double sum_sq = 0, sum_range = 0;
  sim.samples.resize(s.poses.empty() ? s.samples : static_cast<int>(given.size()));
  for (PositionSample& m : sim.samples) {
    if (s.poses.empty()) {
      draw(&m);
    } else {
      measure(given[&m - sim.samples.data()], &m);
    }
    const double range = m.p.norm();
    sigma.push_back(s.noise_m + s.noise_per_m * range);
    for (int i = 0; i < 3; ++i) m.p[i] += sigma.back() * gauss(rng);
    for (int v : root_to_reflector->Variables()) m.q[v] += s.encoder_sigma_rad * gauss(rng);
    sum_sq += sigma.back() * sigma.back();
    sum_range += range;
    if (sim.samples.size() >= 500 && (&m - sim.samples.data() + 1) % 500 == 0) {
      reporter.Progress("  " + std::to_string(&m - sim.samples.data() + 1) + "/" +
                        std::to_string(sim.samples.size()) + " poses");
    }
  }
  const double n = static_cast<double>(sim.samples.size());
  sim.position_sigma_m = std::sqrt(sum_sq / n);
  sim.mean_range_m = sum_range / n;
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
  for (const PositionSample& m : sim.samples) samples.push_back({m.q, m.p, m.weight, noise});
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

void WriteTracker(const DatasetFolder& folder,
                  const RobotModel& nominal,
                  const TrackerScenario& s,
                  const TrackerSimulation& sim,
                  const nlohmann::json& added) {
  WriteSampleCsv(folder.dir / "samples.csv",
                 nominal,
                 PositionColumns(),
                 sim.samples,
                 "laser-tracker measurements: joint angles [rad] (recorded), reflector position in the tracker "
                 "frame [m], weight (sigma / sigma_i)^2");
  WriteSampleCsv(folder.dir / "held_out.csv",
                 nominal,
                 PositionColumns(),
                 sim.held_out,
                 "held-out configurations (true angles and positions)");
  nlohmann::json meta = FrameScenarioMetadata("position", "Simulated laser-tracker measurements of " + nominal.name, s);
  meta["simulation"] = {
      {"scenario", "tracker"}, {"options", s.ToJson()}, {"attempts", sim.attempts}, {"mean_range_m", sim.mean_range_m}};
  if (!added.empty()) meta["setup_frames"] = added;
  PutStatedSigma(&meta, "position_sigma_m", sim.position_sigma_m);
  folder.WriteDataset(sim.truth, meta);
}

SimulatedData RunTracker(const RobotModel& robot, const ScenarioOptions& options, Reporter& reporter) {
  TrackerScenario s = TrackerScenario::FromOptions(options);
  nlohmann::json added;
  const RobotModel nominal = WithTrackerFrames(robot, s, &added);
  if (!options.poses_file.empty()) {
    s.poses = ReadJointRows(ReadCsv(options.poses_file), nominal, FramePath(nominal, "root", s.frame)->Variables(), {}).q;
    reporter.Progress("measuring the " + std::to_string(s.poses.size()) + " configurations of " +
                      options.poses_file.string());
  }
  for (const nlohmann::json& f : added) {
    reporter.Progress("the robot has no frame '" + f["name"].get<std::string>() + "': added on " +
                      f["parent"].get<std::string>() +
                      " (a job lists it under \"frames\": see setup_frames in dataset.json)");
  }
  auto sim = std::make_shared<TrackerSimulation>(SimulateTracker(nominal, s, reporter));
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%zu tracker measurements (%d configurations drawn), %zu held-out; mean range %s, sigma %s",
                sim->samples.size(),
                sim->attempts,
                sim->held_out.size(),
                Length(sim->mean_range_m).c_str(),
                Length(sim->position_sigma_m).c_str());
  return MakeSimulatedData(
      line, options, nominal, [sim, s, added](const DatasetFolder& folder, const RobotModel& model) {
        WriteTracker(folder, model, s, *sim, added);
      });
}

const bool kTrackerSimulatorRegistered = RegisterScenario(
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
