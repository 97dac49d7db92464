#pragma once
// The property of a window a reader accepted (run.window, a scenario's run section): it passes the
// one window check every interface uses (check_window_options) and reads back from its own JSON
// (window_options_json, as run.json holds it) unchanged.
#include <string>

#include "fuzz_input.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace regbench::fuzz {

inline void check_window(const scenarios::WindowOptions& window, const std::string& field) {
  try {
    scenarios::check_window_options(window);
    const scenarios::WindowOptions again =
        scenarios::parse_window_options(scenarios::window_options_json(window), field);
    if (again.window_s != window.window_s || again.overlap_s != window.overlap_s ||
        again.false_alarm != window.false_alarm)
      finding(field + " reads back different");
  } catch (const InputError& e) {
    finding("an accepted " + field + " is refused by the window check: " + e.what());
  }
}

}  // namespace regbench::fuzz
