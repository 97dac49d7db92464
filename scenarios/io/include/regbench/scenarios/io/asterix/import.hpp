#pragma once
// ASTERIX reports → recorded data (SENSORS.json + PLOTS.csv, WGS-84, 3-D) with association by
// Mode S address and a kinematic gate, and a summary of what was read, kept and why not.
//
// Sensors. Every radar (SAC/SIC) with a site in the sites file becomes a sensor whose id is the
// site's id, at the site's latitude and longitude and height ground_height_m + antenna_height_m;
// it estimates range and azimuth. Radars without a site are left out with a warning. ADS-B
// (CAT021) becomes one reference sensor per ground station (`reference: true`), whose plots are
// the reported WGS-84 positions expressed as slant range, azimuth and elevation about the
// station's site (its site from the sites file, else the first radar's site): an exact change of
// coordinates, so that `regbench solve` reads them as an unbiased sensor.
//
// Plots. Every CAT048 report with a measured position (I048/040), a time of day (I048/140) and a
// data source is a candidate; reports of TYP 0 (no detection) and simulated ones (SIM) are not.
// time_s = the time of day unrolled over midnight (each time is taken nearest to the previous one
// of the stream, so 86399.9 → 0.1 continues as 86400.1). Target = the Mode S address (six hex
// digits), else "A<Mode 3/A octal>/T<track number>@<site>", else the report has no identity.
//
// Height. A radar measures no elevation: it becomes a range–azimuth–height sensor (core
// measurement_kind.hpp; SENSORS.json "measurement": "range_azimuth_height", sigma.height_m =
// sigma_height_m) whose plots carry the aircraft's height: the flight level (Mode C, I048/090, valid
// and not garbled) converted by core/barometric.hpp: the pressure of that ISA pressure altitude,
// its geopotential height in the ISA with sea-level pressure `qnh_hpa` and temperatures offset by
// `isa_deviation_k` (defaults: the ISA itself), geometric, plus `geoid_m`. A report without a valid flight level takes
// the one of the same aircraft nearest in time (any radar, or ADS-B) within height_window_s; else it
// is left out. The gate below also needs a position: the elevation at which the straight line of
// slant range r from the antenna reaches that ellipsoidal height (a report for which none does is
// left out). With derive_elevation (--derive-elevation, the behaviour before altitude-aided
// measurements) the radars are range–azimuth–elevation sensors instead, with that derived
// elevation as their measured elevation, not estimated (sigma_elevation_deg expresses the height's
// uncertainty as an angle). ADS-B stays an elevation-measuring reference: its elevation is an
// exact change of coordinates of the reported position, not a derived one.
//
// Gate. For each target, plots (all sensors) closer in time than gate_window_s are compared: two
// are consistent when their distance ≤ gate_speed_mps · |Δt| + gate_distance_m (the allowance
// covers the radars' biases and the height's error). A plot consistent with fewer than half of
// its neighbours is rejected (garbled plot, wrong address); a plot without neighbours is kept.
//
// Duplicates (one sensor, one target, one time) keep the first.
#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios::asterix {

struct RadarSite {
  std::string id;
  int sac = 0, sic = 0;
  double lat_deg = 0.0, lon_deg = 0.0;
  double ground_height_m = 0.0, antenna_height_m = 0.0;
  double rotation_period_s = 0.0;  // 0 when not given
  std::string type;
  Geodetic antenna() const { return {lat_deg, lon_deg, ground_height_m + antenna_height_m}; }
};

// The sites file (/work/shared/realdata/sites.json layout): {"note": "…", "sites": [{"id",
// "sac", "sic", "lat_deg", "lon_deg", "ground_height_m", "antenna_height_m",
// "rotation_period_s" (optional), "type" (optional)}]}. Strict: unknown keys are errors.
std::vector<RadarSite> parse_sites_json(const nlohmann::json& j, const std::string& file);
std::vector<RadarSite> read_sites_json(const std::string& path);
nlohmann::json sites_to_json(const std::vector<RadarSite>& sites, const std::string& note);

struct ImportOptions {
  double sigma_range_m = 50.0;
  double sigma_azimuth_deg = 0.05;
  double sigma_elevation_deg = 0.1;   // --derive-elevation only
  double sigma_height_m = 25.0;       // the radars' height σ (Mode C: see NoiseSigma::height_m)
  bool derive_elevation = false;
  double adsb_sigma_range_m = 20.0;
  double adsb_sigma_azimuth_deg = 0.01;
  double adsb_sigma_elevation_deg = 0.01;
  double geoid_m = 0.0;
  double qnh_hpa = 1013.25;     // the local atmosphere for Mode C heights (barometric.hpp)
  double isa_deviation_k = 0.0;
  double height_window_s = 30.0;
  double gate_speed_mps = 400.0;
  double gate_distance_m = 3000.0;
  double gate_window_s = 60.0;
  // Threads for the import (0: the machine's cores). With two or more, the plots' geometry is
  // computed on a second thread while the reports are read, decoded and imported on the first,
  // and finish() runs its passes in two halves side by side; the result is the same.
  unsigned threads = 0;
};

