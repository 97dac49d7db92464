#pragma once
// A scratch path of the test process's own under the system's temporary directory: the process id
// is in the name, so that test runs at the same time (two clones, two worktrees, ctest -j) never
// share a file.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace regbench::test_support {

inline std::filesystem::path scratch_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("regbench-" + std::to_string(::getpid()) + "-" + name);
}

// A scratch directory (scratch_path(name)), empty at the start and removed at the end of the test.
struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& name) : path(scratch_path(name)) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() { std::filesystem::remove_all(path); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  // Writes `bytes` to the file `name` in it; returns the file's path.
  std::string file(const std::string& name, const std::vector<std::uint8_t>& bytes) const {
    const std::filesystem::path p = path / name;
    std::ofstream o(p, std::ios::binary);
    o.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return p.string();
  }
};

}  // namespace regbench::test_support
