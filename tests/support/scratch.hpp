#pragma once
// A scratch path of the test process's own under the system's temporary directory: the process id
// is in the name, so that test runs at the same time (two clones, two worktrees, ctest -j) never
// share a file.
#include <filesystem>
#include <string>
#include <unistd.h>

namespace regbench::test_support {

inline std::filesystem::path scratch_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("regbench-" + std::to_string(::getpid()) + "-" + name);
}

}  // namespace regbench::test_support
