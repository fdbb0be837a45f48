#include "datasets/io/urdf_io.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include "datasets/io/input_files.h"
#include "models/base/errors.h"
#include "models/base/plausible.h"
#include "models/kinematic_path.h"
#include "models/transform.h"

namespace calib {
namespace {

// urdfdom reports through console_bridge; its lines become the message.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() { console_bridge::useOutputHandler(this); }
  ~CapturedLog() override { console_bridge::restorePreviousOutputHandler(); }
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR || text.empty()) return;
    if (!errors.empty()) errors += "; ";
    errors += text;
  }
  std::string errors;
};

bool Movable(const urdf::Joint& j) {
  return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS || j.type == urdf::Joint::PRISMATIC;
}

Eigen::Matrix4d PoseMatrix(const urdf::Pose& pose) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z).toRotationMatrix();
  m.topRightCorner<3, 1>() << pose.position.x, pose.position.y, pose.position.z;
  return m;
}

class TreeWalk {
 public:
  TreeWalk(const urdf::ModelInterface& urdf, std::string file) : urdf_(urdf), file_(std::move(file)) {}

  RobotModel Run() {
    model_.name = urdf_.getName().empty() ? "robot" : urdf_.getName();
    model_.description = "read from " + std::filesystem::path(file_).filename().string();
    CheckTree();
    Visit(*urdf_.getRoot(), -1, Eigen::Matrix4d::Identity(), {});
    if (model_.joints.empty()) throw InputError(file_ + ": the URDF has no revolute, continuous or prismatic joint");
    std::string error;
    if (!model_.Finalize(&error)) throw InputError(file_ + ": " + error);
    return model_;
  }

 private:
  // The walk below recurses: every link must be reached once from the root
  // (urdfdom lets some cycles through, found by fuzz_urdf), at most
  // kMaxDepth links deep.
  void CheckTree() const {
    constexpr int kMaxDepth = 1000;
    std::map<std::string, int> depth_of;
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> open = {{urdf_.getRoot(), 0}};
    while (!open.empty()) {
      const auto [link, depth] = open.back();
      open.pop_back();
      if (!depth_of.emplace(link->name, depth).second) {
        throw InputError(file_ + ": link '" + link->name +
                         "' is reached twice from the root (the links form a cycle or a link has two parents)");
      }
      if (depth > kMaxDepth) throw InputError(file_ + ": the tree is more than 1000 links deep");
      for (const urdf::JointSharedPtr& j : link->child_joints) {
        const urdf::LinkConstSharedPtr child = urdf_.getLink(j->child_link_name);
        if (child) open.push_back({child, depth + 1});
      }
    }
  }

  bool MovableBelow(const urdf::Link& link) {
    for (const urdf::JointSharedPtr& j : link.child_joints) {
      if (Movable(*j)) return true;
      const urdf::LinkConstSharedPtr child = urdf_.getLink(j->child_link_name);
      if (child && MovableBelow(*child)) return true;
    }
    return false;
  }

  std::string Where(const urdf::Joint& j) const { return file_ + ": joint '" + Printable(j.name) + "'"; }

  // A name as a message can show it: bytes that are not printable ASCII as '?'.
  static std::string Printable(std::string name) {
    for (char& c : name) {
      const unsigned char u = static_cast<unsigned char>(c);
      if (u < 0x20 || u >= 0x7F) c = '?';
    }
    return name;
  }

  // Names become CSV columns and parameter names (plausible::NameProblem).
  void CheckName(const std::string& what, const std::string& name) const {
    const std::string problem = plausible::NameProblem(name);
    if (!problem.empty()) throw InputError(file_ + ": " + what + " '" + Printable(name) + "': its name holds " + problem);
  }

