#include "datasets/skin_touch_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "calib/json_util.h"
#include "datasets/csv.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

std::vector<int> ParseTaxelIds(const CsvTable& table, size_t r, int c) {
  std::vector<int> ids;
  std::stringstream ss(table.rows[r][c]);
  std::string item;
  while (std::getline(ss, item, ';')) {
    char* end = nullptr;
    const long id = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0') {
      table.Fail(r, c, "expected taxel ids separated by ';', got '" + table.rows[r][c] + "'");
    }
    ids.push_back(static_cast<int>(id));
  }
  if (ids.empty()) table.Fail(r, c, "no taxel ids");
  return ids;
}

std::vector<SkinTouchSample> ReadSamples(const std::filesystem::path& file,
                                         const RobotModel& model,
                                         const std::vector<int>& required_variables,
                                         int touched_joint) {
  const CsvTable table = ReadCsv(file);
  const int taxel_col = table.Column("taxels");
  const int weight_col = table.Column("weight");
  if (taxel_col < 0) throw InputError(table.file + ": missing column 'taxels'");
  for (int v : required_variables) {
    if (table.Column(model.variables[v].name) < 0) {
      throw InputError(table.file + ": missing joint column '" + model.variables[v].name +
                       "' (the touch chain uses it)");
    }
  }
  std::vector<int> var_of_col(table.header.size(), -1);
  for (size_t c = 0; c < table.header.size(); ++c) {
    if (static_cast<int>(c) == taxel_col || static_cast<int>(c) == weight_col) continue;
    var_of_col[c] = model.VariableIndex(table.header[c]);
    if (var_of_col[c] < 0) {
      throw InputError(table.file + ": unknown column '" + table.header[c] +
                       "' (not a joint variable of robot '" + model.name + "')");
    }
  }
  if (table.rows.empty()) throw InputError(table.file + ": no samples");
  std::vector<SkinTouchSample> samples;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    SkinTouchSample s;
    s.line = table.lines[r];
    s.q.assign(model.variables.size(), 0.0);
    for (size_t c = 0; c < table.header.size(); ++c) {
      const int v = var_of_col[c];
      if (v < 0) continue;
      const double q = table.Number(r, static_cast<int>(c));
      const Variable& var = model.variables[v];
      if (q < var.lower || q > var.upper) {
        char msg[200];
        std::snprintf(msg, sizeof msg,
                      "%.6g rad is outside the joint limits [%.6g, %.6g] rad%s", q, var.lower,
                      var.upper, std::abs(q) > 2 * M_PI ? " (angles must be in radians)" : "");
        table.Fail(r, static_cast<int>(c), msg);
      }
      s.q[v] = q;
    }
    s.taxels = ParseTaxelIds(table, r, taxel_col);
    for (int id : s.taxels) {
      int p = -1, t = -1;
      if (!model.FindTaxel(id, &p, &t)) {
        table.Fail(r, taxel_col, "unknown taxel id " + std::to_string(id));
      }
      if (model.skin[p].link != touched_joint) {
        table.Fail(r, taxel_col, "taxel " + std::to_string(id) + " is on patch '" +
                                     model.skin[p].name + "', not on the touched link");
      }
    }
    s.p_s = MeanTaxelPosition(model, s.taxels);
    if (weight_col >= 0) {
      s.weight = table.Number(r, weight_col);
      if (!(s.weight > 0)) table.Fail(r, weight_col, "weight must be positive");
    }
    samples.push_back(std::move(s));
  }
  return samples;
}

}  // namespace

Eigen::Vector3d MeanTaxelPosition(const RobotModel& model, const std::vector<int>& taxels) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int id : taxels) {
    int p = -1, t = -1;
    model.FindTaxel(id, &p, &t);
    sum += model.skin[p].taxels[t].position;
  }
  return sum / static_cast<double>(taxels.size());
}

