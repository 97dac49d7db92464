#include "regbench/core/alignment.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/units.hpp"

namespace regbench {
namespace {

struct RawTrack {
  std::vector<double> t, r, az, el;
};

// Sorts one sensor's plots of one target by time, drops repeated time stamps, unwraps azimuth.
RawTrack make_track(std::vector<const Plot*> plots, int* dropped) {
  std::stable_sort(plots.begin(), plots.end(),
                   [](const Plot* a, const Plot* b) { return a->time_s < b->time_s; });
  RawTrack tr;
  for (const Plot* p : plots) {
    if (!tr.t.empty() && !(p->time_s > tr.t.back())) {
      ++*dropped;
      continue;
    }
    double az = p->azimuth_deg;
    if (!tr.az.empty()) az = tr.az.back() + wrap_deg_180(az - tr.az.back());
    tr.t.push_back(p->time_s);
    tr.r.push_back(p->range_m);
    tr.az.push_back(az);
    tr.el.push_back(p->elevation_deg);
  }
  return tr;
}

}  // namespace

AlignedData align(const Dataset& data, const AlignmentOptions& options) {
  const int n = static_cast<int>(data.sensors.size());
  AlignedData out;
  out.dimension = data.dimension;
  out.num_sensors = n;
  out.sensors.resize(n);

  // target → sensor → plots
  std::map<int, std::vector<std::vector<const Plot*>>> by_target;
  for (const Plot& p : data.plots) {
    auto& per_sensor = by_target[p.target];
    if (per_sensor.empty()) per_sensor.resize(n);
    per_sensor[p.sensor].push_back(&p);
  }

  struct Pending {
    double time;
    int owner;
  };
  std::ostringstream why_none;
  for (auto& [target, per_sensor] : by_target) {
    TargetWindow w;
    w.target = target;
    w.start_s = -INFINITY;
    w.end_s = INFINITY;
    std::vector<TrackSplines> splines(n);
    std::vector<std::vector<double>> nodes(n);
    int dropped = 0;
    for (int i = 0; i < n; ++i) {
      if (static_cast<int>(per_sensor[i].size()) < std::max(2, options.min_nodes)) continue;
      RawTrack tr = make_track(per_sensor[i], &dropped);
      if (static_cast<int>(tr.t.size()) < std::max(2, options.min_nodes)) continue;
      const Sensor& s = data.sensors[i];
      const bool time_free = s.is_free(BiasComponent::kTime);
      const double lo = time_free ? s.bound(BiasComponent::kTime).lower : 0.0;
      const double hi = time_free ? s.bound(BiasComponent::kTime).upper : 0.0;
      w.start_s = std::max(w.start_s, tr.t.front() - std::min(lo, 0.0));
      w.end_s = std::min(w.end_s, tr.t.back() - std::max(hi, 0.0));
      splines[i].active = true;
      splines[i].range_m = CubicSpline(tr.t, tr.r);
      splines[i].azimuth_deg = CubicSpline(tr.t, tr.az);
      splines[i].elevation_deg = CubicSpline(tr.t, tr.el);
      nodes[i] = std::move(tr.t);
      w.sensors.push_back(i);
    }
    if (dropped > 0)
      out.notes.push_back("target " + std::to_string(target) + ": " + std::to_string(dropped) +
                          " plot(s) with a repeated time stamp ignored");
    if (w.sensors.size() < 2 || !(w.start_s < w.end_s)) {
      std::string msg = "target " + std::to_string(target) + ": ";
      msg += w.sensors.size() < 2 ? "seen by fewer than two sensors"
                                  : "no time window shared by all sensors that see it";
      out.notes.push_back(msg + "; not used");
      why_none << "\n  " << msg;
      continue;
    }
    // Each sensor keeps its own nodes inside the window: M = Σ M_i epochs.
    std::vector<Pending> pending;
    for (int i : w.sensors)
      for (double t : nodes[i])
        if (t >= w.start_s && t <= w.end_s) pending.push_back({t, i});
    std::stable_sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) {
      return a.time < b.time || (a.time == b.time && a.owner < b.owner);
    });
    const int window_index = static_cast<int>(out.windows.size());
    w.first_epoch = out.num_epochs();
    int gap_dropped = 0;
    for (const Pending& e : pending) {
      std::vector<char> present(n, 0);
      int count = 0;
      for (int j : w.sensors) {
        const bool own = std::binary_search(nodes[j].begin(), nodes[j].end(), e.time);
        if (own || splines[j].range_m.gap_at(e.time) <= options.max_gap_s) {
          present[j] = 1;
          ++count;
        }
      }
      if (count < 2) {
        ++gap_dropped;
        continue;
      }
      out.time_s.push_back(e.time);
      out.window.push_back(window_index);
      out.owner.push_back(e.owner);
      out.num_present.push_back(count);
      out.info_weight.push_back(1.0 / count);
      for (int j = 0; j < n; ++j) {
        SensorSamples& s = out.sensors[j];
        double r = 0.0, az = 0.0, el = 0.0;
        if (present[j]) {
          r = splines[j].range_m.evaluate(e.time);
          az = splines[j].azimuth_deg.evaluate(e.time);
          el = data.dimension == 3 ? splines[j].elevation_deg.evaluate(e.time) : 0.0;
        }
        s.range_m.push_back(r);
        s.azimuth_deg.push_back(az);
        s.elevation_deg.push_back(el);
        s.sin_az.push_back(std::sin(deg_to_rad(az)));
        s.cos_az.push_back(std::cos(deg_to_rad(az)));
        s.sin_el.push_back(std::sin(deg_to_rad(el)));
        s.cos_el.push_back(std::cos(deg_to_rad(el)));
        s.present.push_back(present[j] ? 1.0 : 0.0);
      }
    }
    if (gap_dropped > 0)
      out.notes.push_back("target " + std::to_string(target) + ": " + std::to_string(gap_dropped) +
                          " epoch(s) dropped: a gap longer than max_gap_s left fewer than two sensors");
    w.num_epochs = out.num_epochs() - w.first_epoch;
    if (w.num_epochs == 0) continue;
    out.windows.push_back(std::move(w));
    out.splines.push_back(std::move(splines));
  }
  if (out.num_epochs() == 0) {
    std::string detail = why_none.str();
    if (by_target.empty()) detail = "\n  there are no plots";
    throw InputError("", 0, "time_s",
                     "no time overlap: no target has a window in which two or more sensors observe it" +
                         detail);
  }
  return out;
}

}  // namespace regbench
