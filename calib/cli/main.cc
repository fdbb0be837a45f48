// The `calib` command line: run calibration jobs, simulate datasets, print the
// seed's tables. Each command is a file of its own under calib/cli/ that
// registers itself (command.h); this file parses the flags, dispatches, prints
// usage and help and installs the signal handlers. Flags live in calib/cli/
// only; the library never reads FLAGS_.
// Exit codes: 0 success, 1 a run that did not converge or failed, 2 bad input
// or a refused output place, 128 + n a signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP).
#include <ceres/version.h>
#include <gflags/gflags.h>
#include <glog/logging.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "calib_version.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib::cli {
namespace {

// A flag's default as given (0.05, not gflags' 0.050000000000000003).
std::string DefaultText(const gflags::CommandLineFlagInfo& info) {
  if (info.default_value.empty()) return "\"\"";
  if (info.type != "double") return info.default_value;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", std::strtod(info.default_value.c_str(), nullptr));
  return buf;
}

// Each flag of `command`: its meaning for this command (flag_help, else its
// own description without a leading "NAME: "), and its default.
void PrintFlags(const std::string& name, const Command& command) {
  for (const char* flag : command.flags) {
    const gflags::CommandLineFlagInfo info = gflags::GetCommandLineFlagInfoOrDie(flag);
    std::string text = info.description;
    if (text.rfind(name + ": ", 0) == 0) text = text.substr(name.size() + 2);
    for (const auto& [f, own] : command.flag_help) {
      if (!std::strcmp(f, flag)) text = own;
    }
    std::printf("  --%-24s %s (default: %s)\n", flag, text.c_str(), DefaultText(info).c_str());
  }
}

void PrintUsage() {
  std::printf("calib: kinematic calibration engine (Ceres)\n\nusage: calib <command> [args] [flags]\n\n");
  for (const auto& [name, c] : Commands().Entries()) std::printf("  %-12s %s\n", name.c_str(), c.usage);
  std::printf(
      "\n`calib <command> --help` documents the command and its flags; `calib --version` the versions.\n"
      "Exit codes: 0 success, 1 a run that did not converge or failed, 2 bad input or a refused output "
      "place, 128+n a signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP).\n");
}

// First SIGINT/SIGTERM/SIGHUP: ask the work to stop (it unwinds, removes its
// temporaries and keeps older outputs). A second one, a second or more later
// (supervisors such as timeout(1) deliver one signal twice), ends the process
// at once, unless an output is being swapped into place; the next run into
// the same place removes what is left.
struct timespec g_first_signal_time;

extern "C" void OnStopSignal(int signal) {
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
  if (calib::PendingSignal() == 0) g_first_signal_time = now;
  const bool repeated = now.tv_sec - g_first_signal_time.tv_sec >= 2;
  if (calib::PendingSignal() != 0 && repeated && !calib::CommitInProgress()) {
    static const char kMessage[] = "\ncalib: second signal: stopping now\n";
    (void)!write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
    _exit(128 + signal);
  }
  calib::RequestStop(signal);
}

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return with EINTR
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
}

// A filesystem error: the path and the system's reason, not the library's
// wording. A path the user named that cannot be (too long, missing, not a
// folder, not allowed) is bad input (2); anything else a failure (1).
int FilesystemErrorExit(const std::filesystem::filesystem_error& e) {
  const int code = e.code().value();
  std::string where = e.path1().string();
  if (!e.path2().empty()) where += " -> " + e.path2().string();
  std::fprintf(stderr, "error: %s: %s\n", where.c_str(), e.code().message().c_str());
  const bool named_badly =
      code == ENAMETOOLONG || code == ENOENT || code == ENOTDIR || code == EACCES || code == ELOOP || code == EROFS;
  return named_badly ? 2 : 1;
}

int RunCommand(const std::string& name, const Command& command, int argc, char** argv) {
  try {
    std::vector<std::string> args;
    try {
      args = ParseFlags(name, command, argc, argv);
    } catch (const calib::InputError& e) {
      return UsageError(e.what(), command.usage);  // a flag not taken, a bad value, a missing one
    }
    if (command.arguments) {
      if (const std::string problem = ArgumentProblem(args, *command.arguments); !problem.empty()) {
        return UsageError(problem, command.usage);
      }
    }
    const int code = command.run(args);
    if (code == 0 && calib::PendingSignal() != 0) {
      // The signal came while the finished output was swapped into place.
      std::fprintf(stderr,
                   "calib %s: %s arrived after the output was complete; it holds the new results\n",
                   name.c_str(),
                   calib::SignalName(calib::PendingSignal()).c_str());
      return 128 + calib::PendingSignal();
    }
    return code;
  } catch (const calib::Interrupted& e) {
    std::fprintf(
        stderr, "calib %s: %s; nothing was written and any earlier output is unchanged\n", name.c_str(), e.what());
    return 128 + e.signal();
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    return FilesystemErrorExit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

bool IsHelp(const char* arg) { return !std::strcmp(arg, "--help") || !std::strcmp(arg, "-h"); }

int Main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  // Ceres' own log lines ("Error in evaluating the ResidualBlock", "Terminating:
  // ...") are not the program's messages: what they say comes back in the
  // solver summary, which the run reports in its own words. Only a fatal check
  // prints; GLOG_minloglevel=0 in the environment shows them all.
  if (std::getenv("GLOG_minloglevel") == nullptr) FLAGS_minloglevel = google::GLOG_FATAL;
  InstallStopHandlers();
  // The job blocks of commands and protocols (calib/engine/job_blocks.h) are
  // registered with them, by the static initialisers of their files.
  if (argc < 2 || IsHelp(argv[1]) || !std::strcmp(argv[1], "help")) {
    PrintUsage();
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version") || !std::strcmp(argv[1], "version")) {
    std::printf("calib %s (Ceres Solver %s)\n", CALIB_VERSION, CERES_VERSION_STRING);
    return 0;
  }
  const std::string name = argv[1];
  const Command* command = Commands().Find(name);
  if (command == nullptr) {
    std::fprintf(stderr, "calib: unknown command '%s'\n\n", name.c_str());
    PrintUsage();
    return 2;
  }
  for (int i = 2; i < argc; ++i) {
    if (IsHelp(argv[i])) {
      std::printf("usage: %s\n\n%s\n\n%s\n",
                  command->usage,
                  command->summary,
                  command->flags.empty() ? "flags: none" : "flags:");
      PrintFlags(name, *command);
      return 0;
    }
  }
  return RunCommand(name, *command, argc, argv);
}

}  // namespace
}  // namespace calib::cli

int main(int argc, char** argv) { return calib::cli::Main(argc, argv); }
