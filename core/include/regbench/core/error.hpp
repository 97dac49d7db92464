#pragma once
// InputError: the one exception type for bad input. It names where the problem is (file, line,
// field) so that every front end can print "file:line: field: what" and exit non-zero.
#include <stdexcept>
#include <string>

namespace regbench {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, long line, std::string field, const std::string& what)
      : std::runtime_error(format(file, line, field, what)),
        file_(std::move(file)), line_(line), field_(std::move(field)), message_(what) {}
  explicit InputError(const std::string& what) : InputError("", 0, "", what) {}

  const std::string& file() const { return file_; }
  long line() const { return line_; }  // 0 when not applicable
  const std::string& field() const { return field_; }
  // What is wrong, without the "file:line: field 'x': " prefix (to re-throw it elsewhere).
  const std::string& message() const { return message_; }

 private:
  static std::string format(const std::string& file, long line, const std::string& field,
                            const std::string& what) {
    std::string s;
    if (!file.empty()) s += file;
    if (line > 0) s += (s.empty() ? "line " : ":") + std::to_string(line);
    if (!field.empty()) s += (s.empty() ? "" : ": ") + std::string("field '") + field + "'";
    if (!s.empty()) s += ": ";
    return s + what;
  }
  std::string file_;
  long line_;
  std::string field_;
  std::string message_;
};

}  // namespace regbench
