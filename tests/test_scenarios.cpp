// Scenario specs, the simulator, sweeps and the shipped presets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>

#include "regbench/core/error.hpp"
#include "regbench/core/geometry.hpp"
#include "regbench/core/metrics.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/statistics.hpp"
#include "regbench/core/units.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "support/same_plots.hpp"
#include "support/scratch.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using nlohmann::json;

namespace {

json base_spec() {
  return json::parse(R"({
    "name": "base",
    "dimension": 2,
    "frame": "enu",
    "duration_s": 600,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
       "bias": {"range_m": 200, "azimuth_deg": -0.5}, "scan_period_s": 10},
      {"id": "B", "site": [60000, 0, 0], "sigma": {"range_m": 80, "azimuth_deg": 0.05},
       "bias": {"range_m": {"plus_minus": [100, 300]}, "azimuth_deg": [-1, 1]},
       "scan_period_s": 12, "scan_phase_s": 3}
    ],
    "targets": [
      {"count": 1, "motion": "constant_velocity", "start": {"x_m": 20000, "y_m": 80000},
       "heading_deg": 90, "speed_mps": 200}
    ]
  })");
}

// Parses j and returns the InputError it throws (fails the test when nothing is thrown).
InputError parse_error(const json& j, const std::string& file = "spec.json") {
  try {
    parse_scenario(j, file);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for " << j.dump();
  return InputError("none");
}

void expect_field_error(const json& j, const std::string& field, const std::string& what_part = "") {
  const InputError e = parse_error(j);
  EXPECT_EQ(e.file(), "spec.json") << e.what();
  EXPECT_EQ(e.field(), field) << e.what();
  if (!what_part.empty()) {
    EXPECT_NE(std::string(e.what()).find(what_part), std::string::npos) << e.what();
  }
}

double mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Parsing

TEST(ScenarioParse, BaseSpecParses) {
  const ScenarioSpec s = parse_scenario(base_spec(), "spec.json");
  EXPECT_EQ(s.name, "base");
  EXPECT_EQ(s.dimension, 2);
  ASSERT_EQ(s.sensors.size(), 2u);
  EXPECT_EQ(s.sensors[1].sensor.id, "B");
  EXPECT_DOUBLE_EQ(s.sensors[1].sensor.sigma.range_m, 80.0);
  EXPECT_EQ(s.sensors[1].bias_of(BiasComponent::kRange).kind, Drawn::Kind::kPlusMinus);
  EXPECT_EQ(s.sensors[1].bias_of(BiasComponent::kAzimuth).kind, Drawn::Kind::kUniform);
  EXPECT_DOUBLE_EQ(s.sensors[0].bias_of(BiasComponent::kRange).value, 200.0);
  // Default estimate in 2-D: range and azimuth.
  EXPECT_TRUE(s.sensors[0].sensor.is_free(BiasComponent::kRange));
  EXPECT_TRUE(s.sensors[0].sensor.is_free(BiasComponent::kAzimuth));
  EXPECT_FALSE(s.sensors[0].sensor.is_free(BiasComponent::kElevation));
  EXPECT_EQ(s.num_targets(), 1);
}

TEST(ScenarioParse, ErrorsNameTheField) {
  {
    json j = base_spec();
    j["sensors"][1]["sigma"]["range_m"] = -5;
    expect_field_error(j, "sensors[1].sigma.range_m", "> 0");
  }
  {
    json j = base_spec();
    j["sensors"][1]["sigma"]["range_m"] = "50";
    expect_field_error(j, "sensors[1].sigma.range_m", "number");
  }
  {
    json j = base_spec();
    j["sensors"][1]["sigma"]["rnage_m"] = 3;
    expect_field_error(j, "sensors[1].sigma.rnage_m", "unknown key");
  }
  {
    json j = base_spec();
    j["sensors"][0]["colour"] = "red";
    expect_field_error(j, "sensors[0].colour", "unknown key");
  }
  {
    json j = base_spec();
    j["extra"] = 1;
    expect_field_error(j, "extra", "unknown key");
  }
  {
    json j = base_spec();
    j["dimension"] = 4;
    expect_field_error(j, "dimension");
  }
  {
    json j = base_spec();
    j["dimension"] = 2.5;
    expect_field_error(j, "dimension", "integer");
  }
  {
    json j = base_spec();
    j.erase("duration_s");
    expect_field_error(j, "duration_s", "missing");
  }
  {
    json j = base_spec();
    j["frame"] = "ecef";
    expect_field_error(j, "frame");
  }
  {
    json j = base_spec();
    j["frame"] = "wgs84";  // 2-D with WGS-84
    expect_field_error(j, "frame", "3");
  }
  {
    json j = base_spec();
    j["sensors"][0]["bias"]["range_m"] = 700;  // outside the default ±500 m bounds
    expect_field_error(j, "sensors[0].bias.range_m", "bounds");
  }
  {
    json j = base_spec();
    j["sensors"][1]["bias"]["azimuth_deg"] = {{"plus_minus", {0.5, 3.0}}};
    expect_field_error(j, "sensors[1].bias.azimuth_deg", "bounds");
  }
  {
    json j = base_spec();
    j["sensors"][1]["bias"]["azimuth_deg"] = {{"gauss", 1.0}};
    expect_field_error(j, "sensors[1].bias.azimuth_deg");
  }
  {
    json j = base_spec();
    j["sensors"][0]["estimate"] = {"range", "azimth"};
    expect_field_error(j, "sensors[0].estimate[1]", "azimth");
  }
  {
    json j = base_spec();
    j["sensors"][0]["estimate"] = {"range", "elevation"};
    expect_field_error(j, "sensors[0].estimate[1]", "2-D");
  }
  {
    json j = base_spec();
    j["sensors"][0]["bounds"] = {{"range", {100, -100}}};
    expect_field_error(j, "sensors[0].bounds.range");
  }
  {
    json j = base_spec();
    j["sensors"][0]["reference"] = true;  // a reference sensor with a bias
    expect_field_error(j, "sensors[0].bias.range_m", "reference");
  }
  {
    json j = base_spec();
    j["sensors"][1]["id"] = "A";
    expect_field_error(j, "sensors[1].id", "duplicate");
  }
  {
    json j = base_spec();
    j["sensors"][1]["detection_probability"] = 1.5;
    expect_field_error(j, "sensors[1].detection_probability");
  }
  {
    json j = base_spec();
    j["sensors"][1]["outliers"] = {{"fraction", 0.1}, {"range_km", 5}};
    expect_field_error(j, "sensors[1].outliers.range_km", "unknown key");
  }
  {
    json j = base_spec();
    j["sensors"][1]["site"] = {1, 2, 3, 4};
    expect_field_error(j, "sensors[1].site");
  }
  {
    json j = base_spec();
    j["sensors"][1]["scan_phase_s"] = -1;
    expect_field_error(j, "sensors[1].scan_phase_s");
  }
  {
    json j = base_spec();
    j["targets"][0]["motion"] = "hover";
    expect_field_error(j, "targets[0].motion", "hover");
  }
  {
    json j = base_spec();
    j["targets"][0]["motion"] = "coordinated_turn";
    expect_field_error(j, "targets[0].turn_rate_deg_s", "missing");
  }
  {
    json j = base_spec();
    j["targets"][0]["turn_rate_deg_s"] = 1.0;  // not used by a straight track
    expect_field_error(j, "targets[0].turn_rate_deg_s", "coordinated_turn");
  }
  {
    json j = base_spec();
    j["targets"][0]["start_s"] = 700;  // after the end of the scenario
    expect_field_error(j, "targets[0].start_s", "empty");
  }
  {
    json j = base_spec();
    j["targets"][0]["speed_mps"] = {{"uniform", {300, 200}}};
    expect_field_error(j, "targets[0].speed_mps.uniform", "lo");
  }
  {
    json j = base_spec();
    j["sweep"] = {{"parameter", "noise_scale"}};
    expect_field_error(j, "sweep.values", "missing");
  }
  {
    json j = base_spec();
    j["dimension"] = 3;  // 3-D needs sigma.elevation_deg and the targets' altitude
    expect_field_error(j, "sensors[0].sigma.elevation_deg", "missing");
  }
}

TEST(ScenarioParse, JsonSyntaxErrorNamesTheLine) {
  const auto path = regbench::test_support::scratch_path("bad_scenario.json");
  {
    std::ofstream out(path);
    out << "{\n  \"dimension\": 2,\n  \"frame\": \"enu\"\n  \"duration_s\": 5\n}\n";
  }
  try {
    load_scenario(path.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.line(), 4) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(load_scenario("/nonexistent/regbench.json"), InputError);
  EXPECT_THROW(load_preset("no-such-preset"), InputError);
}

TEST(ScenarioParse, CanonicalJsonRoundTrips) {
  for (const std::string& name : preset_names()) {
    SCOPED_TRACE(name);
    const ScenarioSpec s = load_preset(name);
    const json j = to_json(s);
    const ScenarioSpec again = parse_scenario(j, s.file);
    EXPECT_EQ(to_json(again), j);
  }
  const ScenarioSpec s = parse_scenario(base_spec(), "spec.json");
  EXPECT_EQ(to_json(parse_scenario(to_json(s))), to_json(s));
}

// ------------------------------------------------------------------------------------------------
// Seeds and determinism

TEST(Seeds, DeriveSeedMixesEveryArgument) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t b = 0; b < 4; ++b)
    for (std::uint64_t g = 0; g < 16; ++g)
      for (std::uint64_t t = 0; t < 64; ++t) seen.insert(derive_seed(b, g, t));
  EXPECT_EQ(seen.size(), 4u * 16u * 64u);
  EXPECT_NE(derive_seed(1, 2, 3), derive_seed(1, 3, 2));
  EXPECT_EQ(derive_seed(1, 2, 3), derive_seed(1, 2, 3));
  // Pinned: changing the mixing would silently change every stored run (and break --resume).
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(derive_seed(42, 0, 0), 0x20B8A0076E4D1162ULL);
  EXPECT_EQ(derive_seed(42, 3, 17), 0x6684036A99688723ULL);
}

