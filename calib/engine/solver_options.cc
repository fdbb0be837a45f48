#include "calib/engine/solver_options.h"

namespace calib {

const NameTable<LinearSolver>& LinearSolverNames() {
  static const NameTable<LinearSolver> names = {{LinearSolver::kDenseQr, "dense_qr"},
                                                {LinearSolver::kDenseNormalCholesky, "dense_normal_cholesky"},
                                                {LinearSolver::kSparseNormalCholesky, "sparse_normal_cholesky"},
                                                {LinearSolver::kDenseSchur, "dense_schur"},
                                                {LinearSolver::kSparseSchur, "sparse_schur"},
                                                {LinearSolver::kIterativeSchur, "iterative_schur"},
                                                {LinearSolver::kCgnr, "cgnr"}};
  return names;
}

bool IsDense(LinearSolver s) {
  return s == LinearSolver::kDenseQr || s == LinearSolver::kDenseNormalCholesky || s == LinearSolver::kDenseSchur;
}
bool IsSparse(LinearSolver s) { return s == LinearSolver::kSparseNormalCholesky || s == LinearSolver::kSparseSchur; }
bool IsSchur(LinearSolver s) {
  return s == LinearSolver::kDenseSchur || s == LinearSolver::kSparseSchur || s == LinearSolver::kIterativeSchur;
}
bool IsIterative(LinearSolver s) { return s == LinearSolver::kIterativeSchur || s == LinearSolver::kCgnr; }
bool Factorizes(LinearSolver s) { return !IsIterative(s); }

const NameTable<TrustRegion>& TrustRegionNames() {
  static const NameTable<TrustRegion> names = {{TrustRegion::kLevenbergMarquardt, "levenberg_marquardt"},
                                               {TrustRegion::kDoglegTraditional, "dogleg"},
                                               {TrustRegion::kDoglegTraditional, "dogleg_traditional"},
                                               {TrustRegion::kDoglegSubspace, "dogleg_subspace"}};
  return names;
}

const NameTable<Backend>& BackendNames() {
  static const NameTable<Backend> names = {{Backend::kNone, ""},
                                           {Backend::kEigen, "eigen"},
                                           {Backend::kLapack, "lapack"},
                                           {Backend::kSuiteSparse, "suite_sparse"},
                                           {Backend::kEigenSparse, "eigen_sparse"}};
  return names;
}

Backend DefaultBackend(LinearSolver s) {
  return IsDense(s) ? Backend::kEigen : IsSparse(s) ? Backend::kSuiteSparse : Backend::kNone;
}

bool SolverOptions::IsValid(std::string* error) const {
  if (!(function_tolerance >= 0) || !(gradient_tolerance >= 0) || !(parameter_tolerance >= 0)) {
    *error = "tolerances must be >= 0";
    return false;
  }
  return loss.IsValid(error);
}

}  // namespace calib
