#pragma once
// Strict reading of JSON input files (scenario specs, SENSORS.json, and whatever else a front end
// reads). A FieldReader wraps one JSON value together with the file it came from and its field path
// ("sensors[1].sigma.range_m"); every error it raises is a regbench::InputError naming both.
//
// Objects are read key by key; done() then rejects every key that was not asked for, so a typo in an
// input file is an error instead of a silently ignored setting. A document read from a file
// (read_json_document) knows the line of every field, so errors name the line too; a key given
// twice in one object is an error there (JSON leaves it open; nlohmann would keep the last).
//
//   FieldReader root(json, "scenario.json");
//   int dim = root.at("dimension").as_int();
//   double d = root.value_or("duration_s", 600.0);
//   for (FieldReader s : root.at("sensors").items()) { ...; s.done(); }
//   root.done();
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "regbench/core/plausible.hpp"

namespace regbench::scenarios {

// A number as the outputs write it: NaN as null, ±infinity as "inf" / "-inf" (JSON has neither).
nlohmann::json json_number(double v);
// Its inverse, lenient: a number, "inf" or "-inf" as written; anything else (null included) → NaN.
double number_from_json(const nlohmann::json& j);

// The line (1-based) of every field path of a document: "sensors[1].sigma.range_m" → 14.
using JsonLines = std::map<std::string, long>;
// The line of `path`, or of its nearest enclosing field; 0 when unknown (no map, or the root).
long line_of(const JsonLines* lines, std::string path);

class FieldReader {
 public:
  FieldReader(const nlohmann::json& value, std::string file, std::string path = "",
              std::shared_ptr<const JsonLines> lines = nullptr);

  const nlohmann::json& json() const { return *value_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  // "" at the root

  const std::shared_ptr<const JsonLines>& lines() const { return lines_; }
  long line() const { return line_of(lines_.get(), path_); }
  // A reader of another value of the same document (same file and line map) at `path`.
  FieldReader sibling(const nlohmann::json& value, std::string path) const;

  // Throws InputError(file, line of path, path, what).
  [[noreturn]] void fail(const std::string& what) const;
  // This value as written, cut short for messages (excerpt of its JSON text).
  std::string shown() const;
  // The path of a key of this object / an element of this array.
  std::string child_path(std::string_view key) const;
  std::string element_path(std::size_t index) const;

  // --- this value as an object ---------------------------------------------------------------
  bool is_object() const { return value_->is_object(); }
  bool has(std::string_view key) const;  // requires an object
  // Required key (error "missing" when absent); marks the key as read.
  FieldReader at(std::string_view key);
  // Optional key; marks it as read when present.
  std::optional<FieldReader> find(std::string_view key);
  // Convenience: optional numeric/bool/string key with a default.
  double value_or(std::string_view key, double fallback);
  bool value_or(std::string_view key, bool fallback);
  std::string value_or(std::string_view key, const std::string& fallback);
  // Rejects keys never asked for (has() does not count as asking). Names the first unknown key
  // and lists the keys that were read.
  void done() const;

  // --- this value as a scalar or array ---------------------------------------------------------
  double as_number() const;           // a finite JSON number
  // A finite number inside its plausible range (core/plausible.hpp); the error names the range.
  double as_number_in(const plausible::Range& range) const;
  double as_positive() const;         // > 0
  double as_non_negative() const;     // >= 0
  double as_probability() const;      // in [0, 1]
  long as_integer() const;            // an integral JSON number
  int as_int() const;
  bool as_bool() const;
  std::string as_string() const;
  std::vector<FieldReader> items() const;  // elements of an array (error when not an array)
  std::size_t size() const;                // array size (error when not an array)
  std::vector<double> as_numbers() const;  // array of finite numbers
  // Two numbers [lo, hi] with lo <= hi (strict: lo < hi).
  std::pair<double, double> as_interval(bool strict = false) const;

 private:
  std::string type_name() const;
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
  std::shared_ptr<std::set<std::string>> used_;
  std::shared_ptr<const JsonLines> lines_;
};

// A parsed JSON file with the line of each field.
struct JsonDocument {
  nlohmann::json value;
  std::shared_ptr<const JsonLines> lines;
  std::string file;
  FieldReader root() const { return FieldReader(value, file, "", lines); }
};

// Parses JSON text strictly: syntax errors and a key given twice in one object are
// InputError(file, line, field, what). Line breaks are \n, \r\n or a lone \r.
JsonDocument parse_json_document(const std::string& text, const std::string& file);
// Reads and parses a JSON file (a missing or unreadable file is an InputError too).
JsonDocument read_json_document(const std::string& path);
nlohmann::json read_json_file(const std::string& path);  // read_json_document(path).value

// The line (1-based) of a byte offset in a text (\n, \r\n or a lone \r end a line).
long line_of_offset(const std::string& text, std::size_t offset);

// Output files. Every file regbench writes goes through AtomicFile, with these rules:
//  - a regular file (or a new one) is replaced atomically: the text goes to a temporary file in
//    the target's directory and commit() renames it into place, keeping the old file's
//    permissions; destroyed without commit() (an error on the way) the temporary file is removed
//    and the target is untouched;
//  - a symbolic link is followed: its final target is replaced as above, the link stays a link;
//  - a device, a FIFO or anything else that is not a regular file is never replaced: the text is
//    streamed into it (not atomic: a reader sees it as it comes);
//  - a directory is an InputError;
//  - "-" is standard output.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::ostream& stream() { return *stream_; }
  void commit();  // InputError when a write or the rename failed
  // The file finally written (symbolic links resolved; "-" for standard output).
  const std::string& target() const { return target_; }

 private:
  enum class Mode { kReplace, kStream, kStdout };
  std::string path_, target_, tmp_;
  std::ofstream out_;
  std::ostream* stream_ = &out_;
  Mode mode_ = Mode::kReplace;
  bool had_target_ = false;
  bool committed_ = false;
  int slot_ = -1;  // in the registry of temporary files removed on an interrupt
};

// Writes `text` to `path` through an AtomicFile (the rules above). Throws InputError on failure.
void write_file_atomically(const std::string& path, const std::string& text);

// Removes the temporary files of AtomicFiles not yet committed. Async-signal-safe: for a SIGINT
// handler, so that an interrupted command leaves no ".name.tmp.PID" behind.
void remove_temporary_files() noexcept;

}  // namespace regbench::scenarios
