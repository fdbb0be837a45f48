// Which parameters a calibration estimates: the free set selected by names or
// glob patterns ("r_*.offset", "camera", "table"), bounds, Gaussian priors, and
// the seed's perturbation of initial values (seed 000, eq. 4). Everything is
// indexed by the blocks of a ParameterLayout (the model's, then the datasets'
// own) and their tangent coordinates; the values live in a ParameterValues
// store that Ceres points into.
#pragma once

#include <ceres/problem.h>

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "problems/parameter_layout.h"

namespace calib {

struct Prior {
  bool active = false;
  double mean = 0;   // default: the nominal value
  double sigma = 0;  // same unit as the parameter
};

// A tangent coordinate of a parameter block.
struct Coordinate {
  int block = -1;
  int index = -1;
  std::string name;          // "<joint>.a", "<frame>.tx", "<frame>.rx", "<plane>.d"
  bool length = false;       // metres, else radians
  bool on_manifold = false;  // of a non-Euclidean block (a rotation, a unit vector)
};

// Every tangent coordinate of the layout, block by block.
std::vector<Coordinate> Coordinates(const ParameterLayout& layout);

// Per block, per tangent coordinate.
template <typename T>
using PerCoordinate = std::vector<std::vector<T>>;

struct ParameterSet {
  PerCoordinate<bool> free;
  PerCoordinate<double> lower, upper;  // Euclidean blocks only
  PerCoordinate<Prior> prior;          // Euclidean blocks only

  ParameterSet() = default;
  explicit ParameterSet(const ParameterLayout& layout);
  int NumFree() const;
  bool AnyFree(int block) const;

  // Applies free/fixed masks (SubsetManifold, or the block's own manifold),
  // bounds and priors to the blocks of `values` that are in `problem` (blocks
  // that no residual reads are left alone). `constraints` false leaves out
  // priors and bounds (the identification Jacobian sees the data alone).
  void Apply(const ParameterLayout& layout,
             ParameterValues* values,
             ceres::Problem* problem,
             bool constraints = true) const;
};

// Coordinates whose names match a glob pattern (fnmatch); a pattern without '.'
// matches every coordinate of matching joints, frames and blocks.
std::vector<Coordinate> MatchParameters(const ParameterLayout& layout, const std::string& pattern);

// Values of every coordinate: Euclidean values as they are, others as their
// tangent coordinates about `reference` (a rotation: the rotation vector of
// q * q_reference^-1 [rad]).
std::vector<double> CoordinateValues(const ParameterLayout& layout,
                                     const ParameterValues& values,
                                     const ParameterValues& reference);

// Seed eq. (4): x <- x + p * U[-1, 1] * x for every free Euclidean value in
// `used` (zero values stay zero, as the seed notes). A draw is made for every
// Euclidean value, free or not, so that streams do not depend on the set.
void PerturbFree(const ParameterLayout& layout,
                 const ParameterSet& set,
                 const PerCoordinate<bool>& used,
                 double fraction,
                 std::mt19937_64* rng,
                 ParameterValues* values);

}  // namespace calib
