#include <set>

#include "models/base/errors.h"
#include "problems/closed_loop/closed_loop_kind.h"

namespace calib {

template class SampleBuilder<ClosedLoopKind>;

std::unique_ptr<ClosedLoopBuilder> MakeClosedLoopBuilder(std::shared_ptr<const KinematicPath> path,
                                                         std::vector<ContactGroup> groups,
                                                         std::vector<ContactSample> samples,
                                                         LossOptions loss) {
  std::set<std::string> names;
  for (const ContactGroup& g : groups) {
    if (!names.insert(g.name).second) throw InputError("contact group '" + g.name + "' is named twice");
  }
  std::vector<int> count(groups.size(), 0);
  for (const ContactSample& s : samples) {
    if (s.group < 0 || s.group >= static_cast<int>(groups.size())) {
      throw InputError("a closed-loop sample names contact group " + std::to_string(s.group) +
                       ", which does not exist");
    }
    ++count[s.group];
  }
  ClosedLoopKind kind;
  int own = 0;
  for (size_t g = 0; g < groups.size(); ++g) {
    if (count[g] == 0) throw InputError("contact group '" + groups[g].name + "' has no samples");
    kind.own_of_group.push_back(groups[g].known ? -1 : own++);
  }
  kind.groups = std::move(groups);
  return std::make_unique<ClosedLoopBuilder>(
      "closed_loop", std::move(kind), std::move(path), std::move(samples), std::move(loss));
}

std::vector<BlockInfo> ClosedLoopKind::OwnBlocks() const {
  std::vector<BlockInfo> blocks;
  for (const ContactGroup& g : groups) {
    if (g.known) continue;
    BlockInfo b;
    b.name = g.name;
    b.size = 3;
    b.coordinates = {g.name + ".x", g.name + ".y", g.name + ".z"};
    b.units = {Unit::kMetre, Unit::kMetre, Unit::kMetre};
    b.free_by_default = true;
    blocks.push_back(std::move(b));
  }
  return blocks;
}

ParameterValues ClosedLoopKind::OwnInitialValues() const {
  ParameterValues v;
  for (const ContactGroup& g : groups) {
    if (!g.known) v.push_back({g.point.x(), g.point.y(), g.point.z()});
  }
  return v;
}

}  // namespace calib
