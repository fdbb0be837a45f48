// "closed_loop" samples: a contact held while the joints move (Roncone et al.
// 2014, section IV). Samples come in contact groups; within a group the
// contact is one point c_g fixed in the touched frame (a skin link, the other
// hand, the root for a point fixed in the world), on which the touching point
// (a fingertip, the other palm) must sit:
//
//   r = W (p_e(Phi, theta) - c_g - o)      [3, whitened, unitless]
//
// p_e: the touching point in the touched frame, at the end of the path;
// o: the measured offset, zero for a held contact (synthetic data for Monte
// Carlo put noise there); W: sqrt(w)/sigma I, sigma how well the contact is
// held (taxel spread, finger compliance). An unknown contact is a block of the
// kind's own, "<group>" with coordinates <group>.x, .y, .z [m] (free unless the
// job fixes it, and eliminable: a Schur solver treats the groups like the
// points of bundle adjustment); a known one (a trusted taxel, a calibrated
// fixture point) is data. Two hands held together (palm to palm) and a
// fingertip on a fixed point in the world (touched frame: root) are the same
// kind.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/sample_builder.h"

namespace calib {

struct ContactGroup {
  std::string name;                                 // the block's and its coordinates' prefix
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // initial (unknown) or known value, touched frame [m]
  bool known = false;
};

struct ContactSample : SampleBase {
  int group = 0;  // index into the kind's groups
  // What p_e - c_g was measured to be: zero for a held contact; synthetic
  // measurements (Monte Carlo) put the truth's residual plus noise here.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

struct ClosedLoopKind : MeasurementKind {
  using Sample = ContactSample;
  static constexpr int kResiduals = 3;
  static constexpr int kOwnValues = 3;  // the contact point
  static constexpr auto kMeasured = &ContactSample::offset;

  std::vector<ContactGroup> groups;
  std::vector<int> own_of_group;  // the own-block index of each group (-1: known)

  template <typename T>
  void Predict(const Sample& s, const T* p, T const* const* own, T* h) const {
    const bool known = own_of_group[s.group] < 0;
    for (int i = 0; i < 3; ++i) h[i] = p[i] - (known ? T(groups[s.group].point[i]) : own[0][i]);
  }
  std::vector<BlockInfo> OwnBlocks() const;  // one per unknown group, in group order
  ParameterValues OwnInitialValues() const;
  std::vector<int> OwnBlocksOf(const Sample& s) const {
    const int own = own_of_group[s.group];
    return own < 0 ? std::vector<int>{} : std::vector<int>{own};
  }
};

using ClosedLoopBuilder = SampleBuilder<ClosedLoopKind>;
extern template class SampleBuilder<ClosedLoopKind>;

// Throws InputError for duplicate group names, a group without samples, or
// a sample naming no group.
std::unique_ptr<ClosedLoopBuilder> MakeClosedLoopBuilder(std::shared_ptr<const KinematicPath> path,
                                                         std::vector<ContactGroup> groups,
                                                         std::vector<ContactSample> samples,
                                                         LossOptions loss);

}  // namespace calib
