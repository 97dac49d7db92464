#include "regbench/core/locations.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace regbench {

namespace fs = std::filesystem;

std::string core_library_directory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&core_library_directory), &info) == 0 || !info.dli_fname)
    return "";
  std::error_code ec;
  const fs::path self = fs::canonical(info.dli_fname, ec);
  return ec ? "" : self.parent_path().string();
}

std::vector<std::string> module_directories() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("REGBENCH_MODULE_DIR"); env && *env) out.emplace_back(env);
  if (const std::string core = core_library_directory(); !core.empty())
    out.push_back((fs::path(core) / "regbench").string());
  std::error_code ec;
  const fs::path exe = fs::canonical("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path() / ".." / "lib" / "regbench").lexically_normal().string());
  return out;
}

std::string data_directory() {
  if (const char* env = std::getenv("REGBENCH_DATA_DIR"); env && *env) return env;
  const std::string core = core_library_directory();
  if (core.empty()) return "";
#ifdef REGBENCH_LIB_TO_DATA
  const char* installed = REGBENCH_LIB_TO_DATA;  // relative, e.g. "../share/regbench"
#else
  const char* installed = "../share/regbench";
#endif
  for (const char* rel : {installed, "../share/regbench"}) {
    const fs::path dir = (fs::path(core) / rel).lexically_normal();
    std::error_code ec;
    if (fs::is_directory(dir, ec)) return dir.string();
  }
  return "";
}

}  // namespace regbench
