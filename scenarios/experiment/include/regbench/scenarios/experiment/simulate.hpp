#pragma once
// The simulator: a scenario spec and a trial seed → a Dataset plus the truth behind it.
//
// Model (all in one common frame, docs/conventions.md §3):
//  - Sensor i scans at true times t = phase_i + k·period_i (k = 0, 1, …, t < duration). At each
//    scan every target alive at t (its [start_s, end_s]) is detected with probability Pd_i.
//  - The true polar coordinates come from the target's common-frame position x through the core's
//    forward model (true_polar and biased_polar in measurement_model.hpp): local = R_iᵀ (x − o_i)
//    (Dataset::placements()), its polar coordinates. In 2-D the plane is flat (z = 0, range horizontal).
//  - Plots beyond max_range_m, or below the horizon in 3-D (true elevation < 0), are not produced.
//    In WGS-84 a target certainly beyond max_range_m (a bound from its x, y and altitude alone) is
//    skipped before its geodetic conversion; its random numbers are drawn all the same.
//  - A flight (motion "flight", scenario.hpp FlightSpec) is alive while airborne within
//    [0, duration): [start_s, end_s] = [departure, departure + T] ∩ [0, duration].
//  - measured = true + bias + noise: r = (1 + g)·r_true + b_r + σ_r·n, θ = θ_true + b_θ + σ_θ·n,
//    φ = φ_true + b_φ + σ_φ·n, t_meas = t_true + b_t; n standard normal. A range–azimuth–height
//    sensor ("measurement": "range_azimuth_height") gets no elevation but h = h_true + σ_h·n, h_true
//    the target's exact height: geodetic (GeographicLib, WGS-84) or the flat frame's up coordinate,
//    so that its plots differ from the model's sphere (measurement_model.hpp) as real ones do; its
//    outliers draw ±outliers.height_m instead of ±elevation_deg (the same random numbers).
//  - With probability outliers.fraction a detected plot is replaced by a gross outlier, uniform in
//    the box ±range_m, ±azimuth_deg (, ±elevation_deg) around the true polar position (no bias,
//    no noise). A plot whose measured range would be ≤ 0 is dropped.
//
//  - A time-varying bias (SensorSpec::variation, bias_variation.hpp) replaces b by b(t) at the
//    scan's true time t in every line above (b_t too: t_meas = t + b_t(t)); its random numbers
//    come from engines of their own, so the stream below is the same with or without it.
//
// Determinism: everything is drawn from one regbench::Rng (std::mt19937_64) seeded with the trial
// seed, in a fixed order: per sensor its bias components (range, azimuth, elevation, gain, time)
// then its scan phase; per target (groups in order) x, y, altitude, speed, heading, turn rate,
// climb — a flight target instead x, y, cruise altitude, speed, heading, climb, then flight
// duration T, departure (uniform in [−T, duration), one number), low altitude, descent rate, then
// its path: a leg's duration, and while the path is shorter than T a turn's rate and turn angle,
// again and again until the path covers T (the last segment may end after the landing); then per
// sensor, per scan, per alive target exactly eight numbers (detection, outlier,
// three noises, three outlier offsets) whether or not they are used, so that a plot's noise does not
// depend on whether an earlier plot was detected. Fixed values draw nothing. Uniform and normal
// variates are computed here from the engine's raw 64-bit outputs (not with the standard library's
// distributions), so the same seed gives the same dataset with every standard library.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/bias.hpp"
#include "regbench/core/method.hpp"  // regbench::Rng
#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/experiment/bias_variation.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/solve/method_run.hpp"  // the seeds

namespace regbench::scenarios {

// ---- random numbers -------------------------------------------------------------------------
double uniform01(Rng& rng);                       // [0, 1), 53 random bits, one engine output
double uniform(Rng& rng, double lo, double hi);   // [lo, hi)
double standard_normal(Rng& rng);                 // Box–Muller, exactly two engine outputs
double draw(const Drawn& d, Rng& rng);            // fixed: none; uniform: one; ±: one or two

// ---- truth ----------------------------------------------------------------------------------
// One segment of a flight's horizontal path, in the flight's own frame: times after departure,
// headings relative to the initial heading, and the displacement per unit speed (metres per m/s)
// from the start point, so that the start, speed and initial heading can change without it.
struct FlightSegment {
  double tau_s = 0.0;          // begins this long after departure
  double heading_deg = 0.0;    // heading at its beginning, relative to TargetTruth::heading_deg
  double turn_rate_deg_s = 0.0;  // 0 on a straight leg
  double east_s = 0.0, north_s = 0.0;  // displacement at its beginning / speed
};

// One realised target: its drawn parameters and its trajectory.
struct TargetTruth {
  int id = 0;     // Plot::target
  int group = 0;  // index into ScenarioSpec::targets
  Motion motion = Motion::kConstantVelocity;
  double start_s = 0.0, end_s = 0.0;  // alive in [start_s, end_s]
  Vec3 start = Vec3::Zero();          // CV/CT: x, y (common ENU) and altitude at start_s;
                                      // flight: x, y and the low altitude at departure
  double speed_mps = 0.0;             // horizontal speed (CV/CT); along the path (waypoints)
  double heading_deg = 0.0;
  double turn_rate_deg_s = 0.0;
  double climb_mps = 0.0;
  std::vector<Vec3> waypoints;        // x, y, altitude
  std::vector<double> waypoint_times; // arrival time at each waypoint
  // Flight: alive in [start_s, end_s] = [departure, departure + duration] ∩ [0, scenario duration];
  // climb_mps is the climb rate, start.z() the low altitude (scenario.hpp, FlightSpec).
  double departure_s = 0.0, flight_duration_s = 0.0;
  double cruise_altitude_m = 0.0, descent_mps = 0.0;
  std::vector<FlightSegment> path;    // in time order, the first at τ = 0
  // How altitude maps to the common frame.
  int dimension = 2;
  bool wgs84 = false;
  Geodetic origin;

