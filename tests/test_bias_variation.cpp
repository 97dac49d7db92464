// Time-varying biases in the simulator (bias_variation.hpp): the scenario key, its checks, b(t)
// in the plots, the walk's statistics, determinism, TRUTH.json and sweeps.
#include <gtest/gtest.h>

#include <cmath>

#include "regbench/core/error.hpp"
#include "regbench/core/units.hpp"
#include "regbench/scenarios/experiment/bias_variation.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using nlohmann::json;

namespace {

// Two radars, one slow target crossing between them for an hour; B's azimuth bias as given.
json spec_with(const json& variation) {
  json j = json::parse(R"({
    "name": "variation", "dimension": 2, "duration_s": 3600,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
       "bias": {"range_m": 200, "azimuth_deg": -0.5}, "scan_period_s": 10},
      {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
       "bias": {"range_m": -150, "azimuth_deg": 0.4}, "scan_period_s": 8, "scan_phase_s": 3}
    ],
    "targets": [{"count": 2, "motion": "constant_velocity", "start": {"x_m": [40000, 60000], "y_m": -60000},
                 "heading_deg": [-5, 5], "speed_mps": 30}]
  })");
  if (!variation.is_null()) j["sensors"][1]["bias_variation"] = {{"azimuth_deg", variation}};
  return j;
}

ScenarioSpec parse(const json& j) { return parse_scenario(j, "spec.json"); }

std::string error_field(const json& j) {
  try {
    parse(j);
  } catch (const InputError& e) {
    return e.field();
  }
  return "";
}

}  // namespace

TEST(BiasVariation, AbsentByDefaultAndRoundTripsThroughTheCanonicalJson) {
  const ScenarioSpec plain = parse(spec_with(nullptr));
  EXPECT_FALSE(plain.has_bias_variation());
  EXPECT_FALSE(to_json(plain)["sensors"][1].contains("bias_variation"));
  const json v = {{"drift_rate", 1e-4}, {"step", {{"size", 0.2}, {"time_s", 1800}}},
                  {"daily", {{"amplitude", {{"plus_minus", 0.05}}}, {"phase_deg", json::array({0, 360})}}}};
  const ScenarioSpec varied = parse(spec_with(v));
  ASSERT_TRUE(varied.has_bias_variation());
  const json canonical = to_json(varied);
  EXPECT_EQ(canonical["sensors"][1]["bias_variation"]["azimuth_deg"]["daily"]["period_s"], 86400.0);
  EXPECT_EQ(to_json(parse_scenario(canonical)), canonical);
}

TEST(BiasVariation, ImpossibleVariationsAreRefusedNamingTheField) {
  EXPECT_EQ(error_field(spec_with({{"drift_rate", -1e-3}})), "sensors[1].bias_variation.azimuth_deg.drift_rate");
  EXPECT_EQ(error_field(spec_with({{"drift_rate", 1e6}})), "sensors[1].bias_variation.azimuth_deg.drift_rate");
  EXPECT_EQ(error_field(spec_with({{"step", {{"size", 0.1}, {"time_s", 4000}}}})),
            "sensors[1].bias_variation.azimuth_deg.step.time_s");
  EXPECT_EQ(error_field(spec_with({{"daily", {{"amplitude", 0.1}, {"period_s", 0}}}})),
            "sensors[1].bias_variation.azimuth_deg.daily.period_s");
  // A period of 1e-300 s: t / period overflows over a long scenario (sin(inf) is NaN).
  EXPECT_EQ(error_field(spec_with({{"daily", {{"amplitude", 0.1}, {"period_s", 1e-300}}}})),
            "sensors[1].bias_variation.azimuth_deg.daily.period_s");
  EXPECT_EQ(error_field(spec_with({{"daily", {{"amplitude", 0.1}, {"phase_deg", 1e300}}}})),
            "sensors[1].bias_variation.azimuth_deg.daily.phase_deg");
  EXPECT_EQ(error_field(spec_with({{"step", {{"size", 0.1}}}})), "sensors[1].bias_variation.azimuth_deg.step.time_s");
  EXPECT_EQ(error_field(spec_with({{"drift", 1}})), "sensors[1].bias_variation.azimuth_deg.drift");
  // The step takes the bias outside its search bounds (the default ±2°: 0.4 + 2).
  EXPECT_EQ(error_field(spec_with({{"step", {{"size", 2}, {"time_s", 10}}}})),
            "sensors[1].bias_variation.azimuth_deg");
  json reference = spec_with({{"step", {{"size", 0.1}, {"time_s", 10}}}});
  reference["sensors"][1]["reference"] = true;
  reference["sensors"][1]["bias"] = json::object();
  EXPECT_EQ(error_field(reference), "sensors[1].bias_variation.azimuth_deg");
  json elevation = spec_with(nullptr);
  elevation["sensors"][1]["bias_variation"] = {{"elevation_deg", {{"drift_rate", 1e-4}}}};
  EXPECT_EQ(error_field(elevation), "sensors[1].bias_variation.elevation_deg");
}

