#include "calib/engine/calibration_problem.h"

#include <algorithm>
#include <cstdio>
#include <random>

#include "datasets/io/csv.h"
#include "datasets/io/sample_io.h"
#include "models/kinematic_path.h"

#include "models/base/errors.h"

namespace calib {

const NameTable<ValidationMethod>& ValidationMethodNames() {
  static const NameTable<ValidationMethod> names = {{ValidationMethod::kNone, ""},
                                                    {ValidationMethod::kSplit, "split"},
                                                    {ValidationMethod::kCrossValidation, "cross_validation"}};
  return names;
}

CalibrationProblem MakeProblem(std::shared_ptr<const RobotModel> model, std::vector<Dataset> datasets) {
  CalibrationProblem p;
  p.model = std::move(model);
  p.layout = ParameterLayout(*p.model);
  p.initial = p.model->Values();
  for (const Dataset& d : datasets) {
    p.own_first.push_back(p.layout.size());
    const std::vector<BlockInfo> own = d.builder->OwnBlocks();
    const ParameterValues init = d.builder->OwnInitialValues();
    for (size_t k = 0; k < own.size(); ++k) {
      if (p.layout.Find(own[k].name) >= 0) {
        throw InputError("dataset '" + d.spec.name + "': a parameter block named '" + own[k].name +
                         "' exists already (give the dataset's planes or points other names)");
      }
      p.layout.Add(own[k]);
      p.initial.push_back(init.at(k));
    }
  }
  p.datasets = std::move(datasets);
  p.parameters = ParameterSet(p.layout);
  p.setup.assign(p.layout.size(), false);
  for (int b = p.layout.num_model_blocks(); b < p.layout.size(); ++b) p.setup[b] = true;
  for (const Dataset& d : p.datasets) {
    const KinematicPath* path = d.builder->MeasuredPath();
    if (!path) continue;
    for (int f : {path->from_frame(), path->to_frame()}) {
      if (f >= 0) MarkSetupFrame(&p, f);
    }
  }
  return p;
}

void MarkSetupFrame(CalibrationProblem* p, int frame) {
  p->setup[p->model->TranslationBlock(frame)] = true;
  p->setup[p->model->RotationBlock(frame)] = true;
}

namespace {

template <typename Values, typename View>
View MakeView(const CalibrationProblem& p, int d, Values* values) {
  View v;
  for (int b = 0; b < p.layout.num_model_blocks(); ++b) v.model.push_back((*values)[b].data());
  const int n = static_cast<int>(p.datasets[d].builder->OwnBlocks().size());
  for (int k = 0; k < n; ++k) v.own.push_back((*values)[p.own_first[d] + k].data());
  return v;
}

}  // namespace

ConstBlocks DatasetView(const CalibrationProblem& p, int d, const ParameterValues& values) {
  return MakeView<const ParameterValues, ConstBlocks>(p, d, &values);
}

MutableBlocks DatasetView(const CalibrationProblem& p, int d, ParameterValues* values) {
  return MakeView<ParameterValues, MutableBlocks>(p, d, values);
}

RobotModel ModelWithValues(const CalibrationProblem& p, const ParameterValues& values) {
  RobotModel m = *p.model;
  m.SetValues(values);
  return m;
}

std::optional<ParameterValues> TruthValues(const CalibrationProblem& p) {
  for (const Dataset& d : p.datasets) {
    if (!d.truth) continue;
    ParameterValues t = d.truth->Values();
    for (size_t e = 0; e < p.datasets.size(); ++e) {
      const int n = static_cast<int>(p.datasets[e].builder->OwnBlocks().size());
      for (int k = 0; k < n; ++k) {
        const ParameterValues& own = p.datasets[e].own_truth;
        t.push_back(k < static_cast<int>(own.size()) ? own[k] : p.initial[p.own_first[e] + k]);
      }
    }
    return t;
  }
  return std::nullopt;
}

std::string WhereOf(const CalibrationProblem& p) { return p.file.empty() ? p.name : p.file.string(); }

std::vector<std::vector<double>> WorkspaceConfigurations(const CalibrationProblem& p, std::string* source) {
  const WorkspaceOptions& w = p.workspace;
  const RobotModel& model = *p.model;
  if (!w.file.empty()) {
    // Every joint a dataset measures along must be given (no silent zeros).
    std::vector<int> required;
    for (const Dataset& d : p.datasets) {
      const KinematicPath* path = d.builder->MeasuredPath();
      if (!path) continue;
      for (int v : path->Variables()) {
        if (std::find(required.begin(), required.end(), v) == required.end()) required.push_back(v);
      }
    }
    const JointRows rows = ReadJointRows(ReadCsv(w.file), model, required, {});
    *source = std::to_string(rows.q.size()) + " configurations from " + w.file.string();
    return rows.q;
  }
  std::mt19937_64 rng(w.seed);
  std::shared_ptr<const KinematicPath> to_frame;
  if (!w.frame.empty()) to_frame = FramePath(model, "root", w.frame);
  std::vector<std::vector<double>> out;
  long attempts = 0;
  while (static_cast<int>(out.size()) < w.configurations) {
    if (++attempts > 1000L * w.configurations) {
      throw InputError(WhereOf(p) + ": workspace: too few configurations put frame '" + w.frame +
                       "' inside the box: widen workspace.min / workspace.max");
    }
    std::vector<double> q(model.variables.size());
    for (size_t v = 0; v < q.size(); ++v) {
      const Variable& var = model.variables[v];
      const double margin = std::min(w.margin_rad, 0.25 * (var.upper - var.lower));
      q[v] = std::uniform_real_distribution<double>(var.lower + margin, var.upper - margin)(rng);
    }
    if (to_frame) {
      const Eigen::Vector3d x = to_frame->Evaluate(p.initial, q.data()).topRightCorner<3, 1>();
      bool inside = true;
      for (int i = 0; i < 3; ++i) inside &= x[i] >= w.box_min[i] && x[i] <= w.box_max[i];
      if (!inside) continue;
    }
    out.push_back(q);
  }
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%d configurations drawn uniformly within the joint limits%s (seed %llu)%s",
                w.configurations,
                w.margin_rad > 0 ? (" less " + FormatNumber(w.margin_rad, "%.3g") + " rad").c_str() : "",
                static_cast<unsigned long long>(w.seed),
                w.frame.empty() ? "" : (", frame " + w.frame + " inside the box").c_str());
  *source = line;
  return out;
}

}  // namespace calib
