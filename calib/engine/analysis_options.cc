#include "calib/engine/analysis_options.h"

namespace calib {

const NameTable<ColumnScaling>& ColumnScalingNames() {
  static const NameTable<ColumnScaling> names = {{ColumnScaling::kColumnNorm, "column_norm"},
                                                 {ColumnScaling::kPriorSigma, "prior_sigma"}};
  return names;
}

bool AnalysisOptions::IsValid(std::string* error) const {
  if (!(rank_tolerance > 0 && rank_tolerance < 1) || !(weak_threshold > 0 && weak_threshold < 1) ||
      !(coefficient_cutoff >= 0 && coefficient_cutoff < 1)) {
    *error = "rank_tolerance, weak_threshold and coefficient_cutoff must lie in (0, 1)";
    return false;
  }
  if (!(weak_threshold > rank_tolerance)) {
    *error = "weak_threshold must lie above rank_tolerance";
    return false;
  }
  return true;
}

}  // namespace calib
