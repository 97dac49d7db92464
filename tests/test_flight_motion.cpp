// Motion "flight" (traffic that comes and goes) and the network-hour / network-day presets.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "regbench/core/error.hpp"
#include "regbench/core/geometry.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/units.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/truth_bound.hpp"
#include "support/same_plots.hpp"
#include "support/scratch.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using nlohmann::json;

namespace {

// Three radars about 200 km apart and a flight group with the FORMAT.md example's ranges.
json flight_spec(const char* frame = "wgs84", double duration_s = 3600, int count = 40) {
  json j = json::parse(R"({
    "name": "flights", "dimension": 3,
    "sensors": [
      {"id": "A", "measurement": "range_azimuth_height", "sigma": {"range_m": 50, "azimuth_deg": 0.02},
       "bias": {"range_m": 100}, "scan_period_s": 5, "max_range_m": 250000},
      {"id": "B", "measurement": "range_azimuth_height", "sigma": {"range_m": 50, "azimuth_deg": 0.02},
       "bias": {"azimuth_deg": 0.1}, "scan_period_s": 8, "scan_phase_s": [0, 8], "max_range_m": 250000},
      {"id": "C", "measurement": "range_azimuth_height", "sigma": {"range_m": 50, "azimuth_deg": 0.02},
       "scan_period_s": 12, "scan_phase_s": [0, 12], "detection_probability": 0.9, "max_range_m": 250000}
    ],
    "targets": [
      {"count": 40, "motion": "flight", "start": {"x_m": [-200000, 200000], "y_m": [-200000, 200000]},
       "heading_deg": [0, 360], "speed_mps": [180, 250], "altitude_m": [7000, 12000], "climb_mps": [7, 15],
       "turn_rate_deg_s": {"plus_minus": [0.5, 1.5]},
       "flight": {"duration_s": [1200, 7200], "low_altitude_m": [600, 1500], "descent_mps": [5, 12],
                  "leg_s": [300, 1500], "turn_deg": [15, 120]}}
    ]
  })");
  j["frame"] = frame;
  j["duration_s"] = duration_s;
  j["targets"][0]["count"] = count;
  if (std::string(frame) == "wgs84") {
    j["sensors"][0]["site"] = {{"lat_deg", 40.0}, {"lon_deg", -3.5}, {"height_m", 700}};
    j["sensors"][1]["site"] = {{"lat_deg", 41.5}, {"lon_deg", -2.0}, {"height_m", 1200}};
    j["sensors"][2]["site"] = {{"lat_deg", 39.0}, {"lon_deg", -1.5}, {"height_m", 900}};
  } else {
    j["sensors"][0]["site"] = json::array({0, 0, 700});
    j["sensors"][1]["site"] = json::array({150000, 150000, 1200});
    j["sensors"][2]["site"] = json::array({150000, -120000, 900});
  }
  return j;
}

InputError parse_error(const json& j) {
  try {
    parse_scenario(j, "spec.json");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for " << j.dump();
  return InputError("none");
}

void expect_field_error(const json& j, const std::string& field, const std::string& what_part) {
  const InputError e = parse_error(j);
  EXPECT_EQ(e.file(), "spec.json") << e.what();
  EXPECT_EQ(e.field(), field) << e.what();
  EXPECT_NE(std::string(e.what()).find(what_part), std::string::npos) << e.what();
}

// The flights of a long scenario that are airborne wholly inside it (nothing clamped).
std::vector<TargetTruth> whole_flights(std::uint64_t seed) {
  const Simulation sim = simulate(parse_scenario(flight_spec("enu", 100000, 30)), seed);
  std::vector<TargetTruth> out;
  for (const TargetTruth& t : sim.targets)
    if (t.departure_s > 0.0 && t.departure_s + t.flight_duration_s < 100000) out.push_back(t);
  return out;
}

Vec3 at(const TargetTruth& f, double tau) { return f.horizontal_state(f.departure_s + tau); }

double horizontal_speed(const TargetTruth& f, double tau, double dt) {
  const Vec3 d = at(f, tau + dt / 2) - at(f, tau - dt / 2);
  return std::hypot(d.x(), d.y()) / dt;
}

// Heading (rad) of the chord over [τ − ε, τ + ε]: on a circular arc (or a line) exactly the
// tangent's heading at τ.
double chord_heading(const TargetTruth& f, double tau, double eps) {
  const Vec3 d = at(f, tau + eps) - at(f, tau - eps);
  return std::atan2(d.x(), d.y());
}

double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

}  // namespace

