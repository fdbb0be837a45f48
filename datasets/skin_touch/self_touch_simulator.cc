#include "datasets/skin_touch/self_touch_simulator.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"
#include "models/base/plausible.h"

namespace calib {
namespace {

// Residual of the self-touch solver over the IK variables x (one block):
//   r[0:3] = w_p (p_tip(x) - contact)      position, [m] * w_p
//   r[3:6] = w_o (z_tip(x) + normal)       |z + n|^2 = 2 + 2 cos(alpha), seed eq. 2
struct SelfTouchIkResidual {
  KinematicPath path;
  std::vector<std::vector<double>> values;  // the path's parameter blocks (constant here)
  std::vector<double> q_base;
  std::vector<int> ik_variables;
  Eigen::Vector3d contact, normal;
  double w_p = 1, w_o = 1;

  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const Matrix4<T> m = path.EvaluateAtAngles<T>(values, q_base, ik_variables, x[0]);
    for (int i = 0; i < 3; ++i) {
      r[i] = T(w_p) * (m(i, 3) - T(contact[i]));
      r[3 + i] = T(w_o) * (m(i, 2) + T(normal[i]));
    }
    return true;
  }
};

void RunIkStage(SelfTouchIkResidual functor,
                std::vector<double>* x,
                const std::vector<double>& lower,
                const std::vector<double>& upper) {
  SolveBoundedLeastSquares(std::move(functor), 6, lower, upper, 200, 1e-15, x);
}

double Uniform(std::mt19937_64* rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}

std::string TouchingChain(const RobotModel& model, const std::string& frame) {
  Attachment a;
  model.FrameAttachment(frame, &a);
  return a.chain < 0 ? "root" : model.chains[a.chain].name;
}

}  // namespace

bool SelfTouchOptions::IsValid(const RobotModel& model, std::string* error) const {
  if (num_samples < 1 || num_samples > kMaxSamples || num_held_out < 0 || num_held_out > kMaxSamples) {
    *error = "samples must lie in [1, " + std::to_string(kMaxSamples) + "] and held_out in [0, " +
             std::to_string(kMaxSamples) + "]";
    return false;
  }
  // Upper limits far above any real robot, below what makes the simulation meaningless.
  if (!(length_perturbation_m >= 0 && length_perturbation_m <= 0.1) ||
      !(angle_perturbation_rad >= 0 && angle_perturbation_rad <= 0.5) ||
      !(encoder_sigma_rad >= 0 && encoder_sigma_rad <= 5 * M_PI / 180) ||
      !(activation_radius_m > 0 && activation_radius_m <= 0.1) || !(contact_offset_m >= 0) ||
      !(limit_margin_rad >= 0 && limit_margin_rad <= 0.5)) {
    *error =
        "length_perturbation_m must lie in [0, 0.1] m, angle_perturbation in [0, 0.5] rad (28.6 deg), "
        "encoder_sigma in [0, 5] deg, activation_radius_m in (0, 0.1] m, contact_offset_m >= 0";
    return false;
  }
  if (!(outlier_fraction >= 0 && outlier_fraction <= 0.5)) {
    *error = "outlier_fraction must lie in [0, 0.5]";
    return false;
  }
  if (contact_offset_m >= activation_radius_m) {
    *error = "contact_offset_m must be smaller than activation_radius_m (a touch activates its taxel)";
    return false;
  }
  const int link = model.JointIndex(touched_link);
  if (link < 0) {
    *error = "robot '" + model.name + "' has no joint '" + touched_link + "'";
    return false;
  }
  bool has_taxels = false;
  for (const SkinPatch& p : model.skin) has_taxels |= p.link == link && !p.taxels.empty();
  if (!has_taxels) {
    *error = "no skin patch on link '" + touched_link + "'";
    return false;
  }
  Attachment a;
  if (!model.FrameAttachment(touching_frame, &a)) {
    *error = "robot '" + model.name + "' has no frame '" + touching_frame + "'";
    return false;
  }
  for (const auto& [name, value] : fixed_variables) {
    const int v = model.VariableIndex(name);
    if (v < 0 || value < model.variables[v].lower || value > model.variables[v].upper) {
      *error = "fixed variable '" + name + "' is unknown or outside its limits";
      return false;
    }
  }
  return true;
}

