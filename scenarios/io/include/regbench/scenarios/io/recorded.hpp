#pragma once
// Recorded data: SENSORS.json + PLOTS.csv → regbench::Dataset, and back (scenarios/FORMAT.md).
//
// SENSORS.json
//   {"dimension": 2|3, "frame": "enu"|"wgs84", "origin": {lat_deg, lon_deg, height_m} (optional,
//    WGS-84 only), "sensors": [{"id": "A", "site": [x, y, z] | {"lat_deg", "lon_deg", "height_m"},
//    "sigma": {"range_m", "azimuth_deg", "elevation_deg" (3-D)}, "estimate": ["range", "azimuth",
//    "elevation", "range_gain", "time"], "bounds": {"range": [lo, hi], …}, "reference": false}]}
//   `estimate` defaults to range and azimuth, plus elevation in 3-D; `bounds` default to the
//   core's default_bounds (±500 m, ±2°, ±1e-3, ±2 s).
// PLOTS.csv
//   header plots_csv_columns() (below; columns in any order), one
//   plot a row, rows in any order; lines end in \n, \r\n or a lone \r. Optional columns
//   flight_level, ground_speed_mps, heading_deg (cells may be empty) are read into
//   PlotsFile::kinematics. Target ids are integers or arbitrary strings; strings are mapped to
//   0, 1, … in order of first appearance (target_names keeps the original spelling).
//
// Every error is an InputError naming the file, the line and the field. Values outside their
// plausible range (core/plausible.hpp) are errors; plot rows that no radar produces (beyond the
// instrumented range, an elevation below −10°, a plot a day from the rest of its track) are
// reported in PlotsFile::implausible, and dropped with PlotsReadOptions::gate_implausible.
#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "regbench/core/bias.hpp"
#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/io/json_fields.hpp"

