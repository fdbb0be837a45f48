// A child process for the bench suite: its standard output, exit status,
// wall time and peak resident memory (wait4's rusage: the child's own).
#pragma once

#include <string>
#include <vector>

namespace calib::bench {

struct ProcessResult {
  int exit_code = -1;  // -1: killed by a signal or not started
  std::string output;  // standard output (standard error goes to ours)
  double wall_s = 0;
  long peak_rss_kb = 0;
};

ProcessResult RunProcess(const std::vector<std::string>& argv);

}  // namespace calib::bench
