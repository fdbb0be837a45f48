#include "calib/analysis/analysis.h"

#include <ceres/ceres.h>
#include <fnmatch.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <unordered_set>

#include "calib/engine/assembly.h"
#include "models/base/eigen_decompositions.h"
#include "models/base/errors.h"
#include "models/base/format.h"

namespace calib {
namespace {

const char* Unit(const FreeColumn& c) { return c.length ? "m" : "rad"; }

// The physical direction D v of a scaled direction v. Terms are kept when
// they reach `cutoff` of the largest in scaled units (the units the analysis
// works in: physical coefficients mix m and rad, and a cutoff on them drops
// terms that matter); the kept terms are given in physical units, the largest
// of them +1.
std::vector<Term> ToTerms(const Eigen::VectorXd& v_scaled, const std::vector<FreeColumn>& cols, double cutoff) {
  const double big_scaled = v_scaled.cwiseAbs().maxCoeff();
  if (!(big_scaled > 0)) return {};
  std::vector<int> kept;
  for (int j = 0; j < v_scaled.size(); ++j) {
    if (std::abs(v_scaled[j]) >= cutoff * big_scaled) kept.push_back(j);
  }
  double big = 0;
  for (int j : kept) {
    const double x = v_scaled[j] * cols[j].scale;
    if (std::abs(x) > std::abs(big)) big = x;
  }
  std::vector<Term> terms;
  for (int j : kept) terms.push_back({cols[j].name, v_scaled[j] * cols[j].scale / big});
  std::stable_sort(terms.begin(), terms.end(), [](const Term& a, const Term& b) {
    return std::abs(a.coefficient) > std::abs(b.coefficient);
  });
  return terms;
}

// "only r_elbow.d + l_elbow.d is seen" and the like.
std::string Words(const std::vector<Term>& terms, const std::vector<FreeColumn>& cols, bool unseen) {
  auto unit = [&](const std::string& name) {
    for (const FreeColumn& c : cols) {
      if (c.name == name) return Unit(c);
    }
    return "";
  };
  if (terms.empty()) return "";
  if (terms.size() == 1) {
    return terms[0].name +
           (unseen ? " is not seen at all: changing it leaves every residual unchanged" : " is barely seen on its own");
  }
  std::ostringstream w;
  if (terms.size() == 2) {
    // J_x + c J_y = 0: the residuals depend on x and y only through y - c x.
    const double c = terms[1].coefficient;
    const std::string x = terms[0].name, y = terms[1].name;
    if (unseen) {
      if (std::abs(c + 1) < 0.02) {
        w << x << " and " << y << " cannot be separated: only their sum " << x << " + " << y << " is seen";
      } else if (std::abs(c - 1) < 0.02) {
        w << x << " and " << y << " cannot be separated: only their difference " << y << " - " << x << " is seen";
      } else {
        w << x << " and " << y << " cannot be separated: only " << y << " " << (c < 0 ? "+ " : "- ")
          << Fmt("%.4g", std::abs(c)) << " " << x << " is seen";
      }
      return w.str();
    }
  }
  // Words name the six largest terms; identifiability.json keeps them all.
  constexpr size_t kShown = 6;
  w << (unseen ? "moving " : "the data barely see moving ");
  for (size_t i = 0; i < std::min(terms.size(), kShown); ++i) {
    w << (i ? ", " : "") << terms[i].name << " by " << Fmt("%+.4g", terms[i].coefficient) << " " << unit(terms[i].name);
  }
  if (terms.size() > kShown) w << " (and " << terms.size() - kShown << " smaller terms)";
  w << (unseen ? " together leaves every residual unchanged" : " together");
  return w.str();
}

// The base set's order of preference: the job's `prefer` patterns first (in
// their order), then the set-up values, then the robot's. A combination of a
// robot value and a set-up value that the data cannot see is then held by
// the robot value (at its nominal), and the set-up value (a reflector offset,
// a tracker's pose) takes it: the robot's frames do not move where the data
// cannot see them.
int Tier(const FreeColumn& column, const std::vector<std::string>& prefer) {
  for (size_t i = 0; i < prefer.size(); ++i) {
    const std::string p = prefer[i].find('.') == std::string::npos ? prefer[i] + ".*" : prefer[i];
    if (fnmatch(p.c_str(), column.name.c_str(), 0) == 0) return static_cast<int>(i);
  }
  return static_cast<int>(prefer.size()) + (column.setup ? 0 : 1);
}

// Column-pivoted Gram-Schmidt QR that picks `rank` columns, always from the
// most preferred tier that still has a column above `tol` (Khalil & Dombre's
// base parameters by QR with column pivoting, with a user preference).
std::vector<int> PivotedBase(Eigen::MatrixXd work, int rank, double tol, const std::vector<int>& tier) {
  const int n = static_cast<int>(work.cols());
  std::vector<bool> chosen(n, false);
  std::vector<int> base;
  for (int k = 0; k < rank; ++k) {
    int best = -1;
    double best_norm = 0;
    int best_tier = std::numeric_limits<int>::max();
    for (int j = 0; j < n; ++j) {
      if (chosen[j]) continue;
      const double norm = work.col(j).norm();
      if (norm <= tol) continue;
      if (tier[j] < best_tier || (tier[j] == best_tier && norm > best_norm)) {
        best = j;
        best_norm = norm;
        best_tier = tier[j];
      }
    }
    if (best < 0) break;
    chosen[best] = true;
    base.push_back(best);
    const Eigen::VectorXd q = work.col(best) / best_norm;
    for (int pass = 0; pass < 2; ++pass) {  // re-orthogonalise once
      for (int j = 0; j < n; ++j) {
        if (!chosen[j]) work.col(j) -= q * q.dot(work.col(j));
      }
    }
    work.col(best).setZero();
  }
  return base;
}

nlohmann::json TermsJson(const std::vector<Term>& terms) {
  nlohmann::json j = nlohmann::json::object();
  for (const Term& t : terms) j[t.name] = t.coefficient;
  return j;
}

nlohmann::json IndicesJson(const ObservabilityIndices& o) {
  const char* convention =
      "singular values sigma_1 >= ... >= sigma_L of the whitened, column-scaled identification "
      "Jacobian (not of J^T J); m = number of poses";
  struct Index {
    const char* key;
    double value;
    const char* formula;
    const char* name;
  };
  const Index indices[] = {{"O1", o.O1, "(sigma_1 ... sigma_L)^(1/L) / sqrt(m)", "Borm & Menq 1991, D-optimality"},
                           {"O2", o.O2, "sigma_L / sigma_1", "Driels & Pathre 1990, inverse condition number"},
                           {"O3", o.O3, "sigma_L", "Nahvi et al. 1994, E-optimality"},
                           {"O4", o.O4, "sigma_L^2 / sigma_1", "Nahvi & Hollerbach 1996, noise amplification index"},
                           {"O5",
                            o.O5,
                            "1 / (1/sigma_1 + ... + 1/sigma_L)",
                            "Sun & Hollerbach 2008, A-type (formula as usually quoted: docs/reference.md §5)"}};
  nlohmann::json j = nlohmann::json::object();
  for (const Index& index : indices) {
    j[index.key] = {
        {"value", index.value}, {"formula", index.formula}, {"name", index.name}, {"convention", convention}};
  }
  return j;
}

}  // namespace

namespace {

// Rows of the residual blocks `ids` (in that order) with each block's
// nuisance columns projected out (EliminationProjector): the Jacobian of the
// free values, the residuals, the block of each row, and per block its
// projector (empty: none). The evaluated CRS matrix lists the `main_columns`
// free values first, then the nuisance blocks in the order of `nuisance_of`.
struct ReducedRows {
  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  std::vector<int> block_of_row;
  std::vector<Eigen::MatrixXd> projector;
};

ReducedRows Reduce(const ceres::Problem& problem,
                   const std::vector<ceres::ResidualBlockId>& ids,
                   const std::vector<double*>& nuisance_of,
                   const std::vector<int>& nuisance_size,
                   const ceres::CRSMatrix& crs,
                   const std::vector<double>& residuals,
                   int main_columns) {
  ReducedRows out;
  auto k_of = [&](size_t i) { return i < nuisance_of.size() && nuisance_of[i] ? nuisance_size[i] : 0; };
  std::vector<int> rows_of(ids.size());
  int total = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    rows_of[i] = problem.GetCostFunctionForResidualBlock(ids[i])->num_residuals();
    total += rows_of[i] - k_of(i);
  }
  // Written in place; only a block with nuisance columns goes through a
  // small dense copy of its own rows.
  out.J = Eigen::MatrixXd::Zero(total, main_columns);
  out.r.resize(total);
  out.projector.resize(ids.size());
  int row = 0, at = 0, nuisance_column = main_columns;
  for (size_t i = 0; i < ids.size(); ++i) {
    const int rows = rows_of[i], k = k_of(i);
    if (k == 0) {
      for (int rr = 0; rr < rows; ++rr) {
        for (int e = crs.rows[row + rr]; e < crs.rows[row + rr + 1]; ++e) out.J(at + rr, crs.cols[e]) = crs.values[e];
        out.r[at + rr] = residuals[row + rr];
      }
    } else {
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, main_columns), N = Eigen::MatrixXd::Zero(rows, k);
      for (int rr = 0; rr < rows; ++rr) {
        for (int e = crs.rows[row + rr]; e < crs.rows[row + rr + 1]; ++e) {
          const int c = crs.cols[e];
          if (c < main_columns) {
            J(rr, c) = crs.values[e];
          } else {
            N(rr, c - nuisance_column) = crs.values[e];
          }
        }
      }
      const Eigen::MatrixXd P = EliminationProjector(N);
      out.J.middleRows(at, rows - k) = P * J;
      out.r.segment(at, rows - k) = P * Eigen::Map<const Eigen::VectorXd>(residuals.data() + row, rows);
      out.projector[i] = P;
      nuisance_column += k;
    }
    out.block_of_row.insert(out.block_of_row.end(), rows - k, static_cast<int>(i));
    at += rows - k;
    row += rows;
  }
  return out;
}