// ------------------------------------------------------------------------------------------------
// Kinematics

TEST(FlightMotion, DrawnValuesStayInTheirRanges) {
  const auto flights = whole_flights(11);
  ASSERT_GE(flights.size(), 20u);
  for (const TargetTruth& f : flights) {
    EXPECT_GE(f.speed_mps, 180.0);
    EXPECT_LE(f.speed_mps, 250.0);
    EXPECT_GE(f.flight_duration_s, 1200.0);
    EXPECT_LE(f.flight_duration_s, 7200.0);
    EXPECT_GE(f.start.z(), 600.0);
    EXPECT_LE(f.start.z(), 1500.0);
    EXPECT_GE(f.cruise_altitude_m, 7000.0);
    EXPECT_LE(f.cruise_altitude_m, 12000.0);
    EXPECT_GE(f.start.x(), -200000.0);
    EXPECT_LE(f.start.x(), 200000.0);
    EXPECT_EQ(f.start_s, f.departure_s);
    EXPECT_EQ(f.end_s, f.departure_s + f.flight_duration_s);
  }
}

TEST(FlightMotion, PositionAndVelocityAreContinuousAtEveryPhaseBoundary) {
  // Horizontal: across a leg/turn boundary the position jumps by nothing and the velocity by at
  // most what the turn itself changes over the finite-difference step (v·ω·ε). Vertically the
  // rate may jump, the altitude not.
  const double v_max = 250.0, w_max = deg_to_rad(1.5), eps = 0.01, delta = 1e-6;
  int boundaries = 0;
  for (const TargetTruth& f : whole_flights(12)) {
    std::vector<double> taus;
    for (const FlightSegment& s : f.path)
      if (s.tau_s > 0.0 && s.tau_s < f.flight_duration_s) taus.push_back(s.tau_s);
    const double climb_end = (f.cruise_altitude_m - f.start.z()) / f.climb_mps;
    const double descent_start = f.flight_duration_s - (f.cruise_altitude_m - f.start.z()) / f.descent_mps;
    for (double tau : {climb_end, descent_start})
      if (tau > eps && tau < f.flight_duration_s - eps) taus.push_back(tau);
    for (double tau : taus) {
      ++boundaries;
      const Vec3 before = at(f, tau - delta), after = at(f, tau + delta);
      EXPECT_LE((after - before).head<2>().norm(), 2.0 * delta * v_max + 1e-6) << tau;
      EXPECT_LE(std::abs(after.z() - before.z()), 2.0 * delta * 15.0 + 1e-6) << tau;
      const Vec3 left = (at(f, tau) - at(f, tau - eps)) / eps, right = (at(f, tau + eps) - at(f, tau)) / eps;
      EXPECT_LE((right - left).head<2>().norm(), v_max * w_max * eps * 1.01 + 1e-6) << tau;
    }
  }
  EXPECT_GT(boundaries, 60);
}