  Joint ReadJoint(const urdf::Joint& u) {
    CheckName("joint", u.name);
    Joint j;
    j.name = u.name;
    j.link = u.child_link_name;
    j.convention = Convention::kOrigin;
    const urdf::Pose& pose = u.parent_to_joint_origin_transform;
    // The origin's rotation as urdfdom holds it (a quaternion of the rpy) is
    // the chart's reference; the calibration moves a rotation vector after
    // it. (urdfdom's own getRPY would snap a pitch within 0.26 degrees of
    // +-90 degrees to exactly 90, up to 4.5 mrad off.)
    j.p = {pose.position.x, pose.position.y, pose.position.z, 0.0, 0.0, 0.0, 0.0};
    j.origin_rotation = PoseMatrix(pose).topLeftCorner<3, 3>();
    if (!Movable(u)) {
      j.type = JointType::kFixed;
      return j;
    }
    j.type = u.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
    j.variable = u.name;
    j.axis = Eigen::Vector3d(u.axis.x, u.axis.y, u.axis.z);
    if (!(j.axis.norm() > 1e-9)) throw InputError(Where(u) + ": a zero axis");
    j.axis.normalize();
    const urdf::Joint* limited = &u;
    const bool prismatic = j.type == JointType::kPrismatic;
    // A mimic of a mimic follows its leader's leader: the variable is the
    // first joint along that is no mimic, the offsets add up.
    std::vector<std::string> followed = {u.name};
    for (const urdf::Joint* follower = &u; follower->mimic;) {
      const urdf::Joint& f = *follower;
      if (std::abs(f.mimic->multiplier - 1.0) > 1e-12) {
        throw InputError(Where(f) + ": mimic multiplier " + std::to_string(f.mimic->multiplier) +
                         " (only 1 is supported: the joints then share one variable)");
      }
      const bool offset_ok = prismatic ? plausible::Length(f.mimic->offset) : plausible::Angle(f.mimic->offset);
      if (!offset_ok) {
        throw InputError(Where(f) + ": <mimic offset>: " + (prismatic ? plausible::LengthRule() : plausible::AngleRule()));
      }
      const urdf::JointConstSharedPtr leader = urdf_.getJoint(f.mimic->joint_name);
      if (!leader || !Movable(*leader)) {
        throw InputError(Where(f) + ": mimics '" + f.mimic->joint_name + "', which is not a movable joint");
      }
      if (std::find(followed.begin(), followed.end(), leader->name) != followed.end()) {
        std::string cycle;
        for (const std::string& n : followed) cycle += n + " -> ";
        throw InputError(Where(u) + ": the mimic joints form a cycle (" + cycle + leader->name + ")");
      }
      if ((leader->type == urdf::Joint::PRISMATIC) != prismatic) {
        throw InputError(Where(f) + ": mimics '" + leader->name + "', a joint of the other type (" +
                         (prismatic ? "revolute" : "prismatic") + ")");
      }
      followed.push_back(leader->name);
      j.p[kOriginOffset] += f.mimic->offset;
      limited = leader.get();
      follower = leader.get();
    }
    j.variable = limited->name;
    if (!(prismatic ? plausible::Length(j.p[kOriginOffset]) : plausible::Angle(j.p[kOriginOffset]))) {
      throw InputError(Where(u) + ": the mimic offsets along " + followed.back() + " add up to " +
                       std::to_string(j.p[kOriginOffset]) + ": " +
                       (prismatic ? plausible::LengthRule() : plausible::AngleRule()));
    }
    if (limited->type == urdf::Joint::CONTINUOUS) {
      j.lower = -M_PI;
      j.upper = M_PI;
    } else if (!limited->limits || !(limited->limits->lower < limited->limits->upper)) {
      throw InputError(Where(*limited) + ": needs <limit lower=\"...\" upper=\"...\"/> with lower < upper");
    } else {
      j.lower = limited->limits->lower;
      j.upper = limited->limits->upper;
      const bool ok = prismatic ? plausible::Length(j.lower) && plausible::Length(j.upper)
                                : plausible::Angle(j.lower) && plausible::Angle(j.upper);
      if (!ok) {
        throw InputError(Where(*limited) + ": <limit lower upper>: " +
                         (prismatic ? "beyond 100 m: a prismatic joint's limits are in metres"
                                    : "larger than 2*pi: limits are in radians"));
      }
    }
    return j;
  }

