// Job files for tests, built as JSON values rather than spliced text (a path
// with a quote or a backslash in it cannot break them): the robot, the
// datasets, the parameters and any other block, written with the files the
// job reads into a scratch folder.
//
//   const auto job = test::JobBuilder(Source("models/robots/icub_v1.json"))
//                        .Dataset("skin_touch", Source("datasets/data/icub_selftouch/dataset.json"))
//                        .Free({"r_elbow"})
//                        .Set("solver", {{"max_iterations", 300}})
//                        .Write(dir);
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tests/test_util.h"

namespace calib::test {

// Writes `j` (a job, a dataset's metadata) to `file`, creating its folder;
// returns `file`.
inline std::filesystem::path WriteJson(const std::filesystem::path& file, const nlohmann::json& j) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  WriteFile(file, j.dump(2) + "\n");
  return file;
}

class JobBuilder {
 public:
  // `robot` as the job names it: absolute, or relative to the job's folder.
  explicit JobBuilder(const std::filesystem::path& robot) {
    job_["robot"] = robot.string();
    job_["datasets"] = nlohmann::json::array();
  }

  // Appends {"kind": kind, "path": path} and the entry's `extra` keys ("name",
  // "sigma_m", "loss", "joint_corrections", ...).
  JobBuilder& Dataset(const std::string& kind,
                      const std::filesystem::path& path,
                      const nlohmann::json& extra = nlohmann::json::object()) {
    nlohmann::json entry = {{"kind", kind}, {"path", path.string()}};
    entry.update(extra);
    job_["datasets"].push_back(entry);
    return *this;
  }
  // parameters.free and parameters.fixed.
  JobBuilder& Free(const std::vector<std::string>& patterns) { return Parameter("free", patterns); }
  JobBuilder& Fixed(const std::vector<std::string>& patterns) { return Parameter("fixed", patterns); }
  // Any key of the parameters block ("bounds", "priors").
  JobBuilder& Parameter(const std::string& key, nlohmann::json value) {
    job_["parameters"][key] = std::move(value);
    return *this;
  }
  // Any top-level key ("solver", "perturbation", "identifiability",
  // "evaluation", ...), replacing what was there.
  JobBuilder& Set(const std::string& key, nlohmann::json value) {
    job_[key] = std::move(value);
    return *this;
  }
  JobBuilder& AcceptImplausible() { return Set("accept_implausible", true); }
  // A file the job reads (a dataset's metadata, samples, a robot), written
  // next to it at `relative` by Write().
  JobBuilder& File(const std::filesystem::path& relative, std::string text) {
    files_[relative] = std::move(text);
    return *this;
  }
  JobBuilder& JsonFile(const std::filesystem::path& relative, const nlohmann::json& j) {
    return File(relative, j.dump(2) + "\n");
  }

  const nlohmann::json& json() const { return job_; }

  // Writes the job to dir / name and its files next to it (creating the
  // folders); returns the job file's path.
  std::filesystem::path Write(const std::filesystem::path& dir, const std::string& name = "job.json") const {
    for (const auto& [relative, text] : files_) {
      const std::filesystem::path file = dir / relative;
      std::filesystem::create_directories(file.parent_path());
      WriteFile(file, text);
    }
    return WriteJson(dir / name, job_);
  }

 private:
  nlohmann::json job_ = nlohmann::json::object();
  std::map<std::filesystem::path, std::string> files_;
};

// A job on `robot` with one dataset of `kind` at `data` (the entry's `extra`
// keys added), its implausible estimates accepted: how most test jobs start.
inline JobBuilder OneDatasetJob(const std::filesystem::path& robot,
                                const std::string& kind,
                                const std::filesystem::path& data,
                                const nlohmann::json& extra = nlohmann::json::object()) {
  JobBuilder job(robot);
  job.AcceptImplausible().Dataset(kind, data, extra);
  return job;
}

// The iCub (models/robots/icub_v1.json) on the self-touch dataset `data`, by
// default the bundled one.
inline JobBuilder IcubSkinTouchJob(
    const std::filesystem::path& data = Source("datasets/data/icub_selftouch/dataset.json"),
    const nlohmann::json& extra = nlohmann::json::object()) {
  return OneDatasetJob(Source("models/robots/icub_v1.json"), "skin_touch", data, extra);
}

}  // namespace calib::test