// The per-sample unknowns (angle corrections) at their best for the values as
// they stand, the others held: the analysis then linearises where a solve
// ends, at the corrected angles, not at the recorded ones (the corrections
// start at zero in every assembly). Each sample's corrections meet only its
// own rows, so the system is block diagonal.
void SettleNuisance(const Assembly& a) {
  std::unordered_set<double*> nuisance;
  for (double* b : a.nuisance_of) {
    if (b) nuisance.insert(b);
  }
  if (nuisance.empty()) return;
  ceres::Problem& problem = *a.problem;
  std::vector<double*> blocks, held;
  problem.GetParameterBlocks(&blocks);
  for (double* b : blocks) {
    if (nuisance.count(b) || problem.IsParameterBlockConstant(b)) continue;
    problem.SetParameterBlockConstant(b);
    held.push_back(b);
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.logging_type = ceres::SILENT;
  o.max_num_iterations = 100;
  o.function_tolerance = 1e-15;
  o.gradient_tolerance = 1e-15;
  o.parameter_tolerance = 1e-15;
  o.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  for (double* b : held) problem.SetParameterBlockVariable(b);
}

// The free values' blocks of `a` (non-constant, layout order) as
// evaluation blocks, then the nuisance blocks; returns the free columns.
int EvaluationBlocks(const CalibrationProblem& p,
                     ParameterValues* values,
                     const Assembly& a,
                     ceres::Problem::EvaluateOptions* options) {
  int main_columns = 0;
  for (int b = 0; b < p.layout.size(); ++b) {
    double* block = (*values)[b].data();
    if (!a.problem->HasParameterBlock(block) || a.problem->IsParameterBlockConstant(block)) continue;
    options->parameter_blocks.push_back(block);
    main_columns += a.problem->ParameterBlockTangentSize(block);
  }
  for (double* block : a.nuisance_of) {
    if (block) options->parameter_blocks.push_back(block);
  }
  return main_columns;
}

// The free values whose blocks the assembly's residuals read (its
// non-constant blocks), in layout order.
std::vector<FreeColumn> FreeColumnsRead(const CalibrationProblem& p,
                                        const ParameterSet& set,
                                        ParameterValues* values,
                                        const Assembly& a) {
  std::vector<FreeColumn> columns;
  const std::vector<Coordinate> coords = Coordinates(p.layout);
  for (size_t k = 0; k < coords.size(); ++k) {
    const Coordinate& c = coords[k];
    double* block = (*values)[c.block].data();
    if (!a.problem->HasParameterBlock(block) || a.problem->IsParameterBlockConstant(block)) continue;
    if (!set.free[c.block][c.index]) continue;
    FreeColumn col;
    col.block = c.block;
    col.coord = c.index;
    col.index = static_cast<int>(k);
    col.name = c.name;
    col.length = c.length;
    col.setup = c.block < static_cast<int>(p.setup.size()) && p.setup[c.block];
    columns.push_back(col);
  }
  return columns;
}

// Each sample's map from whitened residuals to metres. A sample whose
// nuisance was projected out: its point rows come first, and the reduced
// rows reach metres through the projector's point columns.
std::vector<Eigen::MatrixXd> SampleToMetres(const CalibrationProblem& p,
                                            const std::vector<Eigen::MatrixXd>& projector) {
  std::vector<Eigen::MatrixXd> to_metres;
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    for (int i = 0; i < p.datasets[d].builder->num_samples(); ++i) {
      to_metres.push_back(p.datasets[d].builder->ResidualToMetres(i));
    }
  }
  for (size_t i = 0; i < projector.size() && i < to_metres.size(); ++i) {
    const Eigen::MatrixXd& P = projector[i];
    if (P.size() == 0) continue;
    const int d = static_cast<int>(to_metres[i].cols());
    to_metres[i] = to_metres[i] * P.leftCols(d).inverse();
  }
  return to_metres;
}

}  // namespace

