#pragma once
// Time registration (the paper's §2.2, Eq. 7).
//
// Per target, only the window where every sensor taking part has data is used. The sensors taking
// part are the largest set of those that see the target (with at least min_nodes plots) whose spans
// share a window of positive length — ties broken by the longer window, then by sensor order. A
// sensor outside that set leaves this target's window, not the target: the notes name it, its span
// and the window kept (a third radar that sees the target only after the other two, say). A target
// is dropped only when no two sensors share a window. Every sensor keeps
// its own time nodes; the other sensors' measurements are interpolated onto them by cubic splines
// (per sensor, per coordinate, azimuth unwrapped across 0°/360°), so with M_i nodes of sensor i in
// the window there are M = Σ M_i aligned epochs. Nothing is extrapolated. A sensor is marked absent
// at an epoch whose bracketing node interval is longer than `max_gap_s` (missed detections), and an
// epoch with fewer than two sensors present is dropped.
//
// A free clock offset b_t means the sensor's value at true time τ is its spline at τ + b_t. The
// window is shrunk by the time bounds so that no evaluation inside the bounds ever extrapolates.
#include <string>
#include <vector>

#include "regbench/core/sensor.hpp"
#include "regbench/core/short_track_options.hpp"
#include "regbench/core/spline.hpp"

namespace regbench {

// Which alignment builds the epochs (align() below): the spline alignment of this header, the
// short-track alignment (short_track_alignment.hpp), or per target the one its plots allow (auto:
// spline where at least two sensors have spline_min_plots plots of the target with a common
// window, short-track for the rest). AlignedData::notes says which was used and why.
enum class AlignmentMode { kAuto, kSpline, kShortTrack };

struct AlignmentOptions {
  double max_gap_s = 60.0;  // longest node interval a spline may bridge
  int min_nodes = 2;        // a sensor with fewer nodes in a window does not take part in it
  AlignmentMode mode = AlignmentMode::kAuto;
  int spline_min_plots = 3;  // auto: plots per sensor a target needs for the spline alignment
  ShortTrackOptions short_track;
};

// One sensor's splines on one target's window (time in that sensor's own clock). The third
// coordinate is the elevation, or the height for a range–azimuth–height sensor (then elevation_deg
// is left empty); third() is whichever the sensor measures.
struct TrackSplines {
  bool active = false;
  bool measures_height = false;
  CubicSpline range_m, azimuth_deg, elevation_deg, height_m;  // azimuth unwrapped
  const CubicSpline& third() const { return measures_height ? height_m : elevation_deg; }
};

struct TargetWindow {
  int target = 0;
  double start_s = 0.0, end_s = 0.0;
  std::vector<int> sensors;  // sensors taking part
  int first_epoch = 0;       // epochs [first_epoch, first_epoch + num_epochs)
  int num_epochs = 0;
};

// Structure-of-arrays samples of one sensor at every aligned epoch. The sines and cosines of the
// measured angles are precomputed here once, so that objectives need no trigonometry per point.
// A range–azimuth–height sensor's samples carry the measured height (height_m); its elevation_deg
// (and sin_el, cos_el) is the elevation that height gives at zero bias (measurement_model.hpp), for
// initialisations and displays only: with a range bias the elevation moves, so the objectives
// correct such a sensor's points by the direct formula from (r, θ, h). third() is what it measured.
struct SensorSamples {
  bool measures_height = false;
  std::vector<double> range_m, azimuth_deg, elevation_deg;  // measured, at the epoch time
  std::vector<double> height_m;  // range–azimuth–height sensors only (else empty)
  std::vector<double> sin_az, cos_az, sin_el, cos_el;
  std::vector<double> present;  // 1.0 where the sensor has a value at the epoch, else 0.0
  const std::vector<double>& third() const { return measures_height ? height_m : elevation_deg; }
};

// Appends one sensor's sample at `time` to s: its splines evaluated (the azimuth wrapped into
// [0°, 360°) when wrap_azimuth), for a range–azimuth–height sensor the height and the elevation it
// gives at zero bias, and the sines and cosines; an absent sample (zeros, present 0) when splines is
// null. Shared by the spline and the short-track alignment.
void append_sample(SensorSamples& s, int dimension, const SensorPlacement& placement,
                   const TrackSplines* splines, double time, bool wrap_azimuth);

struct AlignedData {
  int dimension = 2;
  int num_sensors = 0;
  std::vector<double> time_s;  // epoch time
  std::vector<int> window;     // epoch → index into windows
  std::vector<int> owner;      // epoch → the sensor whose node it is
  std::vector<int> num_present;
  // Information weight 1 / num_present: each raw plot contributes to num_present epochs on
  // average, so the Fisher information and the ML residuals count every plot once.
  std::vector<double> info_weight;
  std::vector<SensorSamples> sensors;
  std::vector<TargetWindow> windows;
  std::vector<std::vector<TrackSplines>> splines;  // [window][sensor]
  std::vector<std::string> notes;  // what was skipped and why, for reports
  // Per epoch the largest propagation σ (m, per axis) of its carried samples; empty when no
  // epoch comes from the short-track alignment, 0 at spline epochs.
  std::vector<double> propagation_sigma_m;
  std::string mode_used = "spline";  // "spline", "short-track" or "mixed"

  int num_epochs() const { return static_cast<int>(time_s.size()); }
};

// The alignment options.mode selects (alignment_mode.cpp); with every target fit for splines,
// auto gives exactly align_splines(). Throws InputError when no target has a window shared by
// two or more sensors. notes says what was left out and why, and which alignment was used.
AlignedData align(const Dataset& data, const AlignmentOptions& options = {});
// The spline alignment described at the top of this header.
// notes says what was left out and why (sensors without overlap, repeated time stamps, gaps).
AlignedData align_splines(const Dataset& data, const AlignmentOptions& options = {});

}  // namespace regbench
