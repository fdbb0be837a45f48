#include "datasets/io/input_files.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

#include "models/base/errors.h"

namespace calib {
namespace {

std::mutex g_mutex;
std::set<std::filesystem::path>& Inputs() {
  static std::set<std::filesystem::path> inputs;
  return inputs;
}

std::string KindOf(const struct stat& st) {
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISFIFO(st.st_mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a regular file";
}

}  // namespace

void CheckInputFile(const std::filesystem::path& file) {
  struct stat st;
  if (file.empty()) throw InputError("an input file name is empty");
  const std::string name = file.string();
  if (name.find('\0') != std::string::npos) {
    throw InputError(name.substr(0, name.find('\0')) + "\\0...: the file name holds a NUL byte");
  }
  if (::stat(file.c_str(), &st) != 0) {
    throw InputError(name + ": " + (errno == ENOENT ? std::string("no such file") : std::strerror(errno)));
  }
  if (!S_ISREG(st.st_mode)) {
    throw InputError(file.string() + ": is " + KindOf(st) + ", expected a regular file");
  }
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxInputBytes) {
    throw InputError(file.string() + ": " + std::to_string(st.st_size >> 20) + " MiB is larger than the " +
                     std::to_string(kMaxInputBytes >> 20) + " MiB an input may have");
  }
  std::error_code ec;
  const std::filesystem::path canonical = std::filesystem::canonical(file, ec);
  std::lock_guard<std::mutex> lock(g_mutex);
  Inputs().insert(ec ? std::filesystem::absolute(file) : canonical);
}

std::string ReadInputFile(const std::filesystem::path& file) {
  CheckInputFile(file);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(file.string() + ": read error");
  return buffer.str();
}

std::vector<std::filesystem::path> InputsRead() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return {Inputs().begin(), Inputs().end()};
}

}  // namespace calib
