// The two ways a command ends early that are not bugs: bad user input (a file,
// field or flag that is wrong, or an output place that may not be written) and
// a stop asked for by a signal. The CLI maps them to exit codes 2 and 128 + n.
#pragma once

#include <stdexcept>
#include <string>

namespace calib {

// Bad user input or a refused output: caught in main, printed, exit 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A SIGINT, SIGTERM or SIGHUP asked the program to stop; thrown where work can
// be abandoned cleanly (see models/base/interrupt.h). Exit 128 + signal.
class Interrupted : public std::runtime_error {
 public:
  Interrupted(int signal, const std::string& what);
  int signal() const { return signal_; }

 private:
  int signal_;
};

}  // namespace calib
