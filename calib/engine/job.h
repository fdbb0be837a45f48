// Calibration jobs from JSON: robot, datasets, free parameters, perturbation
// and trials, solver options. Every key is documented in docs/formats.md and an
// unknown key is an error.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/engine/parameters.h"
#include "calib/engine/analysis_options.h"
#include "models/robot_model.h"
#include "problems/losses.h"
#include "problems/problem_builder.h"

namespace calib {

struct SolverOptions {
  std::string linear_solver = "dense_qr";  // dense_qr | dense_normal_cholesky | sparse_normal_cholesky | dense_schur | sparse_schur | iterative_schur | cgnr
  std::string trust_region_strategy = "levenberg_marquardt";  // or dogleg
  int max_iterations = 200;
  double function_tolerance = 1e-10;   // |delta cost| / cost
  double gradient_tolerance = 1e-12;   // max-norm of the projected gradient
  double parameter_tolerance = 1e-10;  // |delta x| / (|x| + tol)
  int num_threads = 1;
  LossOptions loss;                    // default loss for every dataset
  bool IsValid(std::string* error) const;
};

// Seed eq. (4) perturbation of the initial values over several starts.
struct Perturbation {
  double fraction = 0.0;  // p: 0.1 for 10 %, 0.3 for 30 %
  int trials = 1;         // starts; each draws its own perturbation
  uint64_t seed = 1;
};

struct Job {
  std::filesystem::path file;
  std::string name;          // defaults to the file's stem
  std::string description;
  std::filesystem::path robot_file;
  RobotModel nominal;
  std::vector<DatasetSpec> datasets;
  std::vector<std::string> free_patterns;
  ParameterSet parameters;
  Perturbation perturbation;
  SolverOptions solver;
  AnalysisOptions analysis;  // "analysis": how the Jacobian is analysed
  // "evaluation": seed-002 test touches after the fit (simulated data only).
  bool has_evaluation = false;
  nlohmann::json evaluation;  // checked by ReadHandEyeEvaluation when loading
  bool auto_fix = false;     // "identifiability.auto_fix": fix dependent values before solving
};

Job LoadJob(const std::filesystem::path& file);

}  // namespace calib
