#include "calib/analysis/simulator_draws.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "calib/analysis/analysis.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/engine/concurrent.h"
#include "calib/engine/job.h"
#include "datasets/scenario.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {

bool SimulatorDrawOptions::IsValid(std::string* error) const {
  if (draws < 2 || draws > 100000) {
    *error = "draws must lie in [2, 100000]";
    return false;
  }
  if (threads < 1 || threads > 256) {
    *error = "threads must lie in [1, 256]";
    return false;
  }
  return true;
}

namespace {

// One job on one draw: z per base value and the NEES, or why not.
struct Check {
  bool ok = false;
  std::string failure;
  std::vector<std::pair<std::string, double>> z;
  double nees = 0;
  int dof = 0;
};

Check CheckRun(const std::filesystem::path& job_file, const std::string& dataset, const std::filesystem::path& file) {
  Check out;
  JobDatasets source;
  source.replaced[dataset] = file;
  const CalibrationProblem problem = LoadJob(job_file, SilentReporter(), source);
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), /*warn=*/false);
  if (run.run.best < 0) {
    out.failure = "no start converged";
    return out;
  }
  const std::optional<ParameterValues> truth = TruthValues(problem);
  const CovarianceReport& cov = run.at_solution.covariance;
  if (!truth || !cov.ok) {
    out.failure = truth ? "no covariance (" + cov.message + ")" : "the draw has no truth";
    return out;
  }
  const Identifiability& id = run.at_solution.identifiability;
  const ParameterValues& final = run.run.trials[run.run.best].final;
  const TruthEquivalentResult te = TruthEquivalent(problem, problem.parameters, id, *truth, final);
  if (te.values.empty()) {
    out.failure = "the noise-free solve for the truth-equivalent values did not converge";
    return out;
  }
  const std::vector<double> x = CoordinateValues(problem.layout, final, problem.initial);
  std::map<std::string, double> error;
  for (size_t k = 0; k < te.values.size(); ++k) {
    const FreeColumn& c = id.columns[id.base[k]];
    error[c.name] = x[c.index] - te.values[k];
  }
  // The covariance's own parameters that have a truth-equivalent value.
  std::vector<int> rows;
  for (size_t i = 0; i < cov.parameters.size(); ++i) {
    if (error.count(cov.parameters[i]) && cov.std[i] > 0) rows.push_back(static_cast<int>(i));
  }
  const double unscale = cov.scaled ? 1.0 / cov.variance_factor : 1.0;
  Eigen::MatrixXd C(rows.size(), rows.size());
  Eigen::VectorXd e(rows.size());
  for (size_t a = 0; a < rows.size(); ++a) {
    e[a] = error[cov.parameters[rows[a]]];
    for (size_t b = 0; b < rows.size(); ++b) C(a, b) = cov.covariance(rows[a], rows[b]) * unscale;
    out.z.emplace_back(cov.parameters[rows[a]], e[a] / cov.std[rows[a]]);  // by the std the run reports
  }
  if (rows.empty()) {
    out.failure = "no value of the covariance has a truth-equivalent";
    return out;
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(C);
  out.nees = e.dot(ldlt.solve(e));
  out.dof = static_cast<int>(rows.size());
  out.ok = std::isfinite(out.nees);
  if (!out.ok) out.failure = "the covariance is singular";
  return out;
}

// A folder of this process's own for one draw (removed by the caller).
std::filesystem::path MakeDrawFolder(uint64_t seed) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path tmp = fs::temp_directory_path(ec);
  if (ec) throw InputError("simulator draws: no temporary folder (TMPDIR): " + ec.message());
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const fs::path dir =
        tmp / ("calib-draw-" + std::to_string(getpid()) + "-" + std::to_string(seed) + "-" + std::to_string(attempt));
    if (fs::create_directory(dir, ec)) return dir;
    if (ec && ec != std::errc::file_exists) break;
  }
  throw InputError("simulator draws: cannot make a temporary folder in " + tmp.string() +
                   (ec ? ": " + ec.message() : std::string()));
}

