#include "regbench/scenarios/io/json_fields.hpp"

#include <atomic>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <iterator>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/input_files.hpp"

namespace regbench::scenarios {

nlohmann::json json_number(double v) {
  if (std::isnan(v)) return nullptr;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

double number_from_json(const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  if (j == "inf") return std::numeric_limits<double>::infinity();
  if (j == "-inf") return -std::numeric_limits<double>::infinity();
  return std::numeric_limits<double>::quiet_NaN();
}

long line_of(const JsonLines* lines, std::string path) {
  if (!lines) return 0;
  while (!path.empty()) {
    auto it = lines->find(path);
    if (it != lines->end()) return it->second;
    const auto cut = path.find_last_of(".[");
    path.resize(cut == std::string::npos ? 0 : cut);
  }
  return 0;
}

FieldReader::FieldReader(const nlohmann::json& value, std::string file, std::string path,
                         std::shared_ptr<const JsonLines> lines)
    : value_(&value), file_(std::move(file)), path_(std::move(path)),
      used_(std::make_shared<std::set<std::string>>()), lines_(std::move(lines)) {}

FieldReader FieldReader::sibling(const nlohmann::json& value, std::string path) const {
  return FieldReader(value, file_, std::move(path), lines_);
}

void FieldReader::fail(const std::string& what) const { throw InputError(file_, line(), path_, what); }

std::string FieldReader::shown() const { return excerpt(value_->dump()); }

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
  if (!has(key)) throw InputError(file_, line(), child_path(key), "missing (required)");
  used_->insert(std::string(key));
  return sibling(value_->find(key).value(), child_path(key));
}

std::optional<FieldReader> FieldReader::find(std::string_view key) {
  if (!has(key)) return std::nullopt;
  used_->insert(std::string(key));
  return sibling(value_->find(key).value(), child_path(key));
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
    const std::string field = child_path(it.key());
    throw InputError(file_, line_of(lines_.get(), field), field,
                     "unknown key" + (known.empty() ? std::string() : " (keys read here: " + known + ")"));
  }
}

double FieldReader::as_number() const {
  if (!value_->is_number()) fail("expected a number, got " + type_name());
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("value is not a finite number");
  return v;
}

double FieldReader::as_number_in(const plausible::Range& range) const {
  const double v = as_number();
  try {
    plausible::require(v, range, path_);
  } catch (const InputError& e) {
    fail(e.message());
  }
  return v;
}

double FieldReader::as_positive() const {
  const double v = as_number();
  if (!(v > 0.0)) fail("must be > 0 (got " + shown() + ")");
  return v;
}

double FieldReader::as_non_negative() const {
  const double v = as_number();
  if (!(v >= 0.0)) fail("must be >= 0 (got " + shown() + ")");
  return v;
}

double FieldReader::as_probability() const {
  const double v = as_number();
  if (!(v >= 0.0 && v <= 1.0)) fail("must be in [0, 1] (got " + shown() + ")");
  return v;
}

long FieldReader::as_integer() const {
  if (value_->is_number_integer()) return value_->get<long>();
  if (value_->is_number_float()) {
    const double v = value_->get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9e15) return static_cast<long>(v);
    fail("expected an integer, got " + shown());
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
    out.push_back(sibling((*value_)[i], element_path(i)));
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
    fail("expected an interval [lo, hi], got " + shown());
  const auto v = as_numbers();
  if (strict ? !(v[0] < v[1]) : !(v[0] <= v[1]))
    fail(std::string("interval needs lo ") + (strict ? "<" : "<=") + " hi (got " + shown() + ")");
  return {v[0], v[1]};
}

