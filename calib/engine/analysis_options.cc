#include "calib/engine/analysis_options.h"

namespace calib {

bool AnalysisOptions::IsValid(std::string* error) const {
  if (scaling != "column_norm" && scaling != "prior_sigma") {
    *error = "scaling must be column_norm or prior_sigma";
    return false;
  }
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