const std::vector<std::string>& IcubSelfTouchJoints() {
  static const std::vector<std::string> joints = {"l_wrist_prosup",
                                                  "l_elbow",
                                                  "l_shoulder_yaw",
                                                  "l_shoulder_roll",
                                                  "l_shoulder_pitch",
                                                  "r_shoulder_pitch",
                                                  "r_shoulder_roll",
                                                  "r_shoulder_yaw",
                                                  "r_elbow",
                                                  "r_wrist_prosup",
                                                  "r_wrist_pitch",
                                                  "r_wrist_yaw"};
  return joints;
}

RobotModel PerturbRobot(const RobotModel& nominal, double length_m, double angle_rad, std::mt19937_64* rng) {
  RobotModel truth = nominal;
  truth.name = nominal.name + "_truth";
  for (Joint& j : truth.joints) {
    PerturbJoint(length_m, angle_rad, [&](double x) { return Uniform(rng, -x, x); }, &j);
  }
  return truth;
}

SelfTouchSolution SolveSelfTouch(const RobotModel& robot,
                                 const SelfTouchChain& chain,
                                 const SkinContact& target,
                                 const std::vector<double>& q_start,
                                 const SelfTouchOptions& options) {
  SelfTouchIkResidual functor;
  functor.path = chain.path;
  functor.values = chain.path.BlockValues(robot);
  functor.q_base = q_start;
  functor.ik_variables = chain.ik_variables;
  functor.contact = target.point;
  functor.normal = target.normal;
  std::vector<double> x;
  for (int v : chain.ik_variables) x.push_back(q_start[v]);
  // Stage 1: orientation and position together (1 mm weighs like |z + n| = 1).
  functor.w_p = 1e3;
  functor.w_o = 1.0;
  RunIkStage(functor, &x, chain.lower, chain.upper);
  // Stage 2: close the contact, orientation only as a tie-breaker.
  functor.w_o = 1e-3;
  RunIkStage(functor, &x, chain.lower, chain.upper);

  SelfTouchSolution sol;
  sol.q = q_start;
  for (size_t k = 0; k < chain.ik_variables.size(); ++k) sol.q[chain.ik_variables[k]] = x[k];
  const Eigen::Matrix4d m = chain.path.Evaluate(robot, sol.q.data());
  sol.position_error_m = (m.topRightCorner<3, 1>() - target.point).norm();
  const double c = std::clamp(-m.block<3, 1>(0, 2).dot(target.normal), -1.0, 1.0);
  sol.normal_angle_rad = std::acos(c);
  sol.success =
      sol.position_error_m < options.position_tolerance_m && sol.normal_angle_rad < options.max_normal_angle_rad;
  return sol;
}

namespace {

// What every attempt shares: the floating-base path, the solver's variables
// and bounds, the posture of the others, and the taxels of the touched link.
struct TouchSetup : SelfTouchChain {
  std::vector<double> q_base;
  std::vector<const Taxel*> taxels;