// The jobs' one simulated dataset (every job must calibrate the same one),
// into result->dataset; the dataset's name in the jobs.
std::string CheckJobs(const std::vector<std::filesystem::path>& jobs, SimulatorDrawResult* result) {
  std::string dataset_name;
  for (const std::filesystem::path& file : jobs) {
    const CalibrationProblem job = LoadJob(file, SilentReporter());
    if (job.datasets.size() != 1) {
      throw InputError(file.string() + ": datasets: simulator draws redraw one simulated dataset; this job has " +
                       std::to_string(job.datasets.size()));
    }
    const std::filesystem::path path = std::filesystem::weakly_canonical(job.datasets[0].spec.path);
    if (result->dataset.empty()) {
      result->dataset = path;
      dataset_name = job.datasets[0].spec.name;
    } else if (path != result->dataset) {
      throw InputError(file.string() + ": datasets: every job must calibrate the same dataset (" +
                       result->dataset.string() + "), not " + path.string());
    }
    if (job.datasets[0].spec.name != dataset_name) {
      throw InputError(file.string() + ": datasets: name the dataset '" + dataset_name + "' as the first job does");
    }
    JobHonesty h;
    h.job = file.string();
    result->jobs.push_back(h);
  }
  return dataset_name;
}

// One draw: the simulation in a folder of its own (removed after), every job on it.
std::vector<Check> Draw(const SimulatorDrawResult& result,
                        const std::vector<std::filesystem::path>& jobs,
                        const std::string& dataset_name,
                        uint64_t seed) {
  std::vector<Check> checks(jobs.size());
  std::filesystem::path dir;
  try {
    const SimulatedData data = RedrawSimulation(result.dataset, seed, SilentReporter());
    dir = MakeDrawFolder(seed);
    data.write(dir, dir);
    for (size_t j = 0; j < jobs.size(); ++j) checks[j] = CheckRun(jobs[j], dataset_name, dir / "dataset.json");
  } catch (const std::exception& e) {  // bad input, a full disk: this draw fails, the study goes on
    for (Check& c : checks) c.failure = e.what();
  }
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  return checks;
}

std::string ProgressLine(int done, int draws, uint64_t seed, const std::vector<Check>& checks) {
  std::string line = "  draw " + std::to_string(done) + "/" + std::to_string(draws) + " (seed " +
                     std::to_string(seed) + "):";
  for (size_t j = 0; j < checks.size(); ++j) {
    const Check& c = checks[j];
    double sq = 0;
    for (const auto& [name, z] : c.z) sq += z * z;
    char cell[120] = " failed";
    if (c.ok) std::snprintf(cell, sizeof cell, " rms z %.2f, NEES %.1f of %d", std::sqrt(sq / c.z.size()), c.nees, c.dof);
    line += (j ? ";" : "") + std::string(cell);
  }
  return line;
}

// One job's figures over its draws (`checks[k]` of seed `seeds[k]`).
void Summarise(const std::vector<const Check*>& checks, const std::vector<uint64_t>& seeds, JobHonesty* h) {
  std::map<std::string, int> index;
  double sq = 0, nees = 0;
  int dof = 0;
  for (size_t k = 0; k < checks.size(); ++k) {
    const Check& c = *checks[k];
    if (!c.ok) {
      h->failures.push_back("seed " + std::to_string(seeds[k]) + ": " + c.failure);
      continue;
    }
    ++h->runs;
    nees += c.nees;
    dof += c.dof;
    for (const auto& [name, z] : c.z) {
      auto it = index.find(name);
      if (it == index.end()) {
        it = index.emplace(name, static_cast<int>(h->per_value.size())).first;
        h->per_value.push_back({name});
      }
      JobHonesty::Value& v = h->per_value[it->second];
      ++v.count;
      v.mean_z += z;
      v.rms_z += z * z;
      sq += z * z;
      ++h->values;
      h->beyond_3_sigma += std::abs(z) > 3;
    }
  }
  for (JobHonesty::Value& v : h->per_value) {
    v.mean_z /= v.count;
    v.rms_z = std::sqrt(v.rms_z / v.count);
  }
  if (h->values > 0) h->pooled_rms_z = std::sqrt(sq / h->values);
  h->gaussian_beyond_3_sigma = 0.0027 * h->values;
  if (h->runs > 0) {
    h->mean_nees = nees / h->runs;
    h->nees_dof = static_cast<double>(dof) / h->runs;
    h->nees_band_lo = ChiSquareQuantile(dof, 0.025) / h->runs;
    h->nees_band_hi = ChiSquareQuantile(dof, 0.975) / h->runs;
  }
}

}  // namespace

