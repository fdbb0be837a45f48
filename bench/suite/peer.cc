#include "bench/suite/peer.h"

#include "models/base/errors.h"
#include "problems/point/point_kind.h"

namespace calib::bench {
namespace {

nlohmann::json Matrix(const Eigen::Matrix4d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

}  // namespace

nlohmann::json ExportForPeer(const CalibrationProblem& p) {
  if (p.datasets.size() != 1) throw InputError(p.file.string() + ": the peer takes one dataset");
  const auto* builder = dynamic_cast<const PointPathBuilder*>(p.datasets[0].builder.get());
  if (!builder) throw InputError(p.file.string() + ": the peer takes a point-path dataset");
  const KinematicPath& path = builder->kinematic_path();
  nlohmann::json steps = nlohmann::json::array();
  std::vector<const double*> values;
  for (int b : path.blocks()) values.push_back(p.initial[b].data());
  for (const PathStep& s : path.steps()) {
    if (s.kind == PathStep::kFixed) {
      steps.push_back({{"kind", "fixed"}, {"matrix", Matrix(s.fixed)}});
    } else if (s.kind == PathStep::kLink) {
      const std::vector<double>& dh = p.initial[s.block];
      std::vector<bool> free(p.parameters.free[s.block].begin(), p.parameters.free[s.block].end());
      steps.push_back(
          {{"kind", "link"}, {"reversed", s.reversed}, {"dh", dh}, {"variable", s.local_variable}, {"free", free}});
    } else {
      if (p.parameters.AnyFree(s.block) || p.parameters.AnyFree(s.block + 1)) {
        throw InputError(p.file.string() + ": the peer holds frames fixed; free DH values only");
      }
      steps.push_back(
          {{"kind", "frame"}, {"matrix", Matrix(path.StepTransform<double>(s, values.data(), nullptr, true))}});
    }
  }
  for (int b = p.layout.num_model_blocks(); b < p.layout.size(); ++b) {
    if (p.parameters.AnyFree(b)) throw InputError(p.file.string() + ": the peer takes no dataset-own values");
  }
  nlohmann::json q = nlohmann::json::array(), target = nlohmann::json::array(), whitening = nlohmann::json::array();
  for (size_t i = 0; i < builder->samples().size(); ++i) {
    const PointSample& s = builder->samples()[i];
    q.push_back(path.LocalAngles(s.q));
    target.push_back({s.target[0], s.target[1], s.target[2]});
    const Eigen::MatrixXd W = builder->ResidualToMetres(static_cast<int>(i)).inverse();
    nlohmann::json w = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) w.push_back({W(r, 0), W(r, 1), W(r, 2)});
    whitening.push_back(w);
  }
  return {{"steps", steps},
          {"q", q},
          {"target", target},
          {"whitening", whitening},
          {"solver",
           {{"function_tolerance", p.solver.function_tolerance},
            {"parameter_tolerance", p.solver.parameter_tolerance},
            {"gradient_tolerance", p.solver.gradient_tolerance},
            {"max_evaluations", nullptr}}}};
}

}  // namespace calib::bench