  // A taxel to touch, drawn uniformly.
  const Taxel& RandomTaxel(std::mt19937_64* rng) const {
    return *taxels[std::uniform_int_distribution<size_t>(0, taxels.size() - 1)(*rng)];
  }
  // A solver start: q_base with every IK variable drawn uniformly within its bounds.
  std::vector<double> RandomStart(std::mt19937_64* rng) const {
    std::vector<double> q = q_base;
    for (size_t k = 0; k < ik_variables.size(); ++k) q[ik_variables[k]] = Uniform(rng, lower[k], upper[k]);
    return q;
  }
};

TouchSetup MakeSetup(const RobotModel& truth, const SelfTouchOptions& options) {
  TouchSetup t;
  const int link = truth.JointIndex(options.touched_link);
  Attachment tip;
  truth.FrameAttachment(options.touching_frame, &tip);
  t.path = KinematicPath(truth, truth.JointAttachment(link), tip);
  t.q_base.assign(truth.variables.size(), 0.0);
  for (int v : t.path.Variables()) {
    if (options.fixed_variables.count(truth.variables[v].name)) continue;
    t.ik_variables.push_back(v);
    t.lower.push_back(truth.variables[v].lower + options.limit_margin_rad);
    t.upper.push_back(truth.variables[v].upper - options.limit_margin_rad);
  }
  for (const auto& [name, value] : options.fixed_variables) t.q_base[truth.VariableIndex(name)] = value;
  for (const SkinPatch& p : truth.skin) {
    if (p.link != link) continue;
    for (const Taxel& x : p.taxels) t.taxels.push_back(&x);
  }
  return t;
}

// The experimenter touches the skin near a taxel (seed II.C.1): a point in a
// disc of contact_offset_m around it, in its tangent plane.
Eigen::Vector3d DrawContact(const Taxel& target, const SelfTouchOptions& options, std::mt19937_64* rng) {
  const Eigen::Vector3d u = target.normal.unitOrthogonal();
  const Eigen::Vector3d w = target.normal.cross(u);
  const double radius = options.contact_offset_m * std::sqrt(Uniform(rng, 0, 1));
  const double phi = Uniform(rng, 0, 2 * M_PI);
  return target.position + radius * (std::cos(phi) * u + std::sin(phi) * w);
}

// One self-touch attempt: a random taxel, a contact drawn near it, the solver
// from a random start (in that draw order).
struct TouchAttempt {
  Eigen::Vector3d contact;
  SelfTouchSolution sol;
};
TouchAttempt TryTouch(const RobotModel& truth,
                      const TouchSetup& setup,
                      const SelfTouchOptions& options,
                      std::mt19937_64* rng) {
  const Taxel& target = setup.RandomTaxel(rng);
  TouchAttempt a;
  a.contact = DrawContact(target, options, rng);
  a.sol = SolveSelfTouch(truth, setup, {a.contact, target.normal}, setup.RandomStart(rng), options);
  return a;
}

// Recorded angles: the solution plus encoder noise, redrawn until within the limits.
std::vector<double> NoisyAngles(const RobotModel& truth,
                                const std::vector<double>& q,
                                std::normal_distribution<double>* encoder,
                                std::mt19937_64* rng) {
  std::vector<double> out = q;
  for (size_t v = 0; v < q.size(); ++v) {
    double noisy;
    do {
      noisy = q[v] + (*encoder)(*rng);
    } while (noisy < truth.variables[v].lower || noisy > truth.variables[v].upper);
    out[v] = noisy;
  }
  return out;
}

}  // namespace

SelfTouchSimulation SimulateSelfTouch(const RobotModel& nominal, const SelfTouchOptions& options, Reporter& reporter) {
  std::mt19937_64 rng(options.seed);
  SelfTouchSimulation sim;
  sim.truth = PerturbRobot(nominal, options.length_perturbation_m, options.angle_perturbation_rad, &rng);
  const RobotModel& truth = sim.truth;
  const TouchSetup setup = MakeSetup(truth, options);
  const int wanted = options.num_samples + options.num_held_out;
  const int max_attempts = options.max_attempts_per_sample * wanted;
  std::normal_distribution<double> encoder(0.0, options.encoder_sigma_rad);
  std::mt19937_64 outlier_rng(options.seed * 7919 + 17);  // its own stream: inliers as without outliers
  double sum_sq = 0, normal_sq = 0, tangent_sq = 0;
  while (sim.successes < wanted && sim.attempts < max_attempts) {
    ThrowIfInterrupted("simulating self-touches");
    ++sim.attempts;
    const auto [contact, sol] = TryTouch(truth, setup, options, &rng);
    if (!sol.success) continue;  // failed attempts are discarded, as in the seed
    SkinTouchSample s;
    for (const Taxel* t : setup.taxels) {
      if ((t->position - contact).norm() < options.activation_radius_m) s.taxels.push_back(t->id);
    }
    s.p_s = MeanTaxelPosition(truth, s.taxels);
    s.q = sol.q;
    if (sim.successes < options.num_samples) {
      s.q = NoisyAngles(truth, sol.q, &encoder, &rng);
      if (options.outlier_fraction > 0 && Uniform(&outlier_rng, 0, 1) < options.outlier_fraction) {
        // A wrong contact: the taxels around another taxel 2-6 cm away fired.
        std::vector<const Taxel*> near;
        for (const Taxel* t : setup.taxels) {
          const double d = (t->position - contact).norm();
          if (d > 0.02 && d < 0.06) near.push_back(t);
        }
        if (!near.empty()) {
          const Taxel& wrong = *near[std::uniform_int_distribution<size_t>(0, near.size() - 1)(outlier_rng)];
          s.taxels.clear();
          for (const Taxel* t : setup.taxels) {
            if ((t->position - wrong.position).norm() < options.activation_radius_m) s.taxels.push_back(t->id);
          }
          s.p_s = MeanTaxelPosition(truth, s.taxels);
          sim.outliers.push_back(static_cast<int>(sim.samples.size()));
          sim.samples.push_back(s);
          ++sim.successes;
          continue;
        }
      }
      sum_sq += (setup.path.Evaluate(truth, s.q.data()).topRightCorner<3, 1>() - s.p_s).squaredNorm();
      // The skin's own error, split along and across it (its estimate on the surface).
      const SkinContact estimate = EstimateContact(truth, s.taxels, true);
      const Eigen::Vector3d e = estimate.point - contact;
      const double across = e.dot(estimate.normal);
      normal_sq += across * across;
      tangent_sq += (e - across * estimate.normal).squaredNorm();
      sim.samples.push_back(s);
    } else {
      sim.held_out.push_back(s);
    }
    ++sim.successes;
    sim.mean_normal_angle_rad += sol.normal_angle_rad / wanted;
    if (sim.successes % 25 == 0) {
      reporter.Progress("  " + std::to_string(sim.successes) + "/" + std::to_string(wanted) + " self-touches");
    }
  }
  const size_t inliers = sim.samples.size() - sim.outliers.size();
  if (inliers > 0) {
    sim.position_sigma_m = std::sqrt(sum_sq / (3.0 * inliers));
    sim.tangent_sigma_m = std::sqrt(tangent_sq / (2.0 * inliers));
    sim.normal_sigma_m = std::sqrt(normal_sq / inliers);
  }
  return sim;
}

