// Where a command writes, made safe for folders full of irreplaceable
// measurements. An output folder is written complete into a temporary sibling
// and swapped into place; it replaces only an empty folder or an earlier
// output of this program (recognised by the marker file written last, whose
// list of files must cover everything in the folder). Never the filesystem
// root, the home folder, the current folder or an ancestor of them, a
// symbolic link, or a folder that is or contains an input. Temporaries of a
// killed run (marker + dead process) are removed by the next run into the
// same place; nothing else is ever removed.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace calib {

// The marker file of a complete output, and of a temporary being written.
inline constexpr const char* kOutputMarker = ".calib-output.json";
inline constexpr const char* kPartialMarker = ".calib-partial.json";

class OutputFolder {
 public:
  // Resolves `out` (trailing slashes, "..", links in the parent) and checks
  // it against the inputs read so far (InputsRead()); throws InputError with
  // what is there and how to choose another folder. `command` ("run",
  // "simulate", ...) goes into the marker. A folder that holds a dataset
  // (`dataset`: simulate, select-poses) is replaced only by the same command,
  // so that a run never replaces data that later runs read.
  OutputFolder(const std::filesystem::path& out, std::string command, bool dataset = false);

  const std::filesystem::path& path() const { return target_; }

  // Checks again (inputs read since included), removes temporaries of killed
  // runs into this place, lets `write` fill a fresh temporary sibling, marks
  // it complete and swaps it into place; the older output is removed only
  // then. On an exception (Interrupted included) the temporary is removed,
  // the older output is kept and the exception goes on.
  void Write(const std::function<void(const std::filesystem::path& dir)>& write);

  // What Write did that a person should know (leftovers removed, an older
  // output replaced); the CLI prints these.
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  void Check() const;
  void Commit(const std::filesystem::path& tmp);
  std::filesystem::path target_;
  std::string command_;
  bool dataset_;
  std::vector<std::string> notes_;
};

// One output file (`calib correct --out FILE`): never an input, an existing
// file replaced only when `overwrite`, never a folder; written into a marked
// temporary folder beside it and renamed into place.
class OutputFile {
 public:
  OutputFile(const std::filesystem::path& out, bool overwrite);
  const std::filesystem::path& path() const { return target_; }
  // `write` fills the file at the path it is given.
  void Write(const std::function<void(const std::filesystem::path& file)>& write);
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  void Check() const;
  std::filesystem::path target_;
  bool overwrite_;
  std::vector<std::string> notes_;
};

// The absolute place `out` names: trailing separators and "." / ".." removed,
// links in its parent resolved (the last component is kept as given).
std::filesystem::path ResolveOutputPath(const std::filesystem::path& out);

}  // namespace calib
