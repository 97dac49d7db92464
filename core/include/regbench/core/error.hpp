#pragma once
// InputError: the one exception type for bad input. It names where the problem is (file, line,
// field) so that every front end can print "file:line: field 'x': what" and exit non-zero.
//
// The location and the message are kept apart: a layer that knows more of the location (the file
// a validated Dataset came from, the line a field was read on) adds it with at() or in_field(),
// and a layer that knows more of the context prefixes the message with context(). Re-throwing
// e.what() as a new message would print the location twice ("field 'x': field 'x': ...").
//
// Values echoed in messages go through excerpt(), which cuts them at kMaxEcho characters and says
// how long they were, so that a 200 kB token does not become a 200 kB error message.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace regbench {

inline constexpr std::size_t kMaxEcho = 80;

// `text` when short; else its first kMaxEcho bytes, "…" and its length ("abc… (200000 bytes)").
// Never cuts a UTF-8 sequence in two. A NUL byte is shown as the two characters "\0": printed as
// such it would end the message early on a terminal, in a log or in a C string.
inline std::string excerpt(std::string_view text, std::size_t max = kMaxEcho) {
  std::size_t cut = text.size();
  if (cut > max) {
    cut = max;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  }
  std::string out;
  out.reserve(cut + 24);
  for (const char c : text.substr(0, cut)) {
    if (c == '\0')
      out += "\\0";
    else
      out += c;
  }
  if (cut < text.size()) out += "\u2026 (" + std::to_string(text.size()) + " bytes)";
  return out;
}

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, long line, std::string field, const std::string& what)
      : std::runtime_error(format(file, line, field, what)),
        file_(std::move(file)), line_(line), field_(std::move(field)), message_(what) {}
  explicit InputError(const std::string& what) : InputError("", 0, "", what) {}

  const std::string& file() const { return file_; }
  long line() const { return line_; }  // 0 when not applicable
  const std::string& field() const { return field_; }
  // What is wrong, without the "file:line: field 'x': " prefix.
  const std::string& message() const { return message_; }

  // The same error located in `file` (and at `line` when > 0); a file or line it already names is
  // kept, since the innermost layer knows best.
  InputError at(const std::string& file, long line = 0) const {
    return InputError(file_.empty() ? file : file_, line_ > 0 ? line_ : line, field_, message_);
  }
  // The same error with its field replaced (a reader that knows the outer name of a field).
  InputError in_field(const std::string& field) const {
    return InputError(file_, line_, field, message_);
  }
  // The same error with "context: " before its message.
  InputError context(const std::string& context) const {
    return InputError(file_, line_, field_, context + ": " + message_);
  }

 private:
  static std::string format(const std::string& file, long line, const std::string& field,
                            const std::string& what) {
    std::string s;
    if (!file.empty()) s += file;
    if (line > 0) s += (s.empty() ? "line " : ":") + std::to_string(line);
    if (!field.empty()) s += (s.empty() ? "" : ": ") + std::string("field '") + excerpt(field) + "'";
    if (!s.empty()) s += ": ";
    return s + what;
  }
  std::string file_;
  long line_;
  std::string field_;
  std::string message_;
};

}  // namespace regbench
