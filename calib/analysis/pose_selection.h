// Pose selection for calibration experiments: choose N of a dataset's
// samples that maximise an observability index of the identifiable
// parameters, by greedy addition then pairwise exchange (DETMAX, Mitchell 1974;
// Sun & Hollerbach 2008), with determinant-lemma and Woodbury updates for O1.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "models/base/name_table.h"

namespace calib {

// What a choice of poses maximises: an observability index of the
// identifiable parameters, O1 (D-optimal), O3 (E-optimal), O4 (noise
// amplification), or (planning only) the predicted accuracy itself.
enum class PoseCriterion { kO1, kO3, kO4, kAccuracy };
// O1 | O3 | O4 | accuracy
const NameTable<PoseCriterion>& PoseCriterionNames();

struct PoseSelectionOptions {
  int count = 30;  // N
  PoseCriterion criterion = PoseCriterion::kO1;  // an index: O1, O3 or O4
  int max_exchange_passes = 20;
  int random_subsets = 20;  // for the random baseline
  uint64_t seed = 1;
  bool IsValid(int num_samples, std::string* error) const;
};

struct PoseSelection {
  std::vector<int> indices;                      // chosen samples (dataset order), sorted
  int num_parameters = 0;                        // identifiable parameters the index is computed on
  double index_all = 0;                          // the criterion on every sample
  double index_random = 0;                       // mean over random subsets of N
  std::vector<std::vector<int>> random_choices;  // those subsets
  double index_greedy = 0;                       // after greedy addition
  double index_after = 0;                        // after exchange
  int exchanges = 0;
  int passes = 0;
};

// Per-sample blocks of the scaled identification Jacobian (base parameters,
// columns scaled by the full data's column norms) of the job's single dataset
// at its initial values. The problem of a subset of the samples is
// SubsetProblem(problem, indices).
std::vector<Eigen::MatrixXd> SampleBlocks(const CalibrationProblem& problem, int* num_parameters);

// Observability index of the information matrix M = sum G_k^T G_k of `n_poses` poses.
double PoseIndex(const Eigen::MatrixXd& M, PoseCriterion criterion, int n_poses);

PoseSelection SelectPoses(const std::vector<Eigen::MatrixXd>& blocks, const PoseSelectionOptions& options);

// The problem restricted to the samples `indices` of its single dataset (in
// memory: the dataset's truth and held-out set are kept).
CalibrationProblem SubsetProblem(const CalibrationProblem& problem, const std::vector<int>& indices);

}  // namespace calib
