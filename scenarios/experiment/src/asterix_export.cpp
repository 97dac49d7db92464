// A simulated trial → ASTERIX blocks (see asterix_export.hpp).
#include "regbench/scenarios/experiment/asterix_export.hpp"

#include "regbench/core/barometric.hpp"
#include "regbench/core/measurement_model.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "regbench/core/error.hpp"

namespace regbench::scenarios::asterix {

namespace {

constexpr double kMetresPerNm = 1852.0;

double time_of_day(double t) {
  double x = std::fmod(t, 86400.0);
  if (x < 0) x += 86400.0;
  return x;
}

struct Pending {
  double t = 0.0;
  int category = 0;
  int sensor = 0;
  Bytes record;
};

// Horizontal velocity of a target at time t in the common frame: speed (m/s), heading (°).
std::pair<double, double> velocity(const TargetTruth& tt, double t) {
  const Vec3 a = tt.horizontal_state(t - 0.5), b = tt.horizontal_state(t + 0.5);
  const double vx = b.x() - a.x(), vy = b.y() - a.y();
  double h = std::atan2(vx, vy) * 180.0 / M_PI;
  if (h < 0) h += 360.0;
  return {std::hypot(vx, vy), h};
}

// The site of every sensor as the import reads it: one SIC each, the reference an ADS-B station.
std::vector<RadarSite> radar_sites(const Dataset& d, const ScenarioSpec& spec, const ExportOptions& opt) {
  std::vector<RadarSite> sites;
  for (std::size_t i = 0; i < d.sensors.size(); ++i) {
    const Sensor& s = d.sensors[i];
    RadarSite r;
    r.id = s.id;
    r.sac = opt.sac;
    r.sic = static_cast<int>(i) + 1;
    r.lat_deg = s.site.geodetic.lat_deg;
    r.lon_deg = s.site.geodetic.lon_deg;
    r.ground_height_m = s.site.geodetic.height_m;
    r.rotation_period_s = spec.sensors[i].scan_period_s;
    r.type = s.reference ? "ADS-B" : "ModeS";
    sites.push_back(r);
  }
  return sites;
}

// What a plot's record carries besides its measurement.
struct PlotContext {
  DataSource source;
  double time_of_day_s = 0.0;
  Mode3A mode3a;
  double true_height_m = 0.0;  // the target's geodetic height at the plot's true time
  double speed_mps = 0.0, heading_deg = 0.0;
};

PlotContext context_of(const Simulation& sim, std::size_t k, const Geodetic& origin, const ExportOptions& opt) {
  const Plot& p = sim.dataset.plots[k];
  const PlotTruth& truth = sim.truth[k];
  PlotContext c;
  c.source = DataSource{opt.sac, p.sensor + 1};
  std::tie(c.speed_mps, c.heading_deg) = velocity(sim.targets[static_cast<std::size_t>(p.target)], truth.time_s);
  c.true_height_m = common_enu_to_geodetic(origin, truth.position).height_m;
  c.time_of_day_s = time_of_day(opt.base_time_of_day_s + p.time_s);
  c.mode3a.code = (0x200 + p.target) & 0x0FFF;
  return c;
}

// A radar's plot as a CAT048 target report (throws InputError beyond an item's range).
Bytes cat048_record(const Plot& p, const Sensor& s, const PlotContext& c) {
  Cat048Report r;
  r.source = c.source;
  r.time_of_day_s = c.time_of_day_s;
  r.descriptor = {0xA0};
  r.position = PolarPosition{p.range_m / kMetresPerNm, p.azimuth_deg};
  r.mode3a = c.mode3a;
  // Mode C: a range–azimuth–height sensor's measured (noisy) height, else the true one.
  const double mode_c_m = s.measures_height() ? p.height_m : c.true_height_m;
  r.flight_level = FlightLevel{false, false, flight_level_from_height(mode_c_m, {})};
  r.address = simulated_address(p.target);
  r.track_number = (p.target + 1) & 0x0FFF;
  r.velocity = PolarVelocity{c.speed_mps / kMetresPerNm, c.heading_deg};
  return encode_record(r);
}

// The reference sensor's plot as a CAT021 ADS-B report: its (unbiased) point as a geodetic position.
Bytes cat021_record(const Plot& p, const Sensor& s, const SensorPlacement& pl, const Geodetic& origin,
                    const PlotContext& c) {
  const double zero[5] = {0, 0, 0, 0, 0};
  const Vec3 common = corrected_point_direct(pl, 3, p.range_m, p.azimuth_deg, third_coordinate(p, s.measurement), zero);
  const Geodetic g = common_enu_to_geodetic(origin, common);
  Cat021Report r;
  r.source = c.source;
  r.descriptor = {0x08};
  r.track_number = (p.target + 1) & 0x0FFF;
  r.time_applicability_position_s = c.time_of_day_s;
  r.time_reception_position_s = c.time_of_day_s;
  r.position_deg = std::array<double, 2>{g.lat_deg, g.lon_deg};
  r.position_hr_deg = std::array<double, 2>{g.lat_deg, g.lon_deg};
  r.address = simulated_address(p.target);
  r.geometric_height_ft = g.height_m / 0.3048;
  r.flight_level = flight_level_from_height(c.true_height_m, {});
  r.quality = {0x4E};
  r.mode3a = c.mode3a;
  r.ground_vector = PolarVelocity{c.speed_mps / kMetresPerNm, c.heading_deg};
  return encode_record(r);
}

// One record per plot, counted by category; a plot no item can hold is counted as not encodable.
void add_plot_records(const Simulation& sim, const ExportOptions& opt, std::vector<Pending>& pending,
                      ExportResult& out) {
  const Dataset& d = sim.dataset;
  const Geodetic origin = d.has_common_origin ? d.common_origin : d.sensors.front().site.geodetic;
  const std::vector<SensorPlacement> place = d.placements();
  for (std::size_t k = 0; k < d.plots.size(); ++k) {
    const Plot& p = d.plots[k];
    const Sensor& s = d.sensors[static_cast<std::size_t>(p.sensor)];
    const PlotContext c = context_of(sim, k, origin, opt);
    try {
      if (!s.reference) {
        pending.push_back({p.time_s, 48, p.sensor, cat048_record(p, s, c)});
        ++out.cat048;
      } else {
        pending.push_back({p.time_s, 21, p.sensor,
                           cat021_record(p, s, place[static_cast<std::size_t>(p.sensor)], origin, c)});
        ++out.cat021;
      }
    } catch (const InputError&) {
      ++out.not_encodable;  // beyond an item's range (I048/040 ends at 256 NM)
    }
  }
}

// The radars' north markers (CAT034), one per scan, on each radar's own (offset) clock.
void add_north_markers(const Simulation& sim, const ScenarioSpec& spec, const ExportOptions& opt,
                       std::vector<Pending>& pending, ExportResult& out) {
  const Dataset& d = sim.dataset;
  for (std::size_t i = 0; i < d.sensors.size(); ++i) {
    if (d.sensors[i].reference) continue;
    const double period = spec.sensors[i].scan_period_s;
    const double clock = sim.biases[i][BiasComponent::kTime];
    for (double t = sim.scan_phase_s[i]; t < spec.duration_s; t += period) {
      ServiceMessage m;
      m.category = 34;
      m.source = DataSource{opt.sac, static_cast<int>(i) + 1};
      m.message_type = 1;
      m.time_of_day_s = time_of_day(opt.base_time_of_day_s + t + clock);
      m.rotation_period_s = period;
      pending.push_back({t + clock - 1e-9, 34, static_cast<int>(i), encode_record(m)});
      ++out.cat034;
    }
  }
}

// The records in time order (stable: ties keep their order), in blocks of one category and sensor
// of at most records_per_block records.
std::vector<Bytes> blocks_in_time_order(std::vector<Pending> pending, int records_per_block) {
  std::stable_sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) { return a.t < b.t; });
  std::vector<Bytes> blocks, group;
  int cat = -1, sensor = -1;
  auto flush = [&] {
    if (!group.empty()) blocks.push_back(make_block(cat, group));
    group.clear();
  };
  for (Pending& p : pending) {
    if (p.category != cat || p.sensor != sensor || static_cast<int>(group.size()) >= records_per_block) {
      flush();
      cat = p.category;
      sensor = p.sensor;
    }
    group.push_back(std::move(p.record));
  }
  flush();
  return blocks;
}

}  // namespace

ExportResult export_simulation(const Simulation& sim, const ScenarioSpec& spec, const ExportOptions& opt) {
  const Dataset& d = sim.dataset;
  if (d.frame != FrameKind::kWgs84 || d.dimension != 3)
    throw InputError("", 0, "--asterix", "an ASTERIX recording needs a 3-D WGS-84 scenario (geodetic sites and heights)");
  if (d.sensors.size() > 255) throw InputError("", 0, "--asterix", "at most 255 sensors (one SIC each)");
  ExportResult out;
  out.sites = radar_sites(d, spec, opt);
  std::vector<Pending> pending;
  add_plot_records(sim, opt, pending, out);
  add_north_markers(sim, spec, opt, pending, out);
  out.blocks = blocks_in_time_order(std::move(pending), opt.records_per_block);
  return out;
}

}  // namespace regbench::scenarios::asterix