TEST(Seeds, PortableDraws) {
  Rng a(123), b(123);
  for (int i = 0; i < 1000; ++i) {
    const double u = uniform01(a);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_EQ(u, uniform01(b));
  }
  // Standard normal: moments over a large sample.
  Rng r(7);
  std::vector<double> x(200000);
  for (double& v : x) v = standard_normal(r);
  EXPECT_NEAR(mean(x), 0.0, 0.01);
  EXPECT_NEAR(stddev(x), 1.0, 0.01);
  // Drawn values stay in their ranges; ± draws both signs.
  Rng q(9);
  const Drawn pm = Drawn::plus_minus(2.0, 3.0);
  int negative = 0;
  for (int i = 0; i < 2000; ++i) {
    const double v = draw(pm, q);
    ASSERT_GE(std::abs(v), 2.0);
    ASSERT_LE(std::abs(v), 3.0);
    negative += v < 0;
  }
  EXPECT_GT(negative, 800);
  EXPECT_LT(negative, 1200);
  EXPECT_EQ(draw(Drawn::fixed(4.5), q), 4.5);
}

TEST(Simulate, SameSeedSameDatasetDifferentSeedDifferent) {
  const ScenarioSpec s = load_preset("network-3d");
  const Simulation a = simulate(s, 11), b = simulate(s, 11), c = simulate(s, 12);
  test_support::expect_same_plots(a.dataset.plots, b.dataset.plots);
  if (HasFatalFailure()) return;
  for (std::size_t i = 0; i < a.biases.size(); ++i) EXPECT_EQ(a.biases[i].value, b.biases[i].value);
  EXPECT_NE(a.biases[0].value, c.biases[0].value);
  bool differ = a.dataset.plots.size() != c.dataset.plots.size();
  for (std::size_t k = 0; !differ && k < a.dataset.plots.size(); ++k)
    differ = a.dataset.plots[k].range_m != c.dataset.plots[k].range_m;
  EXPECT_TRUE(differ);
}

