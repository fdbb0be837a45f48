// Reading user files safely: only regular files (not devices, FIFOs or
// folders) of bounded size are read, and every file read is recorded, so that
// an output place that is or contains one of the program's inputs is refused.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace calib {

// Larger inputs are refused rather than read into memory.
inline constexpr std::uintmax_t kMaxInputBytes = std::uintmax_t{512} << 20;

// The whole file; throws InputError naming the file when it is missing, not a
// regular file (after following links), larger than kMaxInputBytes or unreadable.
std::string ReadInputFile(const std::filesystem::path& file);

// Throws InputError unless `file` is an existing regular file (for readers
// that open files themselves), and records it as an input.
void CheckInputFile(const std::filesystem::path& file);

// Canonical paths of every file read so far by this process.
std::vector<std::filesystem::path> InputsRead();

}  // namespace calib
