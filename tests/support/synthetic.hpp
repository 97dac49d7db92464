#pragma once
// Small synthetic problems for the tests, written without the scenario library so that core tests
// depend on core only: radars at given sites, straight-line targets, scans at a period and phase,
// plots made from the truth through the core's forward model (measurement_model.hpp) with a given bias and Gaussian noise.
#include <cmath>
#include <random>
#include <vector>

#include "regbench/core/regbench.hpp"

namespace regbench::synth {

struct SyntheticTarget {
  Vec3 start;     // common-frame position at t = 0 (m)
  Vec3 velocity;  // m/s
};

struct SyntheticSpec {
  int dimension = 2;
  // WGS-84: sensors' sites geodetic, targets in the common ENU frame at the first site; a
  // range–azimuth–height sensor's height is then the target's exact geodetic height (GeographicLib).
  FrameKind frame = FrameKind::kFlatEnu;
  std::vector<Sensor> sensors;
  std::vector<SensorBias> truth;  // per sensor
  std::vector<SyntheticTarget> targets;
  std::vector<double> period_s;   // per sensor (default 10 s)
  std::vector<double> phase_s;    // per sensor (default 0)
  double duration_s = 1000.0;
  double noise_scale = 0.0;       // 0: noise-free; 1: the sensors' sigmas
  unsigned long seed = 1;
};

inline Dataset make_dataset(const SyntheticSpec& spec) {
  Dataset d;
  d.dimension = spec.dimension;
  d.frame = spec.frame;
  d.sensors = spec.sensors;
  const auto placements = d.placements();
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (std::size_t i = 0; i < spec.sensors.size(); ++i) {
    const double period = i < spec.period_s.size() ? spec.period_s[i] : 10.0;
    const double phase = i < spec.phase_s.size() ? spec.phase_s[i] : 0.0;
    const SensorBias& b = spec.truth[i];
    const Sensor& s = spec.sensors[i];
    for (std::size_t t = 0; t < spec.targets.size(); ++t) {
      for (double tt = phase; tt <= spec.duration_s + 1e-9; tt += period) {
        Vec3 x = spec.targets[t].start + tt * spec.targets[t].velocity;
        if (spec.dimension == 2) x.z() = 0.0;
        const Polar z = biased_polar(true_polar(placements[i], spec.dimension, x), b.value.data(), spec.dimension);
        Plot plot;
        plot.sensor = static_cast<int>(i);
        plot.target = static_cast<int>(t);
        plot.time_s = tt + b.time_s();
        plot.range_m = z.range_m + spec.noise_scale * s.sigma.range_m * gauss(rng);
        plot.azimuth_deg = wrap_deg_360(z.azimuth_deg + spec.noise_scale * s.sigma.azimuth_deg * gauss(rng));
        plot.elevation_deg =
            spec.dimension == 3 ? z.elevation_deg + spec.noise_scale * s.sigma.elevation_deg * gauss(rng) : 0.0;
        if (spec.dimension == 3 && s.measures_height()) {
          const double h = spec.frame == FrameKind::kWgs84
                               ? common_enu_to_geodetic(spec.sensors.front().site.geodetic, x).height_m
                               : x.z();
          plot.elevation_deg = 0.0;
          plot.height_m = h + spec.noise_scale * s.sigma.height_m * gauss(rng);
        }
        d.plots.push_back(plot);
      }
    }
  }
  return d;
}

inline Sensor radar(const std::string& id, Vec3 site, double sigma_r = 50.0, double sigma_az = 0.1,
                    double sigma_el = 0.1) {
  Sensor s;
  s.id = id;
  s.site.enu = site;
  s.sigma = {sigma_r, sigma_az, sigma_el};
  return s;
}

// Two radars 100 km apart (A at the origin, B 100 km east), one target crossing the baseline
// north-south at 200 m/s, 100 scans of 10 s: the standard crossing geometry (the `crossing` preset's).
inline SyntheticSpec crossing_spec(double noise_scale, unsigned long seed) {
  SyntheticSpec s;
  s.dimension = 2;
  s.sensors = {radar("A", {0, 0, 0}), radar("B", {100e3, 0, 0})};
  s.truth.resize(2);
  s.truth[0][BiasComponent::kRange] = 300.0;
  s.truth[0][BiasComponent::kAzimuth] = 0.5;
  s.truth[1][BiasComponent::kRange] = -200.0;
  s.truth[1][BiasComponent::kAzimuth] = -0.3;
  s.targets = {{{50e3, -100e3, 0}, {0, 200, 0}}};
  s.duration_s = 990.0;
  s.noise_scale = noise_scale;
  s.seed = seed;
  return s;
}

// Three radars, the first a reference, two crossing targets: a well-posed noise-free problem with a
// unique answer, used by the conformance suite.
inline SyntheticSpec conformance_spec() {
  SyntheticSpec s;
  s.dimension = 2;
  s.sensors = {radar("REF", {0, 0, 0}, 30.0, 0.05), radar("B", {80e3, 10e3, 0}),
               radar("C", {30e3, 90e3, 0})};
  s.sensors[0].reference = true;
  s.truth.resize(3);
  s.truth[1][BiasComponent::kRange] = 180.0;
  s.truth[1][BiasComponent::kAzimuth] = 0.6;
  s.truth[2][BiasComponent::kRange] = -250.0;
  s.truth[2][BiasComponent::kAzimuth] = -0.45;
  s.targets = {{{40e3, -60e3, 0}, {0, 220, 0}}, {{-50e3, 40e3, 0}, {230, 0, 0}}};
  s.duration_s = 600.0;
  return s;
}

// The crossing geometry, asynchronous (scans of 5 s and 8 s, B 3 s late), the track off the
// midpoint and 5° off the perpendicular (through the midpoint at right angles the clock offset is
// not observable at all), σ = 10 m, 0.02°, B's range gain and clock offset free (truth 2e-4, 0.8 s).
inline SyntheticSpec gain_clock_crossing_spec(unsigned long seed) {
  SyntheticSpec s = crossing_spec(1.0, seed);
  s.period_s = {5.0, 8.0};
  s.phase_s = {0.0, 3.0};
  const double heading = 5.0 * M_PI / 180.0;
  s.targets = {{{45e3, -100e3, 0}, {200.0 * std::sin(heading), 200.0 * std::cos(heading), 0}}};
  for (auto& sensor : s.sensors) sensor.sigma = {10.0, 0.02, 0.02};
  Sensor& b = s.sensors[1];
  b.free[static_cast<int>(BiasComponent::kRangeGain)] = true;
  b.free[static_cast<int>(BiasComponent::kTime)] = true;
  b.bounds[static_cast<int>(BiasComponent::kTime)] = {-4.0, 4.0};
  s.truth[1][BiasComponent::kRangeGain] = 2e-4;
  s.truth[1][BiasComponent::kTime] = 0.8;
  return s;
}

}  // namespace regbench::synth
