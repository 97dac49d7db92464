#pragma once
// Strict reading of JSON input files (scenario specs, SENSORS.json, and whatever else a front end
// reads). A FieldReader wraps one JSON value together with the file it came from and its field path
// ("sensors[1].sigma.range_m"); every error it raises is a regbench::InputError naming both.
//
// Objects are read key by key; done() then rejects every key that was not asked for, so a typo in an
// input file is an error instead of a silently ignored setting.
//
//   FieldReader root(json, "scenario.json");
//   int dim = root.at("dimension").as_int();
//   double d = root.value_or("duration_s", 600.0);
//   for (FieldReader s : root.at("sensors").items()) { ...; s.done(); }
//   root.done();
#include <fstream>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace regbench::scenarios {

class FieldReader {
 public:
  FieldReader(const nlohmann::json& value, std::string file, std::string path = "");

  const nlohmann::json& json() const { return *value_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  // "" at the root

  // Throws InputError(file, 0, path, what).
  [[noreturn]] void fail(const std::string& what) const;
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
};

// Reads and parses a JSON file. Syntax errors become InputError(path, line, "", what); a missing or
// unreadable file is an InputError too.
nlohmann::json read_json_file(const std::string& path);

// The line (1-based) of a byte offset in a text.
long line_of_offset(const std::string& text, std::size_t offset);

// Writes `text` to `path` atomically (a temporary file in the same directory, then rename), so an
// interrupted or failed write never leaves a half-written file. Throws InputError on failure.
void write_file_atomically(const std::string& path, const std::string& text);

// The same for a file written in pieces (a large CSV): the text goes to a temporary file in the
// target's directory, and commit() renames it into place. Destroyed without commit() (an error on
// the way), the temporary file is removed and the target is untouched.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::ostream& stream() { return out_; }
  void commit();  // InputError when a write or the rename failed

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace regbench::scenarios
