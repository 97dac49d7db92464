#include "regbench/core/registry.hpp"

#include <algorithm>

#include "regbench/core/error.hpp"

namespace regbench {

MethodRegistry& MethodRegistry::instance() {
  static MethodRegistry registry;
  return registry;
}

bool MethodRegistry::add(MethodInfo info) {
  if (find(info.name)) return false;
  methods_.push_back(std::move(info));
  return true;
}

const MethodInfo* MethodRegistry::find(const std::string& name) const {
  for (const auto& m : methods_)
    if (m.name == name) return &m;
  return nullptr;
}

std::vector<const MethodInfo*> MethodRegistry::list() const {
  std::vector<const MethodInfo*> out;
  for (const auto& m : methods_) out.push_back(&m);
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
  const MethodInfo* info = find(name);
  if (!info) {
    std::string known;
    for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
    throw InputError("", 0, "method", "unknown method '" + name + "'; known: " + known);
  }
  if (!options.is_null() && !options.is_object())
    throw InputError("", 0, "method " + name, "options must be a JSON object");
  return info->make(options.is_null() ? nlohmann::json::object() : options);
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
                     "value " + std::to_string(v) + " outside [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
}

}  // namespace regbench