SkinTouchDataset LoadSkinTouchDataset(const std::filesystem::path& file, const RobotModel& model) {
  SkinTouchDataset ds;
  ds.file = file;
  ds.metadata = ReadJsonFile(file);
  JsonObject meta(ds.metadata, file.string(), "");
  const std::filesystem::path dir = file.parent_path();
  const std::string kind = meta.String("kind");
  if (kind != "skin_touch") meta.Fail("kind", "expected \"skin_touch\", got \"" + kind + "\"");
  if (meta.Has("robot")) ds.robot_file = dir / meta.String("robot");
  ds.touched_link = meta.String("touched_link");
  ds.touching_frame = meta.String("touching_frame");
  ds.position_sigma_m = meta.Number("position_sigma_m", -1);
  if (meta.Has("position_sigma_m") && !(ds.position_sigma_m > 0)) {
    meta.Fail("position_sigma_m", "must be positive [m]");
  }
  const int touched = model.JointIndex(ds.touched_link);
  if (touched < 0) meta.Fail("touched_link", "robot '" + model.name + "' has no joint '" + ds.touched_link + "'");
  Attachment to;
  if (!model.FrameAttachment(ds.touching_frame, &to)) {
    meta.Fail("touching_frame", "robot '" + model.name + "' has no frame '" + ds.touching_frame + "'");
  }
  // Optional chain names, for people; checked so that they cannot mislead.
  for (const char* key : {"touched_chain", "touching_chain"}) {
    if (!meta.Has(key)) continue;
    const std::string chain = meta.String(key);
    const int c = model.ChainIndex(chain);
    if (c < 0) meta.Fail(key, "robot '" + model.name + "' has no chain '" + chain + "'");
    const std::vector<int>& joints = model.chains[c].joints;
    const int tip_joint = to.chain < 0 ? -1 : model.chains[to.chain].joints[to.num_links - 1];
    const int joint = std::string(key) == "touched_chain" ? touched : tip_joint;
    if (std::find(joints.begin(), joints.end(), joint) == joints.end()) {
      meta.Fail(key, "chain '" + chain + "' does not contain the " +
                         (std::string(key) == "touched_chain" ? "touched link" : "touching frame's link"));
    }
  }
  const KinematicPath path(model, model.JointAttachment(touched), to);
  const std::string samples = meta.String("samples");
  ds.samples = ReadSamples(dir / samples, model, path.Variables(), touched);
  if (meta.Has("truth")) ds.truth_file = dir / meta.String("truth");
  if (meta.Has("held_out")) {
    ds.held_out = ReadSamples(dir / meta.String("held_out"), model, path.Variables(), touched);
  }
  if (!ds.held_out.empty() && ds.truth_file.empty()) {
    meta.Fail("held_out", "held-out configurations need a truth file (\"truth\")");
  }
  meta.Has("description");
  meta.Has("simulation");  // free-form record of how the data were made
  meta.Finish();
  return ds;
}

void WriteSkinTouchSamples(const std::filesystem::path& file,
                           const RobotModel& model,
                           const std::vector<SkinTouchSample>& samples,
                           const std::string& comment) {
  std::vector<std::string> header;
  for (const Variable& v : model.variables) header.push_back(v.name);
  header.push_back("taxels");
  header.push_back("weight");
  std::vector<std::vector<std::string>> rows;
  char buf[64];
  for (const SkinTouchSample& s : samples) {
    std::vector<std::string> row;
    for (double q : s.q) {
      std::snprintf(buf, sizeof buf, "%.10f", q);
      row.push_back(buf);
    }
    std::string ids;
    for (int id : s.taxels) ids += (ids.empty() ? "" : ";") + std::to_string(id);
    row.push_back(ids);
    std::snprintf(buf, sizeof buf, "%g", s.weight);
    row.push_back(buf);
    rows.push_back(std::move(row));
  }
  WriteCsv(file, header, rows, comment);
}

}  // namespace calib
