// The seed's solver on the same calibration: a job's least-squares problem as
// an unconstrained NLP, min f(x) = ½‖r(x)‖² over the free values, solved by
// IPOPT (Debian's coinor-libipopt-dev) with the engine's own residuals and
// Jacobian (Problem::Evaluate on the assembled problem): gradient Jᵀr, Hessian
// the Gauss-Newton JᵀJ (the residuals' second derivatives left out, as a
// least-squares user of IPOPT would). Prints one JSON object: solve time
// (IpoptApplication::OptimizeTNLP), iterations, final cost, status.
//   build/bin/ipopt_peer [--job examples/seed1/exp1.json]
#include <ceres/ceres.h>
#include <gflags/gflags.h>

#include <Eigen/Dense>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "bench/program.h"
#include "calib/engine/assembly.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "models/base/errors.h"

DEFINE_string(job, "examples/seed1/exp1.json", "Job to solve (its first start; no bounds).");
DEFINE_double(tol, 1e-10, "IPOPT's tol (scaled NLP error).");

namespace {

class LeastSquaresNlp : public Ipopt::TNLP {
 public:
  LeastSquaresNlp(const calib::CalibrationProblem& p, const calib::ParameterSet& set, calib::ParameterValues start)
      : values_(std::move(start)), assembly_(calib::Assemble(p, set, &values_)) {
    const std::vector<calib::Coordinate> coords = calib::Coordinates(p.layout);
    for (const calib::Coordinate& c : coords) {
      double* block = values_[c.block].data();
      if (!assembly_.problem->HasParameterBlock(block) || assembly_.problem->IsParameterBlockConstant(block)) continue;
      if (c.index == 0) options_.parameter_blocks.push_back(block);
      if (set.free[c.block][c.index]) free_.push_back({c.block, c.index});
    }
    n_ = static_cast<int>(free_.size());
  }

  double final_cost = 0;
  Ipopt::SolverReturn status = Ipopt::UNASSIGNED;

  bool get_nlp_info(Ipopt::Index& n,
                    Ipopt::Index& m,
                    Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_;
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = n_ * (n_ + 1) / 2;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(
      Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number*, Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) {
      x_l[i] = -2e19;
      x_u[i] = 2e19;
    }
    return true;
  }
  bool get_starting_point(
      Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*)
      override {
    for (int i = 0; i < n; ++i) x[i] = values_[free_[i].first][free_[i].second];
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number& f) override {
    if (!Evaluate(x, new_x)) return false;
    f = cost_;
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* g) override {
    if (!Evaluate(x, new_x)) return false;
    const Eigen::VectorXd grad = J_.transpose() * r_;
    for (int i = 0; i < n; ++i) g[i] = grad[i];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override { return true; }
  bool eval_jac_g(Ipopt::Index,
                  const Ipopt::Number*,
                  bool,
                  Ipopt::Index,
                  Ipopt::Index,
                  Ipopt::Index*,
                  Ipopt::Index*,
                  Ipopt::Number*) override {
    return true;
  }
  bool eval_h(Ipopt::Index n,
              const Ipopt::Number* x,
              bool new_x,
              Ipopt::Number obj_factor,
              Ipopt::Index,
              const Ipopt::Number*,
              bool,
              Ipopt::Index,
              Ipopt::Index* rows,
              Ipopt::Index* cols,
              Ipopt::Number* h) override {
    int k = 0;
    if (h == nullptr) {
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j <= i; ++j, ++k) {
          rows[k] = i;
          cols[k] = j;
        }
      }
      return true;
    }
    if (!Evaluate(x, new_x)) return false;
    const Eigen::MatrixXd H = J_.transpose() * J_;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j, ++k) h[k] = obj_factor * H(i, j);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn s,
                         Ipopt::Index,
                         const Ipopt::Number* x,
                         const Ipopt::Number*,
                         const Ipopt::Number*,
                         Ipopt::Index,
                         const Ipopt::Number*,
                         const Ipopt::Number*,
                         Ipopt::Number obj_value,
                         const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    final_cost = obj_value;
    (void)x;
  }

 private:
  // Residuals and Jacobian at x (once per new point).
  bool Evaluate(const Ipopt::Number* x, bool new_x) {
    if (!new_x && evaluated_) return true;
    for (int i = 0; i < n_; ++i) values_[free_[i].first][free_[i].second] = x[i];
    std::vector<double> r;
    ceres::CRSMatrix crs;
    if (!assembly_.problem->Evaluate(options_, &cost_, &r, nullptr, &crs)) return false;
    // x is the free values themselves: Euclidean blocks only (a rotation's
    // tangent would not be).
    if (crs.num_cols != n_) throw calib::InputError("ipopt_peer takes Euclidean free values only (DH values)");
    r_ = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
    J_ = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int row = 0; row < crs.num_rows; ++row) {
      for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J_(row, crs.cols[k]) = crs.values[k];
    }
    evaluated_ = true;
    return true;
  }

  calib::ParameterValues values_;
  calib::Assembly assembly_;
  ceres::Problem::EvaluateOptions options_;
  std::vector<std::pair<int, int>> free_;
  int n_ = 0;
  bool evaluated_ = false;
  double cost_ = 0;
  Eigen::VectorXd r_;
  Eigen::MatrixXd J_;
};

}  // namespace

int main(int argc, char** argv) {
  calib::bench::StartProgram(
      &argc, &argv, "ipopt_peer [--job FILE]: the job's calibration solved by IPOPT; prints JSON");
  try {
    const calib::CalibrationProblem p = calib::LoadJob(FLAGS_job, calib::SilentReporter());
    const calib::ParameterSet& set = p.parameters;
    for (size_t b = 0; b < set.lower.size(); ++b) {
      for (size_t i = 0; i < set.lower[b].size(); ++i) {
        if (set.free[b][i] && (std::isfinite(set.lower[b][i]) || std::isfinite(set.upper[b][i]))) {
          throw calib::InputError(FLAGS_job + ": ipopt_peer takes a job without bounds");
        }
      }
    }
    const calib::RunResult observed = calib::Observe(p);
    Ipopt::SmartPtr<LeastSquaresNlp> nlp =
        new LeastSquaresNlp(p, p.parameters, calib::StartValues(p, p.parameters, observed.observed, 0));
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetNumericValue("tol", FLAGS_tol);
    app->Options()->SetIntegerValue("max_iter", 3000);
    if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("IPOPT did not initialise");
    const auto start = std::chrono::steady_clock::now();
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const nlohmann::json out = {
        {"solve_s", seconds},
        {"status", static_cast<int>(status)},
        {"succeeded", status == Ipopt::Solve_Succeeded},
        {"iterations", IsValid(app->Statistics()) ? static_cast<int>(app->Statistics()->IterationCount()) : -1},
        {"final_cost", nlp->final_cost},
        {"num_parameters", p.parameters.NumFree()},
        {"version", IPOPT_VERSION}};
    std::printf("%s\n", out.dump().c_str());
    return status == Ipopt::Solve_Succeeded ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
