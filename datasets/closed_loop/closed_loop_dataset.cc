#include "datasets/closed_loop/closed_loop_dataset.h"

#include <map>

#include "datasets/dataset.h"
#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "models/base/errors.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

Eigen::Vector3d Point(JsonObject& j, const std::string& key) {
  const std::vector<double> v = j.Numbers(key, 3);
  for (double x : v) {
    if (!(std::abs(x) <= 10)) j.Fail(key, "expected three numbers in [-10, 10] m");
  }
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

std::vector<ClosedLoopRow> ReadRows(const std::filesystem::path& file,
                                    const RobotModel& model,
                                    const std::vector<int>& required,
                                    std::vector<ContactGroup>* groups,
                                    bool listed) {
  const CsvTable table = ReadCsv(file);
  const JointRows rows = ReadJointRows(table, model, required, {"group"});
  const int col = table.Column("group");
  std::map<std::string, int> index;
  for (size_t g = 0; g < groups->size(); ++g) index[(*groups)[g].name] = static_cast<int>(g);
  std::vector<ClosedLoopRow> out;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const std::string& name = table.rows[r][col];
    if (name.empty()) table.Fail(r, col, "empty contact group name");
    auto it = index.find(name);
    if (it == index.end()) {
      if (listed) table.Fail(r, col, "contact group '" + name + "' is not among the dataset's \"groups\"");
      it = index.emplace(name, static_cast<int>(groups->size())).first;
      ContactGroup g;
      g.name = name;
      groups->push_back(g);
    }
    out.push_back({rows.q[r], it->second, rows.weight[r]});
  }
  return out;
}

}  // namespace

std::shared_ptr<const KinematicPath> ClosedLoopPath(const RobotModel& model,
                                                    const std::string& touched_link,
                                                    const std::string& touched_frame,
                                                    const std::string& touching_frame) {
  Attachment to;
  if (!model.FrameAttachment(touching_frame, &to)) {
    throw InputError("robot '" + model.name + "' has no frame '" + touching_frame + "'");
  }
  if (!touched_link.empty()) {
    const int j = model.JointIndex(touched_link);
    if (j < 0) throw InputError("robot '" + model.name + "' has no joint '" + touched_link + "'");
    return std::make_shared<KinematicPath>(model, model.JointAttachment(j), to);
  }
  return FramePath(model, touched_frame, touching_frame);
}

