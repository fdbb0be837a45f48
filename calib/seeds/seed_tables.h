// The seed's Tables I and II (seed 000) rebuilt from the result.json files of
// calibration runs: end-effector error before/after (mean +- std over starts)
// and the DH parameters in the seed's convention (reversed links negated).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace calib {

// Throws InputError for a missing or malformed result.json.
std::string SeedTables(const std::vector<std::filesystem::path>& run_dirs);

}  // namespace calib
