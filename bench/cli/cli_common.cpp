#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "cli.hpp"
#include "regbench/core/locations.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::cli {

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return it == values.end() || it->second.empty() ? fallback : it->second.back();
}

std::vector<std::string> Args::all(const std::string& name) const {
  auto it = values.find(name);
  return it == values.end() ? std::vector<std::string>{} : it->second;
}

double Args::number(const std::string& name, double fallback) const {
  if (!has(name)) return fallback;
  const std::string s = get(name);
  double v = 0.0;
  std::size_t pos = 0;
  try {
    v = std::stod(s, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos == 0 || pos != s.size() || !std::isfinite(v))
    throw InputError("", 0, name, "not a number: '" + excerpt(s) + "'");
  return v;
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

std::string text_table(const std::vector<std::vector<std::string>>& rows) {
  // Widths in characters, not bytes: "–" and "σ" are one column wide.
  auto width = [](const std::string& s) {
    std::size_t w = 0;
    for (unsigned char c : s) w += (c & 0xC0) != 0x80;
    return w;
  };
  std::vector<std::size_t> widths;
  for (const auto& r : rows)
    for (std::size_t k = 0; k < r.size(); ++k) {
      if (widths.size() <= k) widths.push_back(0);
      widths[k] = std::max(widths[k], width(r[k]));
    }
  std::string out;
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t k = 0; k < r.size(); ++k)
      line += r[k] + (k + 1 < r.size() ? std::string(widths[k] - width(r[k]) + 2, ' ') : "");
    out += line + "\n";
  }
  return out;
}

std::string short_number(const nlohmann::json& v, int digits) {
  if (!v.is_number()) return v.is_string() ? v.get<std::string>() : "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v.get<double>());
  return buf;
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

namespace {

// What the interrupt handler prints; written before the work starts, read only by the handler.
struct InterruptNote {
  std::string before = "regbench: interrupted; nothing was written (outputs are written whole or not at all)";
  std::string after;
  std::atomic<long>* counter = nullptr;
};
InterruptNote g_notes[2];
std::atomic<int> g_note{0};

void write_all(const char* s, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(STDERR_FILENO, s, n);
    if (w <= 0) return;
    s += w;
    n -= static_cast<std::size_t>(w);
  }
}

extern "C" void on_interrupt(int) {
  regbench::scenarios::remove_temporary_files();
  const InterruptNote& note = g_notes[g_note.load()];
  write_all("\n", 1);
  write_all(note.before.data(), note.before.size());
  if (note.counter) {
    char digits[24];
    int n = 0;
    long v = note.counter->load();
    if (v < 0) v = 0;
    do {
      digits[n++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v > 0 && n < 23);
    char text[24];
    for (int i = 0; i < n; ++i) text[i] = digits[n - 1 - i];
    write_all(text, static_cast<std::size_t>(n));
    write_all(note.after.data(), note.after.size());
  }
  write_all("\n", 1);
  ::_exit(130);
}

}  // namespace

void keep_freed_memory_for_reuse() {
  ::mallopt(M_MMAP_THRESHOLD, 64 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 512 << 20);
  ::mallopt(M_TOP_PAD, 16 << 20);
}

void install_interrupt_handler() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void set_interrupt_note(const std::string& before, std::atomic<long>* counter, const std::string& after) {
  // The handler reads g_notes[g_note]; fill the other slot, then switch.
  const int next = 1 - g_note.load();
  g_notes[next].before = before;
  g_notes[next].after = after;
  g_notes[next].counter = counter;
  g_note.store(next);
}

double max_plots_option(const Args& a) {
  if (!a.has("--max-plots")) return scenarios::kDefaultMaxPlots;
  const double v = a.number("--max-plots", scenarios::kDefaultMaxPlots);
  if (!(v >= 1.0))
    throw InputError("", 0, "--max-plots", "expected a number >= 1, got '" + excerpt(a.get("--max-plots")) + "'");
  return v;
}

int default_threads() {
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp<unsigned>(hw, 1, kMaxThreads));
}

// --window W [--overlap O] [--false-alarm A]; the values are checked where every interface checks
// them (check_window_options), under the command line's names.
std::optional<scenarios::WindowOptions> window_options(const Args& a, const std::string& methods_option,
                                                       const std::string& shard_option) {
  if (!a.has("--window")) {
    for (const char* name : {"--overlap", "--false-alarm", "--window-shard", "--window-part"})
      if (a.has(name)) throw InputError("", 0, name, "only with --window (see --help)");
    return std::nullopt;
  }
  scenarios::WindowOptions w;
  w.names = scenarios::command_line_window_names();
  w.names.methods = methods_option, w.names.shard = shard_option;
  w.window_s = a.number("--window", w.window_s);
  w.overlap_s = a.number("--overlap", w.overlap_s);
  w.false_alarm = a.number("--false-alarm", w.false_alarm);
  scenarios::check_window_options(w);
  return w;
}

}  // namespace regbench::cli