IdentificationJacobian ComputeIdentificationJacobian(const CalibrationProblem& p,
                                                     const ParameterValues& at,
                                                     const ParameterSet& set) {
  IdentificationJacobian out;
  ParameterValues values = at;
  const Assembly a = Assemble(p, set, &values, AssemblyOptions::DataAlone());
  SettleNuisance(a);
  out.num_samples = static_cast<int>(a.measurements.size());
  out.nuisance.resize(a.measurements.size());
  for (size_t i = 0; i < a.measurements.size() && i < a.nuisance_of.size(); ++i) {
    if (a.nuisance_of[i]) out.nuisance[i].assign(a.nuisance_of[i], a.nuisance_of[i] + a.nuisance_size[i]);
  }
  out.columns = FreeColumnsRead(p, set, &values, a);
  if (out.columns.empty()) {
    throw InputError(WhereOf(p) +
                     ": no free parameter is read by any dataset (the free values lie off every "
                     "measured path): nothing to analyse");
  }
  ceres::Problem::EvaluateOptions options;
  const int main_columns = EvaluationBlocks(p, &values, a, &options);
  CHECK_EQ(main_columns, static_cast<int>(out.columns.size())) << "Jacobian columns are not the free values";
  options.residual_blocks = a.measurements;
  options.apply_loss_function = false;
  ceres::CRSMatrix crs;
  std::vector<double> residuals;
  a.problem->Evaluate(options, &out.cost, &residuals, nullptr, &crs);
  ReducedRows reduced =
      Reduce(*a.problem, a.measurements, a.nuisance_of, a.nuisance_size, crs, residuals, main_columns);
  out.J = std::move(reduced.J);
  out.sample_of_row = std::move(reduced.block_of_row);
  out.sample_to_metres = SampleToMetres(p, reduced.projector);
  // The cost the per-sample unknowns' best values leave (to first order).
  out.cost = 0.5 * reduced.r.squaredNorm();
  out.r = std::move(reduced.r);
  return out;
}