TEST(FlightMotion, SpeedIsTheDrawnSpeedAndTheAltitudeWithinLowAndCruise) {
  // A chord over dt of an arc of rate ω is shorter than the arc by at most (ω·dt)²/24.
  const double dt = 1.0, w = deg_to_rad(1.5), shrink = (w * dt) * (w * dt) / 24.0;
  for (const TargetTruth& f : whole_flights(13)) {
    for (double tau = dt; tau < f.flight_duration_s - dt; tau += 37.0) {
      const double v = horizontal_speed(f, tau, dt);
      EXPECT_LE(v, f.speed_mps * (1 + 1e-9) + 1e-6);
      EXPECT_GE(v, f.speed_mps * (1 - shrink) - 1e-6);
      const double h = at(f, tau).z();
      EXPECT_GE(h, f.start.z() - 1e-9);
      EXPECT_LE(h, f.cruise_altitude_m + 1e-9);
    }
    EXPECT_NEAR(at(f, 0).z(), f.start.z(), 1e-9);
    EXPECT_NEAR(at(f, f.flight_duration_s).z(), f.start.z(), 1e-6);
  }
}

TEST(FlightMotion, ClimbsThenCruisesThenDescends) {
  // The vertical rate, away from its two kinks, is the climb rate, then 0, then −descent: the
  // phases come in that order and none twice.
  int with_cruise = 0;
  for (const TargetTruth& f : whole_flights(14)) {
    int phase = 0;  // 0 climb, 1 cruise, 2 descent
    for (double tau = 1.0; tau < f.flight_duration_s - 1.0; tau += 10.0) {
      const double rate = (at(f, tau + 0.5).z() - at(f, tau - 0.5).z());
      int p;
      if (std::abs(rate - f.climb_mps) < 1e-6) p = 0;
      else if (std::abs(rate) < 1e-6) p = 1;
      else if (std::abs(rate + f.descent_mps) < 1e-6) p = 2;
      else continue;  // within half a second of a kink
      EXPECT_GE(p, phase) << "tau " << tau;
      phase = std::max(phase, p);
    }
    EXPECT_EQ(phase, 2);
    const double climb = (f.cruise_altitude_m - f.start.z()) / f.climb_mps;
    const double descent = (f.cruise_altitude_m - f.start.z()) / f.descent_mps;
    if (climb + descent < f.flight_duration_s) {
      ++with_cruise;
      EXPECT_NEAR(at(f, climb + 0.5 * (f.flight_duration_s - climb - descent)).z(), f.cruise_altitude_m, 1e-9);
    }
  }
  EXPECT_GT(with_cruise, 10);
}

TEST(FlightMotion, TurnsAreCoordinatedAtTheDrawnRateThroughTheDrawnAngle) {
  const double eps = 0.5;
  int turns = 0;
  for (const TargetTruth& f : whole_flights(15)) {
    ASSERT_FALSE(f.path.empty());
    EXPECT_EQ(f.path.front().tau_s, 0.0);
    for (std::size_t k = 0; k + 1 < f.path.size(); ++k) {
      const FlightSegment& s = f.path[k];
      const double t0 = s.tau_s, t1 = std::min(f.path[k + 1].tau_s, f.flight_duration_s);
      if (t1 - t0 < 4 * eps || t0 < eps) continue;
      const double a = t0 + eps, b = t1 - eps;
      const double rate = rad_to_deg(wrap_pi(chord_heading(f, b, eps / 2) - chord_heading(f, a, eps / 2))) / (b - a);
      if (k % 2 == 0) {  // legs and turns alternate, a leg first
        EXPECT_NEAR(rate, 0.0, 1e-6) << "leg " << k;
        continue;
      }
      ++turns;
      EXPECT_NEAR(rate, s.turn_rate_deg_s, 1e-6) << "turn " << k;
      EXPECT_GE(std::abs(rate), 0.5 - 1e-6);
      EXPECT_LE(std::abs(rate), 1.5 + 1e-6);
      const double angle = std::abs(s.turn_rate_deg_s) * (f.path[k + 1].tau_s - t0);
      EXPECT_GE(angle, 15.0 - 1e-9);
      EXPECT_LE(angle, 120.0 + 1e-9);
    }
  }
  EXPECT_GT(turns, 30);
}

// ------------------------------------------------------------------------------------------------
// Traffic

