#include "regbench/scenarios/json_fields.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "regbench/core/error.hpp"

namespace regbench::scenarios {

FieldReader::FieldReader(const nlohmann::json& value, std::string file, std::string path)
    : value_(&value), file_(std::move(file)), path_(std::move(path)),
      used_(std::make_shared<std::set<std::string>>()) {}

void FieldReader::fail(const std::string& what) const { throw InputError(file_, 0, path_, what); }

std::string FieldReader::child_path(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string FieldReader::element_path(std::size_t index) const {
  return path_ + "[" + std::to_string(index) + "]";
}

std::string FieldReader::type_name() const { return value_->type_name(); }

bool FieldReader::has(std::string_view key) const {
  if (!value_->is_object()) fail("expected an object, got " + type_name());
  return value_->contains(key);
}

FieldReader FieldReader::at(std::string_view key) {
  if (!has(key)) throw InputError(file_, 0, child_path(key), "missing (required)");
  used_->insert(std::string(key));
  return FieldReader(value_->find(key).value(), file_, child_path(key));
}

std::optional<FieldReader> FieldReader::find(std::string_view key) {
  if (!has(key)) return std::nullopt;
  used_->insert(std::string(key));
  return FieldReader(value_->find(key).value(), file_, child_path(key));
}

double FieldReader::value_or(std::string_view key, double fallback) {
  auto f = find(key);
  return f ? f->as_number() : fallback;
}

bool FieldReader::value_or(std::string_view key, bool fallback) {
  auto f = find(key);
  return f ? f->as_bool() : fallback;
}

std::string FieldReader::value_or(std::string_view key, const std::string& fallback) {
  auto f = find(key);
  return f ? f->as_string() : fallback;
}

void FieldReader::done() const {
  if (!value_->is_object()) return;
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    if (used_->count(it.key())) continue;
    std::string known;
    for (const auto& k : *used_) known += (known.empty() ? "" : ", ") + k;
    throw InputError(file_, 0, child_path(it.key()),
                     "unknown key" + (known.empty() ? std::string() : " (keys read here: " + known + ")"));
  }
}

double FieldReader::as_number() const {
  if (!value_->is_number()) fail("expected a number, got " + type_name());
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("value is not a finite number");
  return v;
}

double FieldReader::as_positive() const {
  const double v = as_number();
  if (!(v > 0.0)) fail("must be > 0 (got " + value_->dump() + ")");
  return v;
}

double FieldReader::as_non_negative() const {
  const double v = as_number();
  if (!(v >= 0.0)) fail("must be >= 0 (got " + value_->dump() + ")");
  return v;
}

double FieldReader::as_probability() const {
  const double v = as_number();
  if (!(v >= 0.0 && v <= 1.0)) fail("must be in [0, 1] (got " + value_->dump() + ")");
  return v;
}

long FieldReader::as_integer() const {
  if (value_->is_number_integer()) return value_->get<long>();
  if (value_->is_number_float()) {
    const double v = value_->get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9e15) return static_cast<long>(v);
    fail("expected an integer, got " + value_->dump());
  }
  fail("expected an integer, got " + type_name());
}

int FieldReader::as_int() const {
  const long v = as_integer();
  if (v < -2147483647L || v > 2147483647L) fail("integer out of range");
  return static_cast<int>(v);
}

bool FieldReader::as_bool() const {
  if (!value_->is_boolean()) fail("expected true or false, got " + type_name());
  return value_->get<bool>();
}

std::string FieldReader::as_string() const {
  if (!value_->is_string()) fail("expected a string, got " + type_name());
  return value_->get<std::string>();
}

std::vector<FieldReader> FieldReader::items() const {
  if (!value_->is_array()) fail("expected an array, got " + type_name());
  std::vector<FieldReader> out;
  out.reserve(value_->size());
  for (std::size_t i = 0; i < value_->size(); ++i)
    out.emplace_back((*value_)[i], file_, element_path(i));
  return out;
}

std::size_t FieldReader::size() const {
  if (!value_->is_array()) fail("expected an array, got " + type_name());
  return value_->size();
}

std::vector<double> FieldReader::as_numbers() const {
  std::vector<double> out;
  for (const FieldReader& e : items()) out.push_back(e.as_number());
  return out;
}

std::pair<double, double> FieldReader::as_interval(bool strict) const {
  if (!value_->is_array() || value_->size() != 2)
    fail("expected an interval [lo, hi], got " + value_->dump());
  const auto v = as_numbers();
  if (strict ? !(v[0] < v[1]) : !(v[0] <= v[1]))
    fail(std::string("interval needs lo ") + (strict ? "<" : "<=") + " hi (got " + value_->dump() + ")");
  return {v[0], v[1]};
}

long line_of_offset(const std::string& text, std::size_t offset) {
  long line = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i)
    if (text[i] == '\n') ++line;
  return line;
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based: the position of the offending character.
    const std::size_t at = e.byte > 0 ? static_cast<std::size_t>(e.byte - 1) : 0;
    std::string what = e.what();
    const auto colon = what.find("parse error");
    throw InputError(path, line_of_offset(text, at), "",
                     "invalid JSON: " + (colon == std::string::npos ? what : what.substr(colon)));
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond the range of a double (out_of_range.406, "number overflow parsing '1e999'"):
    // the exception names the literal but not its place, so find the literal for the line.
    std::string what = e.what();
    const auto q0 = what.find('\''), q1 = what.rfind('\'');
    const std::size_t at = q0 != std::string::npos && q1 > q0 ? text.find(what.substr(q0 + 1, q1 - q0 - 1))
                                                              : std::string::npos;
    const auto colon = what.find("number overflow");
    throw InputError(path, at == std::string::npos ? 0 : line_of_offset(text, at), "",
                     "invalid JSON: " + (colon == std::string::npos ? what : what.substr(colon)));
  }
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  namespace fs = std::filesystem;
  const fs::path target(path_);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!dir.empty()) fs::create_directories(dir, ec);
  tmp_ = (dir / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()))).string();
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw InputError(path_, 0, "", "cannot write file");
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  out_.close();
  std::error_code ec;
  std::filesystem::remove(tmp_, ec);
}

void AtomicFile::commit() {
  out_.flush();
  const bool written = static_cast<bool>(out_);
  out_.close();
  if (!written) throw InputError(path_, 0, "", "write failed");
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw InputError(path_, 0, "", "cannot rename temporary file into place");
  committed_ = true;
}

void write_file_atomically(const std::string& path, const std::string& text) {
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

}  // namespace regbench::scenarios