  // `owner`: the model joint whose frame `link` is fixed to (-1: the root);
  // `T_owner_link` its pose there; `chain` the model joints from the root.
  void Visit(const urdf::Link& link, int owner, const Eigen::Matrix4d& T_owner_link, std::vector<int> chain) {
    bool last = owner >= 0;  // the branch's last movable joint: no model joint below
    for (const urdf::JointSharedPtr& u : link.child_joints) {
      if (u->type == urdf::Joint::FLOATING || u->type == urdf::Joint::PLANAR) {
        throw InputError(Where(*u) + ": floating and planar joints are not supported");
      }
      if (u->type == urdf::Joint::UNKNOWN) throw InputError(Where(*u) + ": unknown joint type");
      const urdf::LinkConstSharedPtr child = urdf_.getLink(u->child_link_name);
      if (!child) throw InputError(Where(*u) + ": unknown child link '" + u->child_link_name + "'");
      if (Movable(*u) || MovableBelow(*child)) {
        last = false;
        model_.joints.push_back(ReadJoint(*u));
        const int index = static_cast<int>(model_.joints.size()) - 1;
        std::vector<int> longer = chain;
        longer.push_back(index);
        Visit(*child, index, Eigen::Matrix4d::Identity(), longer);
      } else {
        CheckName("link", child->name);
        Frame f;
        f.name = child->name;
        f.parent_joint = owner;
        const Eigen::Matrix4d T = T_owner_link * PoseMatrix(u->parent_to_joint_origin_transform);
        f.SetTransform(T);
        model_.frames.push_back(f);
        Visit(*child, owner, T, chain);
      }
    }
    if (last && T_owner_link == Eigen::Matrix4d::Identity()) {
      Chain c;
      c.name = link.name;
      c.joints = chain;
      model_.chains.push_back(c);
    }
  }

  const urdf::ModelInterface& urdf_;
  std::string file_;
  RobotModel model_;
};

// ---- Writing origins back into the text --------------------------------