TEST(FlightMotion, TrafficIsSteady) {
  // Departure uniform in [−T, D): airborne at any t in [0, D] with probability T / (D + T); over
  // T uniform in [T1, T2] that is p = 1 − D/(T2 − T1)·ln((D + T2)/(D + T1)), the same at 0, mid and end.
  const double D = 3600, T1 = 1200, T2 = 7200;
  const int n = 2000;
  const double p = 1.0 - D / (T2 - T1) * std::log((D + T2) / (D + T1));
  const double mean = n * p, sd = std::sqrt(n * p * (1 - p));
  json j = flight_spec("enu", D, n);
  for (auto& s : j["sensors"]) s["max_range_m"] = 1;  // no plots: only the traffic
  const Simulation sim = simulate(parse_scenario(j), 21);
  for (double t : {0.0, D / 2, D - 1e-6}) {
    const auto airborne = std::count_if(sim.targets.begin(), sim.targets.end(), [&](const TargetTruth& f) {
      return f.departure_s <= t && t <= f.departure_s + f.flight_duration_s;
    });
    EXPECT_NEAR(static_cast<double>(airborne), mean, 5 * sd) << "t = " << t;
  }
  for (const TargetTruth& f : sim.targets) {
    EXPECT_GE(f.departure_s, -f.flight_duration_s);
    EXPECT_LT(f.departure_s, D);
    EXPECT_EQ(f.start_s, std::max(f.departure_s, 0.0));
    EXPECT_EQ(f.end_s, std::min(f.departure_s + f.flight_duration_s, D));
  }
}

TEST(FlightMotion, EveryPlotIsOfAnAirborneTargetAndAtItsExactPosition) {
  const Simulation sim = simulate(parse_scenario(flight_spec()), 31);
  ASSERT_GT(sim.dataset.plots.size(), 1000u);
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
    const PlotTruth& pt = sim.truth[k];
    const TargetTruth& f = sim.targets[static_cast<std::size_t>(sim.dataset.plots[k].target)];
    ASSERT_GE(pt.time_s, f.departure_s);
    ASSERT_LE(pt.time_s, f.departure_s + f.flight_duration_s);
    ASSERT_GE(pt.time_s, 0.0);
    ASSERT_LT(pt.time_s, 3600.0);
    const Vec3 x = f.position(pt.time_s);  // the core's conversions: the simulator's are the same
    ASSERT_EQ(x.x(), pt.position.x());
    ASSERT_EQ(x.y(), pt.position.y());
    ASSERT_EQ(x.z(), pt.position.z());
    ASSERT_LE(pt.polar.range_m, 250000.0);
  }
}

TEST(FlightMotion, TheRangePreCheckDropsNoPlot) {
  // With Pd 1 and no outliers, the plots are exactly the (sensor, scan, alive target) within
  // max_range_m and above the horizon, counted here from TargetTruth::position alone.
  json j = flight_spec("wgs84", 1800, 60);
  for (auto& s : j["sensors"]) s["detection_probability"] = 1.0, s["max_range_m"] = 180000;
  j["targets"][0]["start"] = {{"x_m", {-600000, 600000}}, {"y_m", {-600000, 600000}}};
  const Simulation sim = simulate(parse_scenario(j), 41);
  const auto placements = sim.dataset.placements();
  long expected = 0, beyond = 0;
  for (std::size_t i = 0; i < placements.size(); ++i) {
    const double period = j["sensors"][i]["scan_period_s"].get<double>();
    for (long k = 0; sim.scan_phase_s[i] + static_cast<double>(k) * period < 1800; ++k)
      for (const TargetTruth& f : sim.targets) {
        const double t = sim.scan_phase_s[i] + static_cast<double>(k) * period;
        if (t < f.start_s || t > f.end_s) continue;
        const Polar p = true_polar(placements[i], 3, f.position(t));
        if (p.range_m <= 180000 && p.elevation_deg >= 0) ++expected;
        if (p.range_m > 180000) ++beyond;
      }
  }
  EXPECT_GT(beyond, 1000);  // the check had something to do
  EXPECT_EQ(static_cast<long>(sim.dataset.plots.size()), expected);
}

