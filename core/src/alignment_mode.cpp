// align(): the choice between the spline alignment (alignment.hpp) and the short-track alignment
// (short_track_alignment.hpp), per target in auto mode, and the merge of both into one AlignedData.
// Auto: spline for a target that two sensors see with spline_min_plots plots sharing a window;
// short-track for the others; back to spline for a target the short-track alignment cannot use
// (no window with two sensors, no velocity), so that data the spline alignment handled before
// (two plots per sensor far apart in time, say) keeps its epochs.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "regbench/core/alignment.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/short_track_alignment.hpp"

namespace regbench {
namespace {

// Auto: a target goes to the spline alignment when at least two sensors have spline_min_plots or
// more plots of it whose spans share a window of positive length (the latest first plot before
// the earliest last plot of some pair).
bool fit_for_splines(const std::vector<std::vector<double>>& times_by_sensor, int min_plots) {
  std::vector<std::pair<double, double>> spans;
  for (const auto& t : times_by_sensor)
    if (static_cast<int>(t.size()) >= min_plots) spans.push_back({*std::min_element(t.begin(), t.end()), *std::max_element(t.begin(), t.end())});
  for (std::size_t a = 0; a < spans.size(); ++a)
    for (std::size_t b = a + 1; b < spans.size(); ++b)
      if (std::max(spans[a].first, spans[b].first) < std::min(spans[a].second, spans[b].second)) return true;
  return false;
}

// Appends b's epochs, windows and notes to a (window indices and first epochs shifted).
void append(AlignedData& a, AlignedData b) {
  const int epoch0 = a.num_epochs(), window0 = static_cast<int>(a.windows.size());
  if (a.propagation_sigma_m.empty()) a.propagation_sigma_m.assign(static_cast<std::size_t>(epoch0), 0.0);
  if (b.propagation_sigma_m.empty()) b.propagation_sigma_m.assign(static_cast<std::size_t>(b.num_epochs()), 0.0);
  auto cat = [](auto& x, const auto& y) { x.insert(x.end(), y.begin(), y.end()); };
  cat(a.time_s, b.time_s);
  for (int w : b.window) a.window.push_back(w + window0);
  cat(a.owner, b.owner);
  cat(a.num_present, b.num_present);
  cat(a.info_weight, b.info_weight);
  cat(a.propagation_sigma_m, b.propagation_sigma_m);
  for (std::size_t i = 0; i < a.sensors.size(); ++i) {
    SensorSamples& x = a.sensors[i];
    const SensorSamples& y = b.sensors[i];
    cat(x.range_m, y.range_m), cat(x.azimuth_deg, y.azimuth_deg), cat(x.elevation_deg, y.elevation_deg);
    cat(x.height_m, y.height_m);
    cat(x.sin_az, y.sin_az), cat(x.cos_az, y.cos_az), cat(x.sin_el, y.sin_el), cat(x.cos_el, y.cos_el);
    cat(x.present, y.present);
  }
  for (TargetWindow w : b.windows) {
    w.first_epoch += epoch0;
    a.windows.push_back(std::move(w));
  }
  for (auto& s : b.splines) a.splines.push_back(std::move(s));
  cat(a.notes, b.notes);
}

Dataset with_targets(const Dataset& data, const std::set<int>& targets) {
  Dataset d = data;
  d.plots.clear();
  for (const Plot& p : data.plots)
    if (targets.count(p.target)) d.plots.push_back(p);
  return d;
}

}  // namespace

AlignedData align(const Dataset& data, const AlignmentOptions& options) {
  if (options.mode == AlignmentMode::kSpline) {
    AlignedData a = align_splines(data, options);
    a.notes.insert(a.notes.begin(), "alignment: spline (by option)");
    return a;
  }
  if (options.mode == AlignmentMode::kShortTrack) {
    AlignedData a = align_short_tracks(data, options);
    a.notes.insert(a.notes.begin(), "alignment: short-track (by option)");
    return a;
  }
  const int n = static_cast<int>(data.sensors.size());
  std::map<int, std::vector<std::vector<double>>> times;
  for (const Plot& p : data.plots) {
    auto& t = times[p.target];
    if (t.empty()) t.resize(static_cast<std::size_t>(n));
    t[static_cast<std::size_t>(p.sensor)].push_back(p.time_s);
  }
  std::set<int> spline_targets;
  std::vector<int> short_targets;
  for (const auto& [target, t] : times) {
    if (fit_for_splines(t, std::max(2, options.spline_min_plots)))
      spline_targets.insert(target);
    else
      short_targets.push_back(target);
  }
  // Every target fit for splines (or none seen at all): exactly the spline alignment.
  if (short_targets.empty()) return align_splines(data, options);
  // The others go to the short-track alignment; a target it cannot use (one sensor per window, no
  // velocity) goes back to the spline alignment, which may still pair its plots.
  AlignedData b;
  try {
    b = align_short_tracks(data, options, &short_targets);
  } catch (const InputError&) {
    return align_splines(data, options);  // nothing short-track: exactly the spline alignment
  }
  std::set<int> kept;
  for (const TargetWindow& w : b.windows) kept.insert(w.target);
  std::size_t back = 0;
  for (int t : short_targets) {
    int seen = 0;
    for (const auto& tt : times[t]) seen += tt.empty() ? 0 : 1;
    if (!kept.count(t) && seen >= 2) spline_targets.insert(t), ++back;
  }
  std::ostringstream why;
  why << "alignment: auto: " << kept.size() << " target(s) without two sensors of >= "
      << std::max(2, options.spline_min_plots) << " plots sharing a window -> short-track; "
      << spline_targets.size() << " -> spline (" << back
      << " of them because the short-track alignment could not use them)";
  if (spline_targets.empty()) {
    b.notes.insert(b.notes.begin(), why.str());
    return b;
  }
  AlignedData a;
  try {
    a = align_splines(with_targets(data, spline_targets), options);
  } catch (const InputError&) {
    b.notes.insert(b.notes.begin(), why.str() + "; the spline alignment found no epoch for them either");
    return b;
  }
  append(a, std::move(b));
  a.mode_used = "mixed";
  a.notes.insert(a.notes.begin(), why.str());
  return a;
}

}  // namespace regbench