SimulatorDrawResult RunSimulatorDraws(const std::vector<std::filesystem::path>& jobs,
                                      const SimulatorDrawOptions& options,
                                      Reporter& reporter) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("simulator draws: " + error);
  if (jobs.empty()) throw InputError("simulator draws: no job");
  SimulatorDrawResult result;
  const std::string dataset_name = CheckJobs(jobs, &result);
  ReadRecipe(result.dataset, options.first_seed, &result.scenario);  // refuses a dataset without a recipe now
  for (int k = 0; k < options.draws; ++k) result.seeds.push_back(options.first_seed + k);
  // Draw k has its own seed: the result does not depend on the threads.
  std::vector<std::vector<Check>> checks(options.draws);
  int done = 0;
  std::mutex lock;
  ForEachIndex(options.draws, options.threads, [&](int k) {
    checks[k] = Draw(result, jobs, dataset_name, result.seeds[k]);
    std::lock_guard<std::mutex> guard(lock);
    reporter.Progress(ProgressLine(++done, options.draws, result.seeds[k], checks[k]));
  });
  ThrowIfInterrupted("the simulator draws");
  for (size_t j = 0; j < jobs.size(); ++j) {
    std::vector<const Check*> of_job;
    for (const std::vector<Check>& c : checks) of_job.push_back(&c[j]);
    Summarise(of_job, result.seeds, &result.jobs[j]);
  }
  return result;
}

std::string SimulatorDrawTable(const SimulatorDrawResult& r) {
  std::ostringstream out;
  out << "Simulator draws of " << r.dataset.string() << " (scenario " << (r.scenario.empty() ? "?" : r.scenario)
      << "), seeds " << r.seeds.front() << "-" << r.seeds.back() << ": each estimate against its truth-equivalent "
      << "by the std its run reports\n\n"
      << "| job | runs | pooled rms z | beyond 3σ (Gaussian) | mean NEES (95 % band) | largest mean z | values "
         "biased > 1σ on average |\n|---|---|---|---|---|---|---|\n";
  for (const JobHonesty& h : r.jobs) {
    std::vector<const JobHonesty::Value*> biased;
    const JobHonesty::Value* largest = nullptr;
    for (const JobHonesty::Value& v : h.per_value) {
      if (std::abs(v.mean_z) > 1) biased.push_back(&v);
      if (!largest || std::abs(v.mean_z) > std::abs(largest->mean_z)) largest = &v;
    }
    char top[160] = "–";
    if (largest) std::snprintf(top, sizeof top, "`%s` %+.2f", largest->name.c_str(), largest->mean_z);
    std::sort(biased.begin(), biased.end(), [](auto* a, auto* b) { return std::abs(a->mean_z) > std::abs(b->mean_z); });
    std::string words;
    for (const JobHonesty::Value* v : biased) {
      char cell[160];
      std::snprintf(cell, sizeof cell, "%s`%s` %+.2f", words.empty() ? "" : ", ", v->name.c_str(), v->mean_z);
      words += cell;
    }
    char row[400];
    std::snprintf(row,
                  sizeof row,
                  " | %d of %zu | %.2f | %d of %d (%.1f) | %.1f ([%.1f, %.1f], dof %.0f) | ",
                  h.runs,
                  r.seeds.size(),
                  h.pooled_rms_z,
                  h.beyond_3_sigma,
                  h.values,
                  h.gaussian_beyond_3_sigma,
                  h.mean_nees,
                  h.nees_band_lo,
                  h.nees_band_hi,
                  h.nees_dof);
    out << "| " << h.job << row << top << " | " << (words.empty() ? "none" : words) << " |\n";
  }
  for (const JobHonesty& h : r.jobs) {
    for (const std::string& f : h.failures) out << "\n- " << h.job << ": " << f;
  }
  if (!r.jobs.empty() && std::any_of(r.jobs.begin(), r.jobs.end(), [](const JobHonesty& h) {
        return !h.failures.empty();
      })) {
    out << "\n";
  }
  return out.str();
}

}  // namespace calib