void WriteSelfTouchDataset(const DatasetFolder& folder,
                           const RobotModel& nominal,
                           const SelfTouchOptions& o,
                           const SelfTouchSimulation& sim) {
  const std::string comment = "joint angles in rad; taxels: activated taxel ids of robot " + nominal.name;
  WriteSampleCsv(folder.dir / "samples.csv", nominal, SkinTouchColumns(), sim.samples, comment + " (measured)");
  WriteSampleCsv(folder.dir / "held_out.csv", nominal, SkinTouchColumns(), sim.held_out, comment + " (true angles)");
  const double rate = sim.attempts ? static_cast<double>(sim.successes) / sim.attempts : 0.0;
  nlohmann::json out = {
      {"kind", "skin_touch"},
      {"description", "Simulated self-touch of " + nominal.name + " (seed 000 protocol)"},
      {"touched_chain", nominal.chains[nominal.JointAttachment(nominal.JointIndex(o.touched_link)).chain].name},
      {"touched_link", o.touched_link},
      {"touching_chain", TouchingChain(nominal, o.touching_frame)},
      {"touching_frame", o.touching_frame},
      {"samples", "samples.csv"},
      {"held_out", "held_out.csv"},
      {"simulation",
       {{"seed", o.seed},
        {"truth_perturbation", {{"length_m", o.length_perturbation_m}, {"angle_rad", o.angle_perturbation_rad}}},
        {"noise",
         {{"encoder_sigma_rad", o.encoder_sigma_rad},
          {"activation_radius_m", o.activation_radius_m},
          {"contact_offset_m", o.contact_offset_m}}},
        {"fixed_variables", o.fixed_variables},
        {"limit_margin_rad", o.limit_margin_rad},
        {"max_normal_angle_rad", o.max_normal_angle_rad},
        {"attempts", sim.attempts},
        {"successes", sim.successes},
        {"success_rate", rate},
        {"mean_normal_angle_rad", sim.mean_normal_angle_rad}}}};
  // The noise as its sources, measured on the inliers (the loader prefers it
  // to the total position_sigma_m): the skin's along and across it, and the
  // encoders'; noise below what any instrument measures (a noise-free
  // simulation) is not stated.
  if (sim.tangent_sigma_m >= plausible::kMinSigma && sim.normal_sigma_m >= plausible::kMinSigma) {
    // With the contact model: how this skin fires (what the simulation drew),
    // from which the loader predicts each touch's contact and its spread.
    out["taxel_noise"] = {{"tangent_sigma_m", sim.tangent_sigma_m},
                          {"normal_sigma_m", sim.normal_sigma_m},
                          {"surface_correction", true},
                          {"activation_radius_m", o.activation_radius_m},
                          {"contact_offset_m", o.contact_offset_m}};
  }
  PutStatedSigma(&out, "encoder_sigma_rad", o.encoder_sigma_rad);
  if (o.outlier_fraction > 0) {
    out["simulation"]["outlier_fraction"] = o.outlier_fraction;
    out["simulation"]["outliers"] = sim.outliers;  // sample indices of the wrong contacts
  }
  PutStatedSigma(&out, "position_sigma_m", sim.position_sigma_m);
  folder.WriteDataset(sim.truth, out);
}