TEST(FlightMotion, SameSeedSamePlots) {
  const ScenarioSpec s = parse_scenario(flight_spec());
  const Simulation a = simulate(s, 51), b = simulate(s, 51), c = simulate(s, 52);
  test_support::expect_same_plots(a.dataset.plots, b.dataset.plots);
  if (HasFatalFailure()) return;
  const bool differs = a.dataset.plots.size() != c.dataset.plots.size() ||
                      a.dataset.plots[0].range_m != c.dataset.plots[0].range_m;
  EXPECT_TRUE(differs);
}

TEST(FlightMotion, SizeEstimateBoundsThePlots) {
  // Each flight is alive at most min(T_max, D) seconds: at most ⌊that / period⌋ + 1 scans a sensor.
  const ScenarioSpec s = parse_scenario(flight_spec("wgs84", 3600, 40));
  const double bound = 40 * ((std::floor(3600 / 5.0) + 1) + (std::floor(3600 / 8.0) + 1) + (std::floor(3600 / 12.0) + 1));
  const SizeEstimate e = estimate_size(s);
  EXPECT_EQ(e.plots, bound);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) EXPECT_LE(static_cast<double>(simulate(s, seed).dataset.plots.size()), e.plots);
  const ScenarioSpec longer = parse_scenario(flight_spec("wgs84", 86400, 40));
  EXPECT_EQ(estimate_size(longer).plots, 40 * ((std::floor(7200 / 5.0) + 1) + (std::floor(7200 / 8.0) + 1) +
                                               (std::floor(7200 / 12.0) + 1)));
  try {
    check_size(s, 1000);
    FAIL() << "no size error";
  } catch (const InputError& err) {
    EXPECT_EQ(err.field(), "duration_s") << err.what();  // the window is the whole scenario
  }
}

TEST(FlightMotion, PathSegmentsAreBoundedBeforeAnythingIsDrawn) {
  json j = flight_spec();
  j["targets"][0]["flight"]["leg_s"] = 0.001;
  j["targets"][0]["count"] = 2000;
  const ScenarioSpec s = parse_scenario(j, "spec.json");
  try {
    simulate(s, 1);
    FAIL() << "no size error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "targets[0].flight.leg_s") << e.what();
  }
}

// ------------------------------------------------------------------------------------------------
// Parsing