// ------------------------------------------------------------------------------------------------
// The measurement model

namespace {
// Two sensors, one long straight track observed every second: thousands of plots per sensor.
json big_sample_spec(int dimension) {
  json j = base_spec();
  j["dimension"] = dimension;
  j["duration_s"] = 4000;
  for (auto& s : j["sensors"]) {
    s["scan_period_s"] = 1;
    if (dimension == 3) s["sigma"]["elevation_deg"] = 0.07;
  }
  j["sensors"][0]["bias"] = {{"range_m", 200}, {"azimuth_deg", -0.5}, {"range_gain", 2e-4}, {"time_s", 0.3}};
  if (dimension == 3) {
    j["sensors"][0]["bias"]["elevation_deg"] = 0.2;
    j["sensors"][0]["site"] = {0, 0, 100};
    j["targets"][0]["altitude_m"] = 9000;
  }
  j["targets"][0]["speed_mps"] = 30;
  return j;
}
}  // namespace

TEST(Simulate, NoiseStatisticsMatchSigma) {
  for (int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    const ScenarioSpec s = parse_scenario(big_sample_spec(dim));
    const Simulation sim = simulate(s, 2024);
    for (int i = 0; i < 2; ++i) {
      std::vector<double> er, ea, ee;
      const SensorBias& b = sim.biases[i];
      for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
        const Plot& p = sim.dataset.plots[k];
        const PlotTruth& t = sim.truth[k];
        if (p.sensor != i) continue;
        EXPECT_FALSE(t.outlier);
        ASSERT_NEAR(p.time_s, t.time_s + b.time_s(), 1e-9);
        er.push_back(p.range_m - ((1.0 + b.range_gain()) * t.polar.range_m + b.range_m()));
        ea.push_back(wrap_deg_180(p.azimuth_deg - t.polar.azimuth_deg - b.azimuth_deg()));
        ee.push_back(p.elevation_deg - t.polar.elevation_deg - b.elevation_deg());
      }
      ASSERT_GT(er.size(), 3000u);
      const Sensor& sn = s.sensors[i].sensor;
      EXPECT_NEAR(stddev(er), sn.sigma.range_m, 0.05 * sn.sigma.range_m);
      EXPECT_NEAR(stddev(ea), sn.sigma.azimuth_deg, 0.05 * sn.sigma.azimuth_deg);
      EXPECT_NEAR(mean(er), 0.0, 4.0 * sn.sigma.range_m / std::sqrt(er.size()));
      EXPECT_NEAR(mean(ea), 0.0, 4.0 * sn.sigma.azimuth_deg / std::sqrt(ea.size()));
      if (dim == 3) {
        EXPECT_NEAR(stddev(ee), sn.sigma.elevation_deg, 0.05 * sn.sigma.elevation_deg);
        EXPECT_NEAR(mean(ee), 0.0, 4.0 * sn.sigma.elevation_deg / std::sqrt(ee.size()));
      } else {
        EXPECT_EQ(stddev(ee), 0.0);
      }
    }
    // The drawn biases of B lie in their ranges; A's are the fixed values.
    EXPECT_EQ(sim.biases[0].range_m(), 200.0);
    EXPECT_EQ(sim.biases[0].time_s(), 0.3);
    EXPECT_GE(std::abs(sim.biases[1].range_m()), 100.0);
    EXPECT_LE(std::abs(sim.biases[1].range_m()), 300.0);
    EXPECT_LE(std::abs(sim.biases[1].azimuth_deg()), 1.0);
  }
}

