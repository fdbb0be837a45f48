#include "datasets/planar/planar_simulator.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "datasets/io/robot_io.h"
#include "datasets/simulators/truth_perturbation.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

// A table under the robot and two walls of a corner in front of it.
std::vector<Plane> DefaultPlanes() {
  return {{"table", Eigen::Vector3d::UnitZ(), 0.0},
          {"front", Eigen::Vector3d::UnitX(), 0.5},
          {"side", Eigen::Vector3d::UnitY(), -0.45}};
}

// A point on the free side of every plane (the robot's side).
const Eigen::Vector3d kFreeSpace(0.1, 0.0, 0.3);

bool OnFreeSide(const std::vector<Plane>& planes, const Eigen::Vector3d& p, int touched) {
  for (size_t j = 0; j < planes.size(); ++j) {
    if (static_cast<int>(j) == touched) continue;
    const double side = planes[j].normal.dot(kFreeSpace) - planes[j].offset_m;
    if ((planes[j].normal.dot(p) - planes[j].offset_m) * side < 0) return false;
  }
  // Inside a plausible workspace, off the robot's own base.
  return p.cwiseAbs().maxCoeff() < 0.9 && p.z() > -0.02 && p.head<2>().norm() > 0.2;
}

void PerturbTruth(const PlanarScenario& s, std::mt19937_64* rng, RobotModel* truth) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Joint& j : truth->joints) {
    PerturbJoint(s.length_perturbation_m, s.angle_perturbation_rad, [&](double x) { return x * u(*rng); }, &j);
  }
  PerturbFrame(s.reference_frame, s.frame_translation_m, s.frame_rotation_rad, rng, truth);
}

// Random angles of the path's variables within the limits (others 0).
std::vector<double> RandomAngles(const RobotModel& model, const KinematicPath& path, std::mt19937_64* rng) {
  std::vector<double> q(model.variables.size(), 0.0);
  for (int v : path.Variables()) {
    const double margin = 0.05;
    q[v] = std::uniform_real_distribution<double>(model.variables[v].lower + margin,
                                                  model.variables[v].upper - margin)(*rng);
  }
  return q;
}

// Moves the path's second variable (a shoulder) until the true probe lies
// `target` off plane k: scan for a sign change, then bisect. False when none
// is found on the free side of the other planes.
bool TouchPlane(const RobotModel& truth,
                const KinematicPath& path,
                const std::vector<Plane>& planes,
                int k,
                double target,
                std::vector<double>* q) {
  const int v = path.Variables().at(std::min<size_t>(1, path.Variables().size() - 1));
  const double lo = truth.variables[v].lower + 0.05, hi = truth.variables[v].upper - 0.05;
  auto f = [&](double x) {
    (*q)[v] = x;
    return planes[k].normal.dot(path.Evaluate(truth, q->data()).topRightCorner<3, 1>()) - planes[k].offset_m - target;
  };
  const int steps = 60;
  double a = lo, fa = f(lo);
  for (int i = 1; i <= steps; ++i) {
    const double b = lo + (hi - lo) * i / steps, fb = f(b);
    if (fa * fb <= 0) {
      double l = a, r = b, fl = fa;
      for (int it = 0; it < 60; ++it) {
        const double m = 0.5 * (l + r), fm = f(m);
        if (fl * fm <= 0) {
          r = m;
        } else {
          l = m;
          fl = fm;
        }
      }
      f(0.5 * (l + r));
      if (OnFreeSide(planes, path.Evaluate(truth, q->data()).topRightCorner<3, 1>(), k)) return true;
    }
    a = b;
    fa = fb;
  }
  return false;
}

}  // namespace

PlanarScenario PlanarScenario::FromOptions(const ScenarioOptions& o) {
  PlanarScenario s;
  JsonObject j = ReadFrameScenario(o, &s);
  s.planes = DefaultPlanes();
  if (j.Has("planes")) s.planes = ReadPlanes(j, "planes");
  if (j.Has("touch")) s.touch = j.Strings("touch");
  for (const std::string& t : s.touch) {
    bool known = false;
    for (const Plane& p : s.planes) known |= p.name == t;
    if (!known) j.Fail("touch", "no plane named '" + t + "'");
  }
  s.frame_translation_m = j.NumberIn("frame_translation_m", s.frame_translation_m, 0, 0.5, "m");
  s.frame_rotation_rad = j.NumberIn("frame_rotation_rad", s.frame_rotation_rad, 0, 0.5, "rad");
  s.length_perturbation_m = j.NumberIn("length_perturbation_m", s.length_perturbation_m, 0, 0.1, "m");
  s.angle_perturbation_rad = j.NumberIn("angle_perturbation_rad", s.angle_perturbation_rad, 0, 0.5, "rad");
  s.plane_guess_error_m = j.NumberIn("plane_guess_error_m", s.plane_guess_error_m, 0, 0.5, "m");
  s.encoder_sigma_rad = j.NumberIn("encoder_sigma_rad", s.encoder_sigma_rad, 0, 0.1, "rad");
  s.probe_sigma_m = j.NumberIn("probe_sigma_m", s.probe_sigma_m, 0, 0.01, "m");
  j.Finish();
  CheckSampleCounts("planar", s.samples, s.held_out);
  return s;
}

nlohmann::json PlanarScenario::ToJson() const {
  return {{"seed", seed},
          {"frame", frame},
          {"reference_frame", reference_frame},
          {"planes", PlanesJson(planes)},
          {"touch", touch},
          {"frame_translation_m", frame_translation_m},
          {"frame_rotation_rad", frame_rotation_rad},
          {"length_perturbation_m", length_perturbation_m},
          {"angle_perturbation_rad", angle_perturbation_rad},
          {"plane_guess_error_m", plane_guess_error_m},
          {"encoder_sigma_rad", encoder_sigma_rad},
          {"probe_sigma_m", probe_sigma_m}};
}

