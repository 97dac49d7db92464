#pragma once
// The build's `regbench` run as a user runs it, through the shell: for the tests that check a
// command end to end (exit status, what it writes, what it says on stderr). Needs the test's
// REGBENCH_BINARY_DIR definition (tests/CMakeLists.txt).
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace regbench::test_support {

inline const std::string& regbench_binary() {
  static const std::string binary = std::string(REGBENCH_BINARY_DIR) + "/bin/regbench";
  return binary;
}

// `regbench ARGS` with stdout discarded and stderr written to `err`: its exit status (-1 when it
// did not exit, e.g. killed by a signal).
inline int run_regbench(const std::string& args, const std::filesystem::path& err) {
  const int rc = std::system((regbench_binary() + " " + args + " >/dev/null 2>" + err.string()).c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A file's bytes ("" when it cannot be read).
inline std::string text_of(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

}  // namespace regbench::test_support
