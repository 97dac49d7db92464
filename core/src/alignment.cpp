#include "regbench/core/alignment.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/units.hpp"

namespace regbench {
namespace {

struct RawTrack {
  std::vector<double> t, r, az, el;
};

// Sorts one sensor's plots of one target by time, drops repeated time stamps, unwraps azimuth.
// el holds the sensor's third coordinate (elevation or height).
RawTrack make_track(std::vector<const Plot*> plots, MeasurementKind kind, int* dropped) {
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
    tr.el.push_back(third_coordinate(*p, kind));
  }
  return tr;
}

// A sensor's usable span on one target: [start, end] of its nodes, shrunk by its clock-offset bounds
// so that no evaluation inside them extrapolates.
struct Span {
  int sensor = 0;
  double start = 0.0, end = 0.0;
};

// The largest set of spans with a common window of positive length (ties: the longest window, then
// the lowest sensor indices): a set of intervals has a common point exactly when its latest start
// lies before its earliest end, so the candidates are, for every span's start, the spans that
// contain it.
std::vector<Span> largest_overlapping(const std::vector<Span>& spans) {
  std::vector<Span> best;
  double best_length = 0.0;
  for (const Span& at : spans) {
    std::vector<Span> set;
    double end = INFINITY;
    for (const Span& s : spans)
      if (s.start <= at.start && s.end > at.start) {
        set.push_back(s);
        end = std::min(end, s.end);
      }
    const double length = end - at.start;
    if (set.size() > best.size() || (set.size() == best.size() && length > best_length)) {
      best = std::move(set);
      best_length = length;
    }
  }
  return best;
}

std::string span_words(const std::vector<Sensor>& sensors, const Span& s) {
  std::ostringstream os;
  os << sensors[s.sensor].id << " [" << s.start << ", " << s.end << "] s";
  return os.str();
}

// The spans of the sensors with at least min_nodes distinct plots of one target (their tracks in
// `tracks`); repeated time stamps are counted in *dropped.
std::vector<Span> usable_spans(const Dataset& data, const std::vector<std::vector<const Plot*>>& per_sensor,
                               const AlignmentOptions& options, std::vector<RawTrack>& tracks,
                               int* dropped) {
  std::vector<Span> spans;
  const int min_nodes = std::max(2, options.min_nodes);
  for (int i = 0; i < static_cast<int>(data.sensors.size()); ++i) {
    if (static_cast<int>(per_sensor[i].size()) < min_nodes) continue;
    tracks[i] = make_track(per_sensor[i], data.sensors[i].measurement, dropped);
    const RawTrack& tr = tracks[i];
    if (static_cast<int>(tr.t.size()) < min_nodes) continue;
    const Sensor& s = data.sensors[i];
    const bool time_free = s.is_free(BiasComponent::kTime);
    const double lo = time_free ? s.bound(BiasComponent::kTime).lower : 0.0;
    const double hi = time_free ? s.bound(BiasComponent::kTime).upper : 0.0;
    spans.push_back({i, tr.t.front() - std::min(lo, 0.0), tr.t.back() - std::max(hi, 0.0)});
  }
  return spans;
}

// When the spans overlap before their clock-offset bounds shrink them and not after: says so and
// names the bounds (else ""), so that the error points at SENSORS.json's bounds.time, not the plots.
std::string clock_bounds_note(const Dataset& data, const std::vector<Span>& spans) {
  std::vector<Span> whole = spans;
  std::ostringstream bounds;
  for (Span& sp : whole) {
    const Sensor& s = data.sensors[static_cast<std::size_t>(sp.sensor)];
    if (!s.is_free(BiasComponent::kTime)) continue;
    const Bounds& b = s.bound(BiasComponent::kTime);
    sp.start += std::min(b.lower, 0.0);
    sp.end += std::max(b.upper, 0.0);
    bounds << (bounds.tellp() > 0 ? ", " : "") << "'" << s.id << "' [" << b.lower << ", " << b.upper << "] s";
  }
  if (bounds.tellp() == 0 || largest_overlapping(whole).size() < 2) return "";
  return " once each sensor's span is shrunk by its clock-offset bounds (SENSORS.json bounds.time: " +
         bounds.str() + "), so that no evaluation extrapolates; the spans overlap without them: narrow the "
         "bounds";
}

// "target 3: C [600, 1000] s shares no time window with ... (A [..], B [..]); left out of ..."
std::string left_out_note(const Dataset& data, const TargetWindow& w, const std::vector<Span>& spans,
                          const std::vector<Span>& chosen) {
  std::ostringstream kept, left, note;
  for (const Span& sp : chosen) kept << (kept.tellp() > 0 ? ", " : "") << span_words(data.sensors, sp);
  for (const Span& sp : spans)
    if (!std::binary_search(w.sensors.begin(), w.sensors.end(), sp.sensor))
      left << (left.tellp() > 0 ? ", " : "") << span_words(data.sensors, sp);
  note << "target " << w.target << ": " << left.str()
       << " shares no time window with the largest set of sensors that do (" << kept.str()
       << "); left out of this target's window [" << w.start_s << ", " << w.end_s << "] s";
  return note.str();
}

// Appends one aligned epoch: every present sensor's splines evaluated at `time`.
void append_epoch(AlignedData& out, int dimension, const std::vector<SensorPlacement>& placements,
                  const std::vector<TrackSplines>& splines, const std::vector<char>& present,
                  int count, double time, int window, int owner) {
  out.time_s.push_back(time);
  out.window.push_back(window);
  out.owner.push_back(owner);
  out.num_present.push_back(count);
  out.info_weight.push_back(1.0 / count);
  for (int j = 0; j < out.num_sensors; ++j)
    append_sample(out.sensors[j], dimension, placements[j], present[j] ? &splines[j] : nullptr, time, false);
}

// target → sensor → its plots.
std::map<int, std::vector<std::vector<const Plot*>>> plots_by_target_and_sensor(const Dataset& data) {
  const std::size_t n = data.sensors.size();
  std::map<int, std::vector<std::vector<const Plot*>>> by_target;
  for (const Plot& p : data.plots) {
    auto& per_sensor = by_target[p.target];
    if (per_sensor.empty()) per_sensor.resize(n);
    per_sensor[p.sensor].push_back(&p);
  }
  return by_target;
}

// The target's window: the intersection of the chosen sensors' spans, its sensors in index order.
TargetWindow window_of(int target, const std::vector<Span>& chosen) {
  TargetWindow w;
  w.target = target;
  w.start_s = -INFINITY;
  w.end_s = INFINITY;
  for (const Span& sp : chosen) {
    w.start_s = std::max(w.start_s, sp.start);
    w.end_s = std::min(w.end_s, sp.end);
    w.sensors.push_back(sp.sensor);
  }
  std::sort(w.sensors.begin(), w.sensors.end());
  return w;
}

// The splines of each of the window's sensors through its plots; the plot times become its nodes.
void fit_window_splines(const Dataset& data, const TargetWindow& w, std::vector<RawTrack>& tracks,
                        std::vector<TrackSplines>& splines, std::vector<std::vector<double>>& nodes) {
  for (int i : w.sensors) {
    RawTrack& tr = tracks[i];
    splines[i].active = true;
    splines[i].measures_height = data.sensors[i].measures_height();
    splines[i].range_m = CubicSpline(tr.t, tr.r);
    splines[i].azimuth_deg = CubicSpline(tr.t, tr.az);
    (splines[i].measures_height ? splines[i].height_m : splines[i].elevation_deg) = CubicSpline(tr.t, tr.el);
    nodes[i] = std::move(tr.t);
  }
}

struct EpochTime {
  double time;
  int owner;  // the sensor whose node it is
};

// Each sensor keeps its own nodes inside the window: M = Σ M_i epochs, in time order (ties by owner).
std::vector<EpochTime> epoch_times(const TargetWindow& w, const std::vector<std::vector<double>>& nodes) {
  std::vector<EpochTime> times;
  for (int i : w.sensors)
    for (double t : nodes[i])
      if (t >= w.start_s && t <= w.end_s) times.push_back({t, i});
  std::stable_sort(times.begin(), times.end(), [](const EpochTime& a, const EpochTime& b) {
    return a.time < b.time || (a.time == b.time && a.owner < b.owner);
  });
  return times;
}

// Appends the window's epochs: at each time, the sensors with a node there or no gap longer than
// max_gap_s around it. Returns how many epochs were dropped because fewer than two sensors remained.
int append_window_epochs(AlignedData& out, const Dataset& data, const std::vector<SensorPlacement>& placements,
                         const TargetWindow& w, const std::vector<TrackSplines>& splines,
                         const std::vector<std::vector<double>>& nodes, double max_gap_s, int window_index) {
  const int n = static_cast<int>(data.sensors.size());
  int gap_dropped = 0;
  for (const EpochTime& e : epoch_times(w, nodes)) {
    std::vector<char> present(n, 0);
    int count = 0;
    for (int j : w.sensors) {
      const bool own = std::binary_search(nodes[j].begin(), nodes[j].end(), e.time);
      if (own || splines[j].range_m.gap_at(e.time) <= max_gap_s) {
        present[j] = 1;
        ++count;
      }
    }
    if (count < 2) {
      ++gap_dropped;
      continue;
    }
    append_epoch(out, data.dimension, placements, splines, present, count, e.time, window_index, e.owner);
  }
  return gap_dropped;
}

// One target: its usable spans, the window of the largest set of sensors that overlap, the splines
// and the epochs; notes for what was left out. A target without a window is noted in `why_none`.
void align_target(AlignedData& out, const Dataset& data, const std::vector<SensorPlacement>& placements,
                  const AlignmentOptions& options, int target,
                  const std::vector<std::vector<const Plot*>>& per_sensor, std::ostringstream& why_none) {
  const int n = static_cast<int>(data.sensors.size());
  std::vector<RawTrack> tracks(n);
  int dropped = 0;
  const std::vector<Span> spans = usable_spans(data, per_sensor, options, tracks, &dropped);
  if (dropped > 0)
    out.notes.push_back("target " + std::to_string(target) + ": " + std::to_string(dropped) +
                        " plot(s) with a repeated time stamp ignored");
  // A sensor without overlap leaves this target's window, not the target: the window is the
  // common window of the largest set of sensors that have one.
  const std::vector<Span> chosen = largest_overlapping(spans);
  if (chosen.size() < 2) {
    std::string msg = "target " + std::to_string(target) + ": ";
    msg += spans.size() < 2 ? "seen by fewer than two sensors"
                            : "no two sensors that see it share a time window" + clock_bounds_note(data, spans);
    out.notes.push_back(msg + "; not used");
    why_none << "\n  " << msg;
    return;
  }
  TargetWindow w = window_of(target, chosen);
  if (chosen.size() < spans.size()) out.notes.push_back(left_out_note(data, w, spans, chosen));
  std::vector<TrackSplines> splines(n);
  std::vector<std::vector<double>> nodes(n);
  fit_window_splines(data, w, tracks, splines, nodes);
  const int window_index = static_cast<int>(out.windows.size());
  w.first_epoch = out.num_epochs();
  const int gap_dropped =
      append_window_epochs(out, data, placements, w, splines, nodes, options.max_gap_s, window_index);
  if (gap_dropped > 0)
    out.notes.push_back("target " + std::to_string(target) + ": " + std::to_string(gap_dropped) +
                        " epoch(s) dropped: a gap longer than max_gap_s left fewer than two sensors");
  w.num_epochs = out.num_epochs() - w.first_epoch;
  if (w.num_epochs == 0) return;
  out.windows.push_back(std::move(w));
  out.splines.push_back(std::move(splines));
}

}  // namespace

