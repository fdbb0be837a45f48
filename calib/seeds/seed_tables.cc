#include "calib/seeds/seed_tables.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>

#include "calib/engine/metrics.h"
#include "datasets/io/json_reader.h"

namespace calib {
namespace {

struct Run {
  std::string name;
  nlohmann::json result;
  std::string file;  // its result.json, for the errors
};

// The library's words without its "[json.exception.type_error.302] " prefix.
std::string Plain(const char* what) {
  const std::string text = what;
  const size_t close = text.rfind("] ");
  return close == std::string::npos ? text : text.substr(close + 2);
}

// `make` (a row of `table` for run `r`); what the run's result.json lacks
// becomes an InputError naming the file, the run and the key.
template <typename Make>
std::string RowOf(const Run& r, const char* table, Make make) {
  try {
    return make();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(r.file + ": run '" + r.name + "': " + table +
                     " reads what this result.json lacks: " + Plain(e.what()));
  }
}

// The node at `keys` below `node`, or nullptr where one is missing.
const nlohmann::json* Find(const nlohmann::json& node, const std::vector<std::string>& keys) {
  const nlohmann::json* n = &node;
  for (const std::string& k : keys) {
    if (!n->is_object() || !n->contains(k)) return nullptr;
    n = &(*n)[k];
  }
  return n;
}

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

// The value at trials[k].phase.keys of every start; InputError naming the
// file and the first key path that is missing or not a number.
std::vector<double> TrialValues(const Run& r, const char* phase, const std::vector<std::string>& keys) {
  std::vector<double> v;
  const nlohmann::json& trials = r.result.at("trials");
  for (size_t k = 0; k < trials.size(); ++k) {
    std::vector<std::string> path = {phase};
    path.insert(path.end(), keys.begin(), keys.end());
    const nlohmann::json* node = Find(trials[k], path);
    if (node == nullptr || !node->is_number()) {
      std::string where = "trials[" + std::to_string(k) + "]";
      for (const std::string& p : path) where += "." + p;
      throw InputError(r.file + ": run '" + r.name + "': " + where + (node ? " is not a number" : " is missing"));
    }
    v.push_back(node->get<double>());
  }
  return v;
}

// Whether any start has trials[k].phase.keys (a column a run without a truth does not have).
bool AnyTrialHas(const Run& r, const char* phase, const std::vector<std::string>& keys) {
  std::vector<std::string> path = {phase};
  path.insert(path.end(), keys.begin(), keys.end());
  for (const nlohmann::json& t : r.result.at("trials")) {
    if (Find(t, path) != nullptr) return true;
  }
  return false;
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
    Run run{"", ReadJsonFile(file), file.string()};
    try {
      CheckRun(run.result);
      run.name = run.result["job"]["name"].get<std::string>();
    } catch (const std::invalid_argument& e) {
      throw InputError(file.string() + ": not a result.json of calib run, or damaged: " + e.what());
    }
    runs.push_back(std::move(run));
  }
  // Runs of one job (their job.name alike) told apart by their folders.
  for (Run& r : runs) {
    const std::string job = r.result["job"]["name"].get<std::string>();
    const auto same = std::count_if(
        runs.begin(), runs.end(), [&](const Run& o) { return o.result["job"]["name"].get<std::string>() == job; });
    if (same > 1) r.name = job + " (" + std::filesystem::path(r.file).parent_path().filename().string() + ")";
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

std::string HandEyeRow(const Run& r);

std::string HandEyeTable(const std::vector<Run>& hand_eye) {
  std::ostringstream out;
  out << "Seed 002: mean distance between the real hand and the real object [cm]\n\n"
         "| run | protocol | tests | uncalibrated | kNN map | parametric | hybrid | seed: uncalibrated -> kNN map |\n"
         "|---|---|---|---|---|---|---|---|\n";
  for (const Run& r : hand_eye) out << RowOf(r, "the seed-002 table", [&] { return HandEyeRow(r); });
  return out.str();
}

// One run's row of the seed-002 table.
std::string HandEyeRow(const Run& r) {
  std::ostringstream out;
  const nlohmann::json& e = r.result.at("evaluation");
  {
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

std::string ErrorRow(const Run& r);

// The seed's Table II; the held-out and parameter columns only for runs with a truth.

std::string ErrorTable(const std::vector<Run>& runs) {
  std::ostringstream out;
  out << "Table II: error at the end-effector [m], mean ± std over starts\n\n";
  out << "| run | starts | initial | optimized | held-out initial | held-out optimized | "
         "length error rms [m] initial → optimized | angle error rms [rad] initial → optimized |\n"
         "|---|---|---|---|---|---|---|---|\n";
  for (const Run& r : runs) out << RowOf(r, "Table II", [&] { return ErrorRow(r); });
  return out.str();
}

// mean ± std over the starts of trials[k].before.keys, `separator`, the same
// after; "-" when no start has it (a run without a simulated truth), an
// InputError naming the key when only some have it (a damaged file).
std::string BeforeAfter(const Run& r, const std::vector<std::string>& keys, const char* separator) {
  if (!AnyTrialHas(r, "before", keys) && !AnyTrialHas(r, "after", keys)) return std::string("-") + separator + "-";
  return PlusMinus(TrialValues(r, "before", keys), "%.4f") + separator +
         PlusMinus(TrialValues(r, "after", keys), "%.4f");
}

// One run's row of Table II.
std::string ErrorRow(const Run& r) {
  std::ostringstream out;
  out << "| " << r.name << " | " << r.result.at("trials").size() << " | " << BeforeAfter(r, {"mean_m"}, " | ") << " | "
      << BeforeAfter(r, {"held_out", "mean_m"}, " | ") << " | "
      << BeforeAfter(r, {"parameter_error", "length_rms_m"}, " → ") << " | "
      << BeforeAfter(r, {"parameter_error", "angle_rms_rad"}, " → ") << " |\n";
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
    const nlohmann::json& parameters = r.result.at("parameters");
    const bool has = std::any_of(parameters.begin(), parameters.end(), [&](const nlohmann::json& q) {
      return q.at("name").get<std::string>() == name;
    });
    std::vector<double> v;
    for (const nlohmann::json& t : r.result.at("trials")) {
      if (t.at("final_parameters").contains(name)) v.push_back(sign * t.at("final_parameters").at(name).get<double>());
    }
    out << " " << (!v.empty() ? PlusMinus(v, "%.4f") : has ? std::string("fixed") : std::string("-")) << " |";
  }
  out << "\n";
  return out.str();
}

// Table I over the first run's chain: reversed links shown negated (seed eq.
// 1); a run whose model has no such value shows "-". Not shown, saying why,
// when the chain is not in DH or none of its values is free.
std::string DhTable(const std::vector<Run>& runs) {
  const Run& first = runs.front();
  const nlohmann::json& dataset = first.result.at("datasets").at(0);
  const std::string dataset_name = dataset.at("name").get<std::string>();
  if (!dataset.contains("chain") || dataset["chain"].empty()) {
    return "\nTable I: not shown: run '" + first.name + "' records no chain for dataset '" + dataset_name +
           "' (datasets[0].chain of " + first.file + ")\n";
  }
  std::map<std::string, const nlohmann::json*> params;
  for (const nlohmann::json& p : first.result.at("parameters")) params[p.at("name").get<std::string>()] = &p;
  std::string rows;
  int index = 0;
  for (const nlohmann::json& link : dataset.at("chain")) {
    const std::string joint = link.at("joint").get<std::string>();
    bool any_free = false;
    for (const char* c : {"a", "d", "alpha", "offset"}) {
      const auto p = params.find(joint + "." + c);
      if (p == params.end()) {
        return "\nTable I: not shown: joint '" + joint + "' of run '" + first.name + "' is not in DH (no " + joint +
               "." + c + "); the table lists DH chains\n";
      }
      any_free |= p->second->value("free", false);
    }
    if (!any_free) continue;
    ++index;
    const double sign = link.at("reversed").get<bool>() ? -1.0 : 1.0;
    for (const char* c : {"a", "d", "alpha", "offset"})
      rows += DhRow(joint, c, index, sign, *params[joint + "." + c], runs);
  }
  if (index == 0) {
    return "\nTable I: not shown: no DH value along the chain of dataset '" + dataset_name + "' of run '" + first.name +
           "' is free\n";
  }
  std::ostringstream out;
  out << "\nTable I: DH parameters along the chain of dataset '" << dataset_name << "' of run '" << first.name
      << "', in the seed's convention (reversed links negated); estimates mean ± std over starts (-: not in the "
         "run's model)\n\n";
  out << "| label | parameter | CAD | truth |";
  for (const Run& r : runs) out << " " << r.name << " |";
  out << "\n|---|---|---|---|";
  for (size_t i = 0; i < runs.size(); ++i) out << "---|";
  out << "\n" << rows;
  return out.str();
}

std::string Tables(std::vector<Run> runs);

}  // namespace

std::vector<std::filesystem::path> FindRunFolders(const std::vector<std::filesystem::path>& paths,
                                                  std::vector<std::string>* skipped) {
  std::vector<std::filesystem::path> runs;
  for (const std::filesystem::path& path : paths) {
    std::error_code ec;
    if (std::filesystem::exists(path / "result.json", ec)) {
      runs.push_back(path);
      continue;
    }
    if (!std::filesystem::is_directory(path, ec)) {
      throw InputError(path.string() + ": " + (std::filesystem::exists(path, ec) ? "not a folder" : "no such folder") +
                       " (calib tables reads the folders calib run --out writes, or a folder of them)");
    }
    std::vector<std::filesystem::path> inside;
    for (const auto& e : std::filesystem::directory_iterator(path, ec)) {
      if (e.is_directory(ec)) inside.push_back(e.path());
    }
    std::sort(inside.begin(), inside.end());
    const size_t before = runs.size();
    for (const std::filesystem::path& dir : inside) {
      if (std::filesystem::exists(dir / "result.json", ec)) {
        runs.push_back(dir);
      } else {
        skipped->push_back(dir.string() + ": no result.json, not a run folder (not read)");
      }
    }
    if (runs.size() == before) {
      throw InputError(path.string() + ": no result.json in it, nor in any of the " + std::to_string(inside.size()) +
                       " folders directly inside it: no run to tabulate (calib tables reads the folders calib run "
                       "--out writes, or a folder of them)");
    }
  }
  return runs;
}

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
  out << RowOf(runs.front(), "Table I", [&] { return DhTable(runs); });
  return out.str();
}

}  // namespace
}  // namespace calib
