// Open loop against closed loop (seed 000's announced comparison), on one
// simulated iCub (seed 1: the bundled skin-touch and closed-loop datasets
// share their true robot): the self-touch chain calibrated from skin touches
// whose taxel positions are known (open), from contacts held while the arms
// move whose points are unknown (closed: 30 contacts x 10 configurations), the
// same with CAD priors (5 mm, 2 degrees on every DH value), with the contacts
// taken as known at the activated taxels' mean, and the mix of both, with the
// same number of samples where the rows say so. Per case: free parameters,
// rank, what the analysis cannot see, the weakest identifiable direction,
// O1, the fit, the held-out error against the truth, the variance factor and
// the solver's diagnosis.
//   build/bin/closed_loop_study
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench/program.h"
#include "calib/analysis/analysis.h"
#include "calib/engine/calibration_problem.h"
#include "calib/engine/job.h"
#include "calib/engine/parameters.h"
#include "calib/engine/solve.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "models/base/errors.h"
#include "problems/closed_loop/closed_loop_kind.h"

namespace {

using namespace calib;

const std::vector<std::string>& kChain = IcubSelfTouchJoints();

// Both bundled datasets, loaded once through a job.
const CalibrationProblem& Both() {
  static const CalibrationProblem p = [] {
    const std::string src = CALIB_SOURCE_DIR;
    const nlohmann::json job = {
        {"robot", src + "/models/robots/icub_v1.json"},
        {"datasets",
         {{{"name", "open"}, {"kind", "skin_touch"}, {"path", src + "/datasets/data/icub_selftouch/dataset.json"}},
          {{"name", "closed"},
           {"kind", "closed_loop"},
           {"path", src + "/datasets/data/icub_closed_loop/dataset.json"}}}},
        {"parameters", {{"free", kChain}}}};
    const std::filesystem::path file = std::filesystem::temp_directory_path() / "closed_loop_study_job.json";
    std::ofstream(file) << job.dump();
    CalibrationProblem loaded = LoadJob(file, SilentReporter());
    std::filesystem::remove(file);
    return loaded;
  }();
  return p;
}

// A dataset of `d`'s kind with its first `count` samples (closed loop: whole
// groups) and, when `known`, its contacts taken as known.
Dataset Take(const Dataset& d, int count, bool known = false) {
  Dataset out = d;
  std::vector<int> first(count);
  for (int i = 0; i < count; ++i) first[i] = i;
  std::shared_ptr<ProblemBuilder> b = d.builder->Subset(first);
  if (known) {
    const auto* c = dynamic_cast<const ClosedLoopBuilder*>(b.get());
    std::vector<ContactGroup> groups = c->measurement().groups;
    for (ContactGroup& g : groups) g.known = true;
    b = MakeClosedLoopBuilder(c->shared_path(), groups, c->samples(), LossOptions());
  }
  out.builder = b;
  out.own_truth.resize(std::min(out.own_truth.size(), b->OwnBlocks().size()));
  return out;
}

double Reach(const RobotModel& m) {
  double sum = 0;
  for (const std::string& j : kChain) {
    const Joint& joint = m.joints[m.JointIndex(j)];
    sum += std::hypot(joint.p[kDhA], joint.p[kDhD]);
  }
  return sum;
}
double TruthReach(const CalibrationProblem& p) { return Reach(*p.datasets[0].truth); }
double NominalReach(const CalibrationProblem& p) { return Reach(*p.model); }

struct Case {
  std::string name;
  std::vector<Dataset> datasets;
  bool hold_touched = false;  // the touched link: the unknown contacts' gauge
  bool priors = false;
};

void Report(const Case& c) {
  const CalibrationProblem& both = Both();
  CalibrationProblem p = MakeProblem(both.model, c.datasets);
  p.name = c.name;
  p.auto_fix = true;
  p.solver = both.solver;
  for (const std::string& j : kChain) {
    if (c.hold_touched && j == "l_wrist_prosup") continue;
    for (const Coordinate& k : MatchParameters(p.layout, j)) {
      p.parameters.free[k.block][k.index] = true;
      if (c.priors) {
        p.parameters.prior[k.block][k.index].active = true;
        p.parameters.prior[k.block][k.index].mean = p.initial[k.block][k.index];
        p.parameters.prior[k.block][k.index].sigma = k.length ? 0.005 : 2 * M_PI / 180;
      }
    }
  }
  const AnalyzedRun run = RunAndAnalyze(p, SilentReporter(), false);
  const Identifiability& id = run.at_solution.identifiability;
  const int samples = [&] {
    int n = 0;
    for (const Dataset& d : c.datasets) n += d.builder->num_samples();
    return n;
  }();
  double weakest = 0;
  if (id.rank > 0 && id.singular_values.size() > 0) weakest = id.singular_values[id.rank - 1] / id.singular_values[0];
  if (run.run.best < 0) {
    std::printf("| %s | %d | %d | – | – | – | – | no start converged | – | – | – | – |\n",
                c.name.c_str(),
                samples,
                p.parameters.NumFree());
    return;
  }
  const TrialResult& t = run.run.trials[run.run.best];
  // The chain's size: sum over its links of sqrt(a^2 + d^2).
  auto reach = [&](const ParameterValues& v) {
    double sum = 0;
    for (const std::string& j : kChain) {
      const std::vector<double>& dh = v[p.layout.Find(j)];
      sum += std::hypot(dh[kDhA], dh[kDhD]);
    }
    return sum;
  };
  std::printf("| %s | %d | %zu | %d | %zu | %.1e | %.3g | %.2f | %.2f → %.2f | %.3f | %.3f | %s |\n",
              c.name.c_str(),
              samples,
              id.columns.size(),
              id.rank,
              run.auto_fixed.size(),
              weakest,
              id.observability_base.O1,
              t.after.all.mean_m * 1e3,
              t.before.held_out.mean_m * 1e3,
              t.after.held_out.mean_m * 1e3,
              t.variance_factor,
              reach(t.final),
              t.diagnosis.empty() ? "–" : t.diagnosis.substr(0, t.diagnosis.find(':')).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  calib::bench::StartProgram(&argc, &argv, "closed_loop_study: open loop against closed loop on one simulated iCub");
  try {
    const CalibrationProblem& both = Both();
    const Dataset& open = both.datasets[0];
    const Dataset& closed = both.datasets[1];
    std::printf(
        "| case | samples | free | rank | auto-fixed | weakest σ/σ₁ | O1 (identifiable) | fit mean [mm] | held-out "
        "[mm] before → after | variance factor | Σ link length [m] | diagnosis |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::printf("(truth: Σ link length %.3f m, nominal %.3f m)\n\n", TruthReach(both), NominalReach(both));
    Report({"open: 300 skin touches (taxels known)", {Take(open, 300)}, false, false});
    Report({"closed: 30 contacts x 10 (touched link free)", {Take(closed, 300)}, false, false});
    Report({"closed: 30 contacts x 10 (touched link held)", {Take(closed, 300)}, true, false});
    Report({"closed, CAD priors (5 mm, 2°)", {Take(closed, 300)}, true, true});
    Report({"closed, contacts known (taxel means)", {Take(closed, 300, true)}, false, false});
    Report({"mix: 150 open + 150 closed (15 contacts)", {Take(open, 150), Take(closed, 150)}, false, false});
    Report({"mix: 300 open + 300 closed", {Take(open, 300), Take(closed, 300)}, false, false});
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
