// `calib select-poses JOB.json --count N --out DIR`: the N samples of the job's
// dataset that maximise an observability index (calib/analysis/pose_selection.h),
// written as a dataset of their own.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calib/analysis/pose_selection.h"
#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/engine/job.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"
#include "models/base/errors.h"

DEFINE_int32(count, 30, "select-poses: the number of samples N to choose.");
DEFINE_string(criterion,
              "O1",
              "select-poses: the observability index to maximise: O1 (D-optimal), O3 (E-optimal), O4 (noise "
              "amplification).");

namespace calib::cli {
namespace {

constexpr const char* kSelectPosesUsage =
    "calib select-poses JOB.json --out DIR [--count N] [--criterion O1|O3|O4] [--quiet]";

// --count (checked before the job loads) and --criterion.
calib::PoseSelectionOptions PoseSelectionFromFlags() {
  calib::PoseSelectionOptions o;
  o.count = FLAGS_count;
  const std::optional<calib::PoseCriterion> criterion = calib::PoseCriterionNames().Find(FLAGS_criterion);
  if (!criterion) throw calib::InputError("--criterion must be O1, O3 or O4, got '" + FLAGS_criterion + "'");
  o.criterion = *criterion;
  return o;
}

// The terminal's line, also the description of the selected dataset.
std::string Summary(const calib::PoseSelectionOptions& o, size_t candidates, const calib::PoseSelection& sel) {
  char summary[512];
  std::snprintf(summary,
                sizeof summary,
                "%s of %d poses: all %zu samples %.5g; random %d (mean of %d) %.5g; greedy %.5g; after %d exchanges "
                "in %d passes %.5g",
                calib::PoseCriterionNames().Name(o.criterion),
                o.count,
                candidates,
                sel.index_all,
                o.count,
                o.random_subsets,
                sel.index_random,
                sel.index_greedy,
                sel.exchanges,
                sel.passes,
                sel.index_after);
  return summary;
}

// selection.json: the chosen samples and the index at each stage.
nlohmann::json SelectionReport(const std::string& job_file,
                               const calib::PoseSelectionOptions& o,
                               size_t candidates,
                               const calib::PoseSelection& sel) {
  return {{"job", job_file},
          {"criterion", calib::PoseCriterionNames().Name(o.criterion)},
          {"count", o.count},
          {"num_candidates", candidates},
          {"num_parameters", sel.num_parameters},
          {"indices", sel.indices},
          {"index",
           {{"all_samples", sel.index_all},
            {"random_mean", sel.index_random},
            {"random_subsets", o.random_subsets},
            {"greedy", sel.index_greedy},
            {"after_exchange", sel.index_after}}},
          {"exchanges", sel.exchanges},
          {"passes", sel.passes}};
}

int SelectPosesCommand(const std::vector<std::string>& args) {
  RequireRange("count", FLAGS_count, 1, 1000000, "");
  const calib::PoseSelectionOptions o = PoseSelectionFromFlags();  // a bad --criterion before any work
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::OutputFolder out(FLAGS_out, "select-poses", /*dataset=*/true);
  int n = 0;
  const std::vector<Eigen::MatrixXd> blocks = calib::SampleBlocks(job, &n);
  std::string error;
  if (!o.IsValid(static_cast<int>(blocks.size()), &error)) throw calib::InputError(error);
  reporter.Progress("selecting " + std::to_string(o.count) + " of " + std::to_string(blocks.size()) + " samples by " +
                    calib::PoseCriterionNames().Name(o.criterion) + " over " + std::to_string(n) +
                    " identifiable parameters");
  const calib::PoseSelection sel = calib::SelectPoses(blocks, o);
  const std::string summary = Summary(o, blocks.size(), sel);
  out.Write([&](const std::filesystem::path& dir) {
    const std::string description = std::string("Selected by calib select-poses from ") + args[0] + ": " + summary;
    job.datasets[0].write_subset(*job.model, sel.indices, dir, description);
    calib::WriteJsonFile(dir / "selection.json", SelectionReport(args[0], o, blocks.size(), sel));
  });
  PrintNotes(out.notes());
  std::printf("%s\nwrote %s/{dataset.json,samples.csv,selection.json}\n", summary.c_str(), out.path().c_str());
  return 0;
}

const bool kSelectPosesRegistered =
    RegisterCommand("select-poses",
                    {kSelectPosesUsage,
                     "Choose N of the job's dataset samples that maximise an observability index of the "
                     "identifiable parameters (greedy addition, then exchange; determinant-lemma and "
                     "Woodbury updates for O1). Writes the subset as a dataset (DIR/dataset.json, "
                     "samples.csv) and DIR/selection.json with the index of all samples, of random "
                     "subsets, after greedy and after exchange.",
                     {"out", "quiet", "count", "criterion"},
                     SelectPosesCommand,
                     Arguments{1, 1, "job file (JOB.json)", {kOutFolder}}});

}  // namespace
}  // namespace calib::cli
