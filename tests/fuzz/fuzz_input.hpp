#pragma once
// Shared plumbing of the libFuzzer targets (tests/fuzz/fuzz_*.cpp): each target defines
// LLVMFuzzerTestOneInput, built either with clang's -fsanitize=fuzzer (scripts/fuzz.sh,
// REGBENCH_FUZZ=ON) or with replay_main.cpp, which feeds it the saved inputs under
// corpus/<target>/ and regressions/<target>/ in the normal test suite.
//
// The contract every target checks: the input is accepted, or refused with regbench::InputError.
// Any other exception, a crash, a sanitizer report or a hang is a finding.
// REGBENCH_FUZZ_VERBOSE (any value) prints each InputError.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <unistd.h>

#include "regbench/core/error.hpp"

namespace regbench::fuzz {

// A private directory for the files the readers open by path (made once per process).
inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base != nullptr && *base != '\0' ? base : "/tmp") + "/regbench-fuzz-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) {
      std::perror("mkdtemp");
      std::abort();
    }
    return tmpl;
  }();
  return dir;
}

// Writes bytes to scratch_dir()/name and returns the path.
inline std::string write_scratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::perror(path.c_str());
    std::abort();
  }
  return path;
}

inline std::string write_scratch(const std::string& name, const std::string& text) {
  return write_scratch(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

// A property does not hold: say which, and abort (libFuzzer saves the input).
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::abort();
}

// Runs `body`; InputError is an accepted outcome, any other exception aborts (a finding).
template <class F>
int expect_success_or_input_error(F&& body) {
  try {
    body();
  } catch (const InputError& e) {
    // REGBENCH_FUZZ_VERBOSE=1 says why an input was refused (to check that a seed gets through).
    static const bool verbose = std::getenv("REGBENCH_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "fuzz: refused: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: exception other than InputError: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: non-standard exception\n");
    std::abort();
  }
  return 0;
}

}  // namespace regbench::fuzz