long line_of_offset(const std::string& text, std::size_t offset) {
  long line = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i)
    if (text[i] == '\n' || (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n'))) ++line;
  return line;
}

namespace {

// An input iterator over the text that publishes how far the parser has read, so that the parser
// callback knows the line of the token it reports.
struct CountingIterator {
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;
  const char* p = nullptr;
  const char** cursor = nullptr;
  reference operator*() const { return *p; }
  CountingIterator& operator++() {
    *cursor = ++p;
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const CountingIterator& o) const { return p == o.p; }
  bool operator!=(const CountingIterator& o) const { return p != o.p; }
};

// Builds the field paths of FieldReader ("a.b[2].c") while the parser walks the document, records
// the line of each, and rejects a key given twice in one object.
class LineRecorder {
 public:
  static constexpr int kMaxDepth = 64;
  LineRecorder(const std::string& text, const std::string& file, const char** cursor, JsonLines& lines)
      : text_(text), file_(file), cursor_(cursor), lines_(lines) {}

  bool operator()(int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    const long line = current_line();
    // No input of regbench nests deeper than a few levels; a deeper one would cost memory
    // quadratic in its depth (the field paths) and a deep recursion when destroyed.
    if (depth > kMaxDepth)
      throw InputError(file_, line, "", "JSON nested deeper than " + std::to_string(kMaxDepth) + " levels");
    switch (event) {
      case E::object_start:
      case E::array_start:
        stack_.emplace_back();
        stack_.back().array = event == E::array_start;
        stack_.back().path = begin_value_below(line);
        break;
      case E::object_end:
      case E::array_end:
        stack_.pop_back();
        break;
      case E::key: {
        Frame& f = stack_.back();
        const std::string key = parsed.get<std::string>();
        f.key_path = f.path.empty() ? key : f.path + "." + key;
        auto [it, fresh] = f.key_lines.emplace(key, line);
        if (!fresh)
          throw InputError(file_, line, f.key_path,
                           "key given twice in one object (first at line " + std::to_string(it->second) + ")");
        lines_.emplace(f.key_path, line);
        break;
      }
      case E::value:
        begin_value(line);
        break;
    }
    return true;
  }

 private:
  struct Frame {
    std::string path;
    bool array = false;
    std::size_t next_index = 0;
    std::string key_path;
    std::map<std::string, long> key_lines;
  };
  // The path of a container that starts here (its frame is already on the stack).
  std::string begin_value_below(long line) {
    if (stack_.size() < 2) return "";
    return begin_value_in(stack_[stack_.size() - 2], line);
  }
  // The path of the value that starts here; array elements get their index and line.
  std::string begin_value(long line) {
    if (stack_.empty()) return "";
    return begin_value_in(stack_.back(), line);
  }
  std::string begin_value_in(Frame& f, long line) {
    if (!f.array) return f.key_path;
    const std::string path = f.path + "[" + std::to_string(f.next_index++) + "]";
    lines_.emplace(path, line);
    return path;
  }
  // The line of the last character the parser reported (the one before its look-ahead).
  long current_line() {
    const std::size_t end = static_cast<std::size_t>(*cursor_ - text_.data());
    const std::size_t upto = end > 0 ? end - 1 : 0;
    for (; scanned_ < upto; ++scanned_) {
      const char c = text_[scanned_];
      if (c == '\n' || (c == '\r' && (scanned_ + 1 >= text_.size() || text_[scanned_ + 1] != '\n'))) ++line_;
    }
    return line_;
  }
  const std::string& text_;
  const std::string& file_;
  const char** cursor_;
  JsonLines& lines_;
  std::vector<Frame> stack_;
  std::size_t scanned_ = 0;
  long line_ = 1;
};

}  // namespace

JsonDocument parse_json_document(const std::string& text, const std::string& file) {
  auto lines = std::make_shared<JsonLines>();
  const char* cursor = text.data();
  CountingIterator first{text.data(), &cursor}, last{text.data() + text.size(), &cursor};
  JsonDocument doc;
  doc.file = file;
  try {
    doc.value = nlohmann::json::parse(first, last, LineRecorder(text, file, &cursor, *lines));
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based: the position of the offending character.
    const std::size_t at = e.byte > 0 ? static_cast<std::size_t>(e.byte - 1) : 0;
    std::string what = e.what();
    const auto colon = what.find("parse error");
    if (colon != std::string::npos) what = what.substr(colon);
    // nlohmann echoes the token it read last: cut it short.
    const auto last_read = what.find("last read: '");
    if (last_read != std::string::npos) {
      const std::size_t b = last_read + 12, q = what.rfind('\'');
      if (q != std::string::npos && q > b)
        what = what.substr(0, b) + excerpt(std::string_view(what).substr(b, q - b)) + what.substr(q);
    }
    throw InputError(file, line_of_offset(text, at), "", "invalid JSON: " + excerpt(what, 400));
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond the range of a double (out_of_range.406, "number overflow parsing '1e999'"):
    // the exception names the literal but not its place, so find the literal for the line.
    std::string what = e.what();
    const auto q0 = what.find('\''), q1 = what.rfind('\'');
    const std::size_t at = q0 != std::string::npos && q1 > q0 ? text.find(what.substr(q0 + 1, q1 - q0 - 1))
                                                              : std::string::npos;
    const auto colon = what.find("number overflow");
    if (colon != std::string::npos) what = what.substr(colon);
    throw InputError(file, at == std::string::npos ? 0 : line_of_offset(text, at), "",
                     "invalid JSON: " + excerpt(what, 400));
  }
  doc.lines = std::move(lines);
  return doc;
}

JsonDocument read_json_document(const std::string& path) {
  require_input_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  std::string text;
  const std::uintmax_t limit = is_pipe(path) ? kMaxPipeBytes : UINTMAX_MAX;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > limit) refuse_endless_pipe(path);
  }
  if (in.bad()) throw InputError(path, 0, "", "read error");
  return parse_json_document(text, path);
}