namespace {

// What the kind's own keys give the reading of its samples.
struct ClosedLoopKeys {
  std::shared_ptr<const KinematicPath> path;  // touched frame -> touching frame
  bool listed = false;                        // the groups are listed: the samples may use no others
  std::vector<bool> has_point;                // per listed group: it gives its point
  // contact_truth, as given
  std::vector<std::pair<std::string, Eigen::Vector3d>> truth;
};

std::vector<ContactGroup> ReadGroups(JsonObject& meta, std::vector<bool>* has_point) {
  std::vector<ContactGroup> groups;
  for (JsonObject& g : meta.Objects("groups")) {
    ContactGroup group;
    group.name = g.String("name");
    group.known = g.Bool("known", false);
    has_point->push_back(g.Has("point"));
    if (has_point->back()) group.point = Point(g, "point");
    if (group.known && !has_point->back()) g.Fail("point", "a known contact needs its point");
    g.Finish();
    for (const ContactGroup& other : groups) {
      if (other.name == group.name) g.Fail("name", "contact group '" + group.name + "' is listed twice");
    }
    groups.push_back(group);
  }
  return groups;
}

// The kind's own keys of the metadata, checked against `model`.
ClosedLoopKeys ReadClosedLoopKeys(JsonObject& meta, const RobotModel& model, ClosedLoopDataset* ds) {
  ClosedLoopKeys keys;
  ds->touched_link = meta.String("touched_link", "");
  ds->touched_frame = meta.String("touched_frame", "");
  if (ds->touched_link.empty() == ds->touched_frame.empty()) {
    meta.Fail("touched_link", "give exactly one of touched_link (a joint: the frame after it) and touched_frame");
  }
  ds->touching_frame = meta.String("touching_frame");
  try {
    keys.path = ClosedLoopPath(model, ds->touched_link, ds->touched_frame, ds->touching_frame);
  } catch (const InputError& e) {
    meta.Fail(ds->touched_link.empty() ? "touched_frame" : "touched_link", e.what());
  }
  keys.listed = meta.Has("groups");
  if (keys.listed) ds->groups = ReadGroups(meta, &keys.has_point);
  if (meta.Has("contact_truth")) {
    JsonObject t = meta.Object("contact_truth");
    for (const std::string& name : t.Keys()) keys.truth.push_back({name, Point(t, name)});
    t.Finish();
  }
  return keys;
}

// Every group needs samples; one without a listed point starts at the mean
// nominal touching point of its samples.
void StartGroupPoints(const std::filesystem::path& file,
                      const RobotModel& model,
                      const KinematicPath& path,
                      std::vector<bool> has_point,
                      ClosedLoopDataset* ds) {
  has_point.resize(ds->groups.size(), false);
  std::vector<Eigen::Vector3d> sum(ds->groups.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(ds->groups.size(), 0);
  for (const ClosedLoopRow& r : ds->samples) {
    sum[r.group] += path.Evaluate(model, r.q.data()).topRightCorner<3, 1>();
    ++count[r.group];
  }
  for (size_t g = 0; g < ds->groups.size(); ++g) {
    if (count[g] == 0)
      throw InputError(file.string() + ": groups: contact group '" + ds->groups[g].name + "' has no samples");
    if (!has_point[g]) ds->groups[g].point = sum[g] / count[g];
  }
}

// The points of contact_truth in the order of `groups` (none without it).
std::vector<Eigen::Vector3d> ContactTruth(const std::filesystem::path& file,
                                          const std::vector<std::pair<std::string, Eigen::Vector3d>>& truth,
                                          const std::vector<ContactGroup>& groups) {
  std::vector<Eigen::Vector3d> out;
  if (truth.empty()) return out;
  for (const ContactGroup& g : groups) {
    bool found = false;
    for (const auto& [name, p] : truth) {
      if (name != g.name) continue;
      out.push_back(p);
      found = true;
    }
    if (!found) throw InputError(file.string() + ": contact_truth: no point for contact group '" + g.name + "'");
  }
  return out;
}

}  // namespace

// The group column holds the group's name.
SampleColumns<ClosedLoopRow> ClosedLoopColumns(const std::vector<ContactGroup>& groups) {
  return {{"group"},
          [groups](const ClosedLoopRow& r, std::vector<std::string>* row) { row->push_back(groups.at(r.group).name); }};
}

ClosedLoopDataset LoadClosedLoopDataset(const std::filesystem::path& file, const RobotModel& model) {
  ClosedLoopDataset ds;
  ClosedLoopKeys keys;
  ds.common =
      ReadDatasetMetadata(file, "closed_loop", [&](JsonObject& meta) { keys = ReadClosedLoopKeys(meta, model, &ds); });
  ds.samples = ReadRows(ds.common.samples_file, model, keys.path->Variables(), &ds.groups, keys.listed);
  StartGroupPoints(file, model, *keys.path, keys.has_point, &ds);
  ds.contact_truth = ContactTruth(file, keys.truth, ds.groups);
  if (!ds.common.held_out_file.empty()) {
    const CsvTable table = ReadCsv(ds.common.held_out_file);
    ds.held_out = ReadJointRows(table, model, keys.path->Variables(), {}).q;
  }
  return ds;
}

nlohmann::json ContactGroupsJson(const std::vector<ContactGroup>& groups) {
  nlohmann::json out = nlohmann::json::array();
  for (const ContactGroup& g : groups) {
    out.push_back({{"name", g.name}, {"point", {g.point.x(), g.point.y(), g.point.z()}}, {"known", g.known}});
  }
  return out;
}

nlohmann::json ClosedLoopMetadata(const ClosedLoopDataset& ds) {
  nlohmann::json meta = {
      {"kind", "closed_loop"}, {"touching_frame", ds.touching_frame}, {"groups", ContactGroupsJson(ds.groups)}};
  if (!ds.touched_link.empty()) meta["touched_link"] = ds.touched_link;
  if (!ds.touched_frame.empty()) meta["touched_frame"] = ds.touched_frame;
  if (!ds.contact_truth.empty()) {
    nlohmann::json t = nlohmann::json::object();
    for (size_t g = 0; g < ds.groups.size(); ++g) {
      t[ds.groups[g].name] = {ds.contact_truth[g].x(), ds.contact_truth[g].y(), ds.contact_truth[g].z()};
    }
    meta["contact_truth"] = t;
  }
  return meta;
}

namespace {

void WriteClosedLoopSubset(const ClosedLoopDataset& ds,
                           const RobotModel& model,
                           const std::vector<int>& indices,
                           const std::filesystem::path& dir,
                           const std::string& description) {
  ClosedLoopDataset sub = ds;
  sub.groups.clear();
  sub.contact_truth.clear();
  sub.samples.clear();
  std::vector<int> new_index(ds.groups.size(), -1);
  for (int i : indices) {
    ClosedLoopRow r = ds.samples.at(i);
    if (new_index[r.group] < 0) {
      new_index[r.group] = static_cast<int>(sub.groups.size());
      sub.groups.push_back(ds.groups[r.group]);
      if (!ds.contact_truth.empty()) sub.contact_truth.push_back(ds.contact_truth[r.group]);
    }
    r.group = new_index[r.group];
    sub.samples.push_back(r);
  }
  WriteSampleCsv(dir / "samples.csv", model, ClosedLoopColumns(sub.groups), sub.samples, description);
  nlohmann::json meta = ClosedLoopMetadata(sub);
  meta["samples"] = "samples.csv";
  WriteSubsetMetadata(ds.common, dir, meta, description);
}

// The noise is how well a contact is held: the job's sigma_m, else the
// dataset's position_sigma_m.
Dataset LoadClosedLoop(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  auto ds = std::make_shared<const ClosedLoopDataset>(LoadClosedLoopDataset(spec.path, model));
  const NoiseModel noise = ChooseNoise(spec, ds->common, reporter);
  std::vector<ContactSample> samples;
  for (const ClosedLoopRow& r : ds->samples) {
    ContactSample s;
    s.q = r.q;
    s.group = r.group;
    s.weight = r.weight;
    s.noise = noise;
    samples.push_back(std::move(s));
  }
  Dataset d =
      FileDataset(ds->common,
                  model,
                  MakeClosedLoopBuilder(ClosedLoopPath(model, ds->touched_link, ds->touched_frame, ds->touching_frame),
                                        ds->groups,
                                        std::move(samples),
                                        spec.loss));
  for (size_t g = 0; g < ds->contact_truth.size(); ++g) {
    if (!ds->groups[g].known)
      d.own_truth.push_back({ds->contact_truth[g].x(), ds->contact_truth[g].y(), ds->contact_truth[g].z()});
  }
  d.held_out = ds->held_out;
  d.write_subset = [ds](const RobotModel& m,
                        const std::vector<int>& indices,
                        const std::filesystem::path& dir,
                        const std::string& description) { WriteClosedLoopSubset(*ds, m, indices, dir, description); };
  return d;
}

const bool kClosedLoopDatasetRegistered = RegisterDatasetKind("closed_loop", LoadClosedLoop);

}  // namespace
}  // namespace calib
