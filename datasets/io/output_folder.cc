#include "datasets/io/output_folder.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "calib_version.h"
#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {
namespace fs = std::filesystem;
namespace {

constexpr const char* kTmpPrefix = ".calib-tmp-";

// p is `dir` or lies below it (both absolute and normalised).
bool IsWithin(const fs::path& p, const fs::path& dir) {
  const fs::path rel = p.lexically_relative(dir);
  return !rel.empty() && *rel.begin() != "..";
}

fs::path CanonicalOrEmpty(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::canonical(p, ec);
  return ec ? fs::path() : c;
}

std::string ReadSmallFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Clock ticks after boot at which process `pid` started (field 22 of
// /proc/PID/stat), or 0 when there is no such process.
unsigned long long ProcessStartTicks(pid_t pid) {
  const std::string stat = ReadSmallFile("/proc/" + std::to_string(pid) + "/stat");
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  for (int k = 3; k <= 22 && fields >> field; ++k) {
    if (k == 22) return std::strtoull(field.c_str(), nullptr, 10);
  }
  return 0;
}

std::string BootId() {
  std::string id = ReadSmallFile("/proc/sys/kernel/random/boot_id");
  while (!id.empty() && (id.back() == '\n' || id.back() == ' ')) id.pop_back();
  return id;
}

nlohmann::json WriterIdentity() {
  return {
      {"pid", static_cast<long long>(getpid())}, {"start_ticks", ProcessStartTicks(getpid())}, {"boot_id", BootId()}};
}

// Whether the process that wrote a temporary may still be running: its pid is
// alive and, when the marker recorded it, started at the same time in this boot.
bool WriterMayBeAlive(pid_t pid, const nlohmann::json& writer) {
  if (writer.is_object() && writer.value("pid", -1LL) == pid && writer.contains("start_ticks")) {
    if (writer.value("boot_id", std::string()) != BootId()) return false;
    return ProcessStartTicks(pid) == writer.value("start_ticks", 0ULL);
  }
  if (pid == getpid()) return true;
  return kill(pid, 0) == 0 || errno == EPERM;
}

// Whether process `pid` started after `folder` was last changed (its pid then
// names another process than the folder's writer). The start is boot time
// (btime of /proc/stat) plus the process's start ticks.
bool StartedAfter(pid_t pid, const fs::path& folder) {
  const unsigned long long ticks = ProcessStartTicks(pid);
  struct stat st {};
  if (ticks == 0 || ::stat(folder.c_str(), &st) != 0) return false;
  std::istringstream proc(ReadSmallFile("/proc/stat"));
  long long boot = -1;
  for (std::string key; proc >> key;) {
    if (key == "btime") {
      proc >> boot;
      break;
    }
  }
  const long hz = ::sysconf(_SC_CLK_TCK);
  if (boot < 0 || hz <= 0) return false;
  const double started = static_cast<double>(boot) + static_cast<double>(ticks) / static_cast<double>(hz);
  return started > static_cast<double>(st.st_mtime) + 2.0;  // btime is whole seconds
}

std::string Tag(const std::string& name) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : name) h = (h ^ c) * 1099511628211ULL;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%08llx", static_cast<unsigned long long>(h & 0xffffffffULL));
  return buf;
}

// .calib-tmp-PID-TAG: short whatever the target's name, so that it always fits
// the 255-byte limit of a file name.
fs::path TemporaryFor(const fs::path& target) {
  return target.parent_path() / (kTmpPrefix + std::to_string(getpid()) + "-" + Tag(target.filename().string()));
}

nlohmann::json ReadMarker(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(file, ec))) return nullptr;
  const nlohmann::json j = nlohmann::json::parse(ReadSmallFile(file), nullptr, false);
  if (!j.is_object() || j.value("program", std::string()) != "calib") return nullptr;
  return j;
}

void WriteJson(const fs::path& file, const nlohmann::json& j) { WriteJsonFile(file, j); }

// Relative paths of the regular files (and links) below `dir`, and of its folders.
void ListTree(const fs::path& dir, std::vector<std::string>* files, std::vector<std::string>* dirs) {
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const std::string rel = it->path().lexically_relative(dir).generic_string();
    if (it->is_directory() && !it->is_symlink()) {
      if (dirs) dirs->push_back(rel);
    } else {
      files->push_back(rel);
    }
  }
  std::sort(files->begin(), files->end());
  if (dirs) std::sort(dirs->begin(), dirs->end());
}