TEST(BiasVariation, NoVariationLeavesTheSimulationAsItWasAndVariationsKeepThePlotsNoise) {
  const ScenarioSpec plain = parse(spec_with(nullptr));
  const ScenarioSpec varied = parse(spec_with({{"drift_rate", 2e-3}, {"step", {{"size", 0.3}, {"time_s", 1800}}},
                                               {"daily", {{"amplitude", 0.05}, {"period_s", 1200}}}}));
  const Simulation a = simulate(plain, 77), b = simulate(varied, 77);
  EXPECT_FALSE(a.biases_vary());
  EXPECT_TRUE(b.biases_vary());
  ASSERT_EQ(a.dataset.plots.size(), b.dataset.plots.size());
  for (std::size_t k = 0; k < a.dataset.plots.size(); ++k) {
    const Plot& p = a.dataset.plots[k];
    const Plot& q = b.dataset.plots[k];
    ASSERT_EQ(p.time_s, q.time_s);
    EXPECT_EQ(p.range_m, q.range_m);  // only B's azimuth varies
    if (p.sensor == 0) {
      EXPECT_EQ(p.azimuth_deg, q.azimuth_deg);
      continue;
    }
    // The same noise: the plots differ by b(t) − b₀ exactly (up to the wrap and rounding).
    const double t = b.truth[k].time_s;
    const double shift = b.bias_at(1, t).azimuth_deg() - b.constant_biases[1].azimuth_deg();
    EXPECT_NEAR(wrap_deg_180(q.azimuth_deg - p.azimuth_deg - shift), 0.0, 1e-9) << "plot " << k;
  }
  // The mean of b(t) over B's plots is the reported truth; A's and B's range stay exactly b₀.
  EXPECT_EQ(b.biases[0].azimuth_deg(), a.biases[0].azimuth_deg());
  EXPECT_EQ(b.biases[1].range_m(), a.biases[1].range_m());
  EXPECT_LE(b.bias_min[1].azimuth_deg(), b.biases[1].azimuth_deg());
  EXPECT_GE(b.bias_max[1].azimuth_deg(), b.biases[1].azimuth_deg());
}