// The shortest text that reads back as exactly `x`.
std::string Number(double x) {
  if (x == 0) return "0";
  char buf[32];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

std::string Triple(const Eigen::Vector3d& v) { return Number(v[0]) + " " + Number(v[1]) + " " + Number(v[2]); }

// A tag of the text: [begin, end) spans "<...>".
struct Tag {
  size_t begin = 0, end = 0;
  std::string name;
  bool closing = false, self_closing = false;
};

// The tags of an XML text in order, comments, CDATA, processing instructions
// and declarations skipped; false on a truncated text.
bool ScanTags(const std::string& xml, std::vector<Tag>* tags) {
  size_t i = 0;
  while ((i = xml.find('<', i)) != std::string::npos) {
    auto skip = [&](const char* open, const char* close) {
      if (xml.compare(i, std::strlen(open), open) != 0) return false;
      const size_t e = xml.find(close, i + std::strlen(open));
      i = e == std::string::npos ? std::string::npos : e + std::strlen(close);
      return true;
    };
    // A declaration or processing instruction ends at its first '>' (as
    // TinyXML, which urdfdom parses with, reads "<?xml ...?." too).
    if (skip("<!--", "-->") || skip("<![CDATA[", "]]>") || skip("<?", ">") || skip("<!", ">")) {
      if (i == std::string::npos) return false;
      continue;
    }
    // '<' before anything but a letter, '_', '/', '!' or '?' opens no
    // element: TinyXML (2.6, which urdfdom parses with) reads it as an
    // unknown node up to the first '>', quotes or not. The check of the
    // written URDF guards the rest.
    // (TinyXML counts every byte from 0x80 up as a letter: "<é>" opens one.)
    const unsigned char next = i + 1 < xml.size() ? static_cast<unsigned char>(xml[i + 1]) : 0;
    if (!(std::isalpha(next) || next >= 0x80 || next == '_' || next == '/' || next == '!' || next == '?')) {
      const size_t e = xml.find('>', i + 1);
      if (e == std::string::npos) return false;
      i = e + 1;
      continue;
    }
    Tag t;
    t.begin = i;
    size_t k = i + 1;
    if (k < xml.size() && xml[k] == '/') {
      t.closing = true;
      ++k;
    }
    const size_t name_end = xml.find_first_of(" \t\r\n/>", k);
    if (name_end == std::string::npos) return false;
    t.name = xml.substr(k, name_end - k);
    // The end of the tag, past quoted attribute values.
    char quote = 0;
    size_t e = name_end;
    for (; e < xml.size(); ++e) {
      if (quote) {
        if (xml[e] == quote) quote = 0;
      } else if (xml[e] == '"' || xml[e] == '\'') {
        quote = xml[e];
      } else if (xml[e] == '>') {
        break;
      }
    }
    if (e >= xml.size()) return false;
    t.end = e + 1;
    t.self_closing = xml[e - 1] == '/';
    tags->push_back(t);
    i = t.end;
  }
  return true;
}

// Where the value of attribute `key` lies inside a tag's text, or false.
bool FindAttribute(const std::string& tag, const std::string& key, size_t* begin, size_t* end) {
  auto space = [&](size_t k) { return k < tag.size() && std::isspace(static_cast<unsigned char>(tag[k])); };
  for (size_t at = tag.find(key); at != std::string::npos; at = tag.find(key, at + 1)) {
    if (!space(at - 1)) continue;
    size_t k = at + key.size();
    while (space(k)) ++k;
    if (k >= tag.size() || tag[k] != '=') continue;
    ++k;
    while (space(k)) ++k;
    if (k >= tag.size() || (tag[k] != '"' && tag[k] != '\'')) continue;
    const size_t close = tag.find(tag[k], k + 1);
    if (close == std::string::npos) return false;
    *begin = k + 1;
    *end = close;
    return true;
  }
  return false;
}

std::string AttributeOf(const std::string& tag, const std::string& key) {
  size_t b = 0, e = 0;
  return FindAttribute(tag, key, &b, &e) ? tag.substr(b, e - b) : std::string();
}

// Before the parser sees it: the element nesting (TinyXML recurses once per
// level: 45,000 levels overflow the stack; a URDF nests five) and the numbers
// of every <origin> (urdfdom takes xyz="1e300" and turns rpy="1e300" into
// some rotation), by the rules every robot file follows.
void CheckText(const std::string& xml, const std::string& file) {
  constexpr int kMaxNesting = 100;
  std::vector<Tag> tags;
  ScanTags(xml, &tags);  // a truncated text: what was scanned; the parser refuses the rest
  std::vector<std::string> open;  // "joint 'j1'" per open element
  for (const Tag& t : tags) {
    if (t.closing) {
      if (!open.empty()) open.pop_back();
      continue;
    }
    const std::string text = xml.substr(t.begin, t.end - t.begin);
    if (t.name == "origin") {
      std::string where = open.size() >= 2 ? open[1] : "an element";
      for (const char* key : {"xyz", "rpy"}) {
        const std::string value = AttributeOf(text, key);
        std::istringstream in(value);
        std::string word;
        while (in >> word) {
          char* end = nullptr;
          const double x = std::strtod(word.c_str(), &end);
          if (end == word.c_str() || *end != '\0') break;  // urdfdom's own message
          const bool length = key[0] == 'x';
          if (length ? !plausible::Length(x) : !plausible::Angle(x)) {
            throw InputError(file + ": " + where + ": <origin " + key + "=\"" + value +
                             "\">: " + (length ? plausible::LengthRule() : plausible::AngleRule()));
          }
        }
      }
    }
    if (t.self_closing) continue;
    const std::string name = AttributeOf(text, "name");
    open.push_back(t.name + (name.empty() ? std::string() : " '" + name + "'"));
    if (static_cast<int>(open.size()) > kMaxNesting) {
      throw InputError(file + ": the XML nests elements more than " + std::to_string(kMaxNesting) +
                       " deep (a URDF nests about five): not a robot description");
    }
  }
}

urdf::ModelInterfaceSharedPtr Parse(const std::string& xml, const std::string& file) {
  CheckText(xml, file);
  urdf::ModelInterfaceSharedPtr urdf;
  std::string errors;
  {
    CapturedLog log;
    urdf = urdf::parseURDF(xml);
    errors = log.errors;
  }
  if (!urdf) {
    throw InputError(file + ": not a valid URDF" + (errors.empty() ? std::string() : " (urdfdom: " + errors + ")"));
  }
  if (!urdf->getRoot()) throw InputError(file + ": the URDF has no root link");
  return urdf;
}

// The tag's text with attribute `key` set to `value` (added when missing).
std::string SetAttribute(const std::string& tag, const std::string& key, const std::string& value) {
  size_t b = 0, e = 0;
  if (FindAttribute(tag, key, &b, &e)) return tag.substr(0, b) + value + tag.substr(e);
  size_t insert = tag.size() - (tag.size() >= 2 && tag[tag.size() - 2] == '/' ? 2 : 1);
  while (insert > 0 && std::isspace(static_cast<unsigned char>(tag[insert - 1]))) --insert;
  return tag.substr(0, insert) + " " + key + "=\"" + value + "\"" + tag.substr(insert);
}

struct Origin {
  Eigen::Vector3d xyz, rpy;
};

// The new origin of every URDF joint, from the model.
std::map<std::string, Origin> Origins(const urdf::ModelInterface& urdf,
                                      const std::string& file,
                                      const RobotModel& model) {
  std::map<std::string, Origin> out;
  auto origin_of = [](const Eigen::Matrix4d& T) {
    return Origin{T.topRightCorner<3, 1>(), RollPitchYaw(T.topLeftCorner<3, 3>())};
  };
  for (const auto& [name, u] : urdf.joints_) {
    const int j = model.JointIndex(name);
    if (j >= 0) {
      const Joint& joint = model.joints[j];
      if (joint.convention != Convention::kOrigin || (joint.type == JointType::kFixed) != !Movable(*u)) {
        throw InputError(file + ": joint '" + name + "' is " + (Movable(*u) ? "movable" : "fixed") +
                         " in the URDF but a " + JointTypeName(joint.type) + " joint of convention " +
                         ConventionName(joint.convention) + " in the model");
      }
      Eigen::Matrix4d T = joint.OriginMatrix();
      if (joint.type != JointType::kFixed) {
        // A mimic joint's offsets (its own and its leaders', added up when it
        // was read) stay in their <mimic> tags.
        double mimic_offsets = 0;
        size_t steps = 0;  // (a cycle is refused when read; bounded here all the same)
        for (urdf::JointConstSharedPtr f = u; f && f->mimic && steps++ < urdf.joints_.size();
             f = urdf.getJoint(f->mimic->joint_name)) {
          mimic_offsets += f->mimic->offset;
        }
        const double fold = joint.p[kOriginOffset] - mimic_offsets;
        if (joint.type == JointType::kRevolute) {
          T = T * AxisRotation<double>(joint.axis, fold);
        } else {
          T.topRightCorner<3, 1>() += T.topLeftCorner<3, 3>() * joint.axis * fold;
        }
      }
      out[name] = origin_of(T);
      continue;
    }
    const int f = model.FrameIndex(u->child_link_name);
    if (f < 0) {
      throw InputError(file + ": joint '" + name + "' (to link '" + u->child_link_name +
                       "') is neither a joint nor a frame of the model");
    }
    // The parent link: a frame itself, or the frame of the joint it hangs on.
    const int parent = model.FrameIndex(u->parent_link_name);
    const Eigen::Matrix4d T_parent = parent >= 0 ? model.frames[parent].T_parent_frame() : Eigen::Matrix4d::Identity();
    out[name] = origin_of(RigidInverse<double>(T_parent) * model.frames[f].T_parent_frame());
  }
  return out;
}

}  // namespace

