// Progress and warnings of long work, without printing from library code: the
// engine, the analysis and the simulators report through this interface; the
// CLI renders it on stderr (progress silenced by --quiet), tests capture it.
#pragma once

#include <string>

namespace calib {

class Reporter {
 public:
  virtual ~Reporter() = default;
  // A line of progress ("iter 3 cost 1.2e-2", "120/300 self-touches").
  virtual void Progress(const std::string& line) = 0;
  // Something the user must read (a rank-deficient problem, unstated noise).
  virtual void Warning(const std::string& text) = 0;
};

// Drops everything.
Reporter& SilentReporter();

}  // namespace calib
