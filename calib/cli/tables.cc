// `calib tables RUN_DIR...`: the seed's Tables I and II from run folders.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/seeds/seed_tables.h"

namespace calib::cli {
namespace {

constexpr const char* kUsage = "calib tables RUN_DIR...";

int Tables(const std::vector<std::string>& args) {
  std::vector<std::filesystem::path> dirs(args.begin(), args.end());
  std::printf("%s", calib::SeedTables(dirs).c_str());
  return 0;
}

const bool kRegistered = RegisterCommand("tables",
                                         {kUsage,
                                          "Print the seed's Table II (end-effector error before/after, mean ± std over "
                                          "starts, plus held-out and parameter error against the simulated truth) and "
                                          "Table I (DH parameters, reversed links negated) from run folders.",
                                          {},
                                          Tables,
                                          Arguments{1, 100000, "run folders", {}}});

}  // namespace
}  // namespace calib::cli
