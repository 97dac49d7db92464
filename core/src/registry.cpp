#include "regbench/core/registry.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "regbench/core/error.hpp"
#include "regbench/core/locations.hpp"
#include "regbench/core/option_help.hpp"

namespace regbench {

namespace fs = std::filesystem;

MethodRegistry& MethodRegistry::instance() {
  static MethodRegistry registry;
  return registry;
}

MethodRegistry::Entry* MethodRegistry::entry(const std::string& name) {
  for (auto& e : methods_)
    if (e.info.name == name) return &e;
  return nullptr;
}

bool MethodRegistry::add(MethodInfo info) {
  const std::lock_guard lock(mutex_);
  if (Entry* e = entry(info.name)) {
    if (e->module.empty() || e->info.make || !info.make) return false;
    e->info.make = std::move(info.make);  // the module registering the method its placeholder lists
    if (e->info.description != info.description || e->info.options_help != info.options_help)
      stale_.push_back(info.name);
    return true;
  }
  methods_.push_back({std::move(info), ""});
  return true;
}

bool MethodRegistry::add_placeholder(MethodInfo info, std::string module) {
  const std::lock_guard lock(mutex_);
  if (entry(info.name)) return false;
  info.make = nullptr;
  methods_.push_back({std::move(info), std::move(module)});
  return true;
}

const MethodInfo* MethodRegistry::find(const std::string& name) const {
  const std::lock_guard lock(mutex_);
  for (const auto& e : methods_)
    if (e.info.name == name) return &e.info;
  return nullptr;
}

std::vector<std::string> MethodRegistry::stale_listings() const {
  const std::lock_guard lock(mutex_);
  return stale_;
}

void MethodRegistry::load_module(const std::string& name) const {
  const std::lock_guard lock(mutex_);
  if (std::find(loaded_modules_.begin(), loaded_modules_.end(), name) != loaded_modules_.end()) return;
  std::string searched;
  for (const auto& dir : module_directories()) {
    const fs::path file = fs::path(dir) / (name + ".so");
    searched += (searched.empty() ? "" : ", ") + file.string();
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) continue;
    // Never closed: the methods it makes, their vtables and their code live in it.
    if (!dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL)) {
      const char* why = dlerror();
      throw std::runtime_error("cannot load module " + file.string() + ": " + (why ? why : "?"));
    }
    loaded_modules_.push_back(name);
    return;
  }
  throw std::runtime_error("module " + name + " not found (looked for " + searched +
                           "; set REGBENCH_MODULE_DIR to its directory)");
}

std::vector<const MethodInfo*> MethodRegistry::list() const {
  const std::lock_guard lock(mutex_);
  std::vector<const MethodInfo*> out;
  for (const auto& e : methods_) out.push_back(&e.info);
  std::sort(out.begin(), out.end(), [](auto* a, auto* b) { return a->name < b->name; });
  return out;
}

std::vector<std::string> MethodRegistry::names() const {
  std::vector<std::string> out;
  for (const auto* m : list()) out.push_back(m->name);
  return out;
}

std::unique_ptr<Method> MethodRegistry::create(const std::string& name,
                                               const nlohmann::json& options) const {
  std::unique_lock lock(mutex_);
  const Entry* e = const_cast<MethodRegistry*>(this)->entry(name);
  const MethodInfo* info = e ? &e->info : nullptr;
  if (!info) {
    std::string known;
    for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
    throw InputError("", 0, "method", "unknown method '" + excerpt(name) + "'; known: " + known);
  }
  if (!options.is_null() && !options.is_object())
    throw InputError("", 0, "method " + name, "options must be a JSON object");
  if (!info->make && !e->module.empty()) load_module(e->module);
  if (!info->make)
    throw std::runtime_error("method " + name + ": module " + e->module + " did not register it");
  const auto make = info->make;  // made outside the lock: a method may create others
  lock.unlock();
  return make(options.is_null() ? nlohmann::json::object() : options);
}

OptionReader::OptionReader(std::string method, const nlohmann::json& options)
    : method_(std::move(method)), options_(options.is_null() ? nlohmann::json::object() : options) {
  if (!options_.is_object()) throw InputError("", 0, method_, "options must be a JSON object");
}

const nlohmann::json* OptionReader::get(const std::string& key) {
  read_.push_back(key);
  auto it = options_.find(key);
  return it == options_.end() ? nullptr : &*it;
}

double OptionReader::number(const std::string& key, double fallback) {
  const auto* v = get(key);
  if (!v) return fallback;
  if (!v->is_number()) throw InputError("", 0, method_ + "." + key, "must be a number");
  return v->get<double>();
}

long OptionReader::integer(const std::string& key, long fallback) {
  const auto* v = get(key);
  if (!v) return fallback;
  if (!v->is_number_integer()) throw InputError("", 0, method_ + "." + key, "must be an integer");
  return v->get<long>();
}

double OptionReader::number(const std::string& key, double fallback, double lo, double hi) {
  const double v = number(key, fallback);
  require_range(method_, key, v, lo, hi);
  return v;
}

long OptionReader::integer(const std::string& key, long fallback, double lo, double hi) {
  const long v = integer(key, fallback);
  require_range(method_, key, static_cast<double>(v), lo, hi);
  return v;
}

bool OptionReader::boolean(const std::string& key, bool fallback) {
  const auto* v = get(key);
  if (!v) return fallback;
  if (!v->is_boolean()) throw InputError("", 0, method_ + "." + key, "must be true or false");
  return v->get<bool>();
}

std::string OptionReader::text(const std::string& key, const std::string& fallback) {
  const auto* v = get(key);
  if (!v) return fallback;
  if (!v->is_string()) throw InputError("", 0, method_ + "." + key, "must be a string");
  return v->get<std::string>();
}

std::size_t OptionReader::choice(const std::string& key, const std::string& fallback,
                                 const std::vector<std::string>& words) {
  const std::string word = text(key, fallback);
  for (std::size_t i = 0; i < words.size(); ++i)
    if (words[i] == word) return i;
  std::string known;
  for (const auto& w : words) known += (known.empty() ? "" : ", ") + w;
  throw InputError("", 0, method_ + "." + key, "unknown value '" + word + "' (one of: " + known + ")");
}

void OptionReader::finish() const {
  for (auto it = options_.begin(); it != options_.end(); ++it) {
    if (std::find(read_.begin(), read_.end(), it.key()) == read_.end())
      throw InputError("", 0, method_ + "." + it.key(), "unknown option of method " + method_);
  }
}

void OptionReader::require_range(const std::string& method, const std::string& key, double v,
                                 double lo, double hi) {
  if (!(v >= lo && v <= hi))
    throw InputError("", 0, method + "." + key,
                     "value " + format_default(v) + " outside [" + format_default(lo) + ", " +
                         format_default(hi) + "]");
}

}  // namespace regbench
