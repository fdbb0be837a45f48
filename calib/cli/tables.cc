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

constexpr const char* kTablesUsage = "calib tables RUN_DIR... [--quiet]";

int Tables(const std::vector<std::string>& args) {
  std::vector<std::string> skipped;
  const std::vector<std::filesystem::path> runs =
      calib::FindRunFolders(std::vector<std::filesystem::path>(args.begin(), args.end()), &skipped);
  PrintNotes(skipped);
  std::printf("%s", calib::SeedTables(runs).c_str());
  return 0;
}

const bool kTablesRegistered = RegisterCommand(
    "tables",
    {kTablesUsage,
     "Print the seed's tables from the result.json of calib run outputs: RUN_DIR is a run folder, or a folder of "
     "them (the folders directly inside it that hold a result.json, by name; others are named in a note and not "
     "read). Table II: end-effector error before/after (mean ± std over starts), with held-out and parameter error "
     "against the simulated truth where the run has one (-: none); Table I: the DH parameters along the first run's "
     "chain (reversed links negated; not shown, saying why, for a chain not in DH); seed-002 runs (with an "
     "\"evaluation\" block) get the table of that study instead. A result.json that lacks what a table reads is an "
     "error naming the file, the run and the key.",
     {"quiet"},
     Tables,
     Arguments{1, 100000, "folders (RUN_DIR..., each a run folder or a folder of them)", {}}});

}  // namespace
}  // namespace calib::cli
