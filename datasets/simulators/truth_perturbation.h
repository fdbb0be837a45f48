// How simulators make a "true" robot out of the nominal one: its frames moved
// and turned (a sensor's registration, a tool or reflector offset).
#pragma once

#include <random>
#include <string>

#include "models/robot_model.h"

namespace calib {

// Moves frame `name` of `model` by U[-translation_m, translation_m] per axis
// of its parent, then turns it by `rotation_rad` about a uniformly drawn axis
// (translation drawn first).
void PerturbFrame(
    const std::string& name, double translation_m, double rotation_rad, std::mt19937_64* rng, RobotModel* model);

}  // namespace calib
