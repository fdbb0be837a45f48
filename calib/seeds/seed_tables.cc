#include "calib/seeds/seed_tables.h"

#include <cstdio>
#include <map>
#include <stdexcept>
#include <sstream>

#include "calib/engine/metrics.h"
#include "datasets/io/json_reader.h"

namespace calib {
namespace {

struct Run {
  std::string name;
  nlohmann::json result;
};

std::string PlusMinus(const std::vector<double>& x, const char* fmt) {
  double mean = 0, std = 0;
  MeanStd(x, &mean, &std);
  char buf[96];
  if (x.size() > 1) {
    std::string f = std::string(fmt) + " ± " + fmt;
    std::snprintf(buf, sizeof buf, f.c_str(), mean, std);
  } else {
    std::snprintf(buf, sizeof buf, fmt, mean);
  }
  return buf;
}

std::vector<double> TrialValues(const nlohmann::json& result, const char* phase, const std::vector<std::string>& keys) {
  std::vector<double> v;
  for (const nlohmann::json& t : result.at("trials")) {
    const nlohmann::json* node = &t.at(phase);
    for (const std::string& k : keys) node = &node->at(k);
    v.push_back(node->get<double>());
  }
  return v;
}

// The library's words without its "[json.exception.type_error.302] " prefix.
std::string Plain(const char* what) {
  const std::string text = what;
  const size_t close = text.rfind("] ");
  return close == std::string::npos ? text : text.substr(close + 2);
}

// The parts of result.json the tables read, checked before any is used.
void CheckRun(const nlohmann::json& r) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (!r.is_object()) fail("expected a JSON object");
  if (!r.contains("job") || !r["job"].is_object() || !r["job"].contains("name") || !r["job"]["name"].is_string()) {
    fail("no job.name");
  }
  if (!r.contains("trials") || !r["trials"].is_array() || r["trials"].empty()) fail("no trials");
  for (size_t t = 0; t < r["trials"].size(); ++t) {
    const nlohmann::json& trial = r["trials"][t];
    for (const char* phase : {"before", "after"}) {
      if (!trial.is_object() || !trial.contains(phase) || !trial[phase].is_object() ||
          !trial[phase].contains("mean_m") || !trial[phase]["mean_m"].is_number()) {
        fail("trials[" + std::to_string(t) + "]." + phase + ".mean_m is missing or not a number");
      }
    }
    if (!trial.contains("final_parameters") || !trial["final_parameters"].is_object()) {
      fail("trials[" + std::to_string(t) + "].final_parameters is missing");
    }
  }
  if (r.contains("best_trial")) {
    const nlohmann::json& b = r["best_trial"];
    if (!b.is_number_integer() || b.get<long long>() < 0 ||
        b.get<long long>() >= static_cast<long long>(r["trials"].size())) {
      fail("best_trial " + JsonText(b) + " names no trial (there are " + std::to_string(r["trials"].size()) + ")");
    }
  }
  if (!r.contains("parameters") || !r["parameters"].is_array()) fail("no parameters");
  for (size_t p = 0; p < r["parameters"].size(); ++p) {
    const nlohmann::json& q = r["parameters"][p];
    if (!q.is_object() || !q.contains("name") || !q["name"].is_string()) {
      fail("parameters[" + std::to_string(p) + "] has no name");
    }
    for (const char* key : {"nominal", "truth"}) {
      if (q.contains(key) && !q[key].is_number()) fail("parameters[" + std::to_string(p) + "]." + key + " is not a number");
    }
    if (q.contains("free") && !q["free"].is_boolean()) fail("parameters[" + std::to_string(p) + "].free is not true or false");
  }
  if (!r.contains("datasets") || !r["datasets"].is_array() || r["datasets"].empty()) fail("no datasets");
  const nlohmann::json& d = r["datasets"][0];
  if (!d.is_object() || !d.contains("name") || !d["name"].is_string()) fail("datasets[0] has no name");
  if (d.contains("chain")) {
    if (!d["chain"].is_array()) fail("datasets[0].chain is not a list");
    for (const nlohmann::json& link : d["chain"]) {
      if (!link.is_object() || !link.contains("joint") || !link["joint"].is_string() || !link.contains("reversed") ||
          !link["reversed"].is_boolean()) {
        fail("datasets[0].chain: a link without joint and reversed");
      }
    }
  }
}

std::vector<Run> ReadRuns(const std::vector<std::filesystem::path>& run_dirs) {
  std::vector<Run> runs;
  for (const auto& dir : run_dirs) {
    const std::filesystem::path file = dir / "result.json";
    Run run{"", ReadJsonFile(file)};
    try {
      CheckRun(run.result);
      run.name = run.result["job"]["name"].get<std::string>();
    } catch (const std::invalid_argument& e) {
      throw InputError(file.string() + ": not a result.json of calib run, or damaged: " + e.what());
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

// Seed 002 runs (with an evaluation) get their own table.
std::vector<Run> TakeHandEyeRuns(std::vector<Run>* runs) {
  std::vector<Run> hand_eye;
  for (auto it = runs->begin(); it != runs->end();) {
    if (it->result.contains("evaluation")) {
      hand_eye.push_back(*it);
      it = runs->erase(it);
    } else {
      ++it;
    }
  }
  return hand_eye;
}

std::string HandEyeTable(const std::vector<Run>& hand_eye) {
  std::ostringstream out;
  out << "Seed 002: mean distance between the real hand and the real object [cm]\n\n"
         "| run | protocol | tests | uncalibrated | kNN map | parametric | hybrid | seed: uncalibrated -> kNN map |\n"
         "|---|---|---|---|---|---|---|---|\n";
  for (const Run& r : hand_eye) {
    const nlohmann::json& e = r.result.at("evaluation");
    char buf[256];
    std::snprintf(buf,
                  sizeof buf,
                  "| %s | %s | %d | %.2f | %.2f | %.2f | %.2f | ",
                  r.name.c_str(),
                  e.at("protocol").get<std::string>().c_str(),
                  e.at("tests").get<int>(),
                  100 * e.at("uncalibrated_m").get<double>(),
                  100 * e.at("knn_m").get<double>(),
                  100 * e.at("parametric_m").get<double>(),
                  100 * e.at("hybrid_m").get<double>());
    out << buf;
    const nlohmann::json& ref = e.at("seed_reference");
    if (ref.is_null()) {
      out << "(no such experiment in the seed) |\n";
    } else {
      std::snprintf(buf,
                    sizeof buf,
                    "%.1f -> %.1f |\n",
                    100 * ref.at("uncalibrated_m").get<double>(),
                    100 * ref.at("knn_m").get<double>());
      out << buf;
    }
  }
  return out.str();
}

// The seed's Table II; the held-out and parameter columns only for runs with a truth.
std::string ErrorTable(const std::vector<Run>& runs) {
  std::ostringstream out;
  out << "Table II: error at the end-effector [m], mean ± std over starts\n\n";
  out << "| run | starts | initial | optimized | held-out initial | held-out optimized | "
         "length error rms [m] initial → optimized | angle error rms [rad] initial → optimized |\n"
         "|---|---|---|---|---|---|---|---|\n";
  for (const Run& r : runs) {
    const bool truth = r.result.at("trials").at(0).at("after").contains("held_out");
    out << "| " << r.name << " | " << r.result.at("trials").size() << " | "
        << PlusMinus(TrialValues(r.result, "before", {"mean_m"}), "%.4f") << " | "
        << PlusMinus(TrialValues(r.result, "after", {"mean_m"}), "%.4f") << " | ";
    if (truth) {
      out << PlusMinus(TrialValues(r.result, "before", {"held_out", "mean_m"}), "%.4f") << " | "
          << PlusMinus(TrialValues(r.result, "after", {"held_out", "mean_m"}), "%.4f") << " | "
          << PlusMinus(TrialValues(r.result, "before", {"parameter_error", "length_rms_m"}), "%.4f") << " → "
          << PlusMinus(TrialValues(r.result, "after", {"parameter_error", "length_rms_m"}), "%.4f") << " | "
          << PlusMinus(TrialValues(r.result, "before", {"parameter_error", "angle_rms_rad"}), "%.4f") << " → "
          << PlusMinus(TrialValues(r.result, "after", {"parameter_error", "angle_rms_rad"}), "%.4f") << " |\n";
    } else {
      out << "- | - | - | - |\n";
    }
  }
  return out.str();
}

// The row of DH value `c` of `joint`, link `index` of Table I; `sign` -1 on a
// reversed link.
std::string DhRow(const std::string& joint,
                  const char* c,
                  int index,
                  double sign,
                  const nlohmann::json& p,
                  const std::vector<Run>& runs) {
  std::ostringstream out;
  const std::string name = joint + "." + c;
  const std::string label = std::string(c[0] == 'o'                  ? "o"
                                        : c[0] == 'a' && c[1] == 'l' ? "α"
                                                                     : std::string(1, c[0])) +
                            "_" + std::to_string(index);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4f", sign * p.at("nominal").get<double>());
  out << "| " << label << " | " << (sign < 0 ? "-" : "") << name << " | " << buf << " | ";
  if (p.contains("truth")) {
    std::snprintf(buf, sizeof buf, "%.4f", sign * p.at("truth").get<double>());
    out << buf;
  } else {
    out << "-";
  }
  out << " |";
  for (const Run& r : runs) {
    std::vector<double> v;
    for (const nlohmann::json& t : r.result.at("trials")) {
      if (t.at("final_parameters").contains(name)) v.push_back(sign * t.at("final_parameters").at(name).get<double>());
    }
    out << " " << (v.empty() ? std::string("fixed") : PlusMinus(v, "%.4f")) << " |";
  }
  out << "\n";
  return out.str();
}

// Table I over the first run's chain: reversed links shown negated (seed eq. 1).
std::string DhTable(const std::vector<Run>& runs) {
  std::ostringstream out;
  const nlohmann::json& first = runs.front().result;
  std::map<std::string, const nlohmann::json*> params;
  for (const nlohmann::json& p : first.at("parameters")) params[p.at("name").get<std::string>()] = &p;
  for (const nlohmann::json& link : first.at("datasets").at(0).at("chain")) {
    const std::string joint = link.at("joint").get<std::string>();
    for (const char* c : {"a", "d", "alpha", "offset"}) {
      if (!params.count(joint + "." + c)) {
        return "\nTable I: not shown: joint '" + joint + "' of run '" + runs.front().name +
               "' is not in DH (no " + joint + "." + c + "); the table lists DH chains\n";
      }
    }
  }
  out << "\nTable I: DH parameters along the chain of dataset '"
      << first.at("datasets").at(0).at("name").get<std::string>()
      << "', in the seed's convention (reversed links negated); estimates mean ± std over starts\n\n";
  out << "| label | parameter | CAD | truth |";
  for (const Run& r : runs) out << " " << r.name << " |";
  out << "\n|---|---|---|---|";
  for (size_t i = 0; i < runs.size(); ++i) out << "---|";
  out << "\n";
  int index = 0;
  for (const nlohmann::json& link : first.at("datasets").at(0).at("chain")) {
    const std::string joint = link.at("joint").get<std::string>();
    const double sign = link.at("reversed").get<bool>() ? -1.0 : 1.0;
    bool any_free = false;
    for (const char* c : {"a", "d", "alpha", "offset"}) any_free |= params.at(joint + "." + c)->at("free").get<bool>();
    if (!any_free) continue;
    ++index;
    for (const char* c : {"a", "d", "alpha", "offset"}) {
      out << DhRow(joint, c, index, sign, *params.at(joint + "." + c), runs);
    }
  }
  return out.str();
}

std::string Tables(std::vector<Run> runs);

}  // namespace

std::string SeedTables(const std::vector<std::filesystem::path>& run_dirs) {
  std::vector<Run> runs = ReadRuns(run_dirs);
  try {
    return Tables(runs);
  } catch (const nlohmann::json::exception& e) {
    std::string files;
    for (const auto& dir : run_dirs) files += (files.empty() ? "" : ", ") + (dir / "result.json").string();
    throw InputError("calib tables: " + files + ": a result.json lacks what the tables read (" + Plain(e.what()) + ")");
  }
}

namespace {

std::string Tables(std::vector<Run> runs) {
  std::ostringstream out;
  const std::vector<Run> hand_eye = TakeHandEyeRuns(&runs);
  if (!hand_eye.empty()) {
    out << HandEyeTable(hand_eye);
    if (runs.empty()) return out.str();
    out << "\n";
  }
  out << ErrorTable(runs);
  out << DhTable(runs);
  return out.str();
}

}  // namespace
}  // namespace calib