bool IsUrdfFile(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".urdf") return true;
  if (ext == ".json") return false;
  CheckInputFile(file);  // a FIFO would block the peek below
  std::FILE* in = std::fopen(file.c_str(), "rb");
  if (!in) return false;  // the JSON reader says why
  char head[64] = {};
  const size_t n = std::fread(head, 1, sizeof head, in);
  std::fclose(in);
  size_t i = n >= 3 && std::memcmp(head, "\xEF\xBB\xBF", 3) == 0 ? 3 : 0;
  while (i < n && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
  return i < n && head[i] == '<';
}

RobotModel RobotModelFromUrdf(const std::string& xml, const std::string& file) {
  const urdf::ModelInterfaceSharedPtr urdf = Parse(xml, file);
  return TreeWalk(*urdf, file).Run();
}

RobotModel LoadUrdf(const std::filesystem::path& file) {
  return RobotModelFromUrdf(ReadInputFile(file), file.string());
}

std::string CalibratedUrdf(const std::string& xml, const std::string& file, const RobotModel& model) {
  const urdf::ModelInterfaceSharedPtr urdf = Parse(xml, file);
  const std::map<std::string, Origin> origins = Origins(*urdf, file, model);
  std::vector<Tag> tags;
  if (!ScanTags(xml, &tags)) throw InputError(file + ": the URDF text ends inside a tag or comment");
  // Edits as (begin, end, text), applied from the back.
  struct Edit {
    size_t begin, end;
    std::string text;
  };
  std::vector<Edit> edits;
  int depth = 0;
  for (size_t i = 0; i < tags.size(); ++i) {
    const Tag& t = tags[i];
    if (t.closing) {
      --depth;
      continue;
    }
    if (depth == 1 && t.name == "joint") {
      const std::string name = AttributeOf(xml.substr(t.begin, t.end - t.begin), "name");
      const auto it = origins.find(name);
      if (it != origins.end()) {
        const std::string xyz = Triple(it->second.xyz), rpy = Triple(it->second.rpy);
        bool found = false;
        int inner = 0;
        for (size_t k = i + 1; !t.self_closing && k < tags.size(); ++k) {
          const Tag& c = tags[k];
          if (c.closing) {
            if (inner-- == 0) break;
            continue;
          }
          if (inner == 0 && c.name == "origin") {
            std::string text = xml.substr(c.begin, c.end - c.begin);
            text = SetAttribute(SetAttribute(text, "xyz", xyz), "rpy", rpy);
            edits.push_back({c.begin, c.end, text});
            found = true;
            break;
          }
          if (!c.self_closing) ++inner;
        }
        if (!found && !t.self_closing) {
          edits.push_back({t.end, t.end, "<origin xyz=\"" + xyz + "\" rpy=\"" + rpy + "\"/>"});
        }
      }
    }
    if (!t.self_closing) ++depth;
  }
  std::string out = xml;
  for (auto e = edits.rbegin(); e != edits.rend(); ++e) out.replace(e->begin, e->end - e->begin, e->text);
  return out;
}