TEST(FlightMotion, StrictFields) {
  auto with = [](const std::function<void(json&)>& f) {
    json j = flight_spec();
    f(j);
    return j;
  };
  auto g = [](json& j) -> json& { return j["targets"][0]; };
  expect_field_error(with([&](json& j) { g(j)["flight"]["colour"] = 1; }), "targets[0].flight.colour", "unknown key");
  expect_field_error(with([&](json& j) { g(j)["flight"]["duration_s"] = "long"; }), "targets[0].flight.duration_s", "expected");
  expect_field_error(with([&](json& j) { g(j)["flight"]["duration_s"] = -5; }), "targets[0].flight.duration_s", "> 0");
  expect_field_error(with([&](json& j) { g(j)["flight"]["duration_s"] = 1e9; }), "targets[0].flight.duration_s", "plausible range");
  expect_field_error(with([&](json& j) { g(j)["flight"]["descent_mps"] = 0; }), "targets[0].flight.descent_mps", "> 0");
  expect_field_error(with([&](json& j) { g(j)["flight"]["leg_s"] = json::array({0, 10}); }), "targets[0].flight.leg_s", "> 0");
  expect_field_error(with([&](json& j) { g(j)["flight"]["turn_deg"] = -1; }), "targets[0].flight.turn_deg", ">= 0");
  expect_field_error(with([&](json& j) { g(j)["flight"]["low_altitude_m"] = 8000; }), "targets[0].altitude_m", "below");
  expect_field_error(with([&](json& j) { g(j)["flight"] = 3; }), "targets[0].flight", "expected");
  expect_field_error(with([&](json& j) { g(j).erase("climb_mps"); }), "targets[0].climb_mps", "missing");
  expect_field_error(with([&](json& j) { g(j)["climb_mps"] = json::array({0, 10}); }), "targets[0].climb_mps", "> 0");
  expect_field_error(with([&](json& j) { g(j).erase("turn_rate_deg_s"); }), "targets[0].turn_rate_deg_s", "missing");
  expect_field_error(with([&](json& j) { g(j)["turn_rate_deg_s"] = json::array({-1, 1}); }), "targets[0].turn_rate_deg_s", "0");
  expect_field_error(with([&](json& j) { g(j)["turn_rate_deg_s"] = {{"plus_minus", {0, 1}}}; }), "targets[0].turn_rate_deg_s", "0");
  expect_field_error(with([&](json& j) { g(j)["speed_mps"] = 0; }), "targets[0].speed_mps", "> 0");
  expect_field_error(with([&](json& j) { g(j)["start_s"] = 10; }), "targets[0].start_s", "not used by motion 'flight'");
  expect_field_error(with([&](json& j) { g(j)["end_s"] = 10; }), "targets[0].end_s", "not used by motion 'flight'");
  expect_field_error(with([&](json& j) { g(j)["waypoints"] = json::array(); }), "targets[0].waypoints", "only used");
  expect_field_error(with([&](json& j) { g(j)["motion"] = "constant_velocity"; g(j).erase("turn_rate_deg_s"); }),
                     "targets[0].flight", "only used by motion 'flight'");
  json flat = flight_spec("enu");
  flat["dimension"] = 2;
  for (auto& s : flat["sensors"]) s.erase("measurement"), s["site"] = json::array({s["site"][0], s["site"][1]});
  expect_field_error(flat, "targets[0].motion", "dimension 3");
  // The defaults are the documented ones, and the canonical JSON parses back to the same spec.
  json j = flight_spec();
  g(j).erase("flight");
  const ScenarioSpec s = parse_scenario(j);
  const FlightSpec& f = s.targets[0].flight;
  EXPECT_EQ(f.duration_s.min_value(), 1200.0);
  EXPECT_EQ(f.duration_s.max_value(), 7200.0);
  EXPECT_EQ(f.low_altitude_m.max_value(), 1000.0);
  EXPECT_EQ(to_json(parse_scenario(to_json(s))), to_json(s));
}

TEST(FlightMotion, ErrorsNameTheLine) {
  const auto path = regbench::test_support::scratch_path("flight_line.json");
  json j = flight_spec();
  j["targets"][0]["flight"]["descent_mps"] = -3;
  {
    std::ofstream out(path);
    out << j.dump(1) << "\n";
  }
  long line = 0;
  {
    std::ifstream in(path);
    std::string text;
    for (long n = 1; std::getline(in, text); ++n)
      if (text.find("\"descent_mps\"") != std::string::npos) line = n;
  }
  try {
    load_scenario(path.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.field(), "targets[0].flight.descent_mps");
    EXPECT_EQ(e.line(), line) << e.what();
  }
  std::filesystem::remove(path);
}

// ------------------------------------------------------------------------------------------------
// The presets

