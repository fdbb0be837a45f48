// Helpers shared by the tests: scratch folders and small files.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace calib::test {

inline std::filesystem::path ScratchDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "calib_tests" /
                                    (std::string(info->test_suite_name()) + "." + info->name() + "." + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void WriteFile(const std::filesystem::path& file, const std::string& text) { std::ofstream(file) << text; }

inline std::string ReadText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Every regular file below `dir`, by relative path, with its bytes.
inline std::map<std::string, std::string> Snapshot(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[e.path().lexically_relative(dir).string()] = ReadText(e.path());
  }
  return files;
}

inline std::string Source(const std::string& relative) { return std::string(CALIB_SOURCE_DIR) + "/" + relative; }

struct Output {
  int code = 0;
  std::string text;  // stdout and stderr
};

// Runs a shell command and collects its output and exit code.
inline Output RunShell(const std::string& command) {
  Output out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.text.append(buf, n);
  const int status = pclose(pipe);
  out.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

// The calib binary with arguments.
inline Output Calib(const std::string& args) { return RunShell(std::string(CALIB_BINARY) + " " + args); }

// The DOM of `html` after headless Chromium (Debian's chromium) has loaded
// and scripted it, offline, with its profile in `profile`.
inline Output RenderDom(const std::filesystem::path& html, const std::filesystem::path& profile) {
  return RunShell(
      "timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync --user-data-dir=" +
      profile.string() + " --dump-dom file://" + html.string());
}

// `calib run --quiet JOB --out OUT`, which must succeed; its result.json.
inline nlohmann::json RunJobResult(const std::filesystem::path& job, const std::filesystem::path& out) {
  const Output o = Calib("run --quiet " + job.string() + " --out " + out.string());
  EXPECT_EQ(o.code, 0) << o.text;
  if (o.code != 0) return nlohmann::json::object();
  return nlohmann::json::parse(ReadText(out / "result.json"));
}

// The truth check of a run's result.json (metrics.truth_check, which must be
// there): `count` estimates compared with their truth-equivalents, at most
// `max_beyond` of them beyond 3 sigma. Returns the rms of their z-scores, for
// the caller's bound.
inline double TruthCheckZRms(const nlohmann::json& result, int count, int max_beyond) {
  const nlohmann::json& t = result["metrics"]["truth_check"];
  EXPECT_EQ(t["count"], count);
  EXPECT_LE(t["beyond_3_sigma"].get<int>(), max_beyond);
  return t["z_rms"].get<double>();
}

// Starts calib in `cwd` in a process group of its own (as a shell job is),
// with `env` ("NAME=value") added and stdout + stderr into `log`; for the
// tests that send it signals. Returns the pid (also the group id).
inline pid_t StartCalib(const std::vector<std::string>& args,
                        const std::vector<std::string>& env,
                        const std::filesystem::path& cwd,
                        const std::filesystem::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    if (chdir(cwd.c_str()) != 0) _exit(126);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    for (const std::string& e : env) putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv{const_cast<char*>(CALIB_BINARY)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CALIB_BINARY, argv.data());
    _exit(127);
  }
  setpgid(pid, pid);
  return pid;
}

// The exit code of `pid`, or 128 + n when signal n killed it.
inline int WaitExit(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

inline bool WaitForFile(const std::filesystem::path& file, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!std::filesystem::exists(file)) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace calib::test