ObservabilityIndices ComputeIndices(const Eigen::VectorXd& s, int num_poses, int rank) {
  ObservabilityIndices o;
  const int L = static_cast<int>(s.size());
  if (L == 0 || num_poses <= 0) return o;
  const double s1 = s[0], sL = s[L - 1];
  // D- and A-type indices of a rank-deficient set are 0 by definition: the
  // rank decides, not whether round-off left the smallest value above 0.
  const bool full_rank = rank >= L && sL > 0;
  double log_sum = 0, inv_sum = 0;
  for (int i = 0; full_rank && i < L; ++i) {
    log_sum += std::log(s[i]);
    inv_sum += 1.0 / s[i];
  }
  o.O1 = full_rank ? std::exp(log_sum / L) / std::sqrt(static_cast<double>(num_poses)) : 0;
  o.O2 = s1 > 0 ? sL / s1 : 0;
  o.O3 = sL;
  o.O4 = s1 > 0 ? sL * sL / s1 : 0;
  o.O5 = full_rank ? 1.0 / inv_sum : 0;
  return o;
}

namespace {

// Column scales D: J_scaled = J D.
void ScaleColumns(const IdentificationJacobian& jac,
                  const ParameterSet& set,
                  const AnalysisOptions& options,
                  Identifiability* id) {
  std::vector<std::string> no_prior;
  for (size_t j = 0; j < id->columns.size(); ++j) {
    FreeColumn& c = id->columns[j];
    if (options.scaling == ColumnScaling::kPriorSigma) {
      const Prior& p = set.prior[c.block][c.coord];
      if (!p.active) no_prior.push_back(c.name);
      c.scale = p.sigma;
    } else {
      const double norm = jac.J.col(static_cast<int>(j)).norm();
      c.scale = norm > 0 ? 1.0 / norm : 1.0;
    }
  }
  if (!no_prior.empty()) {
    std::string list;
    for (const std::string& s : no_prior) list += (list.empty() ? "" : ", ") + s;
    throw InputError("analysis.scaling prior_sigma needs a prior for every free parameter; missing: " + list);
  }
}

// Singular values of Js (all n of them: with fewer residuals than parameters
// the SVD has only m, and the other n - m directions are unseen, value 0) and
// the right singular vectors.
Eigen::MatrixXd SingularValues(const Eigen::MatrixXd& Js, Identifiability* id) {
  const int n = static_cast<int>(Js.cols());
  // SVD of the small triangular factor: same singular values and V as Js.
  Eigen::MatrixXd R = Js;
  if (Js.rows() > Js.cols()) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(Js);
    R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  }
  Eigen::BDCSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullV);
  id->singular_values = Eigen::VectorXd::Zero(n);
  id->singular_values.head(svd.singularValues().size()) = svd.singularValues();
  return svd.matrixV();
}

// Weakly identifiable: singular directions inside the rank but small.
void WeakDirections(const Eigen::MatrixXd& V, const AnalysisOptions& options, Identifiability* id) {
  const double s1 = id->singular_values.size() > 0 ? id->singular_values[0] : 0;
  for (int i = 0; i < id->rank; ++i) {
    if (id->singular_values[i] >= options.weak_threshold * s1) continue;
    Combination c;
    c.terms = ToTerms(V.col(i), id->columns, options.coefficient_cutoff);
    c.singular_value = id->singular_values[i];
    c.words = Words(c.terms, id->columns, false);
    id->weakly_identifiable.push_back(c);
  }
  std::sort(id->weakly_identifiable.begin(),
            id->weakly_identifiable.end(),
            [](const Combination& a, const Combination& b) { return a.singular_value < b.singular_value; });
}

// The base set (chosen here by pivoted QR, or given), each dependent value
// expressed in it, and the unseen directions.
void BaseAndDependents(const Eigen::MatrixXd& Js,
                       const AnalysisOptions& options,
                       const std::vector<int>* given,
                       Identifiability* id) {
  const int n = static_cast<int>(Js.cols());
  if (given) {
    id->base = *given;
  } else {
    std::vector<int> tier(n);
    for (int j = 0; j < n; ++j) tier[j] = Tier(id->columns[j], options.prefer);
    id->base = PivotedBase(Js, id->rank, id->absolute_tolerance, tier);
  }
  std::vector<bool> in_base(n, false);
  for (int j : id->base) in_base[j] = true;
  for (int j = 0; j < n; ++j) {
    if (!in_base[j]) id->dependent.push_back(j);
  }
  Eigen::MatrixXd JB(Js.rows(), id->base.size());
  for (size_t k = 0; k < id->base.size(); ++k) JB.col(k) = Js.col(id->base[k]);
  // No identifiable value at all (every free value unseen): nothing to factor.
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qrB;
  if (!id->base.empty()) qrB.compute(JB);
  id->beta = Eigen::MatrixXd::Zero(id->base.size(), id->dependent.size());
  for (int d : id->dependent) {
    const Eigen::VectorXd beta = id->base.empty() ? Eigen::VectorXd() : Eigen::VectorXd(qrB.solve(Js.col(d)));
    DependentParameter dep;
    dep.name = id->columns[d].name;
    const double norm_d = Js.col(d).norm();
    dep.fit_residual = norm_d > 0 && !id->base.empty() ? (JB * beta - Js.col(d)).norm() / norm_d : 0;
    // Physical: J_d = sum_b beta_s D_b / D_d J_b.
    for (size_t k = 0; k < id->base.size(); ++k) {
      const double coef = beta[k] * id->columns[id->base[k]].scale / id->columns[d].scale;
      id->beta(k, id->dependents.size()) = coef;
      if (std::abs(beta[k]) >= options.coefficient_cutoff)
        dep.expression.push_back({id->columns[id->base[k]].name, coef});
    }
    id->dependents.push_back(dep);
    // The unseen direction: +1 on d, -beta on the base (scaled units).
    Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
    v[d] = 1.0;
    for (size_t k = 0; k < id->base.size(); ++k) v[id->base[k]] = -beta[k];
    Combination c;
    c.terms = ToTerms(v, id->columns, options.coefficient_cutoff);
    c.singular_value = (Js * v).norm() / v.norm();
    c.words = Words(c.terms, id->columns, true);
    id->unidentifiable.push_back(c);
  }
  if (!id->base.empty()) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd_base(JB);
    id->observability_base =
        ComputeIndices(svd_base.singularValues(), id->num_poses, static_cast<int>(id->base.size()));
  }
}

