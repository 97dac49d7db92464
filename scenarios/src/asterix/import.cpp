// ASTERIX reports → SENSORS.json + PLOTS.csv (see import.hpp for the model).
#include "regbench/scenarios/asterix/import.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "regbench/core/barometric.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/csv_table.hpp"
#include "regbench/scenarios/json_fields.hpp"
#include "regbench/scenarios/recorded.hpp"

namespace regbench::scenarios::asterix {

namespace {

constexpr double kMetresPerNm = 1852.0;
constexpr double kMetresPerFoot = 0.3048;
constexpr double kDay = 86400.0;

// Unrolls time of day over midnight: each time is taken nearest to the previous one.
class TimeUnroller {
 public:
  double operator()(double tod) {
    if (!have_) {
      have_ = true;
      last_ = tod;
      return tod;
    }
    const double k = std::round((last_ - tod) / kDay);
    const double t = tod + k * kDay;
    if (std::floor(t / kDay) > std::floor(last_ / kDay)) ++rollovers;
    last_ = t;
    return t;
  }
  int rollovers = 0;

 private:
  bool have_ = false;
  double last_ = 0.0;
};

struct Candidate {
  int sensor = 0;  // index into the sensor list
  std::string target;
  std::optional<std::uint32_t> address;
  double t = 0.0;
  double range_m = 0.0, azimuth_deg = 0.0, elevation_deg = 0.0;
  std::optional<double> height_m;  // ellipsoidal
  PlotExtras extras;
  Vec3 ecef = Vec3::Zero();
  std::string reason;  // why it is left out; empty = kept
};

struct SensorEntry {
  std::string id;
  Geodetic site;
  bool reference = false;
  DataSource source;
};


std::optional<double> height_from_fl(double fl, const ImportOptions& opt) {
  return height_from_flight_level(fl, {opt.qnh_hpa, opt.isa_deviation_k, opt.geoid_m});
}

}  // namespace

// ---- sites -----------------------------------------------------------------------------------

std::vector<RadarSite> parse_sites_json(const nlohmann::json& j, const std::string& file) {
  FieldReader root(j, file);
  if (!root.is_object()) root.fail("the sites file must hold an object {\"sites\": [...]}");
  if (auto n = root.find("note")) n->as_string();
  std::vector<RadarSite> out;
  std::set<std::pair<int, int>> seen;
  std::set<std::string> ids;
  for (FieldReader s : root.at("sites").items()) {
    RadarSite r;
    r.id = s.at("id").as_string();
    if (r.id.empty() || r.id.find_first_of(",\"\n\r") != std::string::npos)
      s.at("id").fail("must be non-empty, without comma or quote");
    r.sac = s.at("sac").as_int();
    r.sic = s.at("sic").as_int();
    if (r.sac < 0 || r.sac > 255) s.at("sac").fail("must be in [0, 255]");
    if (r.sic < 0 || r.sic > 255) s.at("sic").fail("must be in [0, 255]");
    r.lat_deg = s.at("lat_deg").as_number();
    if (std::abs(r.lat_deg) > 90.0) s.at("lat_deg").fail("must be in [-90, 90]");
    r.lon_deg = s.at("lon_deg").as_number();
    if (std::abs(r.lon_deg) > 180.0) s.at("lon_deg").fail("must be in [-180, 180]");
    r.ground_height_m = s.at("ground_height_m").as_number();
    r.antenna_height_m = s.value_or("antenna_height_m", 0.0);
    r.rotation_period_s = s.value_or("rotation_period_s", 0.0);
    r.type = s.value_or("type", std::string());
    s.done();
    if (!seen.insert({r.sac, r.sic}).second)
      s.fail("SAC " + std::to_string(r.sac) + " / SIC " + std::to_string(r.sic) + " listed twice");
    if (!ids.insert(r.id).second) s.fail("site id '" + r.id + "' listed twice");
    out.push_back(r);
  }
  root.done();
  return out;
}

std::vector<RadarSite> read_sites_json(const std::string& path) {
  return parse_sites_json(read_json_file(path), path);
}

nlohmann::json sites_to_json(const std::vector<RadarSite>& sites, const std::string& note) {
  nlohmann::json j;
  j["note"] = note;
  j["sites"] = nlohmann::json::array();
  for (const RadarSite& s : sites) {
    nlohmann::json e = {{"id", s.id}, {"sac", s.sac}, {"sic", s.sic}, {"lat_deg", s.lat_deg},
                        {"lon_deg", s.lon_deg}, {"ground_height_m", s.ground_height_m},
                        {"antenna_height_m", s.antenna_height_m}};
    if (s.rotation_period_s > 0) e["rotation_period_s"] = s.rotation_period_s;
    if (!s.type.empty()) e["type"] = s.type;
    j["sites"].push_back(e);
  }
  return j;
}

// ---- geometry --------------------------------------------------------------------------------

bool elevation_for_height(const Geodetic& site, double range_m, double azimuth_deg, double height_m,
                          double& elevation_deg) {
  const Vec3 o = geodetic_to_ecef(site);
  const Mat3 R = enu_to_ecef_rotation(site);
  auto height_at = [&](double e) { return ecef_to_geodetic(o + R * polar_to_enu(range_m, azimuth_deg, e)).height_m; };
  // The height grows with elevation along a straight line of fixed length: bisection on a bracket,
  // started from the spherical-Earth answer.
  double lo = -90.0, hi = 90.0;
  if (height_m < height_at(lo) || height_m > height_at(hi)) return false;
  const double re = 6371000.0, hs = site.height_m;
  const double s = ((re + height_m) * (re + height_m) - (re + hs) * (re + hs) - range_m * range_m) /
                   (2.0 * range_m * (re + hs));
  double e = std::asin(std::clamp(s, -1.0, 1.0)) * 180.0 / M_PI;
  for (int it = 0; it < 100; ++it) {
    const double f = height_at(e) - height_m;
    if (std::abs(f) < 1e-4) break;
    (f > 0 ? hi : lo) = e;
    // Newton step with the local slope dh/dφ ≈ r cos φ (per radian); bisect when it leaves the bracket.
    const double slope = range_m * std::cos(e * M_PI / 180.0) * M_PI / 180.0;
    double next = slope > 1e-9 ? e - f / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    e = next;
  }
  elevation_deg = e;
  return true;
}

// ---- import ----------------------------------------------------------------------------------

ImportResult import_reports(const std::vector<FileContents>& files, const std::vector<RadarSite>& sites,
                            const ImportOptions& opt) {
  ImportResult out;
  std::map<DataSource, const RadarSite*> site_of;
  for (const RadarSite& s : sites) site_of[{s.sac, s.sic}] = &s;

  std::vector<SensorEntry> sensors;
  std::map<std::pair<int, DataSource>, int> sensor_index;  // (0 radar | 1 ADS-B, source) → index
  std::vector<Candidate> cands;
  std::map<std::string, long> left_out;
  struct PerSource {
    long reports = 0, with_position = 0, kept = 0, north_markers = 0;
    std::map<std::string, long> left_out;
    std::vector<double> marker_times;
  };
  std::map<std::pair<int, DataSource>, PerSource> per_source;
  long cat048 = 0, cat021 = 0, cat034 = 0, cat002 = 0, cat001 = 0, no_position = 0;
  TimeUnroller unroll;
  const RadarSite* first_site = nullptr;

  auto sensor_for = [&](int kind, const DataSource& src, const RadarSite* site) {
    auto key = std::make_pair(kind, src);
    auto it = sensor_index.find(key);
    if (it != sensor_index.end()) return it->second;
    SensorEntry e;
    e.source = src;
    e.reference = kind == 1;
    if (site) {
      e.id = site->id;
      e.site = site->antenna();
    } else {  // ADS-B station without a site: placed at the first radar's site (any point would do)
      e.id = "adsb-" + std::to_string(src.sac) + "-" + std::to_string(src.sic);
      e.site = first_site ? first_site->antenna() : Geodetic{};
    }
    if (kind == 1 && site) e.id = site->id;
    sensors.push_back(e);
    return sensor_index[key] = static_cast<int>(sensors.size() - 1);
  };
  auto leave_out = [&](PerSource& ps, const std::string& why) {
    ++ps.left_out[why];
    ++left_out[why];
  };

  // Pass 1: candidates in file order (time unrolled in that order).
  for (const FileContents& fc : files)
    for (const DecodedBlock& b : fc.blocks) {
      cat001 += static_cast<long>(b.cat001.size());
      for (const ServiceMessage& m : b.service) {
        if (m.category == 2) {
          ++cat002;
          continue;
        }
        ++cat034;
        double t = m.time_of_day_s ? unroll(*m.time_of_day_s) : 0.0;
        if (m.source && m.message_type && *m.message_type == 1 && m.time_of_day_s) {
          PerSource& ps = per_source[{0, *m.source}];
          ++ps.north_markers;
          ps.marker_times.push_back(t);
        }
      }
      for (const Cat048Report& r : b.cat048) {
        ++cat048;
        const double t = r.time_of_day_s ? unroll(*r.time_of_day_s) : 0.0;
        if (!r.source) {
          ++left_out["no data source (I048/010)"];
          continue;
        }
        PerSource& ps = per_source[{0, *r.source}];
        ++ps.reports;
        if (!r.position) {
          ++no_position;
          continue;
        }
        ++ps.with_position;
        if (!r.time_of_day_s) { leave_out(ps, "no time of day (I048/140)"); continue; }
        if (r.typ() == 0) { leave_out(ps, "no detection (I048/020 TYP 0)"); continue; }
        if (!r.descriptor.empty() && (r.descriptor[0] & 0x10)) { leave_out(ps, "simulated target (I048/020 SIM)"); continue; }
        auto sit = site_of.find(*r.source);
        if (sit == site_of.end()) { leave_out(ps, "radar without a site"); continue; }
        if (!first_site) first_site = sit->second;
        Candidate c;
        c.sensor = sensor_for(0, *r.source, sit->second);
        c.t = t;
        c.range_m = r.position->rho_nm * kMetresPerNm;
        c.azimuth_deg = r.position->theta_deg;
        if (r.address) {
          c.address = r.address;
          c.target = address_hex(*r.address);
        } else if (r.track_number) {
          c.target = (r.mode3a ? "A" + mode3a_octal(r.mode3a->code) : std::string()) + "/T" +
                     std::to_string(*r.track_number) + "@" + sit->second->id;
        } else {
          leave_out(ps, "no identity (no Mode S address, no track number)");
          continue;
        }
        if (r.flight_level && !r.flight_level->v && !r.flight_level->g) {
          c.extras.flight_level = r.flight_level->fl;
          c.height_m = height_from_fl(r.flight_level->fl, opt);
        }
        if (r.velocity) {
          c.extras.ground_speed_mps = r.velocity->ground_speed_nm_s * kMetresPerNm;
          c.extras.heading_deg = r.velocity->heading_deg;
        }
        cands.push_back(c);
      }
      for (const Cat021Report& r : b.cat021) {
        ++cat021;
        const auto tod = r.position_time_s();
        const double t = tod ? unroll(*tod) : 0.0;
        if (!r.source) { ++left_out["no data source (I021/010)"]; continue; }
        PerSource& ps = per_source[{1, *r.source}];
        ++ps.reports;
        const auto pos = r.best_position_deg();
        if (!pos) { ++no_position; continue; }
        ++ps.with_position;
        if (!tod) { leave_out(ps, "no time of position (I021/071, I021/073)"); continue; }
        if (!r.address) { leave_out(ps, "no identity (no I021/080 address)"); continue; }
        auto sit = site_of.find(*r.source);
        Candidate c;
        c.sensor = sensor_for(1, *r.source, sit == site_of.end() ? nullptr : sit->second);
        c.t = t;
        c.address = r.address;
        c.target = address_hex(*r.address);
        if (r.flight_level) c.extras.flight_level = *r.flight_level;
        if (r.ground_vector) {
          c.extras.ground_speed_mps = r.ground_vector->ground_speed_nm_s * kMetresPerNm;
          c.extras.heading_deg = r.ground_vector->heading_deg;
        }
        std::optional<double> h;
        if (r.geometric_height_ft) h = *r.geometric_height_ft * kMetresPerFoot;
        else if (r.flight_level) h = height_from_fl(*r.flight_level, opt);
        if (!h) { leave_out(ps, "no height (I021/140, I021/145)"); continue; }
        c.height_m = h;
        // Polar about the station's site; range < 0 is impossible here.
        c.range_m = -1.0;
        c.ecef = geodetic_to_ecef({(*pos)[0], (*pos)[1], *h});
        cands.push_back(c);
      }
    }
  // ADS-B stations placed before the first radar was seen are moved to it.
  for (SensorEntry& e : sensors)
    if (e.reference && e.id.rfind("adsb-", 0) == 0 && first_site) e.site = first_site->antenna();

  // Height of reports without their own: the same aircraft's nearest in time (by address).
  long own_height = 0, borrowed_height = 0;
  {
    std::map<std::string, std::vector<std::pair<double, double>>> heights;  // target → (t, h)
    for (const Candidate& c : cands)
      if (c.height_m) heights[c.target].push_back({c.t, *c.height_m});
    for (auto& [k, v] : heights) std::sort(v.begin(), v.end());
    for (Candidate& c : cands) {
      if (c.height_m) {
        if (c.range_m >= 0) ++own_height;
        continue;
      }
      auto it = heights.find(c.target);
      if (it != heights.end()) {
        const auto& v = it->second;
        auto j = std::lower_bound(v.begin(), v.end(), std::make_pair(c.t, -1e300));
        double best = 1e300, h = 0.0;
        for (auto k : {j, j == v.begin() ? j : j - 1})
          if (k != v.end() && std::abs(k->first - c.t) < best) {
            best = std::abs(k->first - c.t);
            h = k->second;
          }
        if (best <= opt.height_window_s) {
          c.height_m = h;
          ++borrowed_height;
          continue;
        }
      }
      c.reason = "no height (no valid Mode C, none of the same aircraft within the window)";
    }
  }

  // Elevation (radars) or polar coordinates (ADS-B), and the ECEF position for the gate.
  for (Candidate& c : cands) {
    if (!c.reason.empty()) continue;
    const SensorEntry& s = sensors[static_cast<std::size_t>(c.sensor)];
    if (s.reference) {
      const Polar p = enu_to_polar(geodetic_to_common_enu(s.site, ecef_to_geodetic(c.ecef)));
      c.range_m = p.range_m;
      c.azimuth_deg = p.azimuth_deg;
      c.elevation_deg = p.elevation_deg;
    } else {
      if (!elevation_for_height(s.site, c.range_m, c.azimuth_deg, *c.height_m, c.elevation_deg)) {
        c.reason = "height inconsistent with the slant range";
        continue;
      }
      c.ecef = geodetic_to_ecef(s.site) +
               enu_to_ecef_rotation(s.site) * polar_to_enu(c.range_m, c.azimuth_deg, c.elevation_deg);
    }
  }

  // Gate, per target over all sensors.
  long gate_rejected = 0;
  {
    std::map<std::string, std::vector<std::size_t>> by_target;
    for (std::size_t i = 0; i < cands.size(); ++i)
      if (cands[i].reason.empty()) by_target[cands[i].target].push_back(i);
    std::vector<std::size_t> reject;
    for (auto& [target, idx] : by_target) {
      std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return cands[a].t < cands[b].t; });
      std::size_t lo = 0;
      for (std::size_t a = 0; a < idx.size(); ++a) {
        const Candidate& ca = cands[idx[a]];
        while (cands[idx[lo]].t < ca.t - opt.gate_window_s) ++lo;
        int neighbours = 0, consistent = 0;
        for (std::size_t b = lo; b < idx.size() && cands[idx[b]].t <= ca.t + opt.gate_window_s; ++b) {
          if (b == a) continue;
          const Candidate& cb = cands[idx[b]];
          ++neighbours;
          if ((ca.ecef - cb.ecef).norm() <= opt.gate_speed_mps * std::abs(ca.t - cb.t) + opt.gate_distance_m)
            ++consistent;
        }
        if (neighbours > 0 && 2 * consistent < neighbours) reject.push_back(idx[a]);
      }
    }
    for (std::size_t i : reject) cands[i].reason = "rejected by the gate (implied speed)";
    gate_rejected = static_cast<long>(reject.size());
  }

  // Duplicates.
  {
    std::set<std::tuple<int, std::string, double>> seen;
    for (Candidate& c : cands)
      if (c.reason.empty() && !seen.insert({c.sensor, c.target, c.t}).second)
        c.reason = "duplicate (same sensor, target and time)";
  }

  // Sensors with kept plots, in the order radars then ADS-B, each by first appearance.
  std::vector<long> kept_per_sensor(sensors.size(), 0);
  for (Candidate& c : cands) {
    const SensorEntry& s = sensors[static_cast<std::size_t>(c.sensor)];
    PerSource& ps = per_source[{s.reference ? 1 : 0, s.source}];
    if (c.reason.empty()) {
      ++kept_per_sensor[static_cast<std::size_t>(c.sensor)];
      ++ps.kept;
    } else {
      leave_out(ps, c.reason);
    }
  }
  std::vector<int> new_index(sensors.size(), -1);
  Dataset& d = out.dataset;
  d.dimension = 3;
  d.frame = FrameKind::kWgs84;
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t i = 0; i < sensors.size(); ++i) {
      if (kept_per_sensor[i] == 0 || sensors[i].reference != (pass == 1)) continue;
      Sensor s;
      s.id = sensors[i].id;
      s.site.geodetic = sensors[i].site;
      s.reference = sensors[i].reference;
      if (s.reference) {
        s.sigma = {opt.adsb_sigma_range_m, opt.adsb_sigma_azimuth_deg, opt.adsb_sigma_elevation_deg};
        s.free = {false, false, false, false, false};
      } else {
        s.sigma = {opt.sigma_range_m, opt.sigma_azimuth_deg, opt.sigma_elevation_deg, opt.sigma_height_m};
        s.free = {true, true, false, false, false};
        if (!opt.derive_elevation) s.measurement = MeasurementKind::kSlantRangeAzimuthHeight;
      }
      new_index[i] = static_cast<int>(d.sensors.size());
      d.sensors.push_back(s);
    }
  std::vector<const Candidate*> kept;
  for (const Candidate& c : cands)
    if (c.reason.empty()) kept.push_back(&c);
  std::stable_sort(kept.begin(), kept.end(), [](const Candidate* a, const Candidate* b) { return a->t < b->t; });
  std::map<std::string, int> target_id;
  std::map<std::string, std::set<int>> radars_of_address;
  for (const Candidate* c : kept) {
    auto [it, fresh] = target_id.emplace(c->target, static_cast<int>(target_id.size()));
    if (fresh) out.target_names[it->second] = c->target;
    Plot p;
    p.sensor = new_index[static_cast<std::size_t>(c->sensor)];
    p.target = it->second;
    p.time_s = c->t;
    p.range_m = c->range_m;
    p.azimuth_deg = c->azimuth_deg;
    p.elevation_deg = c->elevation_deg;  // derived (radars) or exact (ADS-B); a height sensor ignores it
    if (d.sensors[static_cast<std::size_t>(p.sensor)].measures_height()) p.height_m = *c->height_m;
    d.plots.push_back(p);
    out.extras.push_back(c->extras);
    if (c->address && !sensors[static_cast<std::size_t>(c->sensor)].reference) radars_of_address[c->target].insert(p.sensor);
  }

  // Warnings and summary.
  for (const auto& [key, ps] : per_source)
    if (key.first == 0 && ps.with_position > 0 && !site_of.count(key.second))
      out.warnings.push_back("radar SAC " + std::to_string(key.second.sac) + " / SIC " +
                             std::to_string(key.second.sic) + " has no site in the sites file: its " +
                             std::to_string(ps.with_position) + " plots are left out");
  if (cat001 > 0)
    out.warnings.push_back(std::to_string(cat001) +
                           " CAT001 reports decoded but not imported (no Mode S address to associate them; "
                           "truncated time of day)");
  const long radars = static_cast<long>(std::count_if(d.sensors.begin(), d.sensors.end(), [](const Sensor& s) { return !s.reference; }));
  if (d.sensors.size() < 2)
    out.warnings.push_back("only " + std::to_string(d.sensors.size()) +
                           " sensor with plots: `regbench solve` needs at least two");
  long multi = 0;
  for (const auto& [a, s] : radars_of_address) multi += s.size() >= 2;

  nlohmann::json& j = out.summary;
  j["files"] = nlohmann::json::array();
  for (const FileContents& fc : files) {
    nlohmann::json f = {{"file", fc.file}, {"container", container_name(fc.container)}, {"bytes", fc.stats.bytes},
                        {"blocks", fc.stats.blocks}, {"bad_blocks_skipped", fc.stats.bad_blocks_skipped},
                        {"bytes_skipped", fc.stats.bytes_skipped}, {"skipped", fc.stats.skipped_reasons}};
    nlohmann::json bpc = nlohmann::json::object(), rpc = nlohmann::json::object();
    for (const auto& [c, n] : fc.stats.blocks_per_category) bpc[std::to_string(c)] = n;
    for (const auto& [c, n] : fc.stats.records_per_category) rpc[std::to_string(c)] = n;
    f["blocks_per_category"] = bpc;
    f["records_per_category"] = rpc;
    if (fc.container == Container::kPcap) {
      f["pcap_packets"] = fc.stats.packets;
      f["pcap_packets_skipped"] = fc.stats.packets_skipped;
    }
    j["files"].push_back(f);
  }
  j["reports"] = {{"cat048", cat048}, {"cat021", cat021}, {"cat034", cat034}, {"cat001_not_imported", cat001},
                  {"cat002", cat002}, {"without_measured_position", no_position}};
  j["sources"] = nlohmann::json::array();
  for (const auto& [key, ps] : per_source) {
    auto sit = site_of.find(key.second);
    nlohmann::json s = {{"kind", key.first == 0 ? "radar" : "adsb"}, {"sac", key.second.sac}, {"sic", key.second.sic},
                        {"site", sit == site_of.end() ? nlohmann::json(nullptr) : nlohmann::json(sit->second->id)},
                        {"reports", ps.reports}, {"with_position", ps.with_position}, {"kept", ps.kept},
                        {"left_out", ps.left_out}};
    if (key.first == 0) {
      s["north_markers"] = ps.north_markers;
      if (ps.marker_times.size() >= 2) {
        std::vector<double> dt;
        for (std::size_t k = 1; k < ps.marker_times.size(); ++k) dt.push_back(ps.marker_times[k] - ps.marker_times[k - 1]);
        std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
        s["median_scan_period_s"] = dt[dt.size() / 2];
      }
    }
    j["sources"].push_back(s);
  }
  j["left_out"] = left_out;
  j["kept_plots"] = d.plots.size();
  j["sensors"] = {{"radars", radars}, {"references", static_cast<long>(d.sensors.size()) - radars}};
  j["targets"] = target_id.size();
  j["mode_s_addresses_seen_by_two_or_more_radars"] = multi;
  j["height"] = {{"own_mode_c", own_height}, {"from_another_report_of_the_aircraft", borrowed_height},
                 {"model", "flight level -> pressure (ISA) -> geopotential height in the ISA with QNH " + format_number(opt.qnh_hpa) + " hPa and ISA deviation " + format_number(opt.isa_deviation_k) + " K -> geometric height, + geoid_m " + format_number(opt.geoid_m) + " (core/barometric.hpp)"},
                 {"radars", opt.derive_elevation ? "elevation derived from the height (--derive-elevation)"
                                                 : "range_azimuth_height, sigma_height_m " + format_number(opt.sigma_height_m)}};
  j["gate"] = {{"speed_mps", opt.gate_speed_mps}, {"distance_m", opt.gate_distance_m}, {"window_s", opt.gate_window_s},
               {"rejected", gate_rejected}};
  if (!d.plots.empty())
    j["time"] = {{"first_s", d.plots.front().time_s}, {"last_s", d.plots.back().time_s}, {"midnight_rollovers", unroll.rollovers}};
  j["warnings"] = out.warnings;
  return out;
}

