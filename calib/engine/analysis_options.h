// Options of the identifiability analysis (job key "analysis").
#pragma once

#include <string>
#include <vector>

#include "models/base/name_table.h"

namespace calib {

// Column scaling of the whitened Jacobian: column_norm (1/|J_j|) or
// prior_sigma (each parameter's prior sigma; every free value needs one).
enum class ColumnScaling { kColumnNorm, kPriorSigma };
const NameTable<ColumnScaling>& ColumnScalingNames();

struct AnalysisOptions {
  ColumnScaling scaling = ColumnScaling::kColumnNorm;
  double rank_tolerance = 1e-8;      // sigma_i <= tol * sigma_1: not identifiable
  double weak_threshold = 1e-2;      // sigma_i / sigma_1 below this: weakly identifiable
  double coefficient_cutoff = 0.01;  // terms below this fraction of the largest are dropped
  std::vector<std::string> prefer;   // patterns: base-set preference, first listed first
  // > 0: the estimate corrected for its bias, estimated by this many datasets
  // redrawn from it (calib/analysis/bias_correction.h); 0: none.
  int bias_correction_draws = 0;
  bool IsValid(std::string* error) const;
};

}  // namespace calib