// The base columns of `decision` in `id`'s columns, by name; false when the
// columns differ (another free set).
bool SameDecision(const Identifiability& decision, const Identifiability& id, std::vector<int>* base) {
  if (decision.columns.size() != id.columns.size()) return false;
  for (size_t j = 0; j < id.columns.size(); ++j) {
    if (decision.columns[j].name != id.columns[j].name) return false;
  }
  *base = decision.base;
  return true;
}

}  // namespace

Identifiability AnalyzeIdentifiability(const IdentificationJacobian& jac,
                                       const ParameterSet& set,
                                       const AnalysisOptions& options,
                                       const Identifiability* decision) {
  Identifiability id;
  id.scaling = ColumnScalingNames().Name(options.scaling);
  id.relative_tolerance = options.rank_tolerance;
  id.num_residuals = static_cast<int>(jac.J.rows());
  id.num_poses = jac.num_samples;
  id.columns = jac.columns;
  const int n = static_cast<int>(jac.columns.size());
  ScaleColumns(jac, set, options, &id);
  Eigen::MatrixXd Js = jac.J;
  for (int j = 0; j < n; ++j) Js.col(j) *= id.columns[j].scale;
  id.scaled_jacobian = Js;
  id.sample_of_row = jac.sample_of_row;
  const Eigen::MatrixXd V = SingularValues(Js, &id);
  const double s1 = n > 0 ? id.singular_values[0] : 0;
  id.absolute_tolerance = options.rank_tolerance * s1;
  std::vector<int> given;
  const bool decided = decision && SameDecision(*decision, id, &given);
  if (decided) {
    // One rank decision per job: the one made at the initial values holds at
    // the solution too, where round-off or a nearly singular structure could
    // put a singular value on the other side of the tolerance.
    id.rank = decision->rank;
    id.rank_decided_at = "initial values";
  } else {
    for (int i = 0; i < n; ++i) id.rank += id.singular_values[i] > id.absolute_tolerance;
  }
  id.observability = ComputeIndices(id.singular_values, id.num_poses, id.rank);
  WeakDirections(V, options, &id);
  BaseAndDependents(Js, options, decided ? &given : nullptr, &id);
  return id;
}

TruthEquivalentResult TruthEquivalent(const CalibrationProblem& problem,
                                      const ParameterSet& set,
                                      const Identifiability& id,
                                      const ParameterValues& truth,
                                      const ParameterValues& at) {
  CalibrationProblem noise_free = problem;
  for (size_t d = 0; d < problem.datasets.size(); ++d) {
    noise_free.datasets[d].builder =
        problem.datasets[d].builder->Resampled(DatasetView(problem, static_cast<int>(d), truth), 0.0, nullptr);
  }
  ParameterValues values = at;
  const Assembly assembly = Assemble(noise_free, FixDependent(set, id), &values);
  ceres::Solver::Options options = ToCeresOptions(problem.solver);
  // Noise-free residuals fall to round-off: stop on the step, not the cost.
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-13;
  // From an estimate that drifted far along weakly seen directions (the
  // seed-002 neck: a metre) the way back takes a few hundred steps.
  options.max_num_iterations = 1000;
  ceres::Solver::Summary summary;
  ceres::Solve(options, assembly.problem.get(), &summary);
  if (summary.termination_type != ceres::CONVERGENCE) return {};
  const std::vector<double> v = CoordinateValues(problem.layout, values, problem.initial);
  TruthEquivalentResult out;
  for (int b : id.base) out.values.push_back(v[id.columns[b].index]);
  double sq = 0;
  const std::vector<double> errors = AllSampleErrors(noise_free, values);
  for (double e : errors) sq += e * e;
  if (!errors.empty()) out.model_error_rms_m = std::sqrt(sq / errors.size());
  return out;
}

ParameterSet FixDependent(const ParameterSet& set, const Identifiability& id) {
  ParameterSet out = set;
  for (int d : id.dependent) {
    const FreeColumn& c = id.columns[d];
    // A value with a prior is decided by it where the data say nothing: it
    // stays free (the information with the prior is full rank).
    if (set.prior[c.block][c.coord].active) continue;
    out.free[c.block][c.coord] = false;
  }
  return out;
}