TEST(Simulate, TruthIsConsistentWithTheCoreGeometry) {
  for (const std::string& name : {std::string("network-3d"), std::string("paper-table1")}) {
    SCOPED_TRACE(name);
    const Simulation sim = simulate(load_preset(name), 5);
    const auto placements = sim.dataset.placements();
    for (std::size_t k = 0; k < sim.dataset.plots.size(); k += 7) {
      const PlotTruth& t = sim.truth[k];
      const SensorPlacement& pl = placements[sim.dataset.plots[k].sensor];
      const Vec3 back = pl.rotation * polar_to_enu(t.polar.range_m, t.polar.azimuth_deg, t.polar.elevation_deg) + pl.origin;
      ASSERT_LT((back - t.position).norm(), 1e-6 * std::max(1.0, t.polar.range_m));
      const TargetTruth& tg = sim.targets[sim.dataset.plots[k].target];
      ASSERT_LT((tg.position(t.time_s) - t.position).norm(), 1e-6);
    }
  }
}

TEST(Simulate, AsynchronousPhases) {
  json j = base_spec();
  j["sensors"][0]["bias"]["time_s"] = 0.25;
  j["sensors"][0]["estimate"] = {"range", "azimuth", "time"};
  j["sensors"][1]["scan_phase_s"] = {0, 12};
  const ScenarioSpec s = parse_scenario(j);
  std::set<double> phases;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Simulation sim = simulate(s, seed);
    EXPECT_EQ(sim.scan_phase_s[0], 0.0);
    EXPECT_GE(sim.scan_phase_s[1], 0.0);
    EXPECT_LT(sim.scan_phase_s[1], 12.0);
    phases.insert(sim.scan_phase_s[1]);
    for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
      const Plot& p = sim.dataset.plots[k];
      const double period = p.sensor == 0 ? 10.0 : 12.0;
      const double phase = sim.scan_phase_s[p.sensor];
      const double scans = (sim.truth[k].time_s - phase) / period;
      ASSERT_NEAR(scans, std::round(scans), 1e-9);
      ASSERT_LT(sim.truth[k].time_s, s.duration_s);
      ASSERT_NEAR(p.time_s - sim.truth[k].time_s, p.sensor == 0 ? 0.25 : 0.0, 1e-12);
    }
    const auto n = sim.plots_per_sensor();
    EXPECT_EQ(n[0], 60);  // t = 0, 10, …, 590
  }
  EXPECT_EQ(phases.size(), 5u);
}

TEST(Simulate, DetectionProbability) {
  json j = big_sample_spec(2);
  j["sensors"][1]["detection_probability"] = 0.7;
  const Simulation sim = simulate(parse_scenario(j), 3);
  const auto n = sim.plots_per_sensor();
  EXPECT_EQ(n[0], 4000);
  EXPECT_NEAR(n[1] / 4000.0, 0.7, 0.03);
}

TEST(Simulate, OutlierFraction) {
  json j = big_sample_spec(2);
  j["sensors"][1]["outliers"] = {{"fraction", 0.1}, {"range_m", 5000}, {"azimuth_deg", 5}};
  const Simulation sim = simulate(parse_scenario(j), 4);
  int outliers = 0, total = 0;
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
    const Plot& p = sim.dataset.plots[k];
    const PlotTruth& t = sim.truth[k];
    if (p.sensor != 1) {
      EXPECT_FALSE(t.outlier);
      continue;
    }
    ++total;
    if (!t.outlier) continue;
    ++outliers;
    EXPECT_LE(std::abs(p.range_m - t.polar.range_m), 5000.0);
    EXPECT_LE(std::abs(wrap_deg_180(p.azimuth_deg - t.polar.azimuth_deg)), 5.0);
  }
  EXPECT_EQ(outliers, sim.num_outliers());
  EXPECT_NEAR(static_cast<double>(outliers) / total, 0.1, 0.02);
  // Outliers are gross: their range error spreads over the ±5 km box (std of a uniform ≈ 2887 m).
  std::vector<double> err;
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k)
    if (sim.truth[k].outlier) err.push_back(sim.dataset.plots[k].range_m - sim.truth[k].polar.range_m);
  EXPECT_NEAR(stddev(err), 5000.0 / std::sqrt(3.0), 300.0);
}

