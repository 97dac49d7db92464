// Altitude-aided sensors in the scenario library: the simulator's heights are the targets' exact
// geodetic heights plus N(0, σ_h) noise (a chi-square interval on the normalised errors), the
// readers' rules for SENSORS.json, PLOTS.csv and scenario specs (errors name file, line and field).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

using namespace regbench;
using namespace regbench::scenarios;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// n normalised errors e = (h − h_true)/σ_h: their mean within ±4/√n and Σe² within the χ²_n
// interval n ± 4√(2n) (both ±4σ).
TEST(AltitudeScenarios, SimulatedHeightsAreGeodeticHeightsWithSigmaHNoise) {
  const ScenarioSpec spec = load_preset("ssr-3d");
  const Simulation sim = simulate(spec, derive_seed(3, 0, 0));
  const Geodetic origin = spec.origin;
  double sum = 0.0, sum2 = 0.0;
  long n = 0;
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
    const Plot& p = sim.dataset.plots[k];
    const Sensor& s = sim.dataset.sensors[static_cast<std::size_t>(p.sensor)];
    ASSERT_TRUE(s.measures_height());
    ASSERT_TRUE(std::isfinite(p.height_m)) << k;
    const double truth = common_enu_to_geodetic(origin, sim.truth[k].position).height_m;
    const double e = (p.height_m - truth) / s.sigma.height_m;
    sum += e;
    sum2 += e * e;
    ++n;
  }
  ASSERT_GT(n, 500);
  EXPECT_LE(std::abs(sum / static_cast<double>(n)), 4.0 / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(sum2, static_cast<double>(n), 4.0 * std::sqrt(2.0 * static_cast<double>(n)));
  EXPECT_NO_THROW(Problem p(sim.dataset));
}

TEST(AltitudeScenarios, SpecRulesNameTheField) {
  nlohmann::json j = to_json(load_preset("ssr-3d"));
  nlohmann::json bad = j;
  bad["sensors"][1]["estimate"] = {"range", "azimuth", "elevation"};
  EXPECT_NE(error_of([&] { parse_scenario(bad, "s.json"); }).find("sensors[1].estimate"), std::string::npos)
      << error_of([&] { parse_scenario(bad, "s.json"); });
  bad = j;
  bad["sensors"][2]["bias"]["elevation_deg"] = 0.2;
  EXPECT_NE(error_of([&] { parse_scenario(bad, "s.json"); }).find("sensors[2].bias.elevation_deg"), std::string::npos)
      << error_of([&] { parse_scenario(bad, "s.json"); });
  bad = j;
  bad["sensors"][0]["measurement"] = "range_only";
  EXPECT_NE(error_of([&] { parse_scenario(bad, "s.json"); }).find("sensors[0].measurement"), std::string::npos)
      << error_of([&] { parse_scenario(bad, "s.json"); });
  bad = j;
  bad["sensors"][0]["sigma"]["height_m"] = -3;
  EXPECT_NE(error_of([&] { parse_scenario(bad, "s.json"); }).find("sensors[0].sigma.height_m"), std::string::npos)
      << error_of([&] { parse_scenario(bad, "s.json"); });
  // The canonical JSON reads back to the same spec.
  EXPECT_EQ(to_json(parse_scenario(j, "s.json")), j);
}

TEST(AltitudeScenarios, PlotsCsvHeightColumnRules) {
  Sensor a, b;
  a.id = "A";
  a.measurement = MeasurementKind::kSlantRangeAzimuthHeight;
  b.id = "B";
  const std::vector<Sensor> sensors = {a, b};
  {
    std::istringstream in("sensor,target,time_s,range_m,azimuth_deg,elevation_deg\nA,1,0,1000,10,1\n");
    const std::string e = error_of([&] { parse_plots_csv(in, "P.csv", sensors, 3); });
    EXPECT_NE(e.find("P.csv:1"), std::string::npos) << e;
    EXPECT_NE(e.find("height_m"), std::string::npos) << e;
  }
  {
    std::istringstream in("sensor,target,time_s,range_m,azimuth_deg,elevation_deg,height_m\nB,1,0,1000,10,1,\nA,1,0,1000,10,,\n");
    const std::string e = error_of([&] { parse_plots_csv(in, "P.csv", sensors, 3); });
    EXPECT_NE(e.find("P.csv:3"), std::string::npos) << e;
    EXPECT_NE(e.find("height_m"), std::string::npos) << e;
  }
  {
    std::istringstream in("sensor,target,time_s,range_m,azimuth_deg,elevation_deg,height_m\nB,1,0,1000,10,1,\nA,1,0,1000,10,,9000\n");
    const PlotsFile f = parse_plots_csv(in, "P.csv", sensors, 3);
    ASSERT_EQ(f.plots.size(), 2u);
    EXPECT_TRUE(std::isnan(f.plots[0].height_m));
    EXPECT_EQ(f.plots[1].height_m, 9000.0);
  }
  {  // An implausible height is an error naming it; an uninstrumented one a warning.
    std::istringstream in("sensor,target,time_s,range_m,azimuth_deg,height_m\nA,1,0,1000,10,1e9\n");
    const std::string e = error_of([&] { parse_plots_csv(in, "P.csv", {a, a}, 3); });
    EXPECT_NE(e.find("height_m"), std::string::npos) << e;
    std::istringstream in2("sensor,target,time_s,range_m,azimuth_deg,height_m\nA,1,0,1000,10,60000\n");
    EXPECT_EQ(parse_plots_csv(in2, "P.csv", {a, a}, 3).implausible.size(), 1u);
  }
}

TEST(AltitudeScenarios, SensorsJsonRules) {
  auto sensors = [](const std::string& sensor_b) {
    return nlohmann::json::parse(R"({"dimension": 3, "frame": "wgs84", "sensors": [
      {"id": "A", "site": {"lat_deg": 40, "lon_deg": -3}, "sigma": {"range_m": 50, "azimuth_deg": 0.05, "elevation_deg": 0.1}},
      )" + sensor_b + "]}");
  };
  const SensorsFile ok = parse_sensors_json(
      sensors(R"({"id": "B", "site": {"lat_deg": 41, "lon_deg": -2}, "measurement": "range_azimuth_height",
                  "earth_radius_factor": 1.3333, "sigma": {"range_m": 50, "azimuth_deg": 0.05, "height_m": 30}})"),
      "S.json");
  ASSERT_TRUE(ok.sensors[1].measures_height());
  EXPECT_EQ(ok.sensors[1].sigma.height_m, 30.0);
  EXPECT_EQ(ok.sensors[1].earth_radius_factor, 1.3333);
  EXPECT_FALSE(ok.sensors[1].is_free(BiasComponent::kElevation)) << "default estimate: range and azimuth";
  const std::string e = error_of([&] {
    parse_sensors_json(sensors(R"({"id": "B", "site": {"lat_deg": 41, "lon_deg": -2}, "measurement": "range_azimuth_height",
                                  "sigma": {"range_m": 50, "azimuth_deg": 0.05}, "estimate": ["range", "elevation"]})"),
                       "S.json");
  });
  EXPECT_NE(e.find("sensors[1].estimate"), std::string::npos) << e;
  const std::string e2 = error_of([&] {
    parse_sensors_json(sensors(R"({"id": "B", "site": {"lat_deg": 41, "lon_deg": -2},
                                  "sigma": {"range_m": 50, "azimuth_deg": 0.05, "elevation_deg": 0.1, "height_m": 20}})"),
                       "S.json");
  });
  EXPECT_NE(e2.find("sensors[1].sigma.height_m"), std::string::npos) << e2;
}
