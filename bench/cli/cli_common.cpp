#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "cli.hpp"
#include "regbench/core/locations.hpp"
#include "regbench/core/error.hpp"

namespace regbench::cli {

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return it == values.end() || it->second.empty() ? fallback : it->second.back();
}

std::vector<std::string> Args::all(const std::string& name) const {
  auto it = values.find(name);
  return it == values.end() ? std::vector<std::string>{} : it->second;
}

long Args::integer(const std::string& name, long fallback, long lo, long hi) const {
  if (!has(name)) return fallback;
  const std::string s = get(name);
  long v = 0;
  std::size_t pos = 0;
  try {
    v = std::stol(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != s.size() || s.empty()) throw InputError("", 0, name, "not an integer: '" + s + "'");
  if (v < lo || v > hi)
    throw InputError("", 0, name, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

unsigned long long Args::unsigned_integer(const std::string& name, unsigned long long fallback) const {
  if (!has(name)) return fallback;
  const std::string s = get(name);
  std::size_t pos = 0;
  unsigned long long v = 0;
  try {
    if (!s.empty() && s[0] != '-') v = std::stoull(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != s.size() || s.empty()) throw InputError("", 0, name, "not a non-negative integer: '" + s + "'");
  return v;
}

Args parse_args(int argc, char** argv, int first, const std::vector<OptionDef>& defs) {
  Args a;
  for (int i = first; i < argc; ++i) {
    std::string s = argv[i];
    if (s == "-h" || s == "--help") {
      a.help = true;
      continue;
    }
    if (s.size() > 2 && s.rfind("--", 0) == 0) {
      std::string value;
      bool inline_value = false;
      const auto eq = s.find('=');
      if (eq != std::string::npos) {
        value = s.substr(eq + 1);
        s = s.substr(0, eq);
        inline_value = true;
      }
      const OptionDef* def = nullptr;
      for (const auto& d : defs)
        if (d.name == s) def = &d;
      if (!def) throw InputError("", 0, s, "unknown option (see --help)");
      if (def->takes_value) {
        if (!inline_value) {
          if (i + 1 >= argc) throw InputError("", 0, s, "needs a value");
          value = argv[++i];
        }
      } else if (inline_value) {
        throw InputError("", 0, s, "takes no value");
      }
      if (a.has(s) && !def->repeatable) throw InputError("", 0, s, "given twice");
      a.values[s].push_back(value);
      continue;
    }
    a.positional.push_back(s);
  }
  return a;
}

std::string script_directory() {
  if (const char* d = std::getenv("REGBENCH_SCRIPT_DIR")) return d;
  const std::string data = data_directory();
  return data.empty() ? "scripts" : data + "/scripts";
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

bool have_matplotlib() {
  static const int ok = [] {
    if (!std::filesystem::exists("/usr/bin/python3")) return 0;
    return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0 ? 1 : 0;
  }();
  return ok == 1;
}

int run_python(const std::string& script, const std::vector<std::string>& args) {
  std::string cmd = "/usr/bin/python3";
  cmd += ' ';
  cmd += shell_quote(script);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += shell_quote(a);
  }
  const int rc = std::system(cmd.c_str());
  if (rc == -1) return -1;
  return WEXITSTATUS(rc);
}

int default_threads() {
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace regbench::cli
