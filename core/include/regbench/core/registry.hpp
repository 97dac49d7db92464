#pragma once
// The method registry: a name (plus JSON options) → a method instance. Methods register themselves
// from their own translation unit with REGBENCH_REGISTER_METHOD, so a new method is listed by
// `regbench methods`, reachable from every front end and stamped into the conformance suite the
// moment it is compiled in.
//
// Methods whose library is costly to load (pagmo: its static initialisation dominates a short
// command's run time) live in a loadable module. The registry lists them from a placeholder entry
// (name, description, options help; no `make`) naming its module; the first create() of such a
// method dlopen()s the module from module_directories() (locations.hpp), whose own registrations
// fill in `make`.
#include <functional>
#include <memory>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "regbench/core/method.hpp"

namespace regbench {

struct MethodInfo {
  std::string name;
  std::string description;   // one line: what it is and where it comes from
  std::string options_help;  // one line per option: "name (default): meaning"
  std::function<std::unique_ptr<Method>(const nlohmann::json& options)> make;
  // Whether the method reads the time-aligned epochs (Problem::aligned()); a method on the raw
  // plots alone lets a solve skip the alignment and the epoch figures.
  bool uses_aligned_epochs = true;
};

class MethodRegistry {
 public:
  static MethodRegistry& instance();
  // A new name is appended. A name already present as a module's placeholder gets this entry's
  // `make` (the module registering itself); its description and help differing from the
  // placeholder's are recorded in stale_listings(). Any other repeat is refused (returns false).
  bool add(MethodInfo info);
  // Lists a method made by the loadable module `module` (file <module>.so); info.make is ignored.
  bool add_placeholder(MethodInfo info, std::string module);
  // Throws InputError("unknown method 'x'; known: ...") or the method's own option errors.
  std::unique_ptr<Method> create(const std::string& name,
                                 const nlohmann::json& options = nlohmann::json::object()) const;
  const MethodInfo* find(const std::string& name) const;
  std::vector<const MethodInfo*> list() const;  // sorted by name
  std::vector<std::string> names() const;

  // Loads module `name` (idempotent; thread-safe). Throws std::runtime_error naming the
  // directories searched, or dlopen's message, when it cannot.
  void load_module(const std::string& name) const;
  // Names whose module registered a description or options help other than the placeholder's.
  std::vector<std::string> stale_listings() const;

 private:
  struct Entry {
    MethodInfo info;
    std::string module;  // non-empty: a placeholder until the module fills in info.make
  };
  Entry* entry(const std::string& name);
  std::deque<Entry> methods_;  // a deque: entries keep their address as modules add more
  std::vector<std::string> stale_;
  mutable std::vector<std::string> loaded_modules_;
  mutable std::recursive_mutex mutex_;  // recursive: a module's registrations run inside dlopen
};


// Reads a method's JSON options and refuses what it does not know, with the method and key named.
class OptionReader {
 public:
  OptionReader(std::string method, const nlohmann::json& options);
  double number(const std::string& key, double fallback);
  long integer(const std::string& key, long fallback);
  // The same, and the value (given or fallback) must lie in [lo, hi] (require_range).
  double number(const std::string& key, double fallback, double lo, double hi);
  long integer(const std::string& key, long fallback, double lo, double hi);
  bool boolean(const std::string& key, bool fallback);
  std::string text(const std::string& key, const std::string& fallback);
  // A word from a fixed list: the index in `words` of the value given (or of `fallback`). Any other
  // word is refused with one message for every method: field "method.key", the words listed.
  std::size_t choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& words);
  // The same, each word naming a value: {{"none", LossKind::kNone}, {"huber", LossKind::kHuber}}.
  template <class T>
  T choice(const std::string& key, const std::string& fallback,
           const std::vector<std::pair<std::string, T>>& words) {
    std::vector<std::string> names;
    for (const auto& w : words) names.push_back(w.first);
    return words[choice(key, fallback, names)].second;
  }
  // The same, for an option kept as its word: the word given (or `fallback`), one of `words`.
  std::string word(const std::string& key, const std::string& fallback, const std::vector<std::string>& words) {
    return words[choice(key, fallback, words)];
  }
  // Throws if a key was given that was never read, or a number lies outside [lo, hi].
  void finish() const;
  static void require_range(const std::string& method, const std::string& key, double v, double lo,
                            double hi);

 private:
  const nlohmann::json* get(const std::string& key);
  std::string method_;
  nlohmann::json options_;
  std::vector<std::string> read_;
};

}  // namespace regbench

#define REGBENCH_CONCAT_INNER(a, b) a##b
#define REGBENCH_CONCAT(a, b) REGBENCH_CONCAT_INNER(a, b)
// REGBENCH_REGISTER_METHOD(MethodInfo{...}); at namespace scope in the method's .cpp.
#define REGBENCH_REGISTER_METHOD(...)                                   \
  [[maybe_unused]] static const bool REGBENCH_CONCAT(regbench_registered_, __LINE__) = \
      ::regbench::MethodRegistry::instance().add(__VA_ARGS__)
