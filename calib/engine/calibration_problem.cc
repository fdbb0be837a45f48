#include "calib/engine/calibration_problem.h"

#include "models/base/errors.h"

namespace calib {

bool SolverOptions::IsValid(std::string* error) const {
  if (!(function_tolerance >= 0) || !(gradient_tolerance >= 0) || !(parameter_tolerance >= 0)) {
    *error = "tolerances must be >= 0";
    return false;
  }
  return loss.IsValid(error);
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

}  // namespace calib
