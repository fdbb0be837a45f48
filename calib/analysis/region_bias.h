// Residuals by region of the sensor: the mean residual of the samples taken
// in each region a dataset names (the skin: each patch cut into stretches
// along its length), split along the region's axes, with its standard error.
// A mean many standard errors from zero is a bias the noise model does not
// carry — near a patch's end the activated taxels' mean is pulled inwards —
// or a model error local to that part of the workspace. Against the truth
// (simulated data) it is the sensor's own bias, whatever the fit did.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/engine/parameters.h"

namespace calib {

struct RegionResidual {
  std::string dataset;
  std::string region;
  int samples = 0;
  // Components: along the region's axis (across the normal), across it on
  // the surface, along the normal [m]; the residual is modelled minus measured.
  Eigen::Vector3d mean_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d standard_error_m = Eigen::Vector3d::Zero();
  double max_abs_z = 0;  // the largest |mean / standard error| of the three
};

// Over every dataset whose kind names its samples' regions (the others are
// left out), at `values` (their per-sample unknowns at their best). Regions
// with fewer than 3 samples are left out.
std::vector<RegionResidual> ResidualsByRegion(const CalibrationProblem& problem,
                                              const ParameterValues& values,
                                              const ParameterSet& set);

}  // namespace calib