std::string FirstEntries(const std::vector<std::string>& names) {
  std::string list;
  for (size_t i = 0; i < names.size() && i < 5; ++i) list += (i ? ", " : "") + names[i];
  if (names.size() > 5) list += ", ... (" + std::to_string(names.size()) + " in all)";
  return list;
}

// Entries of an existing folder that no marker accounts for (empty: the
// folder may be replaced). `command` is set to the command named by a valid
// marker (empty without one), `dataset` to whether it holds a dataset.
std::vector<std::string> UnaccountedEntries(const fs::path& dir, std::string* command, bool* dataset) {
  std::vector<std::string> files, dirs, extra;
  ListTree(dir, &files, &dirs);
  const nlohmann::json marker = ReadMarker(dir / kOutputMarker);
  const bool marked = marker.is_object() && marker.contains("files") && marker["files"].is_array();
  *command = marked ? marker.value("command", std::string("?")) : std::string();
  *dataset = marked && marker.value("dataset", false);
  std::set<std::string> listed;
  if (marked) {
    for (const auto& f : marker["files"]) {
      if (f.is_string()) listed.insert(f.get<std::string>());
    }
    listed.insert(kOutputMarker);
  }
  for (const std::string& f : files) {
    if (!listed.count(f)) extra.push_back(f);
  }
  for (const std::string& d : dirs) {
    const std::string prefix = d + "/";
    const bool used = std::any_of(
        listed.begin(), listed.end(), [&](const std::string& f) { return f.compare(0, prefix.size(), prefix) == 0; });
    if (!used) extra.push_back(d + "/");
  }
  return extra;
}

// Refusals that hold for any output place, file or folder.
void CheckProtectedPlace(const fs::path& target, const std::string& what) {
  const std::string hint = "; choose another " + what + " (a new name, or " +
                           (what == "folder" ? "an empty folder or an earlier output of calib)" : "a file of yours)");
  if (target == target.root_path()) throw InputError(target.string() + ": is the filesystem root" + hint);
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(target, ec))) {
    throw InputError(target.string() + ": is a symbolic link; name the place itself" + hint);
  }
  const fs::path cwd = CanonicalOrEmpty(fs::current_path());
  if (!cwd.empty() && IsWithin(cwd, target)) {
    throw InputError(target.string() + (target == cwd ? ": is the current folder" : ": contains the current folder") +
                     hint);
  }
  if (const char* home = std::getenv("HOME")) {
    const fs::path h = CanonicalOrEmpty(home);
    if (!h.empty() && IsWithin(h, target)) {
      throw InputError(target.string() + (target == h ? ": is the home folder" : ": contains the home folder") + hint);
    }
  }
  for (const fs::path& input : InputsRead()) {
    if (IsWithin(input, target)) {
      throw InputError(target.string() +
                       (input == target ? ": is an input of this command"
                                        : ": contains an input of this command (" + input.string() + ")") +
                       hint);
    }
  }
}

// The refusals above for `target`, then what stands there (links not
// followed); nullopt when nothing does.
std::optional<fs::file_status> CheckedPlaceStatus(const fs::path& target, const std::string& what) {
  CheckProtectedPlace(target, what);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (!fs::exists(st)) return std::nullopt;
  return st;
}

// A failure of the system, not of the user's input: the disk is full, a quota
// or an I/O error.
bool SystemFailure(int code) { return code == ENOSPC || code == EDQUOT || code == EIO || code == EROFS; }

// The first bytes of the marker MakeTemporary writes for `target` (as
// WriteJson lays it out: keys sorted, one per line), up to the writer's
// identity, which only the writer knew.
std::string MarkerPrefix(const fs::path& target) {
  const std::string full = nlohmann::json({{"program", "calib"},
                                           {"version", CALIB_VERSION},
                                           {"target", target.filename().string()},
                                           {"writer", nullptr}})
                               .dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
  return full.substr(0, full.find("\"writer\""));
}

