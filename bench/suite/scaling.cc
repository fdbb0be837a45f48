#include "bench/suite/scaling.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "calib/engine/assembly.h"
#include "calib/engine/solve.h"
#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "problems/position/position_builder.h"

namespace calib::bench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// The joints each set frees and the fingertips it measures.
struct SetDefinition {
  std::vector<std::string> frames, joints;
};

SetDefinition Definition(const std::string& set) {
  // The right arm, shoulder to wrist: the self-touch chain from the right
  // shoulder on.
  const std::vector<std::string>& chain = IcubSelfTouchJoints();
  const std::vector<std::string> right(std::find(chain.begin(), chain.end(), "r_shoulder_pitch"), chain.end());
  std::vector<std::string> left;
  for (const std::string& j : right) left.push_back("l" + j.substr(1));
  SetDefinition d;
  if (set == "right_arm") {
    d.frames = {"r_index_tip"};
    d.joints = right;
    return d;
  }
  d.frames = {"r_index_tip", "l_index_tip"};
  d.joints = right;
  d.joints.insert(d.joints.end(), left.begin(), left.end());
  if (set == "both_arms") return d;
  if (set != "upper_body") throw std::invalid_argument("unknown scaling set '" + set + "'");
  for (const char* j : {"torso_pitch", "torso_roll", "l_torso_yaw", "r_torso_yaw"}) d.joints.push_back(j);
  return d;
}

double RmsTipError(const CalibrationProblem& p,
                   const ParameterValues& values,
                   const RobotModel& truth,
                   const std::vector<std::vector<double>>& configurations) {
  double sum = 0;
  int n = 0;
  for (const Dataset& d : p.datasets) {
    const auto* b = dynamic_cast<const PointPathBuilder*>(d.builder.get());
    for (const std::vector<double>& q : configurations) {
      const Eigen::Vector3d x = b->kinematic_path().Evaluate(values, q.data()).topRightCorner<3, 1>();
      const Eigen::Vector3d t = b->kinematic_path().Evaluate(truth, q.data()).topRightCorner<3, 1>();
      sum += (x - t).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

}  // namespace

const std::vector<std::string>& ScalingSets() {
  static const std::vector<std::string> sets = {"right_arm", "both_arms", "upper_body"};
  return sets;
}

ScalingResult RunScalingCase(const std::string& set, int samples, const std::string& source_dir) {
  const SetDefinition def = Definition(set);
  auto nominal = std::make_shared<RobotModel>(LoadRobotModel(source_dir + "/models/robots/icub_v1.json"));
  std::mt19937_64 rng(2026);
  // The truth differs in the set's own joints only, so that the free
  // parameters can describe it (the torso of the one- and two-arm sets stays
  // nominal, as does every fixed joint).
  RobotModel truth = *nominal;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const std::string& name : def.joints) {
    Joint& j = truth.joints.at(truth.JointIndex(name));
    PerturbJoint(0.002, M_PI / 180, [&](double x) { return x * u(rng); }, &j);
  }
  const double sigma = 1e-4;  // a tracker's 0.1 mm
  std::normal_distribution<double> noise(0.0, sigma);
  auto random_q = [&] {
    std::vector<double> q;
    for (const Variable& v : nominal->variables)
      q.push_back(std::uniform_real_distribution<double>(v.lower, v.upper)(rng));
    return q;
  };
  std::vector<Dataset> datasets;
  const int per_frame = samples / static_cast<int>(def.frames.size());
  for (const std::string& frame : def.frames) {
    const auto path = FramePath(*nominal, "root", frame);
    std::vector<PointSample> data(per_frame);
    for (PointSample& s : data) {
      s.q = random_q();
      s.target = path->Evaluate(truth, s.q.data()).topRightCorner<3, 1>();
      for (int i = 0; i < 3; ++i) s.target[i] += noise(rng);
      s.noise = NoiseModel::Isotropic(sigma);
    }
    datasets.push_back(InMemoryDataset(frame, MakePositionBuilder(*nominal, frame, "root", std::move(data))));
  }
  CalibrationProblem problem = MakeProblem(nominal, std::move(datasets));
  for (const std::string& j : def.joints) {
    for (const Coordinate& c : MatchParameters(problem.layout, j)) problem.parameters.free[c.block][c.index] = true;
  }
  problem.solver.linear_solver = LinearSolver::kDenseNormalCholesky;
  std::vector<std::vector<double>> held_out(200);
  for (auto& q : held_out) q = random_q();

  ScalingResult r;
  r.set = set;
  r.samples = per_frame * static_cast<int>(def.frames.size());
  r.parameters = problem.parameters.NumFree();
  ParameterValues values = problem.initial;
  r.rms_error_before_m = RmsTipError(problem, values, truth, held_out);
  const auto start = Clock::now();
  Assembly assembly = Assemble(problem, problem.parameters, &values);
  r.build_s = Seconds(start);
  r.residuals = assembly.problem->NumResiduals();
  ceres::Solver::Summary summary;
  ceres::Solve(ToCeresOptions(problem.solver), assembly.problem.get(), &summary);
  r.solve_s = summary.total_time_in_seconds;
  static_cast<SolveSummary&>(r) = Summarize(summary);
  r.rms_error_after_m = RmsTipError(problem, values, truth, held_out);
  return r;
}

nlohmann::json ToJson(const ScalingResult& r) {
  nlohmann::json j = StepsJson(r);
  j.update({{"set", r.set},
            {"samples", r.samples},
            {"residuals", r.residuals},
            {"parameters", r.parameters},
            {"build_s", r.build_s},
            {"solve_s", r.solve_s},
            {"jacobian_s", r.jacobian_s},
            {"rms_error_before_m", r.rms_error_before_m},
            {"rms_error_after_m", r.rms_error_after_m},
            {"peak_rss_kb", r.peak_rss_kb},
            {"process_s", r.process_s}});
  return j;
}

ScalingResult ScalingResultFromJson(const nlohmann::json& j) {
  ScalingResult r;
  r.set = j.at("set");
  r.samples = j.at("samples");
  r.residuals = j.at("residuals");
  r.parameters = j.at("parameters");
  r.build_s = j.at("build_s");
  r.solve_s = j.at("solve_s");
  r.jacobian_s = j.at("jacobian_s");
  r.linear_solver_s = j.at("linear_solver_s");
  r.iterations = j.at("iterations");
  r.jacobian_evaluations = j.at("jacobian_evaluations");
  r.initial_cost = j.at("initial_cost");
  r.final_cost = j.at("final_cost");
  r.termination = j.at("termination");
  r.rms_error_before_m = j.at("rms_error_before_m");
  r.rms_error_after_m = j.at("rms_error_after_m");
  r.peak_rss_kb = j.at("peak_rss_kb");
  r.process_s = j.at("process_s");
  return r;
}

}  // namespace calib::bench