namespace {

// Checked before the Jacobian: with no free value that a dataset reads there
// is nothing to invert.
bool AnyObservedFree(const CalibrationProblem& p, const ParameterSet& set) {
  const PerCoordinate<bool> observed = Observe(p).observed;
  bool any = false;
  for (size_t b = 0; b < observed.size(); ++b) {
    for (size_t c = 0; c < observed[b].size(); ++c) any |= observed[b][c] && set.free[b][c];
  }
  return any;
}

// The n x n covariance of the free values in tangent space, before any
// variance factor: the inverse of the information J^T J (per-sample unknowns
// projected out, priors and losses included) by an SVD of J, as ceres'
// DENSE_SVD covariance does, with its limit on the condition (1e-20 on the
// ratio of squared singular values); false beyond it (a dependent value is
// free). Computed here rather than by ceres::Covariance, which would invert
// the per-sample unknowns too (thousands of them, densely) and orders the
// Jacobian's columns by the blocks' addresses, so that its last bits changed
// from run to run; here the columns are in layout order.
bool TangentCovariance(
    const CalibrationProblem& p, const ParameterValues& at, const ParameterSet& set, int n, Eigen::MatrixXd* out) {
  ParameterValues values = at;
  const Assembly assembly = Assemble(p, set, &values);
  SettleNuisance(assembly);
  ceres::Problem& problem = *assembly.problem;
  ceres::Problem::EvaluateOptions options;
  const int main_columns = EvaluationBlocks(p, &values, assembly, &options);
  if (main_columns != n || n == 0) return false;
  std::vector<ceres::ResidualBlockId> ids = assembly.measurements, all;
  problem.GetResidualBlocks(&all);
  const std::unordered_set<ceres::ResidualBlockId> measured(assembly.measurements.begin(), assembly.measurements.end());
  for (ceres::ResidualBlockId id : all) {
    if (measured.count(id) == 0) ids.push_back(id);  // priors: after the measurements
  }
  options.residual_blocks = ids;
  options.apply_loss_function = true;
  ceres::CRSMatrix crs;
  std::vector<double> residuals;
  double cost = 0;
  problem.Evaluate(options, &cost, &residuals, nullptr, &crs);
  const ReducedRows reduced =
      Reduce(problem, ids, assembly.nuisance_of, assembly.nuisance_size, crs, residuals, main_columns);
  if (reduced.J.rows() < n) return false;
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(reduced.J, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  if (!(s[n - 1] > 1e-10 * s[0])) return false;
  *out = svd.matrixV() * s.cwiseInverse().cwiseAbs2().asDiagonal() * svd.matrixV().transpose();
  return true;
}

void StdAndCorrelation(int n, CovarianceReport* rep) {
  rep->std = rep->covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  rep->correlation = Eigen::MatrixXd::Identity(n, n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      if (r != c && rep->std[r] > 0 && rep->std[c] > 0) {
        rep->correlation(r, c) = rep->covariance(r, c) / (rep->std[r] * rep->std[c]);
      }
    }
  }
}

// Position uncertainty per sample: J_p = whitened rows * sigma / sqrt(w).
void PositionStd(const IdentificationJacobian& jac, CovarianceReport* rep) {
  const int m = static_cast<int>(jac.J.rows());
  std::vector<double> stds;
  for (int r0 = 0; r0 < m;) {
    int r1 = r0;
    while (r1 < m && jac.sample_of_row[r1] == jac.sample_of_row[r0]) ++r1;
    const Eigen::MatrixXd Jp = jac.sample_to_metres[jac.sample_of_row[r0]] * jac.J.middleRows(r0, r1 - r0);
    stds.push_back(std::sqrt(std::max(0.0, (Jp * rep->covariance * Jp.transpose()).trace())));
    r0 = r1;
  }
  const ErrorStats s = ComputeStats(stds);
  rep->position_std_mean_m = s.mean_m;
  rep->position_std_median_m = s.median_m;
  rep->position_std_max_m = s.max_m;
}

}  // namespace

CovarianceReport ComputeCovariance(const CalibrationProblem& p,
                                   const ParameterValues& at,
                                   const ParameterSet& set,
                                   const std::vector<std::string>& held) {
  CovarianceReport rep;
  rep.conditional_on = held;
  if (!AnyObservedFree(p, set)) {
    rep.message = "no identifiable parameter: every free value is unseen by the data";
    return rep;
  }
  const IdentificationJacobian jac = ComputeIdentificationJacobian(p, at, set);
  const int n = static_cast<int>(jac.columns.size());
  const int m = static_cast<int>(jac.J.rows());
  for (const FreeColumn& c : jac.columns) rep.parameters.push_back(c.name);
  bool stated = true;
  for (const Dataset& d : p.datasets) stated &= d.builder->noise_stated();
  rep.variance_factor = m > n ? 2.0 * jac.cost / (m - n) : 1.0;
  rep.scaled = !stated;
  if (!TangentCovariance(p, at, set, n, &rep.covariance)) {
    rep.message = "the covariance is singular: the free parameters are not identifiable (fix the dependent ones)";
    return rep;
  }
  if (rep.scaled) rep.covariance *= rep.variance_factor;
  StdAndCorrelation(n, &rep);
  PositionStd(jac, &rep);
  rep.ok = true;
  return rep;
}