  // x, y in the common ENU frame and the altitude, at time t (clamped to [start_s, end_s]).
  Vec3 horizontal_state(double t) const;
  // Common-frame position at time t: z = altitude in flat ENU, the point at height `altitude`
  // above the ellipsoid in WGS-84, z = 0 in 2-D.
  Vec3 position(double t) const;
  // position(t) from horizontal_state(t).
  Vec3 position_of(const Vec3& horizontal) const;
  // A flight's altitude τ seconds after departure (the profile of FlightSpec).
  double flight_altitude(double tau) const;
};

// Truth behind one plot (parallel to Dataset::plots).
struct PlotTruth {
  double time_s = 0.0;          // true detection time (measured time − b_t)
  Vec3 position = Vec3::Zero(); // target in the common frame
  Polar polar;                  // true polar coordinates in the sensor's local frame
  bool outlier = false;
};

struct Simulation {
  std::uint64_t seed = 0;
  Dataset dataset;                    // sensors as the spec says, plots sorted by sensor and time
  // The true biases, one per sensor: the constant ones, or where a sensor's bias varies in time
  // (bias_variation.hpp) the mean of b(t) over that sensor's plots, the constant a whole-span
  // estimate aims at (a sensor without plots: b at t = 0).
  Biases biases;
  Biases constant_biases;             // b₀, the constant part (= biases when nothing varies)
  std::vector<BiasTrack> bias_tracks; // per sensor, b(t) − b₀ (none: BiasTrack::any() false)
  // Where some bias varies: per sensor the smallest and largest b(t) over its plots (= biases
  // otherwise).
  Biases bias_min, bias_max;
  std::vector<PlotTruth> truth;       // one per plot
  std::vector<TargetTruth> targets;   // one per target id
  std::vector<double> scan_phase_s;   // per sensor, as drawn

  int num_outliers() const;
  bool biases_vary() const;
  // The true bias of sensor i at true time t: b₀ + its variation.
  SensorBias bias_at(int sensor, double t) const;
  // Plots per sensor.
  std::vector<int> plots_per_sensor() const;
};

// Where a trial came from, for its TRUTH.json.
struct TrialOrigin {
  std::string scenario;
  long grid_point = 0;
  std::string grid_label;
  long trial = 0;
  std::uint64_t base_seed = 1;
};
// TRUTH.json of a simulated trial (regbench simulate, Python simulate()): where it came from, the
// convention, the true biases per sensor, the plot and outlier counts; where some bias varies in
// time also the constant part ("biases_constant") and per varying sensor its b(t)
// ("bias_variation": parameters and a sampled series, bias_variation.hpp track_to_json), and
// "biases" is then the mean of b(t) over each sensor's plots. `duration_s`: the scenario's.
nlohmann::json truth_json(const Simulation& sim, const TrialOrigin& origin, double duration_s);

// The Dataset of a spec without plots (sensors, frame, dimension, origin).
Dataset dataset_skeleton(const ScenarioSpec& spec);

// ---- size -----------------------------------------------------------------------------------
// What one trial of a spec asks for, estimated before anything is allocated: an upper bound of its
// plots, Σ_sensors Σ_groups count × (scans of the sensor within the group's time window), and of
// the scans the simulator walks through, Σ_sensors (duration / period + 1).
// A flight group's term counts each target alive for its longest flight (min(max of
// flight.duration_s, duration_s)); a flight's path has at most 2·(max T / min leg_s + 1)
// segments (`segments`, held to the same limit).
struct SizeEstimate {
  double plots = 0.0;
  double scans = 0.0;
  double segments = 0.0;
  std::string segments_field;  // the flight group with the most: "targets[g].flight.leg_s"
  std::string field;   // the field that contributes most: "targets[g].count", "duration_s", …
  std::string detail;  // the largest term in words
};
SizeEstimate estimate_size(const ScenarioSpec& spec);
// The default limit of plots (and scans) per trial; `regbench run|simulate --max-plots` changes it.
// A day of a national network holds 10-20 M plots; a plot and its truth take about 130 bytes.
inline constexpr double kDefaultMaxPlots = 3e7;
// InputError naming the field and the size when a trial of the spec would exceed max_plots. A
// flight group's bound assumes every sensor sees every flight for its whole length, an order of
// magnitude above what coverage lets through; it is therefore not refused on its plots here, and
// simulate() stops instead at the plot that would exceed the limit (the memory is bounded the
// same way, the error names the same field).
void check_size(const ScenarioSpec& spec, double max_plots = kDefaultMaxPlots);

// Simulates one trial. Throws InputError when the spec is invalid, or asks for more than
// max_plots plots or scans (check_size), or produces more than max_plots plots.
Simulation simulate(const ScenarioSpec& spec, std::uint64_t trial_seed, double max_plots = kDefaultMaxPlots);

}  // namespace regbench::scenarios
