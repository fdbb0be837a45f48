// `calib montecarlo`'s files: montecarlo.json (every figure) and montecarlo.md
// (the table), for either study: the model's own noise on fixed poses
// (monte_carlo.h, against the Cramér-Rao bound) or whole datasets drawn again
// from the simulator (simulator_draws.h).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "calib/analysis/monte_carlo.h"
#include "calib/analysis/simulator_draws.h"

namespace calib {

nlohmann::json ToJson(const MonteCarloResult& r);
nlohmann::json ToJson(const SimulatorDrawResult& r);

// Writes dir/montecarlo.json and dir/montecarlo.md.
void WriteMonteCarloOutputs(const std::filesystem::path& dir, const nlohmann::json& result, const std::string& table);

}  // namespace calib