// Temporaries .calib-tmp-PID-TAG beside `target` whose writer is gone and
// which carry one of our markers; returns what was removed.
std::vector<std::string> RemoveDeadTemporaries(const fs::path& target, std::vector<long>* live = nullptr) {
  std::vector<std::string> removed;
  const fs::path parent = target.parent_path();
  const std::string tag = Tag(target.filename().string());
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) return removed;
  for (const fs::directory_entry& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(kTmpPrefix, 0) != 0) continue;
    const std::string rest = name.substr(std::strlen(kTmpPrefix));
    const size_t dash = rest.find('-');
    if (dash == std::string::npos || rest.substr(dash + 1) != tag) continue;
    const std::string pid_text = rest.substr(0, dash);
    if (pid_text.empty() || pid_text.size() > 9 ||
        !std::all_of(pid_text.begin(), pid_text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
    if (!e.is_directory() || e.is_symlink()) continue;
    const nlohmann::json partial = ReadMarker(e.path() / kPartialMarker);
    const nlohmann::json output = ReadMarker(e.path() / kOutputMarker);
    // A run killed between making the folder and finishing its marker leaves
    // it empty or with (part of) the marker only: its name says whose it is.
    bool only_marker = true;
    for (const fs::directory_entry& inside : fs::directory_iterator(e.path(), ec)) {
      bool ours_inside = inside.path().filename() == kPartialMarker && inside.is_regular_file() && !inside.is_symlink();
      if (ours_inside) {
        // Empty, or the first bytes of the marker this target's writer writes.
        const std::string text = ReadSmallFile(inside.path()), prefix = MarkerPrefix(target);
        ours_inside = text.size() <= prefix.size() ? prefix.compare(0, text.size(), text) == 0
                                                   : text.compare(0, prefix.size(), prefix) == 0;
      }
      only_marker = only_marker && ours_inside;
    }
    const bool unmarked = !partial.is_object() && !output.is_object();
    const bool ours = (partial.is_object() && partial.value("target", std::string()) == target.filename().string()) ||
                      output.is_object() || (!ec && only_marker);
    if (!ours) continue;
    const nlohmann::json writer =
        partial.is_object()  ? partial.value("writer", nlohmann::json())
        : output.is_object() ? output.value("writer", nlohmann::json())
                             : nlohmann::json();
    // Without a marker there is no start time to compare: a process that
    // started after the folder was made has only reused the pid.
    const bool reused = unmarked && pid != ::getpid() && StartedAfter(pid, e.path());
    if (!reused && WriterMayBeAlive(pid, writer)) {
      if (live && pid != ::getpid()) live->push_back(pid);
      continue;
    }
    fs::remove_all(e.path(), ec);
    if (!ec) removed.push_back(e.path().string());
  }
  return removed;
}

// Makes the temporary folder, marked as ours before anything else goes in.
fs::path MakeTemporary(const fs::path& target) {
  const fs::path tmp = TemporaryFor(target);
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  if (ec) {
    const std::string what = target.parent_path().string() + ": cannot create the folder: " + ec.message();
    if (SystemFailure(ec.value())) throw std::runtime_error(what);
    throw InputError(what);
  }
  if (!fs::create_directory(tmp, ec) || ec) {
    const std::string what = target.string() + ": cannot create the temporary folder beside it" +
                             (ec ? ": " + ec.message() : std::string(" (it exists)"));
    if (ec && SystemFailure(ec.value())) throw std::runtime_error(what);
    throw InputError(what);
  }
  // A kill from here until the marker is complete leaves the folder empty or
  // with part of the marker: RemoveDeadTemporaries knows it by its name.
  TestHoldPoint("temporary");
  try {
    WriteJson(tmp / kPartialMarker,
              {{"program", "calib"},
               {"version", CALIB_VERSION},
               {"target", target.filename().string()},
               {"writer", WriterIdentity()}});
  } catch (const std::exception& e) {
    fs::remove_all(tmp, ec);  // ours: made just above
    const std::string what = e.what();
    const size_t colon = what.rfind(": ");
    throw std::runtime_error(target.string() + ": cannot start writing: " +
                             (colon == std::string::npos ? what : what.substr(colon + 2)));
  }
  return tmp;
}