nlohmann::json IdentifiabilityJson(const Identifiability& id,
                                   const CovarianceReport& cov,
                                   const std::vector<std::string>& auto_fixed) {
  nlohmann::json j;
  j["num_parameters"] = id.columns.size();
  j["num_residuals"] = id.num_residuals;
  j["num_poses"] = id.num_poses;
  j["rank"] = id.rank;
  j["tolerance"] = {{"relative", id.relative_tolerance},
                    {"absolute", id.absolute_tolerance},
                    {"rule", "rank = #{sigma_i > relative * sigma_1}"},
                    {"decided_at", id.rank_decided_at}};
  j["scaling"] = id.scaling;
  nlohmann::json params = nlohmann::json::array();
  for (const FreeColumn& c : id.columns) params.push_back({{"name", c.name}, {"column_scale", c.scale}});
  j["parameters"] = params;
  j["singular_values"] =
      std::vector<double>(id.singular_values.data(), id.singular_values.data() + id.singular_values.size());
  j["observability"] = IndicesJson(id.observability);
  j["observability_identifiable_set"] = IndicesJson(id.observability_base);
  auto combos = [](const std::vector<Combination>& list) {
    nlohmann::json a = nlohmann::json::array();
    for (const Combination& c : list) {
      a.push_back({{"combination", TermsJson(c.terms)}, {"singular_value", c.singular_value}, {"words", c.words}});
    }
    return a;
  };
  j["unidentifiable"] = combos(id.unidentifiable);
  j["weakly_identifiable"] = combos(id.weakly_identifiable);
  nlohmann::json base = nlohmann::json::array();
  for (int b : id.base) base.push_back(id.columns[b].name);
  j["identifiable_set"] = base;
  nlohmann::json dep = nlohmann::json::array();
  for (const DependentParameter& d : id.dependents) {
    dep.push_back({{"name", d.name}, {"expression", TermsJson(d.expression)}, {"fit_residual", d.fit_residual}});
  }
  j["dependent"] = dep;
  j["auto_fixed"] = auto_fixed;
  nlohmann::json c = {{"ok", cov.ok},
                      {"parameters", cov.parameters},
                      {"conditional_on_fixed", cov.conditional_on},
                      {"variance_factor", cov.variance_factor},
                      {"scaled_by_variance_factor", cov.scaled}};
  if (!cov.ok) c["message"] = cov.message;
  if (cov.ok) {
    c["std"] = std::vector<double>(cov.std.data(), cov.std.data() + cov.std.size());
    nlohmann::json corr = nlohmann::json::array();
    for (int r = 0; r < cov.correlation.rows(); ++r) {
      std::vector<double> row(cov.correlation.cols());
      for (int k = 0; k < cov.correlation.cols(); ++k) row[k] = cov.correlation(r, k);
      corr.push_back(row);
    }
    c["correlation"] = corr;
    c["position_std_m"] = {
        {"mean", cov.position_std_mean_m}, {"median", cov.position_std_median_m}, {"max", cov.position_std_max_m}};
  }
  j["covariance"] = c;
  return j;
}

Analysis AnalyzeAt(const CalibrationProblem& p, const ParameterValues& at, const ParameterSet& set) {
  Analysis a;
  a.identifiability = AnalyzeIdentifiability(ComputeIdentificationJacobian(p, at, set), set, p.analysis);
  std::vector<std::string> held;
  for (int d : a.identifiability.dependent) {
    const FreeColumn& c = a.identifiability.columns[d];
    if (!set.prior[c.block][c.coord].active) held.push_back(c.name);
  }
  a.covariance = ComputeCovariance(p, at, FixDependent(set, a.identifiability), held);
  return a;
}

namespace {

void WarnRankDeficient(const CalibrationProblem& p, const Identifiability& before, Reporter& reporter) {
  const int n = static_cast<int>(before.columns.size());
  char head[200];
  std::snprintf(head,
                sizeof head,
                "\nWARNING: rank-deficient problem: %d free parameters read by the data, rank %d. "
                "%d combinations are not identifiable from these data:",
                n,
                before.rank,
                n - before.rank);
  std::string text = head;
  for (const Combination& c : before.unidentifiable) text += "\n  - " + c.words;
  text += "\n";
  std::string held, by_prior;
  for (int d : before.dependent) {
    const FreeColumn& c = before.columns[d];
    (p.parameters.prior[c.block][c.coord].active ? by_prior : held) += " " + c.name;
  }
  if (!by_prior.empty()) text += "their priors decide, where the data cannot:" + by_prior + "\n";
  if (!held.empty()) {
    text += p.auto_fix ? "identifiability.auto_fix holds the dependent values at their initial values:" + held
                       : "They will drift along what the data cannot see; their individual values mean nothing. Set "
                         "\"identifiability\": {\"auto_fix\": true} to fix them (see identifiability.json).";
  }
  reporter.Warning(text + "\n");
}

}  // namespace

ParameterSet SolvedSet(const CalibrationProblem& p, const Identifiability& before, std::vector<std::string>* fixed) {
  if (!p.auto_fix || before.rank == static_cast<int>(before.columns.size())) return p.parameters;
  for (int d : before.dependent) {
    const FreeColumn& c = before.columns[d];
    if (!p.parameters.prior[c.block][c.coord].active) fixed->push_back(c.name);
  }
  return FixDependent(p.parameters, before);
}