TEST(Simulate, MaxRangeAndHorizon) {
  json j = base_spec();
  j["sensors"][1]["max_range_m"] = 90000;
  Simulation sim = simulate(parse_scenario(j), 1);
  int b_plots = 0;
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k)
    if (sim.dataset.plots[k].sensor == 1) {
      ++b_plots;
      EXPECT_LE(sim.truth[k].polar.range_m, 90000.0);
    }
  EXPECT_GT(b_plots, 0);
  EXPECT_LT(b_plots, 50);  // the target flies east, away from B's coverage for part of the time

  // 3-D: a sensor on a 2 km mast sees a target at 1 km altitude below its horizon.
  json k = base_spec();
  k["dimension"] = 3;
  for (auto& s : k["sensors"]) s["sigma"]["elevation_deg"] = 0.05;
  k["sensors"][0]["site"] = {0, 0, 2000};
  k["targets"][0]["altitude_m"] = 1000;
  sim = simulate(parse_scenario(k), 1);
  const auto n = sim.plots_per_sensor();
  EXPECT_EQ(n[0], 0);
  EXPECT_EQ(n[1], 50);
  for (const PlotTruth& t : sim.truth) EXPECT_GE(t.polar.elevation_deg, 0.0);
}

TEST(Simulate, Trajectories) {
  TargetTruth cv;
  cv.motion = Motion::kConstantVelocity;
  cv.start = Vec3(1000, 2000, 9000);
  cv.speed_mps = 100;
  cv.heading_deg = 90;  // east
  cv.climb_mps = 5;
  cv.start_s = 10;
  cv.end_s = 1000;
  cv.dimension = 3;
  EXPECT_LT((cv.position(110) - Vec3(11000, 2000, 9500)).norm(), 1e-9);
  EXPECT_LT((cv.position(0) - cv.start).norm(), 1e-9);  // clamped to the window

  TargetTruth ct = cv;
  ct.motion = Motion::kCoordinatedTurn;
  ct.climb_mps = 0;
  ct.heading_deg = 0;
  ct.turn_rate_deg_s = 2.0;  // right turn, full circle in 180 s
  EXPECT_LT((ct.position(190) - ct.start).norm(), 1e-6);
  const double radius = 100.0 / deg_to_rad(2.0);
  // Half a circle later the target is 2R to the east, heading south.
  EXPECT_LT((ct.position(100) - (ct.start + Vec3(2 * radius, 0, 0))).norm(), 1e-6);
  // Speed along the arc stays 100 m/s.
  EXPECT_NEAR((ct.position(50.05) - ct.position(49.95)).norm() / 0.1, 100.0, 1e-3);

  json j = base_spec();
  j["targets"][0] = {{"motion", "waypoints"},
                     {"waypoints", {{0, 50000}, {30000, 90000}, {60000, 50000}}},
                     {"speed_mps", 250}};
  const Simulation sim = simulate(parse_scenario(j), 1);
  const TargetTruth& w = sim.targets[0];
  ASSERT_EQ(w.waypoint_times.size(), 3u);
  EXPECT_NEAR(w.waypoint_times[1], 200.0, 1e-9);  // 50 km at 250 m/s
  EXPECT_NEAR(w.end_s, 400.0, 1e-9);
  EXPECT_LT((w.position(200) - Vec3(30000, 90000, 0)).norm(), 1e-6);
  EXPECT_LT((w.position(300) - Vec3(45000, 70000, 0)).norm(), 1e-6);
  for (const PlotTruth& t : sim.truth) EXPECT_LE(t.time_s, 400.0);
}

TEST(Simulate, Wgs84AltitudeIsHeightAboveTheEllipsoid) {
  const ScenarioSpec s = load_preset("network-3d");
  const Simulation sim = simulate(s, 8);
  for (std::size_t k = 0; k < sim.truth.size(); k += 97) {
    const TargetTruth& tg = sim.targets[sim.dataset.plots[k].target];
    const Geodetic g = common_enu_to_geodetic(s.origin, sim.truth[k].position);
    EXPECT_NEAR(g.height_m, tg.horizontal_state(sim.truth[k].time_s).z(), 1e-3);
  }
}

// ------------------------------------------------------------------------------------------------
// Sweeps

