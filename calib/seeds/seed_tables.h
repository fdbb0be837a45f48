// The seed's Tables I and II (seed 000) rebuilt from the result.json files of
// calibration runs: end-effector error before/after (mean +- std over starts)
// and the DH parameters in the seed's convention (reversed links negated).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace calib {

// The run folders among `paths`: each is a run folder (it holds a
// result.json) or a folder of them (the folders directly inside it that hold
// one, by name). A folder inside without a result.json (an analyze or
// evaluate output, anything else) is not read and goes into `skipped` (a
// sentence each). Throws InputError for a path that is no folder, or a
// folder with no run in it.
std::vector<std::filesystem::path> FindRunFolders(const std::vector<std::filesystem::path>& paths,
                                                  std::vector<std::string>* skipped);

// The tables of the runs in `run_dirs` (run folders). Throws InputError for
// a missing or malformed result.json, naming the file and what it lacks.
std::string SeedTables(const std::vector<std::filesystem::path>& run_dirs);

}  // namespace calib
