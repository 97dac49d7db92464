// libFuzzer target: the JSON a user gives a method (--options NAME=JSON, Python's options=, a run
// section's methods[].options) and a scenario's "run" section. The bytes are parsed strictly
// (parse_json_document, as --options is); an object goes to every registered method's factory,
// which must accept it or refuse it with an InputError naming the option, and as a whole to
// apply_run_section, whose trials, seed, budget and method list must be range-checked. Nothing runs:
// the size of a run is checked elsewhere (require_job_count), not by the parsers.
#include <string>

#include "fuzz_input.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace regbench;
  const std::string text(reinterpret_cast<const char*>(data), size);
  return fuzz::expect_success_or_input_error([&] {
    const nlohmann::json j = scenarios::parse_json_document(text, "options").value;
    if (!j.is_object()) return;
    for (const std::string& name : MethodRegistry::instance().names()) {
      try {
        (void)MethodRegistry::instance().create(name, j);
      } catch (const InputError&) {
      }
    }
    static const scenarios::ScenarioSpec base = scenarios::load_preset("crossing");
    scenarios::RunConfig c;
    c.spec = base;
    c.spec.run = j;
    scenarios::apply_run_section(c);
    scenarios::require_trial_count(c.trials, "trials");
    scenarios::require_evaluation_budget(c.max_evaluations, "max_evaluations");
  });
}
