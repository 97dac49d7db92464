#pragma once
// Synthetic problems for the benchmarks, built from the core alone (no scenario library), so that
// every size of the cost curves is exactly controlled:
//   - scaled_dataset(N, dim, M): N radars on a 60 km circle, straight targets at cruise altitude,
//     1 s scans with the sensors' phases staggered by 1/N s, so that after time alignment there are
//     about M epochs (each sensor keeps its own nodes: M ≈ N × scans per sensor) — the counters
//     report the actual M;
//   - crossing_like(): the `crossing` preset's geometry (2 radars 100 km apart, one track crossing the
//     baseline, 100 scans of 10 s, 2-D), like the `crossing` preset;
//   - network3d_like(): 4 radars on WGS-84 sites 100–250 km apart, 3-D, 6 targets at cruise
//     altitude, asynchronous 4/6/8/12 s scans, detection probability 0.95, like `network-3d`.
// Plots are made from the truth through the core's own geometry (local = R_iᵀ (x − o_i)), with
// measured = true + bias + noise (docs/conventions.md §4). Noise uses std::normal_distribution: benchmarks need
// reproducible sizes, not bit-identical data across standard libraries.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "regbench/core/regbench.hpp"

namespace regbench::bench {

struct Target {
  Vec3 start;     // common-frame position at t = 0 (m)
  Vec3 velocity;  // m/s
};

struct Synthetic {
  Dataset data;
  Biases truth;  // one per sensor
};

// Plots of every target in `targets` by every sensor, scans at phase_i + k·period_i in
// [0, duration_s], each detected with probability pd. A radar reports nothing almost straight above
// it (its cone of silence): a plot steeper than kMaxElevationDeg is dropped after its noise is
// drawn (the other plots keep theirs), which keeps every elevation inside the plausible ±90°.
constexpr double kMaxElevationDeg = 85.0;

inline void add_plots(Synthetic& s, const std::vector<Target>& targets,
                      const std::vector<double>& period_s, const std::vector<double>& phase_s,
                      double duration_s, double noise_scale, double pd, unsigned long seed) {
  const auto placements = s.data.placements();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int dim = s.data.dimension;
  for (std::size_t i = 0; i < s.data.sensors.size(); ++i) {
    const Sensor& sensor = s.data.sensors[i];
    const SensorBias& b = s.truth[i];
    for (std::size_t t = 0; t < targets.size(); ++t) {
      for (double tt = phase_s[i]; tt <= duration_s + 1e-9; tt += period_s[i]) {
        if (pd < 1.0 && u01(rng) > pd) continue;
        Vec3 x = targets[t].start + tt * targets[t].velocity;
        if (dim == 2) x.z() = 0.0;
        const Polar p = true_polar(placements[i], dim, x);
        const Polar z = biased_polar(p, b.value.data(), dim);
        Plot plot;
        plot.sensor = static_cast<int>(i);
        plot.target = static_cast<int>(t);
        plot.time_s = tt + b.time_s();
        plot.range_m = z.range_m + noise_scale * sensor.sigma.range_m * gauss(rng);
        plot.azimuth_deg = wrap_deg_360(z.azimuth_deg + noise_scale * sensor.sigma.azimuth_deg * gauss(rng));
        plot.elevation_deg = dim == 3 ? z.elevation_deg + noise_scale * sensor.sigma.elevation_deg * gauss(rng) : 0.0;
        if (p.elevation_deg > kMaxElevationDeg) continue;
        s.data.plots.push_back(plot);
      }
    }
  }
}

inline Sensor radar(const std::string& id, double sigma_r, double sigma_az, double sigma_el,
                    int dimension) {
  Sensor s;
  s.id = id;
  s.sigma = {sigma_r, sigma_az, sigma_el};
  s.free = {true, true, dimension == 3, false, false};
  return s;
}

// Biases of docs/conventions.md §7 magnitudes, alternating in sign from sensor to sensor.
inline SensorBias typical_bias(int i, int dimension) {
  SensorBias b;
  const double sign = i % 2 == 0 ? 1.0 : -1.0;
  b[BiasComponent::kRange] = sign * (150.0 + 40.0 * i);
  b[BiasComponent::kAzimuth] = -sign * (0.2 + 0.05 * i);
  if (dimension == 3) b[BiasComponent::kElevation] = sign * (0.1 + 0.02 * i);
  return b;
}

// N radars, dimension 2 or 3, about `epochs` aligned epochs (see the file comment).
inline Synthetic scaled(int num_sensors, int dimension, long epochs, unsigned long seed = 1) {
  Synthetic s;
  s.data.dimension = dimension;
  for (int i = 0; i < num_sensors; ++i) {
    Sensor r = radar(std::string(1, static_cast<char>('A' + i)), 50.0, 0.05, 0.05, dimension);
    const double a = 2.0 * kPi * i / num_sensors;
    r.site.enu = Vec3(60e3 * std::cos(a), 60e3 * std::sin(a), dimension == 3 ? 100.0 * i : 0.0);
    s.data.sensors.push_back(r);
    s.truth.push_back(typical_bias(i, dimension));
  }
  // Each sensor scans every target once a second: per target and sensor `scans` nodes.
  const long per_sensor = std::max(3L, epochs / num_sensors);
  const long scans = std::min(per_sensor, 1000L);
  const long num_targets = (per_sensor + scans - 1) / scans;
  std::vector<Target> targets;
  for (long t = 0; t < num_targets; ++t) {
    const double y = -50e3 + 100e3 * (static_cast<double>(t) + 0.5) / static_cast<double>(num_targets);
    targets.push_back({Vec3(-100e3, y, 9000.0), Vec3(200.0, 5.0, 0.0)});
  }
  std::vector<double> period(num_sensors, 1.0), phase(num_sensors);
  for (int i = 0; i < num_sensors; ++i) phase[i] = static_cast<double>(i) / num_sensors;
  // The last scan of every sensor falls inside [0, scans − 1 + 1) s.
  add_plots(s, targets, period, phase, static_cast<double>(scans) - 1.0 + 0.999, 1.0, 1.0, seed);
  return s;
}

// The crossing geometry of the `crossing` preset: A at the origin, B 100 km east, one
// target flying north across the baseline at 160 m/s, 100 scans of 10 s, B's phase 3.7 s, 2-D.
inline Synthetic crossing_like(unsigned long seed = 1, double noise_scale = 1.0) {
  Synthetic s;
  s.data.dimension = 2;
  Sensor a = radar("A", 50.0, 0.1, 0.1, 2), b = radar("B", 50.0, 0.1, 0.1, 2);
  b.site.enu = Vec3(100e3, 0, 0);
  s.data.sensors = {a, b};
  SensorBias ba, bb;
  ba[BiasComponent::kRange] = 250.0;
  ba[BiasComponent::kAzimuth] = 0.6;
  bb[BiasComponent::kRange] = -180.0;
  bb[BiasComponent::kAzimuth] = -0.35;
  s.truth = {ba, bb};
  add_plots(s, {{Vec3(50e3, -80e3, 0), Vec3(10.0, 160.0, 0)}}, {10.0, 10.0}, {0.0, 3.7}, 1000.0,
            noise_scale, 1.0, seed);
  return s;
}

// Like the `network-3d` preset: four en-route radars on WGS-84 sites, 3-D, Mode S noise, six
// targets at 7–11 km, asynchronous scans, Pd 0.95, 600 s. Range, azimuth and elevation free.
inline Synthetic network3d_like(unsigned long seed = 1, double noise_scale = 1.0) {
  Synthetic s;
  s.data.dimension = 3;
  s.data.frame = FrameKind::kWgs84;
  s.data.has_common_origin = true;
  s.data.common_origin = {47.2, 8.6, 0.0};
  const Geodetic sites[4] = {{47.0, 7.0, 500}, {47.8, 8.5, 900}, {46.5, 9.0, 1200}, {47.3, 10.2, 700}};
  for (int i = 0; i < 4; ++i) {
    Sensor r = radar(std::string(1, static_cast<char>('A' + i)), 50.0, 0.02, 0.05, 3);
    r.site.geodetic = sites[i];
    s.data.sensors.push_back(r);
    SensorBias b = typical_bias(i, 3);
    b[BiasComponent::kAzimuth] *= 0.8;
    s.truth.push_back(b);
  }
  std::vector<Target> targets;
  std::mt19937_64 rng(seed * 7919 + 1);
  std::uniform_real_distribution<double> ux(-100e3, 100e3), uy(-80e3, 80e3), uh(0, 2 * kPi),
      us(200, 250), ua(7000, 11000);
  for (int t = 0; t < 6; ++t) {
    const double h = uh(rng), v = us(rng);
    targets.push_back({Vec3(ux(rng), uy(rng), ua(rng)), Vec3(v * std::sin(h), v * std::cos(h), 0)});
  }
  add_plots(s, targets, {4, 6, 8, 12}, {0.5, 2.0, 3.0, 7.0}, 600.0, noise_scale, 0.95, seed);
  return s;
}

// Two radars 60 km apart, 3-D, one target per 1,000 scans of 1 s: about `epochs` aligned epochs
// (the ceres-ml target: 2 radars × 2,000 epochs).
inline Synthetic two_radars_3d(long epochs = 2000, unsigned long seed = 1) {
  return scaled(2, 3, epochs, seed);
}

}  // namespace regbench::bench