nlohmann::json read_json_file(const std::string& path) { return read_json_document(path).value; }

// ---------------------------------------------------------------------------------------------
// Output files

namespace {

// Temporary files of uncommitted AtomicFiles, for remove_temporary_files() (a signal handler):
// fixed slots of pointers to NUL-terminated paths, so that the handler neither allocates nor locks.
constexpr int kTempSlots = 64;
std::atomic<const char*> g_temp_files[kTempSlots];

int register_temporary(const char* path) {
  for (int i = 0; i < kTempSlots; ++i) {
    const char* expected = nullptr;
    if (g_temp_files[i].compare_exchange_strong(expected, path)) return i;
  }
  return -1;  // more open at once than slots: that file is simply not cleaned on an interrupt
}

void unregister_temporary(int slot) {
  if (slot >= 0) g_temp_files[slot].store(nullptr);
}

// Follows symbolic links to the final target (which may not exist yet).
std::filesystem::path resolve_links(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path p(path);
  for (int hops = 0; hops < 40; ++hops) {
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (ec || !fs::is_symlink(st)) return p;
    const fs::path link = fs::read_symlink(p, ec);
    if (ec) throw InputError(path, 0, "", "cannot read the symbolic link " + p.string());
    p = link.is_absolute() ? link : p.parent_path() / link;
  }
  throw InputError(path, 0, "", "too many levels of symbolic links");
}

std::atomic<unsigned> g_temp_counter{0};

}  // namespace

void remove_temporary_files() noexcept {
  for (auto& slot : g_temp_files) {
    const char* p = slot.load();
    if (p) ::unlink(p);
  }
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  namespace fs = std::filesystem;
  if (path_ == "-") {
    mode_ = Mode::kStdout;
    target_ = "-";
    stream_ = &std::cout;
    return;
  }
  const fs::path target = resolve_links(path_);
  target_ = target.string();
  std::error_code ec;
  const fs::file_status st = fs::status(target, ec);
  if (fs::is_directory(st)) throw InputError(path_, 0, "", "is a directory, not a file");
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    // A device, a FIFO, a socket: never replaced, written into.
    mode_ = Mode::kStream;
    out_.open(target_, std::ios::binary | std::ios::out);
    if (!out_) throw InputError(path_, 0, "", "cannot write to it");
    return;
  }
  had_target_ = fs::exists(st);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!had_target_) fs::create_directories(dir, ec);
  tmp_ = (dir / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                 std::to_string(g_temp_counter.fetch_add(1))))
             .string();
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw InputError(path_, 0, "", "cannot write file (in " + dir.string() + ")");
  slot_ = register_temporary(tmp_.c_str());
}

AtomicFile::~AtomicFile() {
  if (committed_ || mode_ != Mode::kReplace) return;
  out_.close();
  std::error_code ec;
  std::filesystem::remove(tmp_, ec);
  unregister_temporary(slot_);
}

void AtomicFile::commit() {
  namespace fs = std::filesystem;
  stream_->flush();
  const bool written = static_cast<bool>(*stream_);
  if (mode_ == Mode::kStdout) {
    if (!written) throw InputError(path_, 0, "", "write to standard output failed");
    committed_ = true;
    return;
  }
  out_.close();
  if (!written || out_.fail()) throw InputError(path_, 0, "", "write failed");
  if (mode_ == Mode::kStream) {
    committed_ = true;
    return;
  }
  std::error_code ec;
  if (had_target_) {
    const fs::perms perms = fs::status(target_, ec).permissions();
    if (!ec) fs::permissions(tmp_, perms, ec);
  }
  fs::rename(tmp_, target_, ec);
  if (ec) throw InputError(path_, 0, "", "cannot rename temporary file into place: " + ec.message());
  unregister_temporary(slot_);
  committed_ = true;
}

void write_file_atomically(const std::string& path, const std::string& text) {
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

}  // namespace regbench::scenarios
