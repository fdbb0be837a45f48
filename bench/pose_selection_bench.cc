// Held-out error against the number of poses N, for poses chosen by
// `calib select-poses` (O1, O3) and for random subsets, on the seed-1 problem:
// each subset is calibrated from the nominal values (48 parameters, the
// dependent one fixed) and evaluated on the dataset's held-out touches against
// the simulated truth.
//   build/bin/pose_selection_bench [--job FILE] [--random 5] [--counts 15,20,30,50,80]
#include <gflags/gflags.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>

#include "bench/program.h"
#include "calib/analysis/analysis.h"
#include "calib/analysis/pose_selection.h"
#include "calib/engine/job.h"
#include "calib/engine/metrics.h"
#include "models/base/errors.h"

DEFINE_string(job, "examples/seed1/exp1.json", "Job with one dataset that has a truth and held-out touches.");
DEFINE_int32(random, 5, "Random subsets per N.");
DEFINE_string(counts, "15,20,30,50,80,150", "Comma-separated N values.");
DEFINE_string(criteria, "O1,O3", "Selection criteria to compare.");

namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

// Calibrates the subset (in memory) and returns the held-out mean error [m].
double HeldOut(const calib::CalibrationProblem& problem, const std::vector<int>& subset) {
  calib::CalibrationProblem sub = calib::SubsetProblem(problem, subset);
  sub.auto_fix = true;
  const calib::AnalyzedRun run = calib::RunAndAnalyze(sub, calib::SilentReporter(), /*warn=*/false);
  if (run.run.best < 0) return -1;
  return run.run.trials[run.run.best].after.held_out.mean_m;
}

}  // namespace

int main(int argc, char** argv) {
  calib::bench::StartProgram(&argc, &argv);
  try {
    const calib::CalibrationProblem problem = calib::LoadJob(FLAGS_job, calib::SilentReporter());
    int n = 0;
    const std::vector<Eigen::MatrixXd> blocks = calib::SampleBlocks(problem, &n);
    std::printf(
        "Held-out mean error [mm] after calibrating on N poses (%zu candidates, %d identifiable parameters)\n\n",
        blocks.size(),
        n);
    std::printf("| N | random (mean ± std of %d) |", FLAGS_random);
    const std::vector<std::string> criteria = Split(FLAGS_criteria);
    for (const std::string& c : criteria) std::printf(" selected %s |", c.c_str());
    std::printf("\n|---|---|");
    for (size_t i = 0; i < criteria.size(); ++i) std::printf("---|");
    std::printf("\n");
    std::mt19937_64 rng(11);
    for (const std::string& count : Split(FLAGS_counts)) {
      const int N = std::stoi(count);
      std::vector<double> random;
      for (int r = 0; r < FLAGS_random; ++r) {
        std::vector<int> all(blocks.size());
        for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
        std::shuffle(all.begin(), all.end(), rng);
        all.resize(N);
        std::sort(all.begin(), all.end());
        const double e = HeldOut(problem, all);
        if (e >= 0) random.push_back(e * 1e3);
      }
      double mean = 0, sd = 0;
      calib::MeanStd(random, &mean, &sd);
      std::printf("| %d | %.3f ± %.3f |", N, mean, sd);
      for (const std::string& c : criteria) {
        calib::PoseSelectionOptions o;
        o.count = N;
        o.criterion = *calib::PoseCriterionNames().Find(c);
        const calib::PoseSelection sel = calib::SelectPoses(blocks, o);
        std::printf(" %.3f |", HeldOut(problem, sel.indices) * 1e3);
      }
      std::printf("\n");
      std::fflush(stdout);
    }
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