bool ClosedLoopOptions::IsValid(std::string* error) const {
  if (groups < 1 || groups > 10000 || configurations < 1 || configurations > 1000 ||
      max_attempts_per_configuration < 1) {
    *error = "groups must lie in [1, 10000] and configurations in [1, 1000]";
    return false;
  }
  if (!(contact_sigma_m >= 0 && contact_sigma_m <= 0.05)) {
    *error = "contact_sigma_m must lie in [0, 0.05] m";
    return false;
  }
  return true;
}

ClosedLoopSimulation SimulateClosedLoop(const RobotModel& nominal,
                                        const SelfTouchOptions& touch,
                                        const ClosedLoopOptions& loop,
                                        Reporter& reporter) {
  std::mt19937_64 rng(touch.seed);
  ClosedLoopSimulation sim;
  sim.truth = PerturbRobot(nominal, touch.length_perturbation_m, touch.angle_perturbation_rad, &rng);
  const RobotModel& truth = sim.truth;
  const TouchSetup setup = MakeSetup(truth, touch);
  std::normal_distribution<double> encoder(0.0, touch.encoder_sigma_rad), unit(0.0, 1.0);
  double sum_sq = 0;
  int recorded = 0;
  const int max_group_attempts = 20 * loop.groups;
  for (int tries = 0; static_cast<int>(sim.groups.size()) < loop.groups; ++tries) {
    if (tries >= max_group_attempts) {
      throw InputError("closed-loop scenario: only " + std::to_string(sim.groups.size()) + " of " +
                       std::to_string(loop.groups) + " contacts could be held in " +
                       std::to_string(loop.configurations) + " configurations each");
    }
    ThrowIfInterrupted("simulating closed-loop contacts");
    const Taxel& target = setup.RandomTaxel(&rng);
    ClosedLoopGroup g;
    g.taxel = target.id;
    g.contact = DrawContact(target, touch, &rng);
    std::vector<int> activated;
    for (const Taxel* t : setup.taxels) {
      if ((t->position - g.contact).norm() < touch.activation_radius_m) activated.push_back(t->id);
    }
    g.taxel_mean = MeanTaxelPosition(truth, activated);
    const int budget = loop.configurations * loop.max_attempts_per_configuration;
    for (int a = 0; a < budget && static_cast<int>(g.q.size()) < loop.configurations; ++a) {
      ++sim.attempts;
      const Eigen::Vector3d held = g.contact + loop.contact_sigma_m * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      const SelfTouchSolution sol = SolveSelfTouch(truth, setup, {held, target.normal}, setup.RandomStart(&rng), touch);
      if (!sol.success) continue;
      std::vector<double> q = NoisyAngles(truth, sol.q, &encoder, &rng);
      sum_sq += (setup.path.Evaluate(truth, q.data()).topRightCorner<3, 1>() - g.contact).squaredNorm();
      ++recorded;
      g.q.push_back(std::move(q));
    }
    if (static_cast<int>(g.q.size()) < loop.configurations) continue;  // a contact the arms cannot hold so often
    sim.groups.push_back(std::move(g));
    reporter.Progress("  contact " + std::to_string(sim.groups.size()) + "/" + std::to_string(loop.groups) +
                      " held in " + std::to_string(loop.configurations) + " configurations");
  }
  if (recorded > 0) sim.position_sigma_m = std::sqrt(sum_sq / (3.0 * recorded));
  // Held-out configurations: further self-touches, true angles.
  while (static_cast<int>(sim.held_out.size()) < touch.num_held_out) {
    ThrowIfInterrupted("simulating closed-loop contacts");
    ++sim.attempts;
    const TouchAttempt attempt = TryTouch(truth, setup, touch, &rng);
    if (attempt.sol.success) sim.held_out.push_back(attempt.sol.q);
  }
  return sim;
}

}  // namespace calib
