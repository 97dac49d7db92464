// A simulated trial → ASTERIX blocks (see asterix_export.hpp).
#include "regbench/scenarios/experiment/asterix_export.hpp"

#include "regbench/core/barometric.hpp"
#include "regbench/core/measurement_model.hpp"

#include <algorithm>
#include <cmath>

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

}  // namespace

ExportResult export_simulation(const Simulation& sim, const ScenarioSpec& spec, const ExportOptions& opt) {
  const Dataset& d = sim.dataset;
  if (d.frame != FrameKind::kWgs84 || d.dimension != 3)
    throw InputError("", 0, "--asterix", "an ASTERIX recording needs a 3-D WGS-84 scenario (geodetic sites and heights)");
  if (d.sensors.size() > 255) throw InputError("", 0, "--asterix", "at most 255 sensors (one SIC each)");
  ExportResult out;
  const Geodetic origin = d.has_common_origin ? d.common_origin : d.sensors.front().site.geodetic;
  const std::vector<SensorPlacement> place = d.placements();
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
    out.sites.push_back(r);
  }
  std::vector<Pending> pending;
  for (std::size_t k = 0; k < d.plots.size(); ++k) {
    const Plot& p = d.plots[k];
    const PlotTruth& truth = sim.truth[k];
    const Sensor& s = d.sensors[static_cast<std::size_t>(p.sensor)];
    const DataSource src{opt.sac, p.sensor + 1};
    const TargetTruth& tt = sim.targets[static_cast<std::size_t>(p.target)];
    const auto [speed, heading] = velocity(tt, truth.time_s);
    const double true_height = common_enu_to_geodetic(origin, truth.position).height_m;
    const double tod = time_of_day(opt.base_time_of_day_s + p.time_s);
    Mode3A m3a;
    m3a.code = (0x200 + p.target) & 0x0FFF;
    try {
      if (!s.reference) {
        Cat048Report r;
        r.source = src;
        r.time_of_day_s = tod;
        r.descriptor = {0xA0};
        r.position = PolarPosition{p.range_m / kMetresPerNm, p.azimuth_deg};
        r.mode3a = m3a;
        // Mode C: a range–azimuth–height sensor's measured (noisy) height, else the true one.
        const double mode_c_m = s.measures_height() ? p.height_m : true_height;
        r.flight_level = FlightLevel{false, false, flight_level_from_height(mode_c_m, {})};
        r.address = simulated_address(p.target);
        r.track_number = (p.target + 1) & 0x0FFF;
        r.velocity = PolarVelocity{speed / kMetresPerNm, heading};
        pending.push_back({p.time_s, 48, p.sensor, encode_record(r)});
        ++out.cat048;
      } else {
        const SensorPlacement& pl = place[static_cast<std::size_t>(p.sensor)];
        const double zero[5] = {0, 0, 0, 0, 0};
        const Vec3 common = corrected_point_direct(pl, 3, p.range_m, p.azimuth_deg,
                                                   third_coordinate(p, s.measurement), zero);
        const Geodetic g = common_enu_to_geodetic(origin, common);
        Cat021Report r;
        r.source = src;
        r.descriptor = {0x08};
        r.track_number = (p.target + 1) & 0x0FFF;
        r.time_applicability_position_s = tod;
        r.time_reception_position_s = tod;
        r.position_deg = std::array<double, 2>{g.lat_deg, g.lon_deg};
        r.position_hr_deg = std::array<double, 2>{g.lat_deg, g.lon_deg};
        r.address = simulated_address(p.target);
        r.geometric_height_ft = g.height_m / 0.3048;
        r.flight_level = flight_level_from_height(true_height, {});
        r.quality = {0x4E};
        r.mode3a = m3a;
        r.ground_vector = PolarVelocity{speed / kMetresPerNm, heading};
        pending.push_back({p.time_s, 21, p.sensor, encode_record(r)});
        ++out.cat021;
      }
    } catch (const InputError&) {
      ++out.not_encodable;  // beyond an item's range (I048/040 ends at 256 NM)
    }
  }
  // North markers of the radars.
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
  std::stable_sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) { return a.t < b.t; });
  std::vector<Bytes> group;
  int cat = -1, sensor = -1;
  auto flush = [&] {
    if (!group.empty()) out.blocks.push_back(make_block(cat, group));
    group.clear();
  };
  for (Pending& p : pending) {
    if (p.category != cat || p.sensor != sensor || static_cast<int>(group.size()) >= opt.records_per_block) {
      flush();
      cat = p.category;
      sensor = p.sensor;
    }
    group.push_back(std::move(p.record));
  }
  flush();
  return out;
}

}  // namespace regbench::scenarios::asterix