std::string CheckedCalibratedUrdf(const std::string& xml,
                                  const std::string& file,
                                  const RobotModel& model,
                                  std::string* why) {
  std::string text;
  RobotModel back;
  try {
    text = CalibratedUrdf(xml, file, model);
    back = RobotModelFromUrdf(text, file + " (calibrated)");
  } catch (const InputError& e) {
    *why = e.what();
    return {};
  }
  // Configurations of both models by variable name: a fixed pattern of
  // fractions of each range (no random stream, the same every run).
  const double fractions[] = {0.5, 0.13, 0.87, 0.31, 0.69};
  for (double f : fractions) {
    std::vector<double> q_model(model.variables.size(), 0.0), q_back(back.variables.size(), 0.0);
    for (size_t v = 0; v < back.variables.size(); ++v) {
      const int k = model.VariableIndex(back.variables[v].name);
      if (k < 0) {
        *why = file + ": the calibrated URDF read back has a joint variable '" + back.variables[v].name +
               "' the model lacks";
        return {};
      }
      const Variable& range = model.variables[k];
      q_back[v] = q_model[k] = range.lower + f * (range.upper - range.lower);
    }
    // False, with the reason in `why`, when `kind` `name` sits elsewhere in the two.
    auto same = [&](const char* kind, const std::string& name, const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
      const double off = (a - b).cwiseAbs().maxCoeff();
      if (off <= 1e-9) return true;
      char line[200];
      std::snprintf(line,
                    sizeof line,
                    ": the calibrated URDF read back puts %s '%s' %.3g off the calibrated model",
                    kind,
                    name.c_str(),
                    off);
      *why = file + line;
      return false;
    };
    for (const Joint& joint : back.joints) {
      const int j = model.JointIndex(joint.name);
      if (j < 0) {
        *why = file + ": the calibrated URDF read back has a joint '" + joint.name + "' the model lacks";
        return {};
      }
      const Eigen::Matrix4d a = KinematicPath(back, Attachment(), back.JointAttachment(back.JointIndex(joint.name)))
                                    .Evaluate(back, q_back.data());
      const Eigen::Matrix4d m =
          KinematicPath(model, Attachment(), model.JointAttachment(j)).Evaluate(model, q_model.data());
      if (!same("joint", joint.name, a, m)) return {};
    }
    for (const Frame& frame : back.frames) {
      if (model.FrameIndex(frame.name) < 0) continue;
      const Eigen::Matrix4d a = FramePath(back, "root", frame.name)->Evaluate(back, q_back.data());
      const Eigen::Matrix4d b = FramePath(model, "root", frame.name)->Evaluate(model, q_model.data());
      if (!same("frame", frame.name, a, b)) return {};
    }
  }
  return text;
}

}  // namespace calib