namespace regbench::scenarios {

// The contents of a SENSORS.json: a Dataset without plots.
struct SensorsFile {
  std::shared_ptr<const JsonLines> lines;  // line of each field (when read from a file)
  int dimension = 2;
  FrameKind frame = FrameKind::kFlatEnu;
  bool has_origin = false;
  Geodetic origin;
  std::vector<Sensor> sensors;
};

// PLOTS.csv's columns, required then [optional] ones:
// "sensor,target,time_s,range_m,azimuth_deg[,elevation_deg][,height_m][,flight_level]…": the one
// specification, quoted by scenarios/FORMAT.md, the README, docs/running.md and the errors.
std::string plots_csv_columns();

SensorsFile parse_sensors_json(const nlohmann::json& j, const std::string& file);
SensorsFile parse_sensors_json(FieldReader root);
SensorsFile read_sensors_json(const std::string& path);

// The optional kinematic columns of PLOTS.csv (flight_level, ground_speed_mps, heading_deg),
// empty cells absent: what a recorded (ASTERIX) plot reports besides its position.
struct PlotKinematics {
  std::optional<double> flight_level;
  std::optional<double> ground_speed_mps;
  std::optional<double> heading_deg;
};

struct PlotsReadOptions {
  // Drop plot rows outside the plausible or instrumented ranges (instead of an error for the
  // former and a warning for the latter); they are listed in PlotsFile::implausible.
  bool gate_implausible = false;
  // Pieces of the file parsed in parallel; the rows and the first error are a serial read's.
  int threads = 1;
  // More bytes than this are an error (0: no limit); read_plots_csv sets kMaxPipeBytes
  // (input_files.hpp) for a pipe.
  std::uintmax_t max_bytes = 0;
};

// A plot row that no radar can produce.
struct ImplausibleRow {
  long line = 0;
  std::string field;   // "range_m", "elevation_deg", "time_s"
  std::string value;   // as written (cut short)
  std::string reason;  // "beyond the instrumented range [0, 1e+06] m", …
  bool gated = false;  // dropped from the plots
};

struct PlotsFile {
  std::vector<Plot> plots;                 // in file order; Plot::sensor indexes the sensors
  std::vector<long> lines;                 // per plot: its line in the file
  std::map<int, std::string> target_names; // target id → its spelling in the file
  bool has_elevation = false;
  bool has_kinematics = false;             // any of the optional kinematic columns present
  std::vector<PlotKinematics> kinematics;  // parallel to plots when has_kinematics
  std::vector<ImplausibleRow> implausible; // in line order
  long gated() const;                      // rows dropped
};

// Parses PLOTS.csv text against the sensors (ids resolve to indices). 3-D needs elevation_deg.
PlotsFile parse_plots_csv(std::istream& in, const std::string& file, const std::vector<Sensor>& sensors,
                          int dimension, const PlotsReadOptions& options = {});
PlotsFile read_plots_csv(const std::string& path, const std::vector<Sensor>& sensors, int dimension,
                         const PlotsReadOptions& options = {});

struct RecordedData {
  Dataset dataset;  // validated
  std::map<int, std::string> target_names;
  std::vector<ImplausibleRow> implausible;  // see PlotsFile
  std::vector<PlotKinematics> kinematics;   // parallel to dataset.plots; empty without the columns
};

// A sensor of SENSORS.json without a plot in PLOTS.csv adds its free components to every dense
// matrix of the solve (information, covariance, observability) while the data say nothing about
// them (RESULT.json gives them null). A few are accepted; more are refused before any work, since
// each costs the solve cubically in the parameter count for nothing (1,000 took minutes). A sensor
// with nothing to estimate (reference, or "estimate": []) costs nothing and is not counted. The
// decision and its reasons: docs/decisions.md.
inline constexpr std::size_t kMaxSensorsWithoutPlots = 8;
// The sensors (indices) with a free component and no plot, in order.
std::vector<std::size_t> free_sensors_without_plots(const Dataset& data);

// Reads both files and validates the Dataset; an error of validation names the file and line of
// the offending field. (A dataset whose sensors never overlap in time is valid here; building a
// Problem from it throws.)
RecordedData read_recorded(const std::string& sensors_json_path, const std::string& plots_csv_path,
                           const PlotsReadOptions& options = {});
// The same from parsed contents (errors name the two given file names). Both refuse more than
// kMaxSensorsWithoutPlots sensors without plots.
RecordedData assemble_recorded(SensorsFile sensors, PlotsFile plots, const std::string& sensors_json_path,
                               const std::string& plots_csv_path);

// Writers. Numbers are written in shortest round-trip form, so reading back gives the same
// doubles. Files are written atomically (never half-written).
nlohmann::json sensors_to_json(const Dataset& data);
void write_sensors_json(const Dataset& data, const std::string& path);
// target_names: optional spelling of target ids (default: the integer id).
void write_plots_csv(const Dataset& data, std::ostream& out,
                     const std::map<int, std::string>* target_names = nullptr);
void write_plots_csv(const Dataset& data, const std::string& path,
                     const std::map<int, std::string>* target_names = nullptr);

// Biases as JSON, per sensor id: {"A": {"range_m": .., "azimuth_deg": .., "elevation_deg": ..,
// "range_gain": .., "time_s": ..}, …} (convention measured = true + bias).
nlohmann::json biases_to_json(const std::vector<Sensor>& sensors, const Biases& biases);

// The sensor keys shared by SENSORS.json and scenario specs: id, site, sigma, estimate, bounds,
// reference. Reads them from the object `r` (leaving other keys for the caller, who calls
// r.done()).
Sensor parse_sensor_fields(FieldReader& r, int dimension, FrameKind frame);
// Whether sensor s can have component c estimated (not a reference sensor, no elevation in 2-D or
// for a range_azimuth_height sensor); an InputError without a location when not.
void check_estimable(BiasComponent c, const Sensor& s, int dimension);
// A sensor's "estimate" list as Sensor::free (unknown, repeated or inestimable components are
// errors naming the element); its "bounds" object into s.bounds (each inside plausible_bias).
std::array<bool, kNumBiasComponents> parse_estimate_field(const FieldReader& est, const Sensor& s, int dimension);
void parse_bounds_field(const FieldReader& b, Sensor& s);
nlohmann::json sensor_fields_to_json(const Sensor& s, int dimension, FrameKind frame);

// Shortest round-trip decimal form of a double ("0.1", "-715.12", "1e-05").
std::string format_number(double v);

}  // namespace regbench::scenarios
