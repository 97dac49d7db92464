// libFuzzer target: a scenario spec (scenarios::load_scenario, validate_scenario, and the JSON it
// writes back, parsed again). Accepted or InputError; nothing else. It does not simulate: the
// size of what a spec asks for is bounded elsewhere (the scenario size limits), not by the reader.
#include <string>

#include "fuzz_input.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace regbench;
  const std::string path = fuzz::write_scratch("scenario.json", data, size);
  return fuzz::expect_success_or_input_error([&] {
    const scenarios::ScenarioSpec spec = scenarios::load_scenario(path);
    scenarios::validate_scenario(spec);
    (void)scenarios::parse_scenario(scenarios::to_json(spec), path);
  });
}
