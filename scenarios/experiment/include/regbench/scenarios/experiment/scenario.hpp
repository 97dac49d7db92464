#pragma once
// Scenario specs: what a simulated experiment looks like, read from JSON (scenarios/FORMAT.md).
//
// A spec is seed-independent: it says what is fixed and what is drawn anew in every trial (a
// `Drawn` scalar); simulate() (simulate.hpp) turns a spec and a trial seed into a Dataset plus the
// truth. Parsing is strict: an unknown key, a wrong type or an impossible value is an InputError
// naming the file and the field path, e.g. "sensors[1].sigma.range_m".
//
// Units as everywhere in regbench: metres, seconds, degrees; bias convention measured = true + bias.
#include <nlohmann/json.hpp>
#include <array>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "regbench/core/alignment.hpp"
#include "regbench/core/sensor.hpp"

namespace regbench::scenarios {

// A scalar that is either fixed or drawn anew every trial.
//   JSON: 5.0                          fixed
//         [lo, hi] or {"uniform": [lo, hi]}   uniform in [lo, hi]
//         {"plus_minus": m}            ±m, the sign drawn at random
//         {"plus_minus": [lo, hi]}     magnitude uniform in [lo, hi], the sign drawn at random
struct Drawn {
  enum class Kind { kFixed, kUniform, kPlusMinus };
  Kind kind = Kind::kFixed;
  double value = 0.0;         // kFixed
  double lo = 0.0, hi = 0.0;  // kUniform: the interval; kPlusMinus: the magnitude's interval

  static Drawn fixed(double v) { return {Kind::kFixed, v, 0.0, 0.0}; }
  static Drawn uniform(double lo, double hi) { return {Kind::kUniform, 0.0, lo, hi}; }
  static Drawn plus_minus(double lo, double hi) { return {Kind::kPlusMinus, 0.0, lo, hi}; }

  bool is_fixed() const { return kind == Kind::kFixed; }
  // Smallest and largest value it can take.
  double min_value() const;
  double max_value() const;
  // Largest magnitude it can take.
  double max_abs() const;
  bool is_zero() const { return kind == Kind::kFixed && value == 0.0; }
  // Multiplies every value it can take by s (used by the bias_scale sweep).
  void scale(double s);
  nlohmann::json to_json() const;
};

// Gross outliers: a fraction of the detected plots is replaced by a plot drawn uniformly in a box
// of ±range_m, ±azimuth_deg, ±elevation_deg (a range–azimuth–height sensor: ±height_m) around the
// target's true polar position (and height).
struct OutlierSpec {
  double fraction = 0.0;
  double range_m = 5000.0;
  double azimuth_deg = 5.0;
  double elevation_deg = 2.0;
  double height_m = 1000.0;
};

// How one bias component varies in time on top of its constant value (bias_variation.hpp has the
// model b(t) = b₀ + w(t) + s·[t ≥ t_s] + A·sin(2π t / P + φ)). JSON, per sensor:
//   "bias_variation": {"azimuth_deg": {"drift_rate": q, "step": {"size": s, "time_s": t_s},
//                                      "daily": {"amplitude": A, "phase_deg": φ, "period_s": P}}}
// every key optional; q, s, t_s, A and φ are Drawn. Units: the component's (per √s for q).
struct BiasVariationSpec {
  Drawn drift_rate;       // >= 0
  Drawn step_size;
  Drawn step_time_s;      // within [0, duration_s]
  Drawn daily_amplitude;
  Drawn daily_phase_deg;
  double daily_period_s = 86400.0;

  // Whether any part can be non-zero (a spec without one writes no "bias_variation").
  bool any() const { return !drift_rate.is_zero() || !step_size.is_zero() || !daily_amplitude.is_zero(); }
};

struct SensorSpec {
  // What the Dataset sees: id, site (enu in the flat frame, geodetic in WGS-84), sigma, which
  // components are estimated, bounds, reference flag.
  Sensor sensor;
  // The true bias, per component (index = BiasComponent). A reference sensor has none.
  std::array<Drawn, kNumBiasComponents> bias;
  // Its variation in time, per component (none by default).
  std::array<BiasVariationSpec, kNumBiasComponents> variation;
  // Scan times t_true = phase + k·period, k = 0, 1, … within [0, duration).
  double scan_period_s = 10.0;
  Drawn scan_phase_s;  // default 0
  double detection_probability = 1.0;
  OutlierSpec outliers;
  // Plots beyond this (true slant) range are not produced.
  double max_range_m = std::numeric_limits<double>::infinity();

