// How a calibration is solved: the job's "solver" block. The named choices
// are enums with one name table each (models/base/name_table.h), parsed once
// where the job is read; solve.cc turns them into Ceres' options.
#pragma once

#include <string>

#include "models/base/name_table.h"
#include "problems/losses.h"

namespace calib {

enum class LinearSolver {
  kDenseQr,
  kDenseNormalCholesky,
  kSparseNormalCholesky,
  kDenseSchur,
  kSparseSchur,
  kIterativeSchur,
  kCgnr
};
// dense_qr | dense_normal_cholesky | sparse_normal_cholesky | dense_schur |
// sparse_schur | iterative_schur | cgnr (Ceres' names, lower case)
const NameTable<LinearSolver>& LinearSolverNames();
bool IsDense(LinearSolver s);       // dense_qr, dense_normal_cholesky, dense_schur
bool IsSparse(LinearSolver s);      // sparse_normal_cholesky, sparse_schur
bool IsSchur(LinearSolver s);       // dense_schur, sparse_schur, iterative_schur
bool IsIterative(LinearSolver s);   // iterative_schur, cgnr
bool Factorizes(LinearSolver s);    // every solver but the iterative ones

// levenberg_marquardt | dogleg (traditional; also "dogleg_traditional") | dogleg_subspace
enum class TrustRegion { kLevenbergMarquardt, kDoglegTraditional, kDoglegSubspace };
const NameTable<TrustRegion>& TrustRegionNames();

// The factorisation library under a dense or sparse solver (none for the
// iterative ones): eigen | lapack (dense), suite_sparse | eigen_sparse (sparse).
enum class Backend { kNone, kEigen, kLapack, kSuiteSparse, kEigenSparse };
const NameTable<Backend>& BackendNames();
Backend DefaultBackend(LinearSolver s);

struct SolverOptions {
  LinearSolver linear_solver = LinearSolver::kDenseQr;
  // levenberg_marquardt or dogleg (traditional). Neither wins everywhere
  // (bench_suite): dogleg reaches the minimum more often from a far start (a
  // sensor's registration at the identity), LM takes ~10x fewer iterations on
  // the camera-arm problem; a suspect end says to try the other.
  TrustRegion trust_region_strategy = TrustRegion::kLevenbergMarquardt;
  int max_iterations = 1000;           // iterations cost milliseconds; a far start may need hundreds
  double function_tolerance = 1e-10;   // |delta cost| / cost
  double gradient_tolerance = 1e-12;   // max-norm of the projected gradient
  double parameter_tolerance = 1e-10;  // |delta x| / (|x| + tol)
  int num_threads = 1;
  LossOptions loss;  // default loss for every dataset
  bool IsValid(std::string* error) const;
};

}  // namespace calib
