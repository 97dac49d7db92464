// libFuzzer target: a scenario spec (scenarios::load_scenario, validate_scenario) on its values.
// Accepted or InputError; and what it accepts must hold up:
//  - its canonical JSON (to_json) is accepted by parse_scenario and is a fixed point (the same
//    JSON again): sweep paths and run.json's copy of the scenario refer to it;
//  - its "run" section (apply_run_section: trials, seed, budget, methods, run.window) is accepted
//    or refused with an InputError; a window it accepts passes the one window check
//    (check_window_options) and reads back from its own JSON (window_options_json) unchanged;
//  - within the size limit (check_size), every drifting bias (bias_variation: drift rate, step,
//    daily sinusoid) realised for trial 1 is finite over the scenario's span, in b(t) and in
//    TRUTH.json's series (track_to_json).
// It does not simulate the plots: the size of what a spec asks for is bounded elsewhere (the
// scenario size limits), not by the reader.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_input.hpp"
#include "fuzz_window.hpp"
#include "regbench/scenarios/experiment/bias_variation.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace {

using namespace regbench;
using namespace regbench::scenarios;

using fuzz::finding;

void check_canonical(const ScenarioSpec& spec) {
  const nlohmann::json canonical = to_json(spec);
  try {
    if (to_json(parse_scenario(canonical, spec.file)) != canonical) finding("to_json is not a fixed point");
  } catch (const InputError& e) {
    finding(std::string("the canonical JSON of an accepted spec is refused: ") + e.what());
  }
}

void check_run_section(const ScenarioSpec& spec) {
  RunConfig c;
  c.spec = spec;
  apply_run_section(c);
  if (c.window) fuzz::check_window(*c.window, "run.window");
}

// A JSON value holds no null and no non-finite number (nlohmann writes NaN as null).
bool all_finite(const nlohmann::json& j) {
  if (j.is_null()) return false;
  if (j.is_number_float()) return std::isfinite(j.get<double>());
  if (j.is_structured())
    for (const auto& v : j)
      if (!all_finite(v)) return false;
  return true;
}

void check_bias_tracks(const ScenarioSpec& spec) {
  if (!spec.has_bias_variation()) return;
  check_size(spec);
  for (std::size_t s = 0; s < spec.sensors.size(); ++s) {
    const SensorSpec& sensor = spec.sensors[s];
    if (!sensor.varies()) continue;
    const BiasTrack track =
        realise_bias_track(sensor, static_cast<int>(s), 0.0, spec.duration_s, spec.dimension, 1);
    for (BiasComponent c : kAllBiasComponents)
      for (int k = 0; k <= 16; ++k)
        if (!std::isfinite(track.at(c, spec.duration_s * k / 16.0)))
          finding("sensor " + sensor.id() + ": a drifting bias is not finite within the span");
    const nlohmann::json series = track_to_json(track, SensorBias{}, spec.duration_s, 64);
    if (!all_finite(series))
      finding("sensor " + sensor.id() + ": TRUTH.json's bias series has a non-finite value");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_scratch("scenario.json", data, size);
  return fuzz::expect_success_or_input_error([&] {
    const ScenarioSpec spec = load_scenario(path);
    validate_scenario(spec);
    check_canonical(spec);
    fuzz::expect_success_or_input_error([&] { check_run_section(spec); });
    check_bias_tracks(spec);
  });
}
