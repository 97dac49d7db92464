#pragma once
// The build's identity, for `regbench --version` and the run records (run.json, RESULT.json):
// the project version of CMake's project() and the git commit the build was configured at
// ("unknown" outside a git checkout).
#include <nlohmann/json.hpp>

namespace regbench {

const char* version();
const char* git_commit();
// {"version": ..., "commit": ...}: what the run records carry.
nlohmann::json build_identity();

}  // namespace regbench
