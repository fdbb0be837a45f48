#include "problems/problem_builder.h"

namespace calib {

std::vector<int> PathEndFrames(const KinematicPath& path) {
  std::vector<int> out;
  for (int f : {path.from_frame(), path.to_frame()}) {
    if (f >= 0) out.push_back(f);
  }
  return out;
}

}  // namespace calib
