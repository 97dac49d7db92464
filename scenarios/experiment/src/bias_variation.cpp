#include "regbench/scenarios/experiment/bias_variation.hpp"

#include <algorithm>
#include <cmath>

#include "regbench/core/units.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::scenarios {

double ComponentVariation::deterministic(double t) const {
  double v = t >= step_time_s ? step_size : 0.0;
  if (daily_amplitude != 0.0) v += daily_amplitude * std::sin(2.0 * kPi * t / daily_period_s + deg_to_rad(daily_phase_deg));
  return v;
}

bool BiasTrack::any() const {
  return std::any_of(component.begin(), component.end(), [](const ComponentVariation& v) { return v.any(); });
}

double BiasTrack::at_scan(BiasComponent c, long k, double t) const {
  const ComponentVariation& v = component[static_cast<int>(c)];
  if (!v.any()) return 0.0;
  const double w = v.walk.empty() ? 0.0 : v.walk[static_cast<std::size_t>(std::clamp<long>(k, 0, static_cast<long>(v.walk.size()) - 1))];
  return w + v.deterministic(t);
}

double BiasTrack::at(BiasComponent c, double t) const {
  const ComponentVariation& v = component[static_cast<int>(c)];
  if (!v.any()) return 0.0;
  double w = 0.0;
  if (!v.walk.empty()) {
    const double u = std::clamp((t - scan_phase_s) / scan_period_s, 0.0, static_cast<double>(v.walk.size() - 1));
    const auto k = static_cast<std::size_t>(std::floor(u));
    const double f = u - static_cast<double>(k);
    w = k + 1 < v.walk.size() ? (1.0 - f) * v.walk[k] + f * v.walk[k + 1] : v.walk[k];
  }
  return w + v.deterministic(t);
}

namespace {

// The engine of sensor i, component c (bias_variation.hpp): independent of the main stream.
Rng variation_engine(std::uint64_t trial_seed, int sensor, BiasComponent c) {
  const std::uint64_t stream = 8ULL * static_cast<std::uint64_t>(sensor) + static_cast<std::uint64_t>(c);
  return Rng(splitmix64(trial_seed ^ 0xB1A5D21F7E3C9A55ULL ^ splitmix64(stream)));
}

// The walk at the scan times t_k = phase + k·period < duration: w(t_0) ~ N(0, q² t_0), then
// independent increments N(0, q² period).
std::vector<double> draw_walk(double q, double phase, double period, double duration, Rng& rng) {
  std::vector<double> w;
  double value = 0.0, previous = 0.0;
  for (long k = 0;; ++k) {
    const double t = phase + static_cast<double>(k) * period;
    if (t >= duration) break;
    value += q * std::sqrt(t - previous) * standard_normal(rng);
    previous = t;
    w.push_back(value);
  }
  return w;
}

}  // namespace

BiasTrack realise_bias_track(const SensorSpec& spec, int sensor, double scan_phase_s, double duration_s,
                             int dimension, std::uint64_t trial_seed) {
  BiasTrack track;
  track.scan_phase_s = scan_phase_s;
  track.scan_period_s = spec.scan_period_s;
  if (spec.sensor.reference) return track;
  for (BiasComponent c : kAllBiasComponents) {
    const BiasVariationSpec& vs = spec.variation_of(c);
    if (!vs.any() || (dimension == 2 && c == BiasComponent::kElevation)) continue;
    Rng rng = variation_engine(trial_seed, sensor, c);
    ComponentVariation& v = track.component[static_cast<int>(c)];
    v.drift_rate = draw(vs.drift_rate, rng);
    v.step_size = draw(vs.step_size, rng);
    v.step_time_s = draw(vs.step_time_s, rng);
    v.daily_amplitude = draw(vs.daily_amplitude, rng);
    v.daily_phase_deg = draw(vs.daily_phase_deg, rng);
    v.daily_period_s = vs.daily_period_s;
    if (v.drift_rate > 0.0) v.walk = draw_walk(v.drift_rate, scan_phase_s, spec.scan_period_s, duration_s, rng);
  }
  return track;
}

nlohmann::json track_to_json(const BiasTrack& track, const SensorBias& constant, double duration_s, int samples) {
  nlohmann::json j = nlohmann::json::object();
  const long scans = std::max(1L, static_cast<long>(std::ceil((duration_s - track.scan_phase_s) / track.scan_period_s)));
  const long stride = std::max(1L, (scans + samples - 1) / std::max(1, samples));
  for (BiasComponent c : kAllBiasComponents) {
    const ComponentVariation& v = track.component[static_cast<int>(c)];
    if (!v.any()) continue;
    nlohmann::json times = nlohmann::json::array(), values = nlohmann::json::array();
    for (long k = 0; k < scans; k += stride) {
      const double t = track.scan_phase_s + static_cast<double>(k) * track.scan_period_s;
      times.push_back(t);
      values.push_back(constant[c] + track.at_scan(c, k, t));
    }
    j[std::string(component_field(c))] = {
        {"constant", constant[c]},
        {"drift_rate", v.drift_rate},
        {"step", {{"size", v.step_size}, {"time_s", v.step_time_s}}},
        {"daily", {{"amplitude", v.daily_amplitude}, {"phase_deg", v.daily_phase_deg}, {"period_s", v.daily_period_s}}},
        {"series", {{"note", "b(t) = constant + walk + step + sinusoid at the sensor's scans k = 0, stride, "
                              "2 stride, ... (exact at those times; the walk is linear between scans)"},
                    {"stride", stride}, {"time_s", times}, {"value", values}}}};
  }
  return j;
}

}  // namespace regbench::scenarios
