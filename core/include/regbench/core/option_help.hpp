#pragma once
// One line of a method's options help, "name (default): meaning", with the default printed from the
// value the code uses (the options struct's member), so that `regbench help NAME` cannot drift from
// what a method does when the option is not given. Numbers print in their shortest form that reads
// back to the same double (fixed or scientific, whichever is shorter), exponents without padding:
// 0.9, 20, 1e-6, 2e8.
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace regbench {

std::string format_default(double value);

// "name (default): meaning".
std::string option_line(const std::string& name, double value, const std::string& meaning);
std::string option_line(const std::string& name, long value, const std::string& meaning);
std::string option_line(const std::string& name, int value, const std::string& meaning);
std::string option_line(const std::string& name, bool value, const std::string& meaning);
std::string option_line(const std::string& name, const std::string& value, const std::string& meaning);
std::string option_line(const std::string& name, const char* value, const std::string& meaning);

// The word that names `value` in an option's table of words (the table OptionReader::choice
// reads), so that a default kept as a value prints as the word that selects it.
template <class T>
std::string word_for(const std::vector<std::pair<std::string, T>>& words, const T& value) {
  for (const auto& w : words)
    if (w.second == value) return w.first;
  return "?";
}

// The lines of a help text, one a line (no newline after the last).
std::string help_lines(std::initializer_list<std::string> lines);

}  // namespace regbench
