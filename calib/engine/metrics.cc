#include "calib/engine/metrics.h"

#include <algorithm>
#include <cmath>

namespace calib {

ErrorStats ComputeStats(std::vector<double> e) {
  ErrorStats s;
  s.count = static_cast<int>(e.size());
  if (e.empty()) return s;
  double sum = 0, sum_sq = 0;
  for (double x : e) {
    sum += x;
    sum_sq += x * x;
    s.max_m = std::max(s.max_m, x);
  }
  s.mean_m = sum / e.size();
  s.rms_m = std::sqrt(sum_sq / e.size());
  s.std_m = e.size() > 1 ? std::sqrt(std::max(0.0, (sum_sq - sum * s.mean_m) / (e.size() - 1))) : 0;
  std::sort(e.begin(), e.end());
  const size_t n = e.size();
  s.median_m = n % 2 ? e[n / 2] : 0.5 * (e[n / 2 - 1] + e[n / 2]);
  return s;
}

nlohmann::json ToJson(const ErrorStats& s) {
  return {{"count", s.count},
          {"mean_m", s.mean_m},
          {"rms_m", s.rms_m},
          {"median_m", s.median_m},
          {"max_m", s.max_m},
          {"std_m", s.std_m}};
}

void MeanStd(const std::vector<double>& x, double* mean, double* std) {
  double sum = 0, sum_sq = 0;
  for (double v : x) sum += v;
  *mean = x.empty() ? 0 : sum / x.size();
  for (double v : x) sum_sq += (v - *mean) * (v - *mean);
  *std = x.size() > 1 ? std::sqrt(sum_sq / (x.size() - 1)) : 0;
}

}  // namespace calib
