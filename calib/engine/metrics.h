// Error statistics people read first: mean, RMS, median and max of per-sample
// Euclidean errors [m].
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

namespace calib {

struct ErrorStats {
  int count = 0;
  double mean_m = 0, rms_m = 0, median_m = 0, max_m = 0, std_m = 0;
};

ErrorStats ComputeStats(std::vector<double> errors);
nlohmann::json ToJson(const ErrorStats& s);

// Mean and sample standard deviation of a list (0 std for one value).
void MeanStd(const std::vector<double>& x, double* mean, double* std);

}  // namespace calib
