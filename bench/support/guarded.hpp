#pragma once
// A benchmark body that throws reports the error through Google Benchmark (the run goes on, and the
// ctest smoke runs fail on the reported error) instead of terminating the whole binary.
#include <benchmark/benchmark.h>

#include <exception>
#include <utility>

namespace regbench::bench {

template <class Body>
auto guarded(Body body) {
  return [body = std::move(body)](benchmark::State& state) {
    try {
      body(state);
    } catch (const std::exception& e) {
      state.SkipWithError(e.what());
    }
  };
}

}  // namespace regbench::bench
