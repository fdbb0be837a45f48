// Helpers shared by the tests: scratch folders and small files.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace calib::test {

inline std::filesystem::path ScratchDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "calib_tests" /
                                    (std::string(info->test_suite_name()) + "." + info->name() + "." + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void WriteFile(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

inline std::string Source(const std::string& relative) {
  return std::string(CALIB_SOURCE_DIR) + "/" + relative;
}

}  // namespace calib::test