TEST(NetworkPresets, ParseWithTheStatedLayoutAndSize) {
  for (const char* name : {"network-hour", "network-day"}) {
    SCOPED_TRACE(name);
    const ScenarioSpec s = load_preset(name);
    EXPECT_EQ(s.frame, FrameKind::kWgs84);
    EXPECT_GE(s.sensors.size(), 10u);
    EXPECT_LE(s.sensors.size(), 12u);
    int gains = 0, clocks = 0;
    for (const SensorSpec& ss : s.sensors) {
      EXPECT_TRUE(ss.sensor.measures_height());
      EXPECT_GE(ss.scan_period_s, 4.0);
      EXPECT_LE(ss.scan_period_s, 12.0);
      EXPECT_GE(ss.detection_probability, 0.9);
      EXPECT_LE(ss.detection_probability, 0.97);
      EXPECT_EQ(ss.max_range_m, 463000.0);
      gains += ss.sensor.is_free(BiasComponent::kRangeGain);
      clocks += ss.sensor.is_free(BiasComponent::kTime);
    }
    EXPECT_GE(gains, 2);
    EXPECT_GE(clocks, 2);
    for (const TargetGroupSpec& g : s.targets) EXPECT_EQ(g.motion, Motion::kFlight);
    EXPECT_EQ(s.run.at("trials"), 1);
  }
  // Both presets pass the default limit before the trial: a flight group's plot bound (every
  // sensor sees every flight throughout) is above what a day holds (10-20 M) and is left to the
  // simulator's own count; the day's scans and path segments are within the limit.
  const SizeEstimate hour = estimate_size(load_preset("network-hour"));
  EXPECT_GE(hour.plots, 5e5);
  EXPECT_LE(hour.plots, kDefaultMaxPlots);
  const SizeEstimate day = estimate_size(load_preset("network-day"));
  EXPECT_GE(day.plots, 2e7);
  EXPECT_NO_THROW(check_size(load_preset("network-day")));
  // The simulator's own count stops a trial at the limit, naming the flight group.
  try {
    simulate(load_preset("network-hour"), 1, 50000);
    ADD_FAILURE() << "no limit";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "targets[0].count");
    EXPECT_NE(std::string(e.what()).find("more than 50000 plots"), std::string::npos) << e.what();
  }
}

TEST(NetworkPresets, HourHoldsHalfAMillionPlotsOfAFewHundredAircraft) {
  const ScenarioSpec s = load_preset("network-hour");
  const auto t0 = std::chrono::steady_clock::now();
  const Simulation sim = simulate(s, derive_seed(1, 0, 0));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 10.0);
  EXPECT_GE(sim.dataset.plots.size(), 350000u);
  EXPECT_LE(sim.dataset.plots.size(), 700000u);
  for (double t : {0.0, 3599.0}) {
    const auto airborne = std::count_if(sim.targets.begin(), sim.targets.end(), [&](const TargetTruth& f) {
      return f.start_s <= t && t <= f.end_s;
    });
    EXPECT_GE(airborne, 200) << t;
    EXPECT_LE(airborne, 600) << t;
  }
  for (int n : sim.plots_per_sensor()) EXPECT_GT(n, 10000);
}

TEST(FlightMotion, TruthTrajectoryDifferentiatesTheFlightsParameters) {
  // Flat frame: x = start + v·R(ψ0)·g(τ), so ∂x/∂(start x, y) are the unit vectors, ∂x/∂v = (x − start)/v
  // horizontally, and the altitude depends on low altitude, climb, cruise and descent only.
  for (const TargetTruth& f : whole_flights(16)) {
    const LocalTrajectory tr = truth_trajectory(f);
    ASSERT_EQ(tr.num_parameters, 8);
    for (double tau : {0.1 * f.flight_duration_s, 0.5 * f.flight_duration_s, 0.9 * f.flight_duration_s}) {
      Vec3 x, v;
      Eigen::MatrixXd d;
      tr.at(f.departure_s + tau, &x, &v, &d);
      EXPECT_EQ(x, f.position(f.departure_s + tau));
      EXPECT_NEAR(d(0, 0), 1.0, 1e-6);
      EXPECT_NEAR(d(1, 1), 1.0, 1e-6);
      EXPECT_NEAR(d(0, 3), (x.x() - f.start.x()) / f.speed_mps, 1e-3);
      EXPECT_NEAR(std::hypot(v.x(), v.y()), f.speed_mps, 1e-3 * f.speed_mps);
      double vertical = 0.0;
      for (int k : {2, 5, 6, 7}) vertical += std::abs(d(2, k));
      EXPECT_GT(vertical, 0.5);  // the altitude follows one of its four parameters
      for (int k : {0, 1, 3, 4}) EXPECT_NEAR(d(2, k), 0.0, 1e-9);
    }
  }
}
