#include "regbench/core/option_help.hpp"

#include <charconv>
#include <system_error>

namespace regbench {

std::string format_default(double value) {
  char buf[64];
  // The shortest form that reads back to the same double, fixed or scientific (20, 0.7298, 1e-06).
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  std::string s(buf, ec == std::errc() ? end : buf);
  // Exponents without the sign "+" and the leading zeros: 1e-6, 2e8.
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string exponent = s.substr(e + 1);
  const bool negative = !exponent.empty() && exponent[0] == '-';
  if (!exponent.empty() && (exponent[0] == '-' || exponent[0] == '+')) exponent.erase(0, 1);
  while (exponent.size() > 1 && exponent[0] == '0') exponent.erase(0, 1);
  return s.substr(0, e) + "e" + (negative ? "-" : "") + exponent;
}

std::string option_line(const std::string& name, const std::string& value, const std::string& meaning) {
  return name + " (" + value + "): " + meaning;
}
std::string option_line(const std::string& name, const char* value, const std::string& meaning) {
  return option_line(name, std::string(value), meaning);
}
std::string option_line(const std::string& name, double value, const std::string& meaning) {
  return option_line(name, format_default(value), meaning);
}
std::string option_line(const std::string& name, long value, const std::string& meaning) {
  return option_line(name, std::to_string(value), meaning);
}
std::string option_line(const std::string& name, int value, const std::string& meaning) {
  return option_line(name, std::to_string(value), meaning);
}
std::string option_line(const std::string& name, bool value, const std::string& meaning) {
  return option_line(name, std::string(value ? "true" : "false"), meaning);
}

std::string help_lines(std::initializer_list<std::string> lines) {
  std::string s;
  for (const std::string& line : lines) s += (s.empty() ? "" : "\n") + line;
  return s;
}

}  // namespace regbench
