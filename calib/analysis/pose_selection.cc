#include "calib/analysis/pose_selection.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "calib/analysis/analysis.h"
#include "models/base/eigen_decompositions.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {

Eigen::MatrixXd Information(const std::vector<Eigen::MatrixXd>& blocks, const std::vector<int>& chosen, int n) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int k : chosen) M.noalias() += blocks[k].transpose() * blocks[k];
  return M;
}

double LogDet(const Eigen::MatrixXd& M) {
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
}

// The poses chosen so far, in the order chosen, and which candidates they are.
struct Picks {
  std::vector<int> chosen;
  std::vector<bool> used;
};

// Greedy addition: until `count` poses are chosen, the unused candidate of
// the highest score(k) (the first of equals) goes to take(k), then is chosen.
template <typename Score, typename Take>
void AddGreedily(size_t candidates, int count, Score score, Take take, Picks* picks) {
  while (static_cast<int>(picks->chosen.size()) < count) {
    int best = -1;
    double best_score = -std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < candidates; ++k) {
      if (picks->used[k]) continue;
      const double s = score(k);
      if (s > best_score) {
        best_score = s;
        best = static_cast<int>(k);
      }
    }
    take(best);
    picks->chosen.push_back(best);
    picks->used[best] = true;
  }
}

// Greedy D-optimal addition with M^-1 kept by Woodbury updates; M starts at
// eps I so that the first poses can be ranked.
void GreedyD(const std::vector<Eigen::MatrixXd>& blocks, int count, double eps, Picks* picks) {
  const int n = static_cast<int>(blocks[0].cols());
  Eigen::MatrixXd Minv = Eigen::MatrixXd::Identity(n, n) / eps;
  // M += G^T G: M^-1 -= M^-1 G^T S^-1 G M^-1, S = I + G M^-1 G^T.
  auto add = [&](int k) {
    const Eigen::MatrixXd& G = blocks[k];
    const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(G.rows(), G.rows()) + G * Minv * G.transpose();
    Minv -= Minv * G.transpose() * S.inverse() * G * Minv;
  };
  for (int k : picks->chosen) add(k);
  // det(M + G^T G) = det M * det(I + G M^-1 G^T)
  auto gain = [&](size_t k) {
    const Eigen::MatrixXd& G = blocks[k];
    const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(G.rows(), G.rows()) + G * Minv * G.transpose();
    return std::log(S.determinant());
  };
  AddGreedily(blocks.size(), count, gain, add, picks);
}

// Greedy addition for an eigenvalue criterion (no cheap update): full
// evaluation of each candidate.
void GreedyEigen(const std::vector<Eigen::MatrixXd>& blocks, int count, PoseCriterion criterion, Picks* picks) {
  const int n = static_cast<int>(blocks[0].cols());
  Eigen::MatrixXd M = Information(blocks, picks->chosen, n);
  AddGreedily(
      blocks.size(),
      count,
      [&](size_t k) { return PoseIndex(M + blocks[k].transpose() * blocks[k], criterion, 1); },
      [&](int k) { M += blocks[k].transpose() * blocks[k]; },
      picks);
}

// Exchange passes: swap a chosen pose for an unused one while the criterion
// improves. For O1 the swap is scored with two determinant-lemma updates.
void Exchange(const std::vector<Eigen::MatrixXd>& blocks,
              const PoseSelectionOptions& o,
              Picks* picks,
              PoseSelection* out) {
  const int n = static_cast<int>(blocks[0].cols());
  const int N = static_cast<int>(picks->chosen.size());
  for (int pass = 0; pass < o.max_exchange_passes; ++pass) {
    ThrowIfInterrupted("selecting poses");
    ++out->passes;
    bool improved = false;
    for (int slot = 0; slot < N; ++slot) {
      Eigen::MatrixXd M = Information(blocks, picks->chosen, n);
      const double current = o.criterion == PoseCriterion::kO1 ? LogDet(M) : PoseIndex(M, o.criterion, N);
      const Eigen::MatrixXd& Gi = blocks[picks->chosen[slot]];
      const Eigen::MatrixXd M_minus = M - Gi.transpose() * Gi;
      int best = -1;
      double best_value = current;
      if (o.criterion == PoseCriterion::kO1) {
        const Eigen::LLT<Eigen::MatrixXd> llt(M_minus);
        if (llt.info() != Eigen::Success) continue;  // this pose is needed for full rank
        const Eigen::MatrixXd Minv_minus = llt.solve(Eigen::MatrixXd::Identity(n, n));
        const double base = LogDet(M_minus);
        for (size_t k = 0; k < blocks.size(); ++k) {
          if (picks->used[k]) continue;
          const Eigen::MatrixXd& G = blocks[k];
          const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(G.rows(), G.rows()) + G * Minv_minus * G.transpose();
          const double value = base + std::log(S.determinant());
          if (value > best_value + 1e-10) {  // log det: additive margin
            best_value = value;
            best = static_cast<int>(k);
          }
        }
      } else {
        for (size_t k = 0; k < blocks.size(); ++k) {
          if (picks->used[k]) continue;
          const double value = PoseIndex(M_minus + blocks[k].transpose() * blocks[k], o.criterion, N);
          if (value > best_value * (1 + 1e-12)) {
            best_value = value;
            best = static_cast<int>(k);
          }
        }
      }
      if (best >= 0) {
        picks->used[picks->chosen[slot]] = false;
        picks->used[best] = true;
        picks->chosen[slot] = best;
        ++out->exchanges;
        improved = true;
      }
    }
    if (!improved) break;
  }
}

}  // namespace

