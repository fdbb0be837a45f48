#include "calib/report/montecarlo_report.h"

#include "datasets/io/json_reader.h"

namespace calib {

nlohmann::json ToJson(const MonteCarloResult& r) {
  nlohmann::json parameters = nlohmann::json::array();
  for (const ParameterStats& s : r.parameters) {
    parameters.push_back({{"name", s.name},
                          {"crlb_std", s.crlb_std},
                          {"sample_std", s.sample_std},
                          {"variance_ratio", s.variance_ratio},
                          {"bias_sigma", s.bias_sigma},
                          {"coverage", s.coverage}});
  }
  return {{"draw", "model"},
          {"question", "are the estimator and its covariance right, given the noise model?"},
          {"draws", r.draws},
          {"converged", r.converged},
          {"num_parameters", r.num_parameters},
          {"held_at_truth", r.fixed},
          {"variance_ratio_band", {r.ratio_band_lo, r.ratio_band_hi}},
          {"bias_band_sigma", r.bias_band},
          {"coverage_band", {r.coverage_band_lo, r.coverage_band_hi}},
          {"nees", r.nees},
          {"nees_band", {r.nees_band_lo, r.nees_band_hi}},
          {"nees_bias", r.nees_bias},
          {"nees_spread", r.nees_spread},
          {"nees_spread_band", {r.nees_spread_band_lo, r.nees_spread_band_hi}},
          {"whitened_cost", r.whitened_cost},
          {"parameters", parameters}};
}

nlohmann::json ToJson(const SimulatorDrawResult& r) {
  nlohmann::json jobs = nlohmann::json::array();
  for (const JobHonesty& h : r.jobs) {
    nlohmann::json values = nlohmann::json::array();
    for (const JobHonesty::Value& v : h.per_value) {
      values.push_back({{"name", v.name}, {"count", v.count}, {"mean_z", v.mean_z}, {"rms_z", v.rms_z}});
    }
    jobs.push_back({{"job", h.job},
                    {"runs", h.runs},
                    {"failures", h.failures},
                    {"values", h.values},
                    {"pooled_rms_z", h.pooled_rms_z},
                    {"beyond_3_sigma", h.beyond_3_sigma},
                    {"gaussian_beyond_3_sigma", h.gaussian_beyond_3_sigma},
                    {"mean_nees", h.mean_nees},
                    {"nees_dof", h.nees_dof},
                    {"nees_band", {h.nees_band_lo, h.nees_band_hi}},
                    {"per_value", values}});
  }
  return {{"draw", "simulator"},
          {"question", "would these error bars be right on the next dataset of this kind?"},
          {"dataset", r.dataset.string()},
          {"scenario", r.scenario},
          {"seeds", r.seeds},
          {"jobs", jobs}};
}

void WriteMonteCarloOutputs(const std::filesystem::path& dir, const nlohmann::json& result, const std::string& table) {
  WriteJsonFile(dir / "montecarlo.json", result);
  WriteTextFile(dir / "montecarlo.md", "# Monte Carlo validation\n\n" + table);
}

}  // namespace calib
