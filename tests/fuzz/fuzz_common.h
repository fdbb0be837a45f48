// Shared set-up of the libFuzzer targets: a scratch folder (on /dev/shm when
// it exists) holding copies of the bad-input corpus's valid files, so that a
// fuzzed file can refer to a robot and datasets like a user's file does.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace calib::fuzz {

// The scratch folder of this process (made by WorkDir, removed at exit).
inline std::filesystem::path WorkDirPath() {
  const std::filesystem::path shm("/dev/shm");
  const std::filesystem::path base = std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path();
  return base / ("calib_fuzz_" + std::to_string(::getpid()));
}

inline const std::filesystem::path& WorkDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = WorkDirPath();
    std::filesystem::create_directories(d);
    std::filesystem::copy(std::filesystem::path(CALIB_SOURCE_DIR) / "tests/bad_inputs/common",
                          d,
                          std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(WorkDirPath(), ec);  // ours: made above
    });
    return d;
  }();
  return dir;
}

inline std::filesystem::path WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::filesystem::path file = WorkDir() / name;
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), size);
  return file;
}

}  // namespace calib::fuzz