TEST(Sweep, GridExpansionOrderLabelsAndValues) {
  json j = base_spec();
  j["sweep"] = {{"grid",
                 {{{"parameter", "noise_scale"}, {"values", {0.5, 2}}},
                  {{"parameter", "/sensors/*/sigma/range_m"}, {"values", {40, 60, 90}}}}}};
  const ScenarioSpec s = parse_scenario(j, "spec.json");
  EXPECT_EQ(grid_size(s), 6);
  const auto grid = expand_sweep(s);
  ASSERT_EQ(grid.size(), 6u);
  EXPECT_EQ(grid[0].label, "noise_scale=0.5,/sensors/*/sigma/range_m=40");
  EXPECT_EQ(grid[5].label, "noise_scale=2,/sensors/*/sigma/range_m=90");
  for (const GridPoint& g : grid) {
    EXPECT_FALSE(g.spec.sweep.has_value());
    EXPECT_EQ(g.spec.name, "base");
    const double scale = g.values[0].second.get<double>();
    const double range = g.values[1].second.get<double>();
    EXPECT_EQ(g.index, (scale == 0.5 ? 0 : 3) + (range == 40 ? 0 : range == 60 ? 1 : 2));
    for (int i = 0; i < 2; ++i) EXPECT_DOUBLE_EQ(g.spec.sensors[i].sensor.sigma.range_m, range);
    EXPECT_DOUBLE_EQ(g.spec.sensors[0].sensor.sigma.azimuth_deg, 0.1 * scale);
    EXPECT_DOUBLE_EQ(g.spec.sensors[1].sensor.sigma.azimuth_deg, 0.05 * scale);
  }
  // No sweep: one point holding the spec.
  const auto one = expand_sweep(parse_scenario(base_spec()));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].label, "");
}

