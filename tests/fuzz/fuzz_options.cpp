// libFuzzer target: the JSON a user gives a method (--options NAME=JSON, Python's options=, a run
// section's methods[].options), a scenario's "run" section and its window (run.window). The bytes
// are parsed strictly (parse_json_document, as --options is); an object goes
//  - to every registered method's factory, which must accept it or refuse it with an InputError
//    naming the option (fuzz_method_values varies each method's own options and runs them);
//  - as a whole to apply_run_section, whose trials, seed, budget, method list and window must be
//    range-checked: a window it accepts passes the one window check and reads back from its JSON;
//  - as run.window's object to parse_window_options, and what that accepts to a windowed solve of
//    fixed data (fuzz_fixtures.hpp): its windows are set up or refused with an InputError, and the
//    record of its first and last window (solved by ls-linear) is accepted by the check a part
//    file's records go through (WindowedSolve::check_record).
// Nothing else runs: the size of a run is checked elsewhere (require_job_count), not by the parsers.
#include <string>

#include "fuzz_fixtures.hpp"
#include "fuzz_input.hpp"
#include "fuzz_window.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/solve/solve.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace {

using namespace regbench;
using namespace regbench::scenarios;

// Windows beyond this many are not set up here: how many windows a solve may have is a work
// limit of its own, not the reader's (the split of a long span into tiny steps takes that long).
constexpr double kMaxWindowsTried = 1e5;

void solve_windows_of(const WindowOptions& window) {
  const Dataset& data = fuzz::crossing_dataset();
  double t0 = data.plots.front().time_s, t1 = t0;
  for (const Plot& p : data.plots) t0 = std::min(t0, p.time_s), t1 = std::max(t1, p.time_s);
  if ((t1 - t0 + window.window_s) / window.step_s() > kMaxWindowsTried) return;
  SolveRequest request;
  request.methods = {{"ls-linear", nlohmann::json::object(), ""}};
  request.max_evaluations = 200;
  const WindowedSolve solve(data, request, window);
  if (solve.count() < 1) fuzz::finding("a windowed solve with no window");
  for (long w : {0L, solve.count() - 1}) {
    const JsonDocument record = parse_json_document(solve.solve(w), "record");
    try {
      solve.check_record(record.root());
    } catch (const InputError& e) {
      fuzz::finding(std::string("a window's own record is refused by its check: ") + e.what());
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return fuzz::expect_success_or_input_error([&] {
    const nlohmann::json j = parse_json_document(text, "options").value;
    if (!j.is_object()) return;
    for (const std::string& name : MethodRegistry::instance().names()) {
      try {
        (void)MethodRegistry::instance().create(name, j);
      } catch (const InputError&) {
      }
    }
    fuzz::expect_success_or_input_error([&] {
      const WindowOptions window = parse_window_options(j, "run.window");
      fuzz::check_window(window, "run.window");
      solve_windows_of(window);
    });
    static const ScenarioSpec base = load_preset("crossing");
    RunConfig c;
    c.spec = base;
    c.spec.run = j;
    apply_run_section(c);
    require_trial_count(c.trials, "trials");
    require_evaluation_budget(c.max_evaluations, "max_evaluations");
    if (c.window) fuzz::check_window(*c.window, "run.window");
  });
}