// Our temporary for `target`, unless another live calib is writing there: the
// look and the making are one step under a lock on the parent folder, so of
// runs into one place at one time exactly one writes and the others say why.
fs::path ClaimTemporary(const fs::path& target, std::vector<std::string>* notes) {
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  if (ec) throw InputError(target.parent_path().string() + ": cannot create the folder: " + ec.message());
  const int fd = ::open(target.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(target.parent_path().string() + ": cannot open: " + std::strerror(errno));
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }  // closing releases the lock
  } unlock{fd};
  while (::flock(fd, LOCK_EX) != 0 && errno == EINTR) {
  }
  std::vector<long> live;
  for (const std::string& r : RemoveDeadTemporaries(target, &live))
    notes->push_back("removed " + r + " left by a killed run");
  if (!live.empty()) {
    throw InputError(target.string() + ": another calib (pid " + std::to_string(live.front()) +
                             ") is writing this output now; nothing was written by this run (the other run's "
                             "output will be complete); run again when it has finished, or choose another output");
  }
  return MakeTemporary(target);
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// Removes what an earlier output's marker lists, then its emptied folders.
// Anything else stays; returns false when something did.
bool RemoveMarkedOutput(const fs::path& dir) {
  std::error_code ec;
  const nlohmann::json marker = ReadMarker(dir / kOutputMarker);
  if (marker.is_object() && marker.contains("files") && marker["files"].is_array()) {
    for (const auto& f : marker["files"]) {
      if (!f.is_string()) continue;
      const fs::path p = (dir / f.get<std::string>()).lexically_normal();
      if (IsWithin(p, dir) && p != dir) fs::remove(p, ec);
    }
    fs::remove(dir / kOutputMarker, ec);
  }
  std::vector<std::string> files, dirs;
  ListTree(dir, &files, &dirs);
  for (auto it = dirs.rbegin(); it != dirs.rend(); ++it) fs::remove(dir / *it, ec);  // only if empty
  fs::remove(dir, ec);
  return !fs::exists(dir, ec);
}

// A message about a file of the temporary `tmp`, about the output `target`
// instead: the temporary is gone when the user reads it.
std::string Untemporary(std::string message, const fs::path& tmp, const fs::path& target) {
  const std::string from = tmp.string(), to = target.string();
  for (size_t at = message.find(from); at != std::string::npos; at = message.find(from, at + to.size())) {
    message.replace(at, from.size(), to);
  }
  return message;
}

// Called in a catch block of a write into the temporary `tmp`: removes it and
// rethrows the exception as the same kind (bad input, a stop, a failure),
// about `target` where it named `shown` (the temporary is gone when the user
// reads it), a filesystem error as the path and the system's reason.
[[noreturn]] void AbandonTemporary(const fs::path& tmp, const fs::path& shown, const fs::path& target) {
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    throw;
  } catch (const InputError& e) {
    throw InputError(Untemporary(e.what(), shown, target));
  } catch (const Interrupted&) {
    throw;
  } catch (const fs::filesystem_error& e) {
    throw std::runtime_error(Untemporary(e.path1().string(), shown, target) + ": " + e.code().message());
  } catch (const std::exception& e) {
    throw std::runtime_error(Untemporary(e.what(), shown, target));
  }
}

// Holds a second signal back while an output is swapped into place.
struct CommitGuard {
  CommitGuard() { SetCommitInProgress(true); }
  ~CommitGuard() { SetCommitInProgress(false); }
};

}  // namespace

fs::path ResolveOutputPath(const fs::path& out) {
  if (out.empty()) throw InputError("the output name is empty");
  const std::string text = out.string();
  for (const fs::path& part : out) {
    if (part.string().size() > NAME_MAX) {
      throw InputError(text.substr(0, 40) + "...: a name in the output path is " + std::to_string(part.string().size()) +
                       " bytes long; a file or folder name holds at most " + std::to_string(NAME_MAX));
    }
  }
  // The temporary beside it (.calib-tmp-PID-TAG, 30 bytes) and the files in
  // an output (plots/..., poses/poses_NNN.csv: under 100) must fit PATH_MAX.
  const size_t length = fs::absolute(out).string().size();
  if (length + 130 >= PATH_MAX) {
    throw InputError(text.substr(0, 40) + "...: the output path is " + std::to_string(length) +
                     " bytes long (with the temporary beside it and the files in it, more than the " +
                     std::to_string(PATH_MAX) + " a path may have)");
  }
  fs::path abs = fs::absolute(out).lexically_normal();
  while (!abs.has_filename() && abs != abs.root_path()) abs = abs.parent_path();
  if (abs == abs.root_path()) return abs;
  return fs::weakly_canonical(abs.parent_path()) / abs.filename();
}

OutputFolder::OutputFolder(const fs::path& out, std::string command, bool dataset)
    : target_(ResolveOutputPath(out)), command_(std::move(command)), dataset_(dataset) {
  Check();
}

void OutputFolder::Check() const {
  const std::optional<fs::file_status> place = CheckedPlaceStatus(target_, "folder");
  if (!place) return;
  const std::string hint =
      "; choose another output folder (a new name, an empty folder, or an earlier output of calib)";
  if (!fs::is_directory(*place)) throw InputError(target_.string() + ": exists and is not a folder" + hint);
  std::string command;
  bool dataset = false;
  const std::vector<std::string> extra = UnaccountedEntries(target_, &command, &dataset);
  if (dataset && command != command_) {
    throw InputError(target_.string() + ": holds a dataset made by `calib " + command + "`, which `calib " + command_ +
                     "` does not replace" + hint);
  }
  if (extra.empty()) return;
  if (!command.empty()) {
    throw InputError(target_.string() + ": is an earlier output of calib, but holds " + std::to_string(extra.size()) +
                     " file(s) calib did not write (" + FirstEntries(extra) + "); move them away or" + hint.substr(1));
  }
  throw InputError(target_.string() + ": is a folder that calib did not write (it holds " + FirstEntries(extra) +
                   "); nothing in it was touched" + hint);
}

