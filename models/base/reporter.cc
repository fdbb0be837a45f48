#include "models/base/reporter.h"

namespace calib {
namespace {

class Silent : public Reporter {
 public:
  void Progress(const std::string&) override {}
  void Warning(const std::string&) override {}
};

}  // namespace

Reporter& SilentReporter() {
  static Silent silent;
  return silent;
}

}  // namespace calib
