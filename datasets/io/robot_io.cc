#include "datasets/io/robot_io.h"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>

#include "datasets/io/json_reader.h"
#include "datasets/io/urdf_io.h"
#include "models/base/plausible.h"
#include "models/transform.h"

namespace calib {
namespace {

// {"xyz": [..], "rpy": [..]} or {"xyz": [..], "rotation": [[..],[..],[..]]}.
Eigen::Matrix4d ReadTransform(JsonObject obj) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (obj.Has("xyz")) {
    const std::vector<double> xyz = obj.Numbers("xyz", 3);
    for (double x : xyz) {
      if (!plausible::Length(x)) obj.Fail("xyz", plausible::LengthRule());
    }
    m.topRightCorner<3, 1>() << xyz[0], xyz[1], xyz[2];
  }
  const bool has_rpy = obj.Has("rpy"), has_rot = obj.Has("rotation");
  if (has_rpy && has_rot) obj.Fail("rotation", "give either rpy or rotation, not both");
  if (has_rpy) {
    const std::vector<double> rpy = obj.Numbers("rpy", 3);
    for (double x : rpy) {
      if (!plausible::Angle(x)) obj.Fail("rpy", plausible::AngleRule());
    }
    const double zero[3] = {0, 0, 0};
    m.topLeftCorner<3, 3>() = XyzRpyMatrix<double>(zero, rpy.data()).topLeftCorner<3, 3>();
  } else if (has_rot) {
    const nlohmann::json& rows = obj.Raw("rotation");
    if (!rows.is_array() || rows.size() != 3) obj.Fail("rotation", "expected 3 rows of 3 numbers");
    for (int r = 0; r < 3; ++r) {
      if (!rows[r].is_array() || rows[r].size() != 3) {
        obj.Fail("rotation", "expected 3 rows of 3 numbers");
      }
      for (int c = 0; c < 3; ++c) {
        if (!rows[r][c].is_number()) obj.Fail("rotation", "expected 3 rows of 3 numbers");
        m(r, c) = rows[r][c].get<double>();
      }
    }
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    if (!(R.transpose() * R).isIdentity(1e-6) || std::abs(R.determinant() - 1.0) > 1e-6) {
      obj.Fail("rotation", "not a rotation matrix (R^T R != I or det != 1)");
    }
  }
  obj.Finish();
  return m;
}

nlohmann::json WriteTransform(const Eigen::Matrix4d& m) {
  nlohmann::json rot = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rot.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return {{"xyz", {m(0, 3), m(1, 3), m(2, 3)}}, {"rotation", rot}};
}

// A joint: "convention" dh (default) | mdh | hayati with a, d, alpha, offset
// (hayati: beta too), or origin (a URDF joint) with xyz, rpy, axis and
// offset; "type" revolute (default) | prismatic | fixed; "limits" of the
// variable [rad, or m for a prismatic joint], none for a fixed joint.
Joint ReadJoint(JsonObject obj) {
  Joint j;
  j.name = obj.String("name");
  j.link = obj.String("link", "");
  const std::string convention = obj.String("convention", "dh");
  if (!ConventionFromName(convention, &j.convention)) {
    obj.Fail("convention", "unknown convention '" + convention + "' (dh, mdh, hayati or origin)");
  }
  const std::string type = obj.String("type", "revolute");
  if (type == "revolute") {
    j.type = JointType::kRevolute;
  } else if (type == "prismatic") {
    j.type = JointType::kPrismatic;
  } else if (type == "fixed") {
    j.type = JointType::kFixed;
  } else {
    obj.Fail("type", "unknown joint type '" + type + "' (revolute, prismatic or fixed)");
  }
  const bool fixed = j.type == JointType::kFixed;
  j.variable = fixed ? "" : obj.String("variable", j.name);
  if (fixed && obj.Has("variable")) obj.Fail("variable", "a fixed joint has no variable");
  auto angle = [&](const char* key, double* out) {
    *out = obj.Number(key);
    if (!plausible::Angle(*out)) obj.Fail(key, plausible::AngleRule());
  };
  const bool prismatic = j.type == JointType::kPrismatic;
  if (j.convention == Convention::kOrigin) {
    const std::vector<double> xyz = obj.Numbers("xyz", 3);
    const std::vector<double> rpy = obj.Numbers("rpy", 3);
    for (int i = 0; i < 3; ++i) {
      if (!plausible::Length(xyz[i])) obj.Fail("xyz", plausible::LengthRule());
      if (!plausible::Angle(rpy[i])) obj.Fail("rpy", plausible::AngleRule());
      j.p[kOriginX + i] = xyz[i];
    }
    // The file's rotation is the chart's reference, the rotation vector 0.
    const double zero[3] = {0, 0, 0};
    j.origin_rotation = XyzRpyMatrix<double>(zero, rpy.data()).topLeftCorner<3, 3>();
    if (!fixed) {
      const std::vector<double> axis = obj.Numbers("axis", 3);
      j.axis = Eigen::Vector3d(axis[0], axis[1], axis[2]);
      if (!(j.axis.norm() > 1e-9)) obj.Fail("axis", "a zero axis");
      j.axis.normalize();
      if (prismatic) {
        j.p[kOriginOffset] = obj.NumberIn("offset", 0.0, -plausible::kLength_m, plausible::kLength_m, "m");
      } else {
        if (obj.Has("offset")) angle("offset", &j.p[kOriginOffset]);
      }
    }
  } else {
    // Nearly parallel axes put a DH common normal hundreds of metres away
    // (exactly, with d values that cancel): 10 km holds them.
    j.p[kDhA] = obj.NumberIn("a", -plausible::kDhLength_m, plausible::kDhLength_m, "m");
    j.p[kDhD] = obj.NumberIn("d", -plausible::kDhLength_m, plausible::kDhLength_m, "m");
    angle("alpha", &j.p[kDhAlpha]);
    angle("offset", &j.p[kDhOffset]);
    if (j.convention == Convention::kHayati) angle("beta", &j.p[kDhBeta]);
  }
  if (!fixed) {
    const std::vector<double> limits = obj.Numbers("limits", 2);
    if (!(limits[0] < limits[1])) obj.Fail("limits", "expected [lower, upper] with lower < upper");
    const bool beyond = prismatic ? !plausible::Length(limits[0]) || !plausible::Length(limits[1])
                                  : !plausible::Angle(limits[0]) || !plausible::Angle(limits[1]);
    if (beyond) {
      obj.Fail("limits",
               prismatic ? "beyond 100 m: a prismatic joint's limits are in metres"
                         : "larger than 2*pi: limits are in radians");
    }
    j.lower = limits[0];
    j.upper = limits[1];
  }
  obj.Finish();
  return j;
}

// An angle past a whole turn (a calibrated offset that drifted) as the same
// angle within one, which the reader takes; anything within one is kept as is.
double WithinOneTurn(double x) { return plausible::Angle(x) ? x : std::remainder(x, 2 * M_PI); }

nlohmann::json WriteJoint(const Joint& j) {
  nlohmann::json out = {{"name", j.name}};
  if (!j.link.empty()) out["link"] = j.link;
  if (j.convention != Convention::kDh) out["convention"] = ConventionName(j.convention);
  if (j.type != JointType::kRevolute) out["type"] = JointTypeName(j.type);
  if (j.convention == Convention::kOrigin) {
    const Eigen::Vector3d rpy = RollPitchYaw(j.OriginMatrix().topLeftCorner<3, 3>());
    out["xyz"] = {j.p[kOriginX], j.p[kOriginX + 1], j.p[kOriginX + 2]};
    out["rpy"] = {rpy[0], rpy[1], rpy[2]};
    if (j.type != JointType::kFixed) {
      out["axis"] = {j.axis.x(), j.axis.y(), j.axis.z()};
      out["offset"] = j.type == JointType::kPrismatic ? j.p[kOriginOffset] : WithinOneTurn(j.p[kOriginOffset]);
    }
  } else {
    out["a"] = j.p[kDhA];
    out["d"] = j.p[kDhD];
    out["alpha"] = WithinOneTurn(j.p[kDhAlpha]);
    out["offset"] = j.type == JointType::kPrismatic ? j.p[kDhOffset] : WithinOneTurn(j.p[kDhOffset]);
    if (j.convention == Convention::kHayati) out["beta"] = WithinOneTurn(j.p[kDhBeta]);
  }
  if (j.type != JointType::kFixed) {
    out["limits"] = {j.lower, j.upper};
    if (j.variable != j.name) out["variable"] = j.variable;
  }
  return out;
}

int JointByName(const RobotModel& model, JsonObject& obj, const std::string& key, const std::string& name) {
  const int j = model.JointIndex(name);
  if (j < 0) obj.Fail(key, "unknown joint '" + name + "'");
  return j;
}

Eigen::Vector3d ReadVector(JsonObject& obj, const std::string& key) {
  const std::vector<double> v = obj.Numbers(key, 3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

}  // namespace

void AddFrames(JsonObject& owner, const std::string& key, RobotModel* model) {
  for (JsonObject f : owner.Objects(key)) {
    Frame frame;
    frame.name = f.String("name");
    if (model->FrameIndex(frame.name) >= 0) f.Fail("name", "the robot already has a frame '" + frame.name + "'");
    const std::string parent = f.String("parent");
    frame.parent_joint = parent == "root" ? -1 : JointByName(*model, f, "parent", parent);
    if (f.Has("transform")) frame.SetTransform(ReadTransform(f.Object("transform")));
    f.Finish();
    model->frames.push_back(frame);
  }
}

RobotModel RobotModelFromJson(const nlohmann::json& json, const std::string& file) {
  JsonObject top(json, file, "");
  RobotModel model;
  model.name = top.String("name");
  model.description = top.String("description", "");
  for (JsonObject j : top.Objects("joints")) model.joints.push_back(ReadJoint(j));
  if (model.joints.empty()) top.Fail("joints", "a robot needs at least one joint");
  for (JsonObject c : top.Objects("chains")) {
    Chain chain;
    chain.name = c.String("name");
    if (c.Has("base")) chain.T_root_base = ReadTransform(c.Object("base"));
    for (const std::string& name : c.Strings("joints")) {
      chain.joints.push_back(JointByName(model, c, "joints", name));
    }
    if (c.Has("tool")) {
      Frame tool;
      tool.name = chain.name + ".tool";
      tool.parent_joint = chain.joints.empty() ? -1 : chain.joints.back();
      tool.SetTransform(ReadTransform(c.Object("tool")));
      model.frames.push_back(tool);
    }
    c.Finish();
    model.chains.push_back(chain);
  }
  if (top.Has("frames")) AddFrames(top, "frames", &model);
  if (top.Has("skin")) {
    for (JsonObject p : top.Objects("skin")) {
      SkinPatch patch;
      patch.name = p.String("name");
      patch.link = JointByName(model, p, "link", p.String("link"));
      for (JsonObject t : p.Objects("taxels")) {
        Taxel taxel;
        taxel.id = t.Int("id", 0, 2147483647);
        taxel.position = ReadVector(t, "position");
        taxel.normal = ReadVector(t, "normal");
        if (std::abs(taxel.normal.norm() - 1.0) > 1e-6) t.Fail("normal", "not a unit vector");
        t.Finish();
        patch.taxels.push_back(taxel);
      }
      p.Finish();
      model.skin.push_back(patch);
    }
  }
  top.Finish();
  std::string error;
  if (!model.Finalize(&error)) throw InputError(file + ": " + error);
  return model;
}

RobotModel LoadRobotModel(const std::filesystem::path& file) {
  if (IsUrdfFile(file)) return LoadUrdf(file);
  return RobotModelFromJson(ReadJsonFile(file), file.string());
}

nlohmann::json RobotModelToJson(const RobotModel& model) {
  nlohmann::json out;
  out["name"] = model.name;
  if (!model.description.empty()) out["description"] = model.description;
  out["joints"] = nlohmann::json::array();
  for (const Joint& j : model.joints) out["joints"].push_back(WriteJoint(j));
  out["chains"] = nlohmann::json::array();
  for (const Chain& c : model.chains) {
    nlohmann::json names = nlohmann::json::array();
    for (int j : c.joints) names.push_back(model.joints[j].name);
    nlohmann::json cc = {{"name", c.name}, {"joints", names}};
    if (c.T_root_base != Eigen::Matrix4d::Identity()) cc["base"] = WriteTransform(c.T_root_base);
    out["chains"].push_back(cc);
  }
  out["frames"] = nlohmann::json::array();
  for (const Frame& f : model.frames) {
    out["frames"].push_back({{"name", f.name},
                             {"parent", f.parent_joint < 0 ? std::string("root") : model.joints[f.parent_joint].name},
                             {"transform", WriteTransform(f.T_parent_frame())}});
  }
  out["skin"] = nlohmann::json::array();
  for (const SkinPatch& p : model.skin) {
    nlohmann::json taxels = nlohmann::json::array();
    for (const Taxel& t : p.taxels) {
      taxels.push_back({{"id", t.id},
                        {"position", {t.position.x(), t.position.y(), t.position.z()}},
                        {"normal", {t.normal.x(), t.normal.y(), t.normal.z()}}});
    }
    out["skin"].push_back({{"name", p.name}, {"link", model.joints[p.link].name}, {"taxels", taxels}});
  }
  return out;
}

std::string JointTableCsv(const RobotModel& nominal, const RobotModel& calibrated) {
  std::string out = "element,convention,parameter,unit,nominal,calibrated,change\n";
  auto row = [&](const std::string& element,
                 const char* convention,
                 const std::string& parameter,
                 bool length,
                 double x0,
                 double x1) {
    const double scale = length ? 1000.0 : 180.0 / M_PI;
    // An angle's change the short way round: 180 deg to -180 deg is no change.
    const double change = length ? x1 - x0 : std::remainder(x1 - x0, 2 * M_PI);
    char line[256];
    std::snprintf(line,
                  sizeof line,
                  "%s,%s,%s,%s,%.12f,%.12f,%.12f\n",
                  element.c_str(),
                  convention,
                  parameter.c_str(),
                  length ? "mm" : "deg",
                  x0 * scale,
                  x1 * scale,
                  change * scale);
    out += line;
  };
  const char* names[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  auto transform =
      [&](const std::string& element, const char* kind, const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
        const Eigen::Vector3d ra = RollPitchYaw(A.topLeftCorner<3, 3>()), rb = RollPitchYaw(B.topLeftCorner<3, 3>());
        for (int c = 0; c < 3; ++c) row(element, kind, names[c], true, A(c, 3), B(c, 3));
        for (int c = 0; c < 3; ++c) row(element, kind, names[3 + c], false, ra[c], rb[c]);
      };
  for (size_t c = 0; c < nominal.chains.size() && c < calibrated.chains.size(); ++c) {
    const Eigen::Matrix4d& A = nominal.chains[c].T_root_base;
    const Eigen::Matrix4d& B = calibrated.chains[c].T_root_base;
    if (A != Eigen::Matrix4d::Identity() || B != Eigen::Matrix4d::Identity())
      transform(nominal.chains[c].name, "base", A, B);
  }
  for (size_t j = 0; j < nominal.joints.size(); ++j) {
    const Joint& a = nominal.joints[j];
    const Joint& b = calibrated.joints[j];
    for (int c = 0; c < a.Size(); ++c) {
      row(a.name, ConventionName(a.convention), a.CoordinateName(c), a.IsLength(c), a.p[c], b.p[c]);
    }
  }
  for (size_t f = 0; f < nominal.frames.size(); ++f) {
    transform(
        nominal.frames[f].name, "frame", nominal.frames[f].T_parent_frame(), calibrated.frames[f].T_parent_frame());
  }
  return out;
}

std::string RobotFileProblem(const RobotModel& model, const std::string& name) {
  try {
    RobotModelFromJson(RobotModelToJson(model), name);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void SaveRobotModel(const RobotModel& model, const std::filesystem::path& file) {
  // Read back by the reader's rules before it is written: a value beyond
  // them (a set-up frame past 100 m) stops here, named, not in the next
  // command that reads the file.
  const std::string problem = RobotFileProblem(model, file.filename().string());
  if (!problem.empty()) throw std::runtime_error("not written, it would not read back: " + problem);
  WriteJsonFile(file, RobotModelToJson(model));
}

}  // namespace calib