void write_import_plots_csv(const ImportResult& r, const std::string& path) {
  std::ostringstream o;
  o << "sensor,target,time_s,range_m,azimuth_deg,elevation_deg,flight_level,ground_speed_mps,heading_deg,height_m\n";
  auto opt = [](const std::optional<double>& v) { return v ? format_number(*v) : std::string(); };
  for (std::size_t i = 0; i < r.dataset.plots.size(); ++i) {
    const Plot& p = r.dataset.plots[i];
    const PlotExtras& e = r.extras[i];
    o << csv_escape(r.dataset.sensors[static_cast<std::size_t>(p.sensor)].id) << ','
      << csv_escape(r.target_names.at(p.target)) << ',' << format_number(p.time_s) << ','
      << format_number(p.range_m) << ',' << format_number(p.azimuth_deg) << ','
      << (std::isnan(p.height_m) ? format_number(p.elevation_deg) : std::string()) << ',' << opt(e.flight_level)
      << ',' << opt(e.ground_speed_mps) << ',' << opt(e.heading_deg) << ','
      << (std::isnan(p.height_m) ? std::string() : format_number(p.height_m)) << '\n';
  }
  write_file_atomically(path, o.str());
}

void write_import(const ImportResult& r, const std::string& dir) {
  write_sensors_json(r.dataset, dir + "/SENSORS.json");
  write_import_plots_csv(r, dir + "/PLOTS.csv");
  write_file_atomically(dir + "/IMPORT.json", r.summary.dump(2) + "\n");
}

}  // namespace regbench::scenarios::asterix