TEST(Sweep, ConvenienceScalars) {
  ScenarioSpec s = parse_scenario(base_spec(), "spec.json");
  ScenarioSpec t = s;
  apply_parameter(t, "bias_scale", 0.5);
  EXPECT_DOUBLE_EQ(t.sensors[0].bias_of(BiasComponent::kRange).value, 100.0);
  EXPECT_DOUBLE_EQ(t.sensors[1].bias_of(BiasComponent::kRange).lo, 50.0);
  EXPECT_DOUBLE_EQ(t.sensors[1].bias_of(BiasComponent::kRange).hi, 150.0);
  EXPECT_DOUBLE_EQ(t.sensors[1].bias_of(BiasComponent::kAzimuth).lo, -0.5);
  // Scaling the truth beyond the search bounds is an error naming the field.
  t = s;
  try {
    apply_parameter(t, "bias_scale", 3.0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sensors[0].bias.range_m");
  }

  t = s;
  apply_parameter(t, "baseline", 20000.0);
  EXPECT_NEAR(baseline_m(t), 20000.0, 1e-9);
  EXPECT_NEAR(t.sensors[0].sensor.site.enu.x() + t.sensors[1].sensor.site.enu.x(), 60000.0, 1e-9);

  t = s;
  apply_parameter(t, "scans", 30);
  EXPECT_DOUBLE_EQ(t.duration_s, 300.0);
  EXPECT_EQ(simulate(t, 1).plots_per_sensor()[0], 30);

  t = s;
  apply_parameter(t, "targets", 4);
  EXPECT_EQ(t.num_targets(), 4);
  EXPECT_EQ(simulate(t, 1).targets.size(), 4u);

  t = s;
  EXPECT_THROW(apply_parameter(t, "targets", 2.5), InputError);
  EXPECT_THROW(apply_parameter(t, "noise_scale", -1.0), InputError);
  EXPECT_THROW(apply_parameter(t, "noise_scale", "big"), InputError);
  EXPECT_THROW(apply_parameter(t, "loudness", 1.0), InputError);
  EXPECT_THROW(apply_parameter(t, "/sensors/7/sigma/range_m", 1.0), InputError);
  EXPECT_THROW(apply_parameter(t, "/sensors/*/sigma/rnage_m", 1.0), InputError);  // unknown key
  EXPECT_THROW(apply_parameter(t, "/sensorz/0", 1.0), InputError);

  // A path into one element, and one into a drawn value.
  t = s;
  apply_parameter(t, "/sensors/1/bias/azimuth_deg", 0.3);
  EXPECT_TRUE(t.sensors[1].bias_of(BiasComponent::kAzimuth).is_fixed());
  EXPECT_DOUBLE_EQ(t.sensors[1].bias_of(BiasComponent::kAzimuth).value, 0.3);
  EXPECT_EQ(t.sensors[0].bias_of(BiasComponent::kAzimuth).value, -0.5);
}

TEST(Sweep, ErrorsNameTheGridPoint) {
  json j = base_spec();
  j["sweep"] = {{"parameter", "/sensors/*/sigma/range_m"}, {"values", {50, -1}}};
  const ScenarioSpec s = parse_scenario(j, "spec.json");
  try {
    expand_sweep(s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "spec.json");
    EXPECT_EQ(e.field(), "sensors[0].sigma.range_m");
    EXPECT_NE(std::string(e.what()).find("sweep point 1"), std::string::npos) << e.what();
  }
  j["sweep"] = {{"parameter", "targets"}, {"values", {1, 2}}};
  j["targets"].push_back(j["targets"][0]);
  try {
    expand_sweep(parse_scenario(j, "spec.json"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sweep.grid[0].values[0]");
  }
}

TEST(Sweep, BaselineInWgs84KeepsTargetsInPlace) {
  const ScenarioSpec s = load_preset("network-3d");
  ScenarioSpec t = s;
  apply_parameter(t, "baseline", 50000.0);
  EXPECT_NEAR(baseline_m(t), 50000.0, 0.01);
  EXPECT_TRUE(t.has_origin);
  EXPECT_EQ(t.origin.lat_deg, s.origin.lat_deg);
  EXPECT_DOUBLE_EQ(t.sensors[0].sensor.site.geodetic.height_m, s.sensors[0].sensor.site.geodetic.height_m);
  // Same seed → the same target trajectories.
  const Simulation a = simulate(s, 3), b = simulate(t, 3);
  EXPECT_LT((a.targets[0].position(100) - b.targets[0].position(100)).norm(), 1e-6);
}

// ------------------------------------------------------------------------------------------------
// Presets

TEST(Presets, AllParseSimulateAndBuildAProblem) {
  const auto names = preset_names();
  for (const char* expected : {"paper-table1", "crossing", "far-track", "colocated", "network-3d", "adsb-reference"})
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const ScenarioSpec s = load_preset(name);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.description.empty());
    // The network presets are simulated by test_flight_motion (hour) and bench/scale (day).
    if (name.rfind("network-", 0) == 0 && name != "network-3d") continue;
    const Simulation sim = simulate(s, derive_seed(1, 0, 0));
    EXPECT_GE(sim.dataset.plots.size(), 100u);
    EXPECT_LE(sim.dataset.plots.size(), 5000u);
    for (int n : sim.plots_per_sensor()) EXPECT_GT(n, 10);
    EXPECT_NO_THROW(sim.dataset.validate());
    const Problem p(sim.dataset, s.alignment);
    EXPECT_GT(p.num_epochs(), 50);
  }
  EXPECT_EQ(resolve_scenario("crossing").name, "crossing");
}

TEST(Presets, ObservabilityIsWhatThePresetClaims) {
  auto obs = [](const std::string& name) {
    const ScenarioSpec s = load_preset(name);
    const Simulation sim = simulate(s, derive_seed(3, 0, 0));
    const Problem p(sim.dataset, s.alignment);
    return analyse_observability(p, sim.biases);
  };
  const Observability crossing = obs("crossing"), colocated = obs("colocated"), far = obs("far-track"),
                      adsb = obs("adsb-reference"), net = obs("network-3d"), paper = obs("paper-table1");
  EXPECT_TRUE(crossing.full_rank);
  EXPECT_TRUE(paper.full_rank);
  EXPECT_TRUE(net.full_rank);
  EXPECT_EQ(net.num_parameters, 12);
  EXPECT_TRUE(adsb.full_rank);
  EXPECT_EQ(adsb.num_parameters, 2);  // the reference estimates nothing
  EXPECT_FALSE(colocated.full_rank);
  EXPECT_EQ(colocated.rank, 2);
  EXPECT_EQ(colocated.num_parameters, 4);
  EXPECT_TRUE(far.full_rank);
  EXPECT_GT(far.condition, 1000.0 * crossing.condition);  // weakly observable common range
}

// The paper's Table 1, before registration: Eq. 19–20 about radar A's site.
TEST(Presets, PaperTable1BeforeFiguresReproduceThePaper) {
  const ScenarioSpec s = load_preset("paper-table1");
  ASSERT_EQ(s.sensors.size(), 2u);
  // Truth within the paper's search bounds ±500 m, ±2°.
  for (const SensorSpec& ss : s.sensors) {
    EXPECT_LE(ss.bias_of(BiasComponent::kRange).max_abs(), 500.0);
    EXPECT_LE(ss.bias_of(BiasComponent::kAzimuth).max_abs(), 2.0);
    EXPECT_EQ(ss.sensor.bound(BiasComponent::kRange).lower, -500.0);
    EXPECT_EQ(ss.sensor.bound(BiasComponent::kAzimuth).upper, 2.0);
  }
  std::vector<double> range_core, az_core, az_mean_core, range_own, az_own;
  for (int trial = 0; trial < 20; ++trial) {
    const Simulation sim = simulate(s, derive_seed(2021, 0, trial));
    const Problem p(sim.dataset, s.alignment);
    const PairFigures f = pair_figures(p, Biases(2));
    range_core.push_back(f.range_mean_m);
    az_core.push_back(f.azimuth_rms_deg);
    az_mean_core.push_back(f.azimuth_mean_deg);

    // Independent cross-check without the core's alignment: at every plot time of either radar,
    // both radars' measurements of the true target (biased, plus this plot's noise for the owner,
    // noise-free for the other) re-expressed about A's site. Its polar coordinates are written out
    // here, not taken from measurement_model.hpp's true_polar / biased_polar or metrics'
    // corrected_point_about, on purpose: the check is of the code that uses them.
    const auto pl = sim.dataset.placements();
    double sr = 0, saa = 0;
    int n = 0;
    for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
      const Plot& plot = sim.dataset.plots[k];
      const Vec3 x = sim.targets[plot.target].position(sim.truth[k].time_s);
      Vec3 pt[2];
      for (int i = 0; i < 2; ++i) {
        const Polar tp = enu_to_polar(Vec3(x - pl[i].origin));
        double r = tp.range_m + sim.biases[i].range_m(), az = tp.azimuth_deg + sim.biases[i].azimuth_deg();
        if (i == plot.sensor) {
          r = plot.range_m;
          az = plot.azimuth_deg;
        }
        pt[i] = polar_to_enu(r, az, 0.0) + pl[i].origin - pl[0].origin;
      }
      const Polar a = enu_to_polar(pt[0]), b = enu_to_polar(pt[1]);
      sr += a.range_m - b.range_m;
      const double da = wrap_deg_180(a.azimuth_deg - b.azimuth_deg);
      saa += da * da;
      ++n;
    }
    range_own.push_back(sr / n);
    az_own.push_back(std::sqrt(saa / n));
  }
  const double r_core = median(range_core), a_core = median(az_core);
  const double r_own = median(range_own), a_own = median(az_own);
  std::printf("paper-table1 before registration (median of 20 trials): core pair_figures %.2f m, RMS %.4f deg"
              " (signed mean %.4f deg); own cross-check %.2f m, %.4f deg; paper -715.12 m, 0.8159 deg\n",
              r_core, a_core, median(az_mean_core), r_own, a_own);
  EXPECT_NEAR(r_core, -715.12, 0.02 * 715.12);
  EXPECT_NEAR(a_core, 0.8159, 0.02 * 0.8159);
  // Read as a signed mean (like the range figure) the azimuth figure matches within 2 % too.
  EXPECT_NEAR(median(az_mean_core), 0.8159, 0.02 * 0.8159);
  EXPECT_NEAR(r_own, -715.12, 0.02 * 715.12);
  EXPECT_NEAR(a_own, 0.8159, 0.02 * 0.8159);
}