PlanarSimulation SimulatePlanar(const RobotModel& nominal, const PlanarScenario& s, Reporter& reporter) {
  if (nominal.FrameIndex(s.reference_frame) < 0) {
    throw InputError("robot '" + nominal.name + "' does not fit the planar scenario: it has no frame '" +
                     s.reference_frame + "' (the frame the planes are given in, attached to the root)");
  }
  const std::shared_ptr<const KinematicPath> path = FramePath(nominal, s.reference_frame, s.frame);
  if (path->Variables().empty()) throw InputError("planar scenario: no joint moves frame '" + s.frame + "'");
  PlanarSimulation sim;
  std::mt19937_64 rng(s.seed);
  sim.truth = nominal;
  sim.truth.name = nominal.name + "_truth";
  PerturbTruth(s, &rng, &sim.truth);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  sim.planes = s.planes;
  for (Plane& p : sim.planes) p.offset_m += s.plane_guess_error_m * u(rng);
  std::vector<int> touched;
  for (size_t k = 0; k < s.planes.size(); ++k) {
    if (s.touch.empty() || std::find(s.touch.begin(), s.touch.end(), s.planes[k].name) != s.touch.end()) {
      touched.push_back(static_cast<int>(k));
    }
  }
  std::normal_distribution<double> gauss(0.0, 1.0);
  double sum_sq = 0;
  while (static_cast<int>(sim.samples.size()) < s.samples) {
    ThrowIfInterrupted("simulating plane touches");
    if (++sim.attempts > 50 * s.samples) {
      throw InputError("planar scenario: only " + std::to_string(sim.samples.size()) + " of " +
                       std::to_string(s.samples) + " touches found in " + std::to_string(sim.attempts - 1) +
                       " attempts: are the planes within reach of frame '" + s.frame + "'?");
    }
    const int k = touched[sim.samples.size() % touched.size()];
    std::vector<double> q = RandomAngles(sim.truth, *path, &rng);
    if (!TouchPlane(sim.truth, *path, s.planes, k, s.probe_sigma_m * gauss(rng), &q)) continue;
    PlanarTouch t;
    t.q = q;
    t.plane = k;
    for (int v : path->Variables()) t.q[v] += s.encoder_sigma_rad * gauss(rng);
    const double e =
        s.planes[k].normal.dot(path->Evaluate(sim.truth, t.q.data()).topRightCorner<3, 1>()) - s.planes[k].offset_m;
    sum_sq += e * e;
    sim.samples.push_back(t);
    if (sim.samples.size() % 50 == 0) {
      reporter.Progress("  " + std::to_string(sim.samples.size()) + "/" + std::to_string(s.samples) + " touches");
    }
  }
  sim.position_sigma_m = std::sqrt(sum_sq / sim.samples.size());
  for (int h = 0; h < s.held_out; ++h) {
    PlanarTouch t;
    t.q = RandomAngles(sim.truth, *path, &rng);
    t.plane = touched[h % touched.size()];
    sim.held_out.push_back(t);
  }
  return sim;
}

void WritePlanarSimulation(const DatasetFolder& folder,
                           const RobotModel& nominal,
                           const PlanarScenario& s,
                           const PlanarSimulation& sim) {
  WriteSampleCsv(folder.dir / "samples.csv",
                 nominal,
                 PlanarColumns(sim.planes),
                 sim.samples,
                 "plane touches: joint angles in rad (measured), signed distance from the plane [m]");
  WriteSampleCsv(folder.dir / "held_out.csv",
                 nominal,
                 PlanarColumns(sim.planes),
                 sim.held_out,
                 "held-out configurations (true angles; plane and distance unused)");
  nlohmann::json meta = FrameScenarioMetadata("planar", "Simulated plane touches of " + nominal.name, s);
  meta["planes"] = PlanesJson(sim.planes);
  meta["plane_truth"] = PlanesJson(s.planes);
  meta["simulation"] = {{"scenario", s.ToJson()}, {"attempts", sim.attempts}};
  PutStatedSigma(&meta, "position_sigma_m", sim.position_sigma_m);
  folder.WriteDataset(sim.truth, meta);
}

namespace {

SimulatedData RunPlanar(const RobotModel& nominal, const ScenarioOptions& options, Reporter& reporter) {
  const PlanarScenario s = PlanarScenario::FromOptions(options);
  auto sim = std::make_shared<PlanarSimulation>(SimulatePlanar(nominal, s, reporter));
  const std::string summary = std::to_string(sim->samples.size()) + " plane touches in " +
                              std::to_string(sim->attempts) + " attempts, " + std::to_string(sim->held_out.size()) +
                              " held-out configurations; position sigma " + std::to_string(sim->position_sigma_m) +
                              " m";
  return MakeSimulatedData(summary, options, nominal, [sim, s](const DatasetFolder& folder, const RobotModel& model) {
    WritePlanarSimulation(folder, model, s, *sim);
  });
}

const bool kPlanarSimulatorRegistered = RegisterScenario(
    "planar",
    {"a probe touching planes (a table and two walls of a corner) on a robot with a frame the planes are "
     "given in; options: frame, reference_frame, planes, touch, frame_translation_m, frame_rotation_rad, "
     "length_perturbation_m, angle_perturbation_rad, plane_guess_error_m, encoder_sigma_rad, probe_sigma_m",
     "models/robots/ur5_probe.json",
     RunPlanar});

}  // namespace
}  // namespace calib
