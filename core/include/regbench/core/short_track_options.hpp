#pragma once
// Options and inputs of the short-track alignment (short_track_alignment.hpp), kept apart so that
// AlignmentOptions can hold them without depending on AlignedData.
#include <cmath>
#include <vector>

namespace regbench {

// What a plot reports of its own motion (ASTERIX I048/200: calculated track velocity in polar
// co-ordinates, over the ground in the aircraft's local horizontal plane). NaN where absent.
struct ReportedVelocity {
  double ground_speed_mps = NAN;
  double heading_deg = NAN;  // clockwise from true north at the aircraft
  bool valid() const { return std::isfinite(ground_speed_mps) && std::isfinite(heading_deg); }
};

// Where the velocity that carries plots to a common time comes from.
//   kFit:      the pooled within-sensor straight-line fit of the aircraft's own plots (every sensor
//              with two or more plots in the window; each sensor its own intercept, so constant
//              biases cancel);
//   kReported: the mean reported ground velocity (horizontal), the vertical rate from the fit;
//   kAuto:     both, combined by their information (reported alone, fit alone where one is
//              missing).
enum class VelocitySource { kAuto, kFit, kReported };

struct ShortTrackOptions {
  // A window of one aircraft: its plots (all sensors) sorted by time, cut where two consecutive
  // plots are more than max_gap_s apart or where the window would last longer than max_window_s.
  double max_gap_s = 6.0;
  double max_window_s = 12.0;
  // A sensor is present at an epoch when one of its plots in the window lies within carry_s of it.
  double carry_s = 6.0;
  VelocitySource velocity = VelocitySource::kAuto;
  // σ per horizontal axis of a reported velocity (m/s): an assumption about the radar tracker's
  // smoothed velocity, not a figure the recording states.
  double reported_velocity_sigma_mps = 5.0;
  // σ of the vertical rate (m/s) where no fit gives it (level flight assumed, climb allowed).
  double vertical_rate_sigma_mps = 10.0;
  // σ per axis of the unknown acceleration (m/s²) over the carry: ½·σ_a·Δt² of position.
  double acceleration_sigma_mps2 = 2.0;
  // Per plot of Dataset::plots (parallel; empty = none reported).
  std::vector<ReportedVelocity> reported;
};

}  // namespace regbench
