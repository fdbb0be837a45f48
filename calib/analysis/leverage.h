// What each sample contributes to the information: its leverage, the trace of
// its rows' block of the hat matrix H = U_r U_r^T of the whitened Jacobian
// W^1/2 J on the subspace the data identify (U_r: its first r left singular
// vectors), so that H = W^1/2 J (J^T W J)^+ J^T W^1/2 there. A leverage lies in
// [0, rows of the sample] and the leverages sum to r: a sample near 1 per row
// decides its directions alone (removing it loses them), one near 0 repeats
// what the others say.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "calib/analysis/analysis.h"

namespace calib {

// Per sample 0..num_samples-1, the leverage of the rows of `J` that
// `sample_of_row` gives it, on the first `rank` singular directions of J
// (columns scaled as the caller likes: H does not change with column scales
// at full rank).
std::vector<double> SampleLeverage(const Eigen::MatrixXd& J,
                                   const std::vector<int>& sample_of_row,
                                   int num_samples,
                                   int rank);

// On the identifiable (base) columns of `id`'s scaled Jacobian: they sum to id.rank.
std::vector<double> SampleLeverage(const Identifiability& id);

}  // namespace calib