AnalyzedRun RunAndAnalyze(const CalibrationProblem& p, Reporter& reporter, bool warn) {
  RequireEnoughResiduals(p, p.parameters);
  AnalyzedRun out;
  const Identifiability before =
      AnalyzeIdentifiability(ComputeIdentificationJacobian(p, p.initial, p.parameters), p.parameters, p.analysis);
  out.before = before;
  const int n = static_cast<int>(before.columns.size());
  if (before.rank < n && warn) {
    WarnRankDeficient(p, before, reporter);
  } else if (before.rank == n) {
    reporter.Progress("identifiability: " + std::to_string(n) + " free parameters, full rank");
  }
  out.solved_set = SolvedSet(p, before, &out.auto_fixed);
  out.run = Run(p, out.solved_set, reporter);
  if (out.run.best < 0) return out;
  if (p.analysis.bias_correction_draws > 0) {
    TrialResult& best = out.run.trials[out.run.best];
    const Identifiability id = AnalyzeIdentifiability(
        ComputeIdentificationJacobian(p, best.final, out.solved_set), out.solved_set, p.analysis, nullptr);
    reporter.Progress("bias correction: " + std::to_string(p.analysis.bias_correction_draws) +
                      " datasets redrawn from the estimate");
    out.bias = EstimateBias(p, best.final, FixDependent(out.solved_set, id), p.analysis.bias_correction_draws,
                            /*seed=*/1, /*threads=*/std::max(1, p.solver.num_threads));
    best.final = CorrectBias(p, best.final, *out.bias);
    best.after = Evaluate(p, best.final, out.solved_set, out.run.observed);
  }
  const ParameterValues& solution = out.run.trials[out.run.best].final;
  out.at_solution.identifiability = AnalyzeIdentifiability(
      ComputeIdentificationJacobian(p, solution, p.parameters), p.parameters, p.analysis, &before);
  std::vector<std::string> held = out.auto_fixed;
  ParameterSet cov_set = out.solved_set;
  if (out.auto_fixed.empty()) {
    const Identifiability& id = out.at_solution.identifiability;
    for (int d : id.dependent) {
      if (!p.parameters.prior[id.columns[d].block][id.columns[d].coord].active) held.push_back(id.columns[d].name);
    }
    cov_set = FixDependent(p.parameters, id);
  }
  out.at_solution.covariance = ComputeCovariance(p, solution, cov_set, held);
  return out;
}

std::vector<DatasetContribution> DatasetContributions(const CalibrationProblem& p,
                                                      const ParameterValues& at,
                                                      const ParameterSet& set,
                                                      const Identifiability& full) {
  std::vector<DatasetContribution> out;
  if (p.datasets.size() < 2 || full.base.empty()) return out;
  const IdentificationJacobian jac = ComputeIdentificationJacobian(p, at, set);
  // The base columns, scaled as in the full analysis (same columns, same order).
  const int nb = static_cast<int>(full.base.size());
  Eigen::MatrixXd Jb(jac.J.rows(), nb);
  for (int k = 0; k < nb; ++k) {
    const FreeColumn& c = full.columns[full.base[k]];
    int col = -1;
    for (size_t j = 0; j < jac.columns.size(); ++j) {
      if (jac.columns[j].name == c.name) col = static_cast<int>(j);
    }
    if (col < 0) return out;  // another free set: nothing comparable
    Jb.col(k) = jac.J.col(col) * c.scale;
  }
  std::vector<int> first(p.datasets.size() + 1, 0);
  for (size_t d = 0; d < p.datasets.size(); ++d) first[d + 1] = first[d] + p.datasets[d].builder->num_samples();
  auto log_det = [&](const Eigen::MatrixXd& A, Eigen::VectorXd* sv) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(A);
    *sv = svd.singularValues();
    double sum = 0;
    for (int i = 0; i < sv->size(); ++i) sum += std::log((*sv)[i]);
    return sum;  // log sqrt det(A^T A)
  };
  Eigen::VectorXd sv_all;
  const double all = log_det(Jb, &sv_all);
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    DatasetContribution c;
    c.name = p.datasets[d].spec.name;
    c.samples = p.datasets[d].builder->num_samples();
    std::vector<int> rows;
    for (int r = 0; r < Jb.rows(); ++r) {
      const int s = jac.sample_of_row[r];
      if (s < first[d] || s >= first[d + 1]) rows.push_back(r);
    }
    Eigen::MatrixXd without(static_cast<Eigen::Index>(rows.size()), nb);
    for (size_t i = 0; i < rows.size(); ++i) without.row(static_cast<Eigen::Index>(i)) = Jb.row(rows[i]);
    Eigen::VectorXd sv;
    const double rest = rows.size() >= static_cast<size_t>(nb) ? log_det(without, &sv) : 0;
    if (rows.size() < static_cast<size_t>(nb)) sv = Eigen::VectorXd::Zero(nb);
    for (int i = 0; i < sv.size(); ++i) c.rank_without += sv[i] > full.absolute_tolerance;
    const int poses = jac.num_samples - c.samples;
    c.O1_without = ComputeIndices(sv, poses, c.rank_without).O1;
    if (c.rank_without < nb) {
      c.volume_ratio = c.volume_ratio_per_parameter = std::numeric_limits<double>::infinity();
    } else {
      c.volume_ratio = std::exp(all - rest);
      c.volume_ratio_per_parameter = std::exp((all - rest) / nb);
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace calib