void OutputFolder::Write(const std::function<void(const fs::path& dir)>& write) {
  Check();
  const fs::path tmp = ClaimTemporary(target_, &notes_);
  try {
    write(tmp);
    TestHoldPoint("write");
    ThrowIfInterrupted("writing " + target_.string());
    std::vector<std::string> files;
    ListTree(tmp, &files, nullptr);
    files.erase(std::remove(files.begin(), files.end(), std::string(kPartialMarker)), files.end());
    WriteJson(tmp / kOutputMarker,
              {{"program", "calib"},
               {"version", CALIB_VERSION},
               {"command", command_},
               {"dataset", dataset_},
               {"written_utc", UtcNow()},
               {"writer", WriterIdentity()},
               {"files", files}});
    fs::remove(tmp / kPartialMarker);
    Commit(tmp);
  } catch (...) {
    AbandonTemporary(tmp, tmp, target_);  // ours: made above, marked before anything went in
  }
}

void OutputFolder::Commit(const fs::path& tmp) {
  CommitGuard guard;
  ThrowIfInterrupted("replacing " + target_.string());
  Check();
  if (renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno != EEXIST && errno != ENOTEMPTY) {
    throw std::runtime_error(target_.string() + ": cannot move the output into place: " + std::strerror(errno));
  }
  // An older output (or an empty folder) is there: swap atomically, then
  // remove it from where the temporary was. An empty folder keeps its
  // permissions (a shared folder's 1777 stays 1777).
  struct stat before {};
  const bool stated = ::lstat(target_.c_str(), &before) == 0;
  std::error_code ec;
  const bool was_empty = fs::is_empty(target_, ec) && !ec;
  if (renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    throw std::runtime_error(target_.string() + ": cannot swap the new output into place: " + std::strerror(errno));
  }
  std::string kept = " (its owner and mode kept)";
  if (was_empty && stated) {
    // Owner first: a change of owner clears the set-id bits chmod then sets.
    if ((::getuid() == 0 && ::lchown(target_.c_str(), before.st_uid, before.st_gid) != 0) ||
        ::chmod(target_.c_str(), before.st_mode & 07777) != 0) {
      kept = std::string(" (its owner and mode could not be kept: ") + std::strerror(errno) + ")";
    }
  }
  if (RemoveMarkedOutput(tmp)) {
    notes_.push_back(was_empty ? "wrote into the empty folder " + target_.string() + kept
                               : "replaced the earlier output in " + target_.string());
  } else {
    notes_.push_back("replaced the earlier output in " + target_.string() +
                     "; files that appeared in it meanwhile "
                     "were kept in " +
                     tmp.string());
  }
}

OutputFile::OutputFile(const fs::path& out, bool overwrite) : target_(ResolveOutputPath(out)), overwrite_(overwrite) {
  if (out.has_filename() == false && out != out.root_path()) {
    throw InputError(out.string() + ": names a folder; give the file to write");
  }
  Check();
}

void OutputFile::Check() const {
  const std::optional<fs::file_status> place = CheckedPlaceStatus(target_, "file");
  if (!place) return;
  if (fs::is_directory(*place)) throw InputError(target_.string() + ": is a folder; give the file to write");
  if (!fs::is_regular_file(*place)) throw InputError(target_.string() + ": exists and is not a regular file");
  if (!overwrite_) {
    throw InputError(target_.string() + ": exists; pass --overwrite to replace it, or choose another file name");
  }
}

void OutputFile::Write(const std::function<void(const fs::path& file)>& write) {
  Check();
  const fs::path tmp = ClaimTemporary(target_, &notes_);
  try {
    const fs::path file = tmp / target_.filename();
    write(file);
    TestHoldPoint("write");
    ThrowIfInterrupted("writing " + target_.string());
    CommitGuard guard;
    Check();
    fs::rename(file, target_);
  } catch (...) {
    AbandonTemporary(tmp, tmp / target_.filename(), target_);
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

}  // namespace calib