const NameTable<PoseCriterion>& PoseCriterionNames() {
  static const NameTable<PoseCriterion> names = {{PoseCriterion::kO1, "O1"},
                                                 {PoseCriterion::kO3, "O3"},
                                                 {PoseCriterion::kO4, "O4"},
                                                 {PoseCriterion::kAccuracy, "accuracy"}};
  return names;
}

bool PoseSelectionOptions::IsValid(int num_samples, std::string* error) const {
  if (criterion == PoseCriterion::kAccuracy) {
    *error = "--criterion must be O1, O3 or O4 (accuracy is calib plan's), got 'accuracy'";
    return false;
  }
  if (count < 1 || count >= num_samples) {
    *error = "--count must be between 1 and the number of samples - 1 (" + std::to_string(num_samples - 1) + "), got " +
             std::to_string(count);
    return false;
  }
  return true;
}

double PoseIndex(const Eigen::MatrixXd& M, PoseCriterion criterion, int n_poses) {
  // sigma_i(J) = sqrt(lambda_i(J^T J)).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);  // ascending
  const double lmin = lambda[0], lmax = lambda[lambda.size() - 1];
  if (criterion == PoseCriterion::kO3) return std::sqrt(lmin);
  if (criterion == PoseCriterion::kO4) return lmax > 0 ? lmin / std::sqrt(lmax) : 0.0;
  if (lmin <= 0) return 0.0;
  return std::exp(0.5 * lambda.array().log().mean()) / std::sqrt(static_cast<double>(n_poses));
}

std::vector<Eigen::MatrixXd> SampleBlocks(const CalibrationProblem& problem, int* num_parameters) {
  if (problem.datasets.size() != 1) {
    throw InputError(WhereOf(problem) + ": datasets: pose selection works on a problem with exactly one dataset");
  }
  const IdentificationJacobian full = ComputeIdentificationJacobian(problem, problem.initial, problem.parameters);
  const Identifiability id = AnalyzeIdentifiability(full, problem.parameters, problem.analysis);
  // Base columns, scaled as in the analysis of all samples.
  Eigen::MatrixXd J(full.J.rows(), id.base.size());
  for (size_t k = 0; k < id.base.size(); ++k) J.col(k) = id.scaled_jacobian.col(id.base[k]);
  *num_parameters = static_cast<int>(id.base.size());
  std::vector<Eigen::MatrixXd> blocks(full.num_samples);
  for (int r0 = 0; r0 < J.rows();) {
    int r1 = r0;
    while (r1 < J.rows() && full.sample_of_row[r1] == full.sample_of_row[r0]) ++r1;
    blocks[full.sample_of_row[r0]] = J.middleRows(r0, r1 - r0);
    r0 = r1;
  }
  return blocks;
}

PoseSelection SelectPoses(const std::vector<Eigen::MatrixXd>& blocks, const PoseSelectionOptions& o) {
  std::string error;
  if (!o.IsValid(static_cast<int>(blocks.size()), &error)) throw InputError(error);
  const int n = static_cast<int>(blocks[0].cols());
  PoseSelection out;
  out.num_parameters = n;
  std::vector<int> all(blocks.size());
  std::iota(all.begin(), all.end(), 0);
  const Eigen::MatrixXd M_all = Information(blocks, all, n);
  out.index_all = PoseIndex(M_all, o.criterion, static_cast<int>(blocks.size()));
  std::mt19937_64 rng(o.seed);
  for (int r = 0; r < o.random_subsets; ++r) {
    std::vector<int> pick = all;
    std::shuffle(pick.begin(), pick.end(), rng);
    pick.resize(o.count);
    out.random_choices.push_back(pick);
    out.index_random += PoseIndex(Information(blocks, pick, n), o.criterion, o.count) / o.random_subsets;
  }
  Picks picks;
  picks.used.assign(blocks.size(), false);
  const std::vector<int>& chosen = picks.chosen;
  const double eps = 1e-9 * M_all.trace() / n;
  if (o.criterion == PoseCriterion::kO1) {
    GreedyD(blocks, o.count, eps, &picks);
  } else {
    // Eigenvalue criteria are flat until the information is full rank: start
    // with D-optimal poses up to ceil(n / rows per pose), then follow the criterion.
    const int seed_poses =
        std::min(o.count, (n + static_cast<int>(blocks[0].rows()) - 1) / static_cast<int>(blocks[0].rows()));
    GreedyD(blocks, seed_poses, eps, &picks);
    GreedyEigen(blocks, o.count, o.criterion, &picks);
  }
  out.index_greedy = PoseIndex(Information(blocks, chosen, n), o.criterion, o.count);
  Exchange(blocks, o, &picks, &out);
  out.index_after = PoseIndex(Information(blocks, chosen, n), o.criterion, o.count);
  out.indices = chosen;
  std::sort(out.indices.begin(), out.indices.end());
  return out;
}

CalibrationProblem SubsetProblem(const CalibrationProblem& problem, const std::vector<int>& indices) {
  CalibrationProblem out = problem;
  Dataset& d = out.datasets.at(0);
  d.builder = problem.datasets.at(0).builder->Subset(indices);
  if (d.write_subset) {
    // Subset indices of the subset are indices into `indices`.
    d.write_subset = [write = d.write_subset, indices](const RobotModel& model,
                                                       const std::vector<int>& picked,
                                                       const std::filesystem::path& dir,
                                                       const std::string& text) {
      std::vector<int> original;
      for (int i : picked) original.push_back(indices.at(i));
      write(model, original, dir, text);
    };
  }
  return out;
}

}  // namespace calib