// ------------------------------------------------------------------------------------------------
// Plausible ranges and size

TEST(ScenarioParse, ImplausibleValuesAreRefusedWithTheirRange) {
  struct Case {
    std::string pointer;
    json value;
    std::string field;
  };
  const std::vector<Case> cases = {
      {"/duration_s", 1e12, "duration_s"},
      {"/sensors/0/scan_period_s", 1e-9, "sensors[0].scan_period_s"},
      {"/sensors/1/site/0", 1e155, "sensors[1].site[0]"},
      {"/sensors/0/sigma/range_m", 1e-151, "sensors[0].sigma.range_m"},
      {"/sensors/1/sigma/azimuth_deg", 20, "sensors[1].sigma.azimuth_deg"},
      {"/targets/0/count", 1e9, "targets[0].count"},
      {"/targets/0/speed_mps", 1e6, "targets[0].speed_mps"},
      {"/targets/0/start/x_m", json::array({0, 1e200}), "targets[0].start.x_m"},
      {"/sensors/0/bounds", json{{"time", {-1e6, 1e6}}}, "sensors[0].bounds.time"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.pointer);
    json j = base_spec();
    j[json::json_pointer(c.pointer)] = c.value;
    expect_field_error(j, c.field, "plausible range");
  }
}

TEST(ScenarioParse, FieldErrorsOfAFileNameTheLine) {
  const auto path = regbench::test_support::scratch_path("line_scenario.json");
  json j = base_spec();
  j["sensors"][1]["sigma"]["range_m"] = 1e-151;
  const std::string text = j.dump(2);
  std::ofstream(path) << text;
  const auto at = text.find("1e-151");
  const long line = 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  try {
    load_scenario(path.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), "sensors[1].sigma.range_m");
  }
  std::filesystem::remove(path);
}

TEST(Simulate, SizeIsEstimatedBeforeAllocating) {
  json j = base_spec();
  ScenarioSpec s = parse_scenario(j, "spec.json");
  // A: scans at 0, 10, …, 590 (60); B: 3, 15, …, 591 (50) — the estimate counts window / period + 1.
  const SizeEstimate e = estimate_size(s);
  EXPECT_EQ(e.plots, 61.0 + 51.0);
  EXPECT_EQ(e.scans, 61.0 + 51.0);
  const Simulation sim = simulate(s, 1);
  EXPECT_LE(static_cast<double>(sim.dataset.plots.size()), e.plots);
  EXPECT_NO_THROW(check_size(s, e.plots));
  EXPECT_THROW(check_size(s, e.plots - 1), InputError);
  EXPECT_THROW(simulate(s, 1, 50.0), InputError);
  // Many targets: the count is named, with the size.
  j["targets"][0]["count"] = 1000000;
  s = parse_scenario(j, "spec.json");
  try {
    check_size(s);
    FAIL() << "no error";
  } catch (const InputError& e2) {
    EXPECT_EQ(e2.field(), "targets[0].count") << e2.what();
    EXPECT_NE(std::string(e2.what()).find("1.12e+08 plots"), std::string::npos) << e2.what();
  }
}