void append_sample(SensorSamples& s, int dimension, const SensorPlacement& placement,
                   const TrackSplines* splines, double time, bool wrap_azimuth) {
  double r = 0.0, az = 0.0, el = 0.0;
  if (splines) {
    r = splines->range_m.evaluate(time);
    az = splines->azimuth_deg.evaluate(time);
    if (wrap_azimuth) az = wrap_deg_360(az);
    if (s.measures_height) {
      const double h = splines->height_m.evaluate(time);
      s.height_m.push_back(h);
      el = rad_to_deg(std::asin(sin_elevation_from_height(placement, r, deg_to_rad(az), h)));
    } else {
      el = dimension == 3 ? splines->elevation_deg.evaluate(time) : 0.0;
    }
  } else if (s.measures_height) {
    s.height_m.push_back(0.0);
  }
  s.range_m.push_back(r);
  s.azimuth_deg.push_back(az);
  s.elevation_deg.push_back(el);
  s.sin_az.push_back(std::sin(deg_to_rad(az)));
  s.cos_az.push_back(std::cos(deg_to_rad(az)));
  s.sin_el.push_back(std::sin(deg_to_rad(el)));
  s.cos_el.push_back(std::cos(deg_to_rad(el)));
  s.present.push_back(splines ? 1.0 : 0.0);
}

AlignedData align_splines(const Dataset& data, const AlignmentOptions& options) {
  const int n = static_cast<int>(data.sensors.size());
  AlignedData out;
  out.dimension = data.dimension;
  out.num_sensors = n;
  out.sensors.resize(n);
  for (int i = 0; i < n; ++i) out.sensors[i].measures_height = data.sensors[i].measures_height();
  const std::vector<SensorPlacement> placements = data.placements();
  const auto by_target = plots_by_target_and_sensor(data);
  std::ostringstream why_none;
  for (const auto& [target, per_sensor] : by_target)
    align_target(out, data, placements, options, target, per_sensor, why_none);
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