  const std::string& id() const { return sensor.id; }
  Drawn& bias_of(BiasComponent c) { return bias[static_cast<int>(c)]; }
  const Drawn& bias_of(BiasComponent c) const { return bias[static_cast<int>(c)]; }
  const BiasVariationSpec& variation_of(BiasComponent c) const { return variation[static_cast<int>(c)]; }
  bool varies() const;  // some component has a variation
};

enum class Motion { kConstantVelocity, kCoordinatedTurn, kWaypoints, kFlight };
// "constant_velocity", "coordinated_turn", "waypoints", "flight"
std::string_view motion_name(Motion m);

// A flight (motion "flight", 3-D only): each target departs at its own time, climbs, cruises and
// descends, and is alive only while airborne. Horizontally it flies at its constant speed_mps
// from its start point (x_m, y_m) on heading_deg: straight legs of leg_s separated by coordinated
// turns at turn_rate_deg_s (the sign gives the side) through turn_deg, leg after turn until
// the flight's end. Vertically, τ seconds after departure of a flight of duration T:
//   h(τ) = min(cruise, low + climb·τ, low + descent·(T − τ)),
// cruise = altitude_m, climb = climb_mps (both of the group): continuous, within [low, cruise].
// Departure uniform in [−T, duration_s): every flight is airborne at some time of [0, duration_s],
// and as many are airborne at t = 0 as near the end (steady traffic).
struct FlightSpec {
  Drawn duration_s = Drawn::uniform(1200.0, 7200.0);  // flight duration T
  Drawn low_altitude_m = Drawn::fixed(1000.0);        // at departure and at landing
  Drawn descent_mps = Drawn::uniform(5.0, 12.0);      // > 0
  Drawn leg_s = Drawn::uniform(300.0, 1500.0);        // straight leg between turns, > 0
  Drawn turn_deg = Drawn::uniform(15.0, 120.0);       // heading change of a turn, >= 0
};

// A group of `count` targets that share one description; each target of the group draws its own
// values. Positions are in the common ENU frame (metres east, north of the common origin: the
// first sensor's site, or the spec's origin). Heading is clockwise from north.
struct TargetGroupSpec {
  int count = 1;
  Motion motion = Motion::kConstantVelocity;
  Drawn x_m, y_m;                       // start position (CV, CT); departure point (flight)
  Drawn altitude_m;                     // 3-D: up in flat ENU, height above the ellipsoid in WGS-84;
                                        // flight: the cruise altitude
  Drawn speed_mps = Drawn::fixed(250.0);
  Drawn heading_deg;                    // CV, CT, flight: initial heading
  Drawn turn_rate_deg_s;                // CT, flight (each turn): + turns right (heading increases)
  Drawn climb_mps;                      // vertical rate (3-D); flight: the climb rate, > 0
  FlightSpec flight;                    // flight only
  // Waypoints: [x, y] or [x, y, altitude]; flown at speed_mps from start_s, the target ends at the
  // last waypoint. Without a third element a waypoint's altitude is altitude_m.
  std::vector<std::array<double, 3>> waypoints;
  std::vector<bool> waypoint_has_altitude;
  double start_s = 0.0;          // not used by flight (each flight draws its departure)
  std::optional<double> end_s;  // default: the scenario's duration

  double end_or(double duration_s) const { return end_s ? *end_s : duration_s; }
};

// One axis of a sweep: a parameter and its values (JSON values, normally numbers).
// The parameter is a convenience scalar (noise_scale, bias_scale, baseline, scans, targets) or a
// JSON-pointer-like path into the spec's canonical JSON with '*' over array elements, e.g.
// "/sensors/*/sigma/range_m" or "/sensors/1/bias/azimuth_deg".
struct SweepAxis {
  std::string parameter;
  std::vector<nlohmann::json> values;
};
// The grid is the Cartesian product of the axes, the first axis varying slowest. Every grid point
// is a whole spec in memory, parsed and checked again (a few kB for a spec of a few sensors), so
// the product is limited, and checked before expansion; and since a spec's size grows with its
// sensors and target groups, so is the product of the grid points and those: at most
// kMaxSweepEntries (100 sensors and groups at 10,000 points; the presets have at most 12).
inline constexpr long kMaxGridPoints = 10000;
inline constexpr long kMaxSweepEntries = 1000000;
struct SweepSpec {
  std::vector<SweepAxis> axes;
};

struct ScenarioSpec {
  std::string name;         // default: the file's stem
  std::string description;  // free text (what the scenario tests, which noise it assumes)
  std::string file;         // where it was read from, for messages ("" when built in code)
  // The line of each field of that file (null when built in code), for messages.
  std::shared_ptr<const std::map<std::string, long>> lines;
  int dimension = 2;
  FrameKind frame = FrameKind::kFlatEnu;
  bool has_origin = false;  // WGS-84 only: the common origin; default the first sensor's site
  Geodetic origin;
  double duration_s = 600.0;
  std::vector<SensorSpec> sensors;
  std::vector<TargetGroupSpec> targets;
  AlignmentOptions alignment;
  std::optional<SweepSpec> sweep;
  // Settings for the Monte Carlo driver (trials, methods, options, …), passed through verbatim and
  // not interpreted here. Null when absent.
  nlohmann::json run;

  int num_targets() const;
  bool has_bias_variation() const;  // some sensor's bias varies in time
  int sensor_index(std::string_view id) const;  // −1 when absent
};

// Parses a spec. `file` (and `lines`, the line of each field) are used in error messages.
// Throws InputError.
ScenarioSpec parse_scenario(const nlohmann::json& j, const std::string& file = "",
                            std::shared_ptr<const std::map<std::string, long>> lines = nullptr);
// Reads and parses a spec file (JSON syntax errors name the line).
ScenarioSpec load_scenario(const std::string& path);
// Checks every constraint of a spec (parse_scenario calls it; call it again after editing a spec
// in code), the plausible range of every field included (core/plausible.hpp, scenarios/FORMAT.md).
// Throws InputError naming spec.file, the line and the field.
void validate_scenario(const ScenarioSpec& spec);
// The canonical JSON of a spec: every default written out, re-parsable by parse_scenario to an
// equal spec. Sweep paths refer to this layout.
nlohmann::json to_json(const ScenarioSpec& spec);

// Presets shipped in scenarios/presets/*.json (directory: $REGBENCH_PRESET_DIR when set, else
// <data dir>/presets, found relative to the core library: regbench/core/locations.hpp).
std::string preset_directory();
std::vector<std::string> preset_names();  // sorted, without ".json"
ScenarioSpec load_preset(std::string_view name);
// A regular file is loaded as a file, and so is a pipe; a preset's name names the preset (even
// where a directory of that name exists); another directory or a device is an InputError naming
// it (input_files.hpp); anything else must name a preset.
ScenarioSpec resolve_scenario(const std::string& name_or_path);

}  // namespace regbench::scenarios
