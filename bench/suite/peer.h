// The peer comparison: the seed-1 problem exported as plain arrays (the path's
// steps, the samples, the free DH values) for bench/peers/numpy_peer.py, which
// solves it with numpy kinematics and scipy.optimize.least_squares.
#pragma once

#include <nlohmann/json.hpp>

#include "calib/engine/calibration_problem.h"

namespace calib::bench {

// The first dataset must be a point-path kind whose free values are DH values
// of its path; throws InputError otherwise.
nlohmann::json ExportForPeer(const CalibrationProblem& problem);

}  // namespace calib::bench
