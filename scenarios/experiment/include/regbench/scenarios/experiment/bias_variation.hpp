#pragma once
// Time-varying biases in the simulator: b(t) = b₀ + w(t) + s·[t ≥ t_s] + A·sin(2π t / P + φ).
//
// Per sensor and bias component, on top of the constant bias b₀ (SensorSpec::bias):
//  - a random walk w(t), w(0) = 0, with increments w(t') − w(t) ~ N(0, q² (t' − t)): q is
//    drift_rate, the σ of the increment per √s (units of the component per √s). The walk is
//    realised at the sensor's scan times (the only times it is observed) and linear in between;
//  - a step of size s at time t_s (step_size, step_time_s);
//  - a sinusoid of amplitude A, phase φ (degrees) and period P (daily_amplitude, daily_phase_deg,
//    daily_period_s, default 86,400 s: a daily cycle, e.g. the antenna's temperature).
// Each of them is off by default (zero); any combination may be on. Every number but the period is
// a Drawn scalar, drawn anew per trial like the constant bias.
//
// Determinism: the variation of sensor i, component c draws from its own engine, seeded with
// splitmix64(trial seed ⊕ K ⊕ splitmix64(8 i + c)), K a fixed constant: its drawn parameters
// (rate, step size, step time, amplitude, phase, in that order) then one standard normal per scan
// for the walk. The simulator's main stream
// is untouched, so the plots' noise is the same with or without a variation, and a scenario
// without one gives exactly the plots it gave before variations existed.
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "regbench/core/bias.hpp"

namespace regbench::scenarios {

// One component's realised variation in one trial (the scenario's Drawn description of it is
// scenario.hpp's BiasVariationSpec).
struct ComponentVariation {
  double drift_rate = 0.0;       // q: σ of the walk's increment per √s
  double step_size = 0.0;        // s
  double step_time_s = 0.0;      // t_s
  double daily_amplitude = 0.0;  // A
  double daily_phase_deg = 0.0;  // φ
  double daily_period_s = 86400.0;
  std::vector<double> walk;      // w at the sensor's scan times (empty without a drift)

  bool any() const { return drift_rate != 0.0 || step_size != 0.0 || daily_amplitude != 0.0; }
  // The deterministic part s·[t ≥ t_s] + A·sin(2π t / P + φ), without the walk.
  double deterministic(double t) const;
};

// The realised b(t) − b₀ of one sensor: per component, on the sensor's scan grid
// t_k = scan_phase + k · scan_period.
struct BiasTrack {
  double scan_phase_s = 0.0, scan_period_s = 1.0;
  std::array<ComponentVariation, kNumBiasComponents> component;

  bool any() const;
  // b(t) − b₀ at scan k (time t_k): exact, no interpolation.
  double at_scan(BiasComponent c, long k, double t) const;
  // b(t) − b₀ at any time: the walk interpolated linearly between scans (held before the first
  // scan and after the last).
  double at(BiasComponent c, double t) const;
};

struct SensorSpec;

// Draws sensor `sensor`'s variation for one trial (the order of the header comment) on its scan
// grid over [0, duration_s). Components without a variation, a reference sensor, and elevation in
// 2-D give none.
BiasTrack realise_bias_track(const SensorSpec& spec, int sensor, double scan_phase_s, double duration_s,
                             int dimension, std::uint64_t trial_seed);

// TRUTH.json's "bias_variation" entry of one sensor: per varying component its parameters and
// the series b(t) (constant included) sampled at `samples` scan times spread evenly over
// [0, duration) (every scan when there are fewer).
nlohmann::json track_to_json(const BiasTrack& track, const SensorBias& constant, double duration_s,
                             int samples = 1000);

}  // namespace regbench::scenarios