TEST(BiasVariation, TheClockOffsetAndTheRangeGainVaryAsTheOtherComponentsDo) {
  // B's clock steps by 0.5 s at 1800 s and its range gain follows a sinusoid of 2e-4 (period
  // 1200 s): with the same noise, a plot is stamped later by b_t(t) − b_t0 and its range is longer
  // by (g(t) − g0) ρ, ρ the true range (docs/models.md §1, §9); its azimuth does not move.
  json varied = spec_with(nullptr);
  varied["sensors"][1]["bias_variation"] = {{"time_s", {{"step", {{"size", 0.5}, {"time_s", 1800}}}}},
                                            {"range_gain", {{"daily", {{"amplitude", 2e-4}, {"period_s", 1200}}}}}};
  const Simulation a = simulate(parse(spec_with(nullptr)), 77), b = simulate(parse(varied), 77);
  ASSERT_EQ(a.dataset.plots.size(), b.dataset.plots.size());
  int after_step = 0;
  for (std::size_t k = 0; k < a.dataset.plots.size(); ++k) {
    const Plot& p = a.dataset.plots[k];
    const Plot& q = b.dataset.plots[k];
    EXPECT_EQ(p.azimuth_deg, q.azimuth_deg);
    if (p.sensor == 0) {
      EXPECT_EQ(p.time_s, q.time_s);
      EXPECT_EQ(p.range_m, q.range_m);
      continue;
    }
    const double t = b.truth[k].time_s;
    const SensorBias now = b.bias_at(1, t);
    const double clock = now.time_s() - b.constant_biases[1].time_s();
    EXPECT_EQ(clock, t >= 1800.0 ? 0.5 : 0.0) << "plot " << k;
    after_step += t >= 1800.0 ? 1 : 0;
    EXPECT_NEAR(q.time_s - p.time_s, clock, 1e-9) << "plot " << k;
    const double gain = now.range_gain() - b.constant_biases[1].range_gain();
    EXPECT_NEAR(gain, 2e-4 * std::sin(2.0 * kPi * t / 1200.0), 1e-15);
    EXPECT_NEAR(q.range_m - p.range_m, gain * b.truth[k].polar.range_m, 1e-6) << "plot " << k;
  }
  EXPECT_GT(after_step, 100);
  const json truth = truth_json(b, {"variation", 0, "", 0, 1}, 3600);
  EXPECT_TRUE(truth["bias_variation"]["B"].contains("time_s"));
  EXPECT_TRUE(truth["bias_variation"]["B"].contains("range_gain"));
}

TEST(BiasVariation, AStepShiftsThePlotsByItsSizeFromItsTime) {
  const ScenarioSpec spec = parse(spec_with({{"step", {{"size", 0.3}, {"time_s", 1800}}}}));
  const Simulation sim = simulate(spec, 5);
  // Azimuth residuals of B's plots before and after the step: each mean is b ± σ/√n.
  double sum[2] = {0, 0};
  int n[2] = {0, 0};
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
    const Plot& p = sim.dataset.plots[k];
    if (p.sensor != 1) continue;
    const int after = sim.truth[k].time_s >= 1800.0 ? 1 : 0;
    sum[after] += wrap_deg_180(p.azimuth_deg - sim.truth[k].polar.azimuth_deg);
    ++n[after];
  }
  ASSERT_GT(n[0], 100);
  ASSERT_GT(n[1], 100);
  const double sigma = 0.1;
  EXPECT_NEAR(sum[0] / n[0], 0.4, 5 * sigma / std::sqrt(n[0]));
  EXPECT_NEAR(sum[1] / n[1], 0.7, 5 * sigma / std::sqrt(n[1]));
  EXPECT_EQ(sim.bias_min[1].azimuth_deg(), 0.4);
  EXPECT_NEAR(sim.bias_max[1].azimuth_deg(), 0.7, 1e-12);
  EXPECT_NEAR(sim.biases[1].azimuth_deg(), 0.4 + 0.3 * n[1] / double(n[0] + n[1]), 1e-12);
}