// The optional kinematic columns of PLOTS.csv (recorded.hpp): flight level (Mode C, or ADS-B
// I021/145), ground speed and heading (I048/200, or the track angle of I021/160).
using PlotExtras = PlotKinematics;

struct ImportResult {
  Dataset dataset;                           // 3-D, WGS-84; plots sorted by time
  std::vector<PlotExtras> extras;            // parallel to dataset.plots
  std::map<int, std::string> target_names;   // target id → address or identity
  nlohmann::json summary;                    // IMPORT.json
  std::vector<std::string> warnings;
};

// The import block by block, so that a recording need not be held: add() every decoded block in
// file order (the times are unrolled in that order), then finish() once with the files' names and
// statistics (their blocks are not used). What it holds is the candidate plots (a hundred bytes
// each, in blocks given back to the system as finish() turns them into plots).
class ReportImporter {
 public:
  ReportImporter(std::vector<RadarSite> sites, const ImportOptions& options);
  ~ReportImporter();
  ReportImporter(const ReportImporter&) = delete;
  ReportImporter& operator=(const ReportImporter&) = delete;
  void add(const DecodedBlock& block);
  ImportResult finish(const std::vector<FileContents>& files);

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// The blocks of files already decoded.
ImportResult import_reports(const std::vector<FileContents>& files, const std::vector<RadarSite>& sites,
                            const ImportOptions& options);
// The recordings read in chunks and imported block by block, in file order (the first problem in
// file order is the error): what `regbench import asterix` writes and `regbench solve --asterix`
// solves.
ImportResult import_asterix_files(const std::vector<std::string>& paths, const std::vector<RadarSite>& sites,
                                  const ReadOptions& read, const ImportOptions& options);

// The elevation (degrees) at which a straight line of slant range r from `site`, at azimuth θ,
// reaches ellipsoidal height h; false when no elevation in [−90°, 90°] does.
bool elevation_for_height(const Geodetic& site, double range_m, double azimuth_deg, double height_m,
                          double& elevation_deg);
// The same with the site's ECEF position and ENU → ECEF rotation computed once by the caller.
bool elevation_for_height(const Vec3& site_ecef, const Mat3& enu_to_ecef, const Geodetic& site, double range_m,
                          double azimuth_deg, double height_m, double& elevation_deg);

// The position of a range–azimuth–height radar's plot (what the gate needs of it): the elevation at
// which the line of slant range r reaches ellipsoidal height h, and that point in ECEF. Newton steps
// on the exact slope (the ellipsoid's normal), the height of each trial point from one Bowring step
// for its latitude: the height is stationary in the latitude, so that step's error does not reach
// it. Heights agree with the exact inversion's to far below a micrometre, but the elevation is not
// elevation_for_height's to the last bit: --derive-elevation, which writes it, keeps that one.
class HeightLocator {
 public:
  explicit HeightLocator(const Geodetic& site);
  // False when no elevation in [-90°, 90°] reaches the height (as elevation_for_height).
  bool locate(double range_m, double azimuth_deg, double height_m, double& elevation_deg, Vec3& ecef) const;

 private:
  bool height_at(const Vec3& p, double& height_m, Vec3& normal) const;
  Geodetic site_;
  Vec3 origin_;
  Mat3 rotation_;
  double meridian_radius_m_ = 0.0, normal_radius_m_ = 0.0;  // at the site
};

// PLOTS.csv with the columns sensor,target,time_s,range_m,azimuth_deg,elevation_deg,
// flight_level,ground_speed_mps,heading_deg,height_m (a height sensor's elevation cell is empty,
// the others' height cell).
// `threads`: the rows formatted on two threads when it allows two (0: the machine's cores); the
// text is the same for any count.
void write_import_plots_csv(const ImportResult& r, const std::string& path, unsigned threads = 0);
void write_import_plots_csv(const ImportResult& r, std::ostream& out, unsigned threads = 0);
// Appends the shortest round-trip form of v (format_number's), without its general algorithm for
// the values ASTERIX items give (multiples of 2^-16: times, ranges, angles, speeds).
void append_shortest(std::string& out, double v);
// The same text as a stream produced while it is read (the import must outlive it).
std::unique_ptr<std::istream> import_plots_csv_stream(const ImportResult& r);
// The import as `regbench solve` reads SENSORS.json and PLOTS.csv after `regbench import`: the
// same parsers, checks and warnings on the same text (errors name the two given names; the
// lines are those of the PLOTS.csv import would write), without writing a file.
RecordedData import_as_recorded(const ImportResult& r, const std::string& sensors_name,
                                const std::string& plots_name, const PlotsReadOptions& options = {});
// DIR/SENSORS.json, DIR/PLOTS.csv, DIR/IMPORT.json.
void write_import(const ImportResult& r, const std::string& dir, unsigned threads = 0);

}  // namespace regbench::scenarios::asterix