TEST(BiasVariation, TheWalksIncrementsHaveVarianceRateSquaredTimesTheirSpan) {
  ScenarioSpec spec = parse(spec_with({{"drift_rate", 1e-3}}));
  spec.duration_s = 86400.0;
  const BiasTrack track = realise_bias_track(spec.sensors[1], 1, 3.0, spec.duration_s, 2, 99);
  const std::vector<double>& w = track.component[static_cast<int>(BiasComponent::kAzimuth)].walk;
  ASSERT_EQ(w.size(), 10800u);  // scans at 3 + 8 k < 86400
  // Standardised increments are N(0, 1): their mean within 5/√n, their variance within 5·√(2/n).
  const double scale = 1e-3 * std::sqrt(8.0);
  double s = 0.0, s2 = 0.0;
  const double n = static_cast<double>(w.size() - 1);
  for (std::size_t k = 1; k < w.size(); ++k) {
    const double z = (w[k] - w[k - 1]) / scale;
    s += z;
    s2 += z * z;
  }
  EXPECT_NEAR(s / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  // The same seed gives the same walk; another sensor or seed another one.
  const BiasTrack again = realise_bias_track(spec.sensors[1], 1, 3.0, spec.duration_s, 2, 99);
  EXPECT_EQ(again.component[1].walk, w);
  EXPECT_NE(realise_bias_track(spec.sensors[1], 1, 3.0, spec.duration_s, 2, 100).component[1].walk, w);
  EXPECT_NE(realise_bias_track(spec.sensors[1], 0, 3.0, spec.duration_s, 2, 99).component[1].walk, w);
  // Between scans the walk is linear; at a scan exact.
  EXPECT_EQ(track.at(BiasComponent::kAzimuth, 3.0 + 8.0 * 5), w[5]);
  EXPECT_DOUBLE_EQ(track.at(BiasComponent::kAzimuth, 3.0 + 8.0 * 5.25), 0.75 * w[5] + 0.25 * w[6]);
}

TEST(BiasVariation, TheDailySinusoidFollowsItsAmplitudePhaseAndPeriod) {
  const ScenarioSpec spec = parse(spec_with({{"daily", {{"amplitude", 0.05}, {"phase_deg", 90}, {"period_s", 1200}}}}));
  const BiasTrack track = realise_bias_track(spec.sensors[1], 1, 3.0, spec.duration_s, 2, 1);
  EXPECT_NEAR(track.at(BiasComponent::kAzimuth, 0.0), 0.05, 1e-15);    // sin(90°)
  EXPECT_NEAR(track.at(BiasComponent::kAzimuth, 600.0), -0.05, 1e-15);  // half a period later
  EXPECT_NEAR(track.at(BiasComponent::kAzimuth, 300.0), 0.0, 1e-15);
  EXPECT_EQ(track.at(BiasComponent::kRange, 300.0), 0.0);
}

TEST(BiasVariation, TruthJsonHoldsTheParametersAndASampledSeries) {
  const ScenarioSpec spec = parse(spec_with({{"step", {{"size", 0.3}, {"time_s", 1800}}}}));
  const Simulation sim = simulate(spec, 5);
  const json t = truth_json(sim, {"variation", 0, "", 0, 1}, spec.duration_s);
  ASSERT_TRUE(t.contains("bias_variation"));
  const json& az = t["bias_variation"]["B"]["azimuth_deg"];
  EXPECT_EQ(az["step"]["size"], 0.3);
  EXPECT_EQ(az["constant"], 0.4);
  const auto& times = az["series"]["time_s"];
  const auto& values = az["series"]["value"];
  ASSERT_EQ(times.size(), 450u);  // every scan of B: 3 + 8 k < 3600
  for (std::size_t k = 0; k < times.size(); ++k)
    EXPECT_NEAR(values[k].get<double>(), times[k].get<double>() >= 1800 ? 0.7 : 0.4, 1e-12);
  EXPECT_FALSE(t["bias_variation"].contains("A"));
  const Simulation plain = simulate(parse(spec_with(nullptr)), 5);
  EXPECT_FALSE(truth_json(plain, {"variation", 0, "", 0, 1}, 3600).contains("bias_variation"));
}

TEST(BiasVariation, ASweepReachesAVariationTheCanonicalJsonLeavesOut) {
  json j = spec_with(nullptr);
  j["sweep"] = {{"grid", {{{"parameter", "/sensors/1/bias_variation/azimuth_deg/step"},
                           {"values", {{{"size", 0.0}, {"time_s", 0}}, {{"size", 0.2}, {"time_s", 900}}}}}}}};
  const std::vector<GridPoint> grid = expand_sweep(parse(j));
  ASSERT_EQ(grid.size(), 2u);
  EXPECT_FALSE(grid[0].spec.has_bias_variation());
  ASSERT_TRUE(grid[1].spec.has_bias_variation());
  EXPECT_EQ(grid[1].spec.sensors[1].variation_of(BiasComponent::kAzimuth).step_time_s.value, 900.0);
  // A misspelt key on the way is still an error naming it.
  json bad = spec_with(nullptr);
  bad["sweep"] = {{"grid", {{{"parameter", "/sensors/1/bias_variaton/azimuth_deg/drift_rate"}, {"values", {1e-4}}}}}};
  EXPECT_THROW(expand_sweep(parse(bad)), InputError);
}
