// ASTERIX reports → SENSORS.json + PLOTS.csv (see import.hpp for the model).
#include "regbench/scenarios/io/asterix/import.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <new>
#include <type_traits>
#include <set>
#include <istream>
#include <iterator>
#include <ostream>
#include <streambuf>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "regbench/core/barometric.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/io/sensor_id.hpp"
#include "../huge_pages.hpp"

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

// Why a candidate is left out (kReasons' text); 0: kept.
enum class Reason : std::uint8_t { kKept, kHeightInconsistent, kNoHeight, kGate, kDuplicate };
constexpr const char* kReasons[] = {
    "", "height inconsistent with the slant range",
    "no height (no valid Mode C, none of the same aircraft within the window)",
    "rejected by the gate (implied speed)", "duplicate (same sensor, target and time)"};

// A report that may become a plot. Absent values are NaN (no decoded value is one): the record is
// 104 bytes, and a day of a national network holds some ten million of them.
struct Candidate {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  double t = 0.0;
  double range_m = 0.0, azimuth_deg = 0.0, elevation_deg = 0.0;
  double height_m = kNone;  // ellipsoidal
  double flight_level = kNone, ground_speed_mps = kNone, heading_deg = kNone;  // PlotExtras
  Vec3 ecef = Vec3::Zero();
  int sensor = 0;  // index into the sensor list
  int key = 0;     // index into the target names (Mode S address or identity)
  bool address = false;  // the key is a Mode S address
  Reason reason = Reason::kKept;
  bool kept() const { return reason == Reason::kKept; }
  bool has_height() const { return !std::isnan(height_m); }
  PlotExtras extras() const {
    auto opt = [](double v) { return std::isnan(v) ? std::nullopt : std::optional<double>(v); };
    return {opt(flight_level), opt(ground_speed_mps), opt(heading_deg)};
  }
};
static_assert(sizeof(Candidate) == 104);
static_assert(std::is_trivially_destructible_v<Candidate>);

// The candidates in blocks of 8 MiB, each its own mapping of huge pages (a fault per 2 MiB while
// it fills, huge_pages.hpp): the storage grows without copying what it holds, and a block whose
// kept candidates have all become plots goes back to the system at once. A recording comes
// roughly in time order, and the plots are made in time order, so the blocks are given back one
// after the other while the plots grow: the memory held beyond the plots stays that of a few
// blocks (the blocks of a recording out of order are given back later).
class CandidateStore {
 public:
  static constexpr std::size_t kBytes = 4 * huge_pages::kHuge;
  static constexpr std::size_t kBlock = kBytes / sizeof(Candidate);
  CandidateStore() = default;
  CandidateStore(const CandidateStore&) = delete;
  CandidateStore& operator=(const CandidateStore&) = delete;

  std::size_t size() const { return n_; }
  std::size_t blocks() const { return blocks_.size(); }
  static std::size_t block_of(std::size_t i) { return i / kBlock; }
  Candidate& operator[](std::size_t i) { return block(i / kBlock)[i % kBlock]; }
  const Candidate& operator[](std::size_t i) const { return block(i / kBlock)[i % kBlock]; }
  void push_back(const Candidate& c) {
    if (n_ % kBlock == 0) blocks_.emplace_back(kBytes);
    new (&block(blocks_.size() - 1)[n_ % kBlock]) Candidate(c);
    ++n_;
  }
  // Block b's storage given back (its candidates are not read again).
  void release(std::size_t b) { blocks_[b].release(); }
  void clear() {
    blocks_.clear();
    n_ = 0;
  }

 private:
  Candidate* block(std::size_t b) const { return reinterpret_cast<Candidate*>(blocks_[b].data()); }
  std::vector<huge_pages::Mapping> blocks_;
  std::size_t n_ = 0;
};

// A kept candidate's time and index: the keys of the plots' time order.
struct TimeIndex {
  double t;
  std::size_t i;
  bool operator<(const TimeIndex& o) const { return t < o.t || (t == o.t && i < o.i); }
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

// A reported flight level or height as PLOTS.csv accepts it (core/plausible.hpp), else none: a
// code outside those ranges (FL -2,048, a geometric height of -60 km) is no aircraft's, and a
// plot written with it would be refused by the reader of the file.
std::optional<double> plausible_flight_level(double fl) {
  return plausible::kFlightLevel.contains(fl) ? std::optional<double>(fl) : std::nullopt;
}
std::optional<double> plausible_height(std::optional<double> h) {
  return h && plausible::kPlotHeight.contains(*h) ? h : std::nullopt;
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
    r.id = read_sensor_id(s.at("id"));  // it becomes a sensor's id in SENSORS.json
    r.sac = s.at("sac").as_int();
    r.sic = s.at("sic").as_int();
    if (r.sac < 0 || r.sac > 255) s.at("sac").fail("must be in [0, 255]");
    if (r.sic < 0 || r.sic > 255) s.at("sic").fail("must be in [0, 255]");
    r.lat_deg = s.at("lat_deg").as_number();
    if (std::abs(r.lat_deg) > 90.0) s.at("lat_deg").fail("must be in [-90, 90]");
    r.lon_deg = s.at("lon_deg").as_number();
    if (std::abs(r.lon_deg) > 180.0) s.at("lon_deg").fail("must be in [-180, 180]");
    // The antenna is a sensor's site (SENSORS.json's ranges: plausible.hpp).
    r.ground_height_m = s.at("ground_height_m").as_number_in(plausible::kSiteUp);
    if (auto a = s.find("antenna_height_m")) r.antenna_height_m = a->as_number_in(plausible::kSiteUp);
    if (!plausible::kSiteUp.contains(r.antenna().height_m))
      s.at("ground_height_m").fail("ground_height_m + antenna_height_m = " + format_number(r.antenna().height_m) +
                                   " m outside the plausible site heights " + plausible::describe(plausible::kSiteUp));
    if (auto p = s.find("rotation_period_s")) r.rotation_period_s = p->as_number_in(plausible::kScanPeriod);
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
  return elevation_for_height(geodetic_to_ecef(site), enu_to_ecef_rotation(site), site, range_m, azimuth_deg,
                              height_m, elevation_deg);
}

bool elevation_for_height(const Vec3& o, const Mat3& R, const Geodetic& site, double range_m, double azimuth_deg,
                          double height_m, double& elevation_deg) {
  auto height_at = [&](double e) { return ecef_to_geodetic(o + R * polar_to_enu(range_m, azimuth_deg, e)).height_m; };
  // The height grows with elevation along a straight line of fixed length: bisection on a bracket,
  // started from the spherical-Earth answer.
  double lo = -90.0, hi = 90.0;
  // Straight down and straight up the heights are the site's ∓ r (to far below a millimetre):
  // the exact check only near those ends.
  const bool inside = height_m > site.height_m - range_m + 1e-3 && height_m < site.height_m + range_m - 1e-3;
  if (!inside && (height_m < height_at(lo) || height_m > height_at(hi))) return false;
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

namespace {
constexpr double kWgs84A = 6378137.0, kWgs84F = 1.0 / 298.257223563;
constexpr double kWgs84E2 = kWgs84F * (2.0 - kWgs84F), kWgs84B = kWgs84A * (1.0 - kWgs84F);
constexpr double kWgs84Ep2 = kWgs84E2 / ((1.0 - kWgs84F) * (1.0 - kWgs84F));  // e'^2
// Nearer the polar axis than this the Bowring step loses accuracy: the exact inversion there.
constexpr double kNearAxisM = 100000.0;
}  // namespace

HeightLocator::HeightLocator(const Geodetic& site)
    : site_(site), origin_(geodetic_to_ecef(site)), rotation_(enu_to_ecef_rotation(site)) {
  const double s = std::sin(site.lat_deg * M_PI / 180.0), w = std::sqrt(1.0 - kWgs84E2 * s * s);
  meridian_radius_m_ = kWgs84A * (1.0 - kWgs84E2) / (w * w * w);
  normal_radius_m_ = kWgs84A / w;
}

bool HeightLocator::height_at(const Vec3& p, double& height_m, Vec3& normal) const {
  const double pxy = std::sqrt(p.x() * p.x() + p.y() * p.y());
  if (pxy < kNearAxisM) return false;
  // Bowring: the parametric latitude's tangent, then the geodetic latitude's sine and cosine.
  const double t = (kWgs84A * p.z()) / (kWgs84B * pxy);
  const double cb = 1.0 / std::sqrt(1.0 + t * t), sb = t * cb;
  const double num = p.z() + kWgs84Ep2 * kWgs84B * sb * sb * sb, den = pxy - kWgs84E2 * kWgs84A * cb * cb * cb;
  const double inv = 1.0 / std::sqrt(num * num + den * den);
  const double c = den * inv, s = num * inv;
  height_m = pxy * c + p.z() * s - kWgs84A * std::sqrt(1.0 - kWgs84E2 * s * s);
  normal = {c * p.x() / pxy, c * p.y() / pxy, s};
  return true;
}

bool HeightLocator::locate(double range_m, double azimuth_deg, double height_m, double& elevation_deg,
                           Vec3& ecef) const {
  const double hs = site_.height_m;
  if (!(height_m > hs - range_m + 1e-3 && height_m < hs + range_m - 1e-3)) {  // near the ends: as before
    if (!elevation_for_height(origin_, rotation_, site_, range_m, azimuth_deg, height_m, elevation_deg)) return false;
    ecef = origin_ + rotation_ * polar_to_enu(range_m, azimuth_deg, elevation_deg);
    return true;
  }
  const double az = azimuth_deg * M_PI / 180.0;
  // The start: the answer on the sphere of the ellipsoid's radius of curvature along the azimuth.
  const double sa = std::sin(az), ca = std::cos(az);
  const double re = 1.0 / (ca * ca / meridian_radius_m_ + sa * sa / normal_radius_m_);
  double e = std::asin(std::clamp(((re + height_m) * (re + height_m) - (re + hs) * (re + hs) - range_m * range_m) /
                                      (2.0 * range_m * (re + hs)), -1.0, 1.0));
  const Vec3 horizontal = rotation_ * Vec3(sa, ca, 0.0), up = rotation_.col(2);
  double lo = -M_PI / 2, hi = M_PI / 2;
  for (int it = 0; it < 60; ++it) {
    const double se = std::sin(e), ce = std::cos(e);
    ecef = origin_ + range_m * (ce * horizontal + se * up);
    double h = 0.0;
    Vec3 normal;
    if (!height_at(ecef, h, normal)) break;
    const double f = h - height_m;
    if (std::abs(f) < 1e-7) {
      elevation_deg = e * 180.0 / M_PI;
      return true;
    }
    (f > 0 ? hi : lo) = e;
    const double slope = range_m * normal.dot(ce * up - se * horizontal);
    double next = slope > 0.0 ? e - f / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    e = next;
  }
  // Near the polar axis, or no convergence: the exact form.
  if (!elevation_for_height(origin_, rotation_, site_, range_m, azimuth_deg, height_m, elevation_deg)) return false;
  ecef = origin_ + rotation_ * polar_to_enu(range_m, azimuth_deg, elevation_deg);
  return true;
}

// ---- import ----------------------------------------------------------------------------------

namespace {

struct PerSource {
  long reports = 0, with_position = 0, kept = 0, north_markers = 0;
  std::map<std::string, long> left_out;
  std::vector<double> marker_times;
};

using SourceKey = std::pair<int, DataSource>;  // (0 radar | 1 ADS-B, source)

// Runs a and b, side by side when there is enough work (the harness runs on two cores).
template <class A, class B>
void side_by_side(bool enough_work, const A& a, const B& b) {
  if (!enough_work) {
    a();
    b();
    return;
  }
  std::thread other([&] { b(); });
  a();
  other.join();
}

unsigned threads_of(const ImportOptions& o) {
  return o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
}

// Whether n items are worth two threads, and two are allowed.
bool split(const ImportOptions& o, std::size_t n) { return n >= 20000 && threads_of(o) >= 2; }

// Runs f(lo, hi) over [0, n) in two halves, side by side when there is enough work: the
// per-plot geometry is independent plot by plot, the gate target by target.
template <class F>
void in_parallel(std::size_t n, bool enough_work, const F& f) {
  side_by_side(enough_work, [&] { f(std::size_t{0}, n / 2); }, [&] { f(n / 2, n); });
}
// The same with the half's number (0, 1) first, for what each half gathers on its own.
template <class F>
void in_halves(std::size_t n, bool enough_work, const F& f) {
  side_by_side(enough_work, [&] { f(0, std::size_t{0}, n / 2); }, [&] { f(1, n / 2, n); });
}

// The six upper-case hex digits of a Mode S address, without a formatting call per plot.
std::string hex6(std::uint32_t a) {
  static const char* kDigits = "0123456789ABCDEF";
  std::string s(6, '0');
  for (int k = 5; k >= 0; --k, a >>= 4) s[static_cast<std::size_t>(k)] = kDigits[a & 15];
  return s;
}

// A radar's site as the location of its plots needs it, computed once.
struct SiteGeometry {
  explicit SiteGeometry(const Geodetic& site)
      : origin(geodetic_to_ecef(site)), rotation(enu_to_ecef_rotation(site)), locator(site) {}
  Vec3 origin;
  Mat3 rotation;
  HeightLocator locator;
};

// A radar plot's elevation and ECEF position from its range, azimuth and height; or why not.
void locate_radar_plot(Candidate& c, const Geodetic& site, const SiteGeometry& g, bool derive_elevation) {
  if (!derive_elevation) {
    if (!g.locator.locate(c.range_m, c.azimuth_deg, c.height_m, c.elevation_deg, c.ecef))
      c.reason = Reason::kHeightInconsistent;
  } else if (!elevation_for_height(g.origin, g.rotation, site, c.range_m, c.azimuth_deg, c.height_m,
                                   c.elevation_deg)) {
    c.reason = Reason::kHeightInconsistent;
  } else {
    c.ecef = g.origin + g.rotation * polar_to_enu(c.range_m, c.azimuth_deg, c.elevation_deg);
  }
}

// Locates radar candidates on a thread of its own while the recording is read: the reading, the
// decoding and the import stay on one thread, the reports in its cache (decoded on one thread and
// imported on another, they crossed between the cores and cost more than the decoding), and the
// geometry, which depends only on the candidate and its sensor's site, runs beside them. The
// importer hands over runs of candidates it will not touch again before finish(), with the sensors
// that appeared since: the thread keeps its own copy of them, as the importer's list grows.
class BackgroundLocator {
 public:
  struct Sensor {
    bool reference = false;
    Geodetic site;
    SiteGeometry geometry;
  };
  explicit BackgroundLocator(bool derive_elevation) : derive_elevation_(derive_elevation), thread_([this] { run(); }) {}
  BackgroundLocator(const BackgroundLocator&) = delete;
  BackgroundLocator& operator=(const BackgroundLocator&) = delete;
  ~BackgroundLocator() { stop(); }

  // c[0, n) to locate, after the work posted before; `added`: the sensors that appeared since.
  void post(Candidate* c, std::size_t n, std::vector<Sensor> added) {
    {
      std::lock_guard<std::mutex> lock(m_);
      queue_.push_back({c, n, std::move(added)});
      posted_ += n;
    }
    changed_.notify_one();
  }
  // Stops once the run in hand is located; returns how many candidates, from the first, are
  // located. The runs not begun are left to the caller (finish() locates them on two threads
  // rather than wait for this one).
  std::size_t stop() {
    {
      std::lock_guard<std::mutex> lock(m_);
      done_ = true;
      for (const Work& w : queue_) posted_ -= w.n;
      queue_.clear();
    }
    changed_.notify_one();
    if (thread_.joinable()) thread_.join();
    return posted_;
  }

 private:
  struct Work {
    Candidate* c;
    std::size_t n;
    std::vector<Sensor> added;
  };
  void run() {
    std::vector<Sensor> sensors;
    for (;;) {
      Work w;
      {
        std::unique_lock<std::mutex> lock(m_);
        changed_.wait(lock, [&] { return !queue_.empty() || done_; });
        if (queue_.empty()) return;
        w = std::move(queue_.front());
        queue_.pop_front();
      }
      std::move(w.added.begin(), w.added.end(), std::back_inserter(sensors));
      for (std::size_t i = 0; i < w.n; ++i) {
        Candidate& c = w.c[i];
        const Sensor& s = sensors[static_cast<std::size_t>(c.sensor)];
        if (!s.reference && c.has_height()) locate_radar_plot(c, s.site, s.geometry, derive_elevation_);
      }
    }
  }
  const bool derive_elevation_;
  std::mutex m_;
  std::condition_variable changed_;
  std::deque<Work> queue_;
  bool done_ = false;
  std::size_t posted_ = 0;
  std::thread thread_;  // last: it starts once the rest is constructed
};

}  // namespace

// What pass 1 gathers over the blocks, and the later passes over the candidates.
struct ReportImporter::State {
  std::vector<RadarSite> sites;
  ImportOptions opt;
  std::map<DataSource, const RadarSite*> site_of;
  std::vector<SensorEntry> sensors;
  std::vector<SiteGeometry> geometry;  // by sensor
  std::map<SourceKey, int> sensor_index;
  CandidateStore cands;
  std::vector<std::string> names;            // by Candidate::key
  std::unordered_map<std::string, int> key_of;
  std::unordered_map<std::uint32_t, int> key_of_address;
  std::map<std::string, long> left_out;
  std::map<SourceKey, PerSource> per_source;
  long cat048 = 0, cat021 = 0, cat034 = 0, cat002 = 0, cat001 = 0, no_position = 0;
  TimeUnroller unroll;
  const RadarSite* first_site = nullptr;
  // The last source looked up: blocks hold one source's reports, so most lookups repeat.
  SourceKey last_key{-1, {}};
  PerSource* last_ps = nullptr;

  // The last radar's site and sensor, for the same reason.
  DataSource last_radar{-1, -1};
  const RadarSite* last_radar_site = nullptr;
  int last_radar_sensor = -1;
  const RadarSite* radar_site(const DataSource& src) {
    if (!(src == last_radar)) {
      auto it = site_of.find(src);
      last_radar = src;
      last_radar_site = it == site_of.end() ? nullptr : it->second;
      last_radar_sensor = -1;
    }
    return last_radar_site;
  }
  int radar_sensor(const DataSource& src, const RadarSite* site) {  // after radar_site(src)
    if (last_radar_sensor < 0) last_radar_sensor = sensor_for(0, src, site);
    return last_radar_sensor;
  }

  PerSource& source(int kind, const DataSource& src) {
    const SourceKey k{kind, src};
    if (!last_ps || !(last_key == k)) {
      last_ps = &per_source[k];
      last_key = k;
    }
    return *last_ps;
  }
  void leave_out(PerSource& ps, const std::string& why) {
    ++ps.left_out[why];
    ++left_out[why];
  }
  int key(const std::string& target) {
    auto [it, fresh] = key_of.emplace(target, static_cast<int>(names.size()));
    if (fresh) names.push_back(target);
    return it->second;
  }
  int address_key(std::uint32_t address) {
    auto it = key_of_address.find(address);
    if (it != key_of_address.end()) return it->second;
    const int k = key(hex6(address & 0xFFFFFFu));
    key_of_address.emplace(address, k);
    return k;
  }
  // With two threads, the candidates are located on the second as they come (BackgroundLocator):
  // [0, posted) have been handed to it, and the sensors [0, sensors_posted).
  bool locate_beside = false;  // two or more threads
  std::unique_ptr<BackgroundLocator> locator;
  std::size_t posted = 0, sensors_posted = 0;
  void push(const Candidate& c);
  // Heights of flight levels, which come in quarters: computed once each.
  std::vector<double> height_of_quarter_fl;
  std::optional<double> height(double fl);
  int sensor_for(int kind, const DataSource& src, const RadarSite* site);
  void distinct_adsb_ids();
  void add_service(const ServiceMessage& m);
  void add_048(const Cat048Report& r);
  void add_021(const Cat021Report& r);
  std::vector<long> count_kept();
  std::vector<int> make_sensors(const std::vector<long>& kept, Dataset& d) const;
  long number_targets(const std::vector<TimeIndex>& kept, std::vector<int>& target_id, ImportResult& out) const;
  void make_plots(const std::vector<TimeIndex>& kept, const std::vector<int>& index_of,
                  const std::vector<int>& target_id, ImportResult& out);
  std::vector<std::string> warnings(const Dataset& d) const;
  nlohmann::json summary(const std::vector<FileContents>& files, const Dataset& d, std::size_t targets, long multi,
                         std::pair<long, long> heights, long gate_rejected,
                         const std::vector<std::string>& warnings) const;
};

std::optional<double> ReportImporter::State::height(double fl) {
  constexpr double kQuarters = 65536.0;
  const double q = fl * 4.0 + kQuarters / 2;
  if (!(q >= 0.0 && q < kQuarters && q == std::floor(q))) return plausible_height(height_from_fl(fl, opt));
  if (height_of_quarter_fl.empty())
    height_of_quarter_fl.assign(static_cast<std::size_t>(kQuarters), std::numeric_limits<double>::quiet_NaN());
  double& h = height_of_quarter_fl[static_cast<std::size_t>(q)];
  if (std::isnan(h)) h = *height_from_fl(fl, opt);
  return plausible_height(h);
}

int ReportImporter::State::sensor_for(int kind, const DataSource& src, const RadarSite* site) {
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
  geometry.emplace_back(e.site);  // final for a radar (an ADS-B station's may move; not used for it)
  return sensor_index[key] = static_cast<int>(sensors.size() - 1);
}

// An ADS-B station named after a site that a radar also reports from (one SAC/SIC for both), or
// whose "adsb-SAC-SIC" is a site's id, takes "-adsb" after its name: sensor ids are unique.
void ReportImporter::State::distinct_adsb_ids() {
  std::set<std::string> taken;
  for (const SensorEntry& e : sensors)
    if (!e.reference) taken.insert(e.id);
  for (const RadarSite& s : sites) taken.insert(s.id);
  for (SensorEntry& e : sensors) {
    if (!e.reference) continue;
    const bool own_site = site_of.count(e.source) && site_of.at(e.source)->id == e.id &&
                          !std::any_of(sensors.begin(), sensors.end(), [&](const SensorEntry& r) {
                            return !r.reference && r.id == e.id;
                          });
    if (!own_site)
      while (taken.count(e.id)) e.id += "-adsb";
    taken.insert(e.id);
  }
}

void ReportImporter::State::add_service(const ServiceMessage& m) {
  if (m.category == 2) {
    ++cat002;
    return;
  }
  ++cat034;
  double t = m.time_of_day_s ? unroll(*m.time_of_day_s) : 0.0;
  if (m.source && m.message_type && *m.message_type == 1 && m.time_of_day_s) {
    PerSource& ps = source(0, *m.source);
    ++ps.north_markers;
    ps.marker_times.push_back(t);
  }
}

void ReportImporter::State::add_048(const Cat048Report& r) {
  ++cat048;
  const double t = r.time_of_day_s ? unroll(*r.time_of_day_s) : 0.0;
  if (!r.source) {
    ++left_out["no data source (I048/010)"];
    return;
  }
  PerSource& ps = source(0, *r.source);
  ++ps.reports;
  if (!r.position) {
    ++no_position;
    return;
  }
  ++ps.with_position;
  if (!r.time_of_day_s) return leave_out(ps, "no time of day (I048/140)");
  if (r.typ() == 0) return leave_out(ps, "no detection (I048/020 TYP 0)");
  if (!r.descriptor.empty() && (r.descriptor[0] & 0x10)) return leave_out(ps, "simulated target (I048/020 SIM)");
  const RadarSite* site = radar_site(*r.source);
  if (!site) return leave_out(ps, "radar without a site");
  if (!first_site) first_site = site;
  Candidate c;
  c.sensor = radar_sensor(*r.source, site);
  c.t = t;
  c.range_m = r.position->rho_nm * kMetresPerNm;
  c.azimuth_deg = r.position->theta_deg;
  if (r.address) {
    c.address = true;
    c.key = address_key(*r.address);
  } else if (r.track_number) {
    c.key = key((r.mode3a ? "A" + mode3a_octal(r.mode3a->code) : std::string()) + "/T" +
                std::to_string(*r.track_number) + "@" + site->id);
  } else {
    return leave_out(ps, "no identity (no Mode S address, no track number)");
  }
  if (r.flight_level && !r.flight_level->v && !r.flight_level->g) {
    if (plausible_flight_level(r.flight_level->fl)) {
      c.flight_level = r.flight_level->fl;
      c.height_m = height(r.flight_level->fl).value_or(Candidate::kNone);
    }
  }
  if (r.velocity) {
    c.ground_speed_mps = r.velocity->ground_speed_nm_s * kMetresPerNm;
    c.heading_deg = r.velocity->heading_deg;
  }
  // Located by finish(), on every thread, once the heights that must be borrowed are known (this
  // thread, which adds every report in file order, is the slower of the two that read).
  c.elevation_deg = std::numeric_limits<double>::quiet_NaN();
  push(c);
}

void ReportImporter::State::add_021(const Cat021Report& r) {
  ++cat021;
  const auto tod = r.position_time_s();
  const double t = tod ? unroll(*tod) : 0.0;
  if (!r.source) {
    ++left_out["no data source (I021/010)"];
    return;
  }
  PerSource& ps = source(1, *r.source);
  ++ps.reports;
  const auto pos = r.best_position_deg();
  if (!pos) {
    ++no_position;
    return;
  }
  ++ps.with_position;
  if (!tod) return leave_out(ps, "no time of position (I021/071, I021/073)");
  if (!r.address) return leave_out(ps, "no identity (no I021/080 address)");
  if (!plausible::kLatitude.contains((*pos)[0]) || !plausible::kLongitude.contains((*pos)[1]))
    return leave_out(ps, "position outside the latitudes and longitudes (I021/130, I021/131)");
  auto sit = site_of.find(*r.source);
  Candidate c;
  c.sensor = sensor_for(1, *r.source, sit == site_of.end() ? nullptr : sit->second);
  c.t = t;
  c.address = true;
  c.key = address_key(*r.address);
  const std::optional<double> fl = r.flight_level ? plausible_flight_level(*r.flight_level) : std::nullopt;
  if (fl) c.flight_level = *fl;
  if (r.ground_vector) {
    c.ground_speed_mps = r.ground_vector->ground_speed_nm_s * kMetresPerNm;
    c.heading_deg = r.ground_vector->heading_deg;
  }
  std::optional<double> h;
  if (r.geometric_height_ft) h = plausible_height(*r.geometric_height_ft * kMetresPerFoot);
  if (!h && fl) h = height(*fl);
  if (!h) return leave_out(ps, "no height (I021/140, I021/145)");
  c.height_m = *h;
  // Polar about the station's site; range < 0 is impossible here.
  c.range_m = -1.0;
  c.ecef = geodetic_to_ecef({(*pos)[0], (*pos)[1], *h});
  push(c);
}

// Adds a candidate; with two threads, hands the candidates over to the locator in runs of
// kRun, or to the end of a store block (a run is within one block: its storage does not move).
void ReportImporter::State::push(const Candidate& c) {
  cands.push_back(c);
  constexpr std::size_t kRun = 4096;
  const std::size_t n = cands.size();
  if (!locate_beside || (n - posted < kRun && n % CandidateStore::kBlock != 0)) return;
  if (!locator) locator = std::make_unique<BackgroundLocator>(opt.derive_elevation);
  std::vector<BackgroundLocator::Sensor> added;
  for (; sensors_posted < sensors.size(); ++sensors_posted)
    added.push_back({sensors[sensors_posted].reference, sensors[sensors_posted].site, geometry[sensors_posted]});
  locator->post(&cands[posted], n - posted, std::move(added));
  posted = n;
}

ReportImporter::ReportImporter(std::vector<RadarSite> sites, const ImportOptions& options)
    : s_(std::make_unique<State>()) {
  s_->sites = std::move(sites);
  s_->opt = options;
  s_->locate_beside = threads_of(options) >= 2;
  for (const RadarSite& site : s_->sites) s_->site_of[{site.sac, site.sic}] = &site;
}

ReportImporter::~ReportImporter() = default;

void ReportImporter::add(const DecodedBlock& b) {
  State& st = *s_;
  st.cat001 += static_cast<long>(b.cat001.size());
  for (const ServiceMessage& m : b.service) st.add_service(m);
  for (const Cat048Report& r : b.cat048) st.add_048(r);
  for (const Cat021Report& r : b.cat021) st.add_021(r);
}

namespace {

// Height of reports without their own: the same aircraft's nearest in time (by address).
// Returns (own, borrowed) counts.
std::pair<long, long> borrow_heights(CandidateStore& cands, std::size_t targets, double window_s) {
  long own_height = 0, borrowed_height = 0;
  // The heights of only the aircraft that have a report without one (usually few or none).
  std::vector<char> lacking(targets, 0);
  bool any_lacking = false;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    const Candidate& c = cands[i];
    if (!c.has_height()) {
      lacking[static_cast<std::size_t>(c.key)] = 1;
      any_lacking = true;
    } else if (c.range_m >= 0) {
      ++own_height;
    }
  }
  if (!any_lacking) return {own_height, 0};
  std::vector<std::vector<std::pair<double, double>>> heights(targets);  // key → (t, h)
  for (std::size_t i = 0; i < cands.size(); ++i) {
    const Candidate& c = cands[i];
    const auto k = static_cast<std::size_t>(c.key);
    if (c.has_height() && lacking[k]) heights[k].push_back({c.t, c.height_m});
  }
  for (auto& v : heights) std::sort(v.begin(), v.end());
  for (std::size_t i = 0; i < cands.size(); ++i) {
    Candidate& c = cands[i];
    if (c.has_height()) continue;
    const auto& v = heights[static_cast<std::size_t>(c.key)];
    if (!v.empty()) {
      auto j = std::lower_bound(v.begin(), v.end(), std::make_pair(c.t, -1e300));
      double best = 1e300, h = 0.0;
      for (auto k : {j, j == v.begin() ? j : j - 1})
        if (k != v.end() && std::abs(k->first - c.t) < best) {
          best = std::abs(k->first - c.t);
          h = k->second;
        }
      if (best <= window_s) {
        c.height_m = h;
        ++borrowed_height;
        continue;
      }
    }
    c.reason = Reason::kNoHeight;
  }
  return {own_height, borrowed_height};
}

// Elevation (radars) or polar coordinates (ADS-B), and the ECEF position for the gate, of the
// plots kept so far and not located yet, in two halves side by side. The first `ahead` candidates
// were located while the recording was read (but those whose height was borrowed, and ADS-B's):
// the halves split what is left.
void locate(CandidateStore& cands, const std::vector<SensorEntry>& sensors, const std::vector<SiteGeometry>& geometry,
            const ImportOptions& opt, std::size_t ahead) {
  const std::size_t n = cands.size(), mid = ahead + (n - ahead) / 2;
  auto located = [&](std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i) {
      Candidate& c = cands[i];
      if (!c.kept()) continue;
      const std::size_t k = static_cast<std::size_t>(c.sensor);
      const SensorEntry& s = sensors[k];
      if (s.reference) {
        const Polar p = enu_to_polar(geodetic_to_common_enu(s.site, ecef_to_geodetic(c.ecef)));
        c.range_m = p.range_m;
        c.azimuth_deg = p.azimuth_deg;
        c.elevation_deg = p.elevation_deg;
      } else if (std::isnan(c.elevation_deg)) {
        locate_radar_plot(c, s.site, geometry[k], opt.derive_elevation);
      }
    }
  };
  side_by_side(split(opt, n - ahead), [&] { located(0, mid); }, [&] { located(mid, n); });
}

// The plots of [lo, hi) consistent with the plot at (t, x, y, z): closer than speed · |Δt| +
// distance, compared squared so that the loop vectorises (an exact square root would not).
int count_consistent(const double* ts, const double* xs, const double* ys, const double* zs, std::size_t lo,
                     std::size_t hi, double t, double x, double y, double z, const ImportOptions& opt) {
  int n = 0;
  for (std::size_t b = lo; b < hi; ++b) {
    const double dx = x - xs[b], dy = y - ys[b], dz = z - zs[b];
    const double allowed = opt.gate_speed_mps * std::abs(t - ts[b]) + opt.gate_distance_m;
    n += dx * dx + dy * dy + dz * dz <= allowed * allowed;
  }
  return n;
}

// The gate over one target's plots idx[0, n) (all sensors, sorted by time): a plot consistent
// with fewer than half of its neighbours within the window in time is rejected; returns how many.
// Times and positions are copied into one array each first (`col`, reused): the neighbours are
// read many times each.
long gate_target(CandidateStore& cands, const std::size_t* idx, std::size_t n, const ImportOptions& opt,
                 std::vector<double>& col) {
  col.resize(4 * n);
  double *ts = col.data(), *xs = ts + n, *ys = xs + n, *zs = ys + n;
  for (std::size_t k = 0; k < n; ++k) {
    const Candidate& c = cands[idx[k]];
    ts[k] = c.t;
    xs[k] = c.ecef.x();
    ys[k] = c.ecef.y();
    zs[k] = c.ecef.z();
  }
  long rejected = 0;
  std::size_t lo = 0, hi = 0;
  for (std::size_t a = 0; a < n; ++a) {
    while (ts[lo] < ts[a] - opt.gate_window_s) ++lo;
    while (hi < n && ts[hi] <= ts[a] + opt.gate_window_s) ++hi;
    const int neighbours = static_cast<int>(hi - lo) - 1;
    const int consistent = count_consistent(ts, xs, ys, zs, lo, a, ts[a], xs[a], ys[a], zs[a], opt) +
                           count_consistent(ts, xs, ys, zs, a + 1, hi, ts[a], xs[a], ys[a], zs[a], opt);
    if (neighbours > 0 && 2 * consistent < neighbours) {
      cands[idx[a]].reason = Reason::kGate;
      ++rejected;
    }
  }
  return rejected;
}

// Duplicates among one target's plots idx[0, n) not rejected by the gate (one sensor, one time):
// the first in file order is kept. `idx` is sorted by time, file order among equal times.
void mark_duplicates(CandidateStore& cands, const std::size_t* idx, std::size_t n) {
  for (std::size_t a = 0; a < n;) {
    std::size_t end = a + 1;
    while (end < n && cands[idx[end]].t == cands[idx[a]].t) ++end;
    for (std::size_t i = a; i < end; ++i) {
      if (!cands[idx[i]].kept()) continue;
      for (std::size_t j = i + 1; j < end; ++j)
        if (cands[idx[j]].kept() && cands[idx[j]].sensor == cands[idx[i]].sensor)
          cands[idx[j]].reason = Reason::kDuplicate;
    }
    a = end;
  }
}

// The gate and the duplicates, target by target (both concern one target's plots only; a
// candidate's reason is written by the thread of its target). Returns how many the gate rejected.
long gate_and_duplicates(CandidateStore& cands, std::size_t targets, const ImportOptions& opt) {
  // The kept candidates of each target, in file order: target k's are at [start[k], start[k + 1]),
  // the first half's candidates before the second's (counted and placed by halves side by side).
  const bool two = split(opt, cands.size());
  std::vector<std::size_t> next[2] = {std::vector<std::size_t>(targets, 0), std::vector<std::size_t>(targets, 0)};
  in_halves(cands.size(), two, [&](int h, std::size_t lo, std::size_t hi) {
    std::vector<std::size_t>& count = next[h];
    for (std::size_t i = lo; i < hi; ++i)
      if (cands[i].kept()) ++count[static_cast<std::size_t>(cands[i].key)];
  });
  std::vector<std::size_t> start(targets + 1, 0);
  for (std::size_t k = 0; k < targets; ++k) {
    const std::size_t n0 = next[0][k], n1 = next[1][k];
    next[0][k] = start[k];
    next[1][k] = start[k] + n0;
    start[k + 1] = start[k] + n0 + n1;
  }
  huge_pages::Array<std::size_t> by_target(start[targets]);
  in_halves(cands.size(), two, [&](int h, std::size_t lo, std::size_t hi) {
    std::vector<std::size_t>& at = next[h];
    for (std::size_t i = lo; i < hi; ++i)
      if (cands[i].kept()) by_target[at[static_cast<std::size_t>(cands[i].key)]++] = i;
  });
  auto gate_targets = [&](std::size_t lo, std::size_t hi) {
    std::vector<double> col;
    std::vector<TimeIndex> order;  // one target's (t, index), sorted: the keys beside each other
    long rejected = 0;
    for (std::size_t tk = lo; tk < hi; ++tk) {
      std::size_t* idx = by_target.data() + start[tk];
      const std::size_t n = start[tk + 1] - start[tk];
      // By time, file order among equal times (the indices are in file order).
      order.resize(n);
      for (std::size_t k = 0; k < n; ++k) order[k] = {cands[idx[k]].t, idx[k]};
      std::sort(order.begin(), order.end());
      for (std::size_t k = 0; k < n; ++k) idx[k] = order[k].i;
      rejected += gate_target(cands, idx, n, opt, col);
      mark_duplicates(cands, idx, n);
    }
    return rejected;
  };
  // The targets split where their plots are halved: a target's cost grows with its plots.
  const std::size_t mid = static_cast<std::size_t>(
      std::lower_bound(start.begin(), start.end() - 1, start[targets] / 2) - start.begin());
  long rejected[2] = {0, 0};
  side_by_side(two, [&] { rejected[0] = gate_targets(0, mid); }, [&] { rejected[1] = gate_targets(mid, targets); });
  return rejected[0] + rejected[1];
}

}  // namespace

namespace {

// The kept candidates by time, file order among equal times (a stable sort by time), as (t, index)
// keys. A counting sort by time buckets first, from the candidates straight into place (a bucket
// spans 1/n_buckets of the times: a few dozen keys in a recording of steady traffic), then each
// bucket sorted; the keys' order is total, so the result is a full sort's. Every pass in two
// halves side by side.
std::vector<TimeIndex> kept_in_time_order(const CandidateStore& cands, const ImportOptions& opt) {
  const std::size_t n = cands.size();
  const bool two = split(opt, n);
  const double inf = std::numeric_limits<double>::infinity();
  double tmin[2] = {inf, inf}, tmax[2] = {-inf, -inf};
  std::size_t count[2] = {0, 0};
  in_halves(n, two, [&](int h, std::size_t lo, std::size_t hi) {
    double a = inf, b = -inf;
    std::size_t k = 0;
    for (std::size_t i = lo; i < hi; ++i)
      if (cands[i].kept()) {
        a = std::min(a, cands[i].t);
        b = std::max(b, cands[i].t);
        ++k;
      }
    tmin[h] = a;
    tmax[h] = b;
    count[h] = k;
  });
  const std::size_t kept = count[0] + count[1];
  const double t0 = std::min(tmin[0], tmin[1]), span = std::max(tmax[0], tmax[1]) - t0;
  const std::size_t buckets = kept / 32 + 1;
  const double scale = span > 0 && std::isfinite(span) ? static_cast<double>(buckets) / span : 0.0;
  // The bucket of t: non-decreasing in t (so equal times share one).
  auto bucket = [&](double t) {
    const double x = (t - t0) * scale;
    if (!(x > 0)) return std::size_t{0};
    return x < static_cast<double>(buckets) ? static_cast<std::size_t>(x) : buckets - 1;
  };
  std::vector<std::size_t> at[2] = {std::vector<std::size_t>(buckets + 1, 0), std::vector<std::size_t>(buckets + 1, 0)};
  in_halves(n, two, [&](int h, std::size_t lo, std::size_t hi) {
    std::vector<std::size_t>& c = at[h];
    for (std::size_t i = lo; i < hi; ++i)
      if (cands[i].kept()) ++c[bucket(cands[i].t)];
  });
  // Where each half's keys of each bucket go: bucket b holds the first half's, then the second's.
  std::vector<std::size_t> first(buckets + 1, 0);
  for (std::size_t b = 0, next = 0; b < buckets; ++b) {
    first[b] = next;
    const std::size_t c0 = at[0][b], c1 = at[1][b];
    at[0][b] = next;
    at[1][b] = next + c0;
    next += c0 + c1;
  }
  first[buckets] = kept;
  std::vector<TimeIndex> keys;
  huge_pages::reserve_faulted_in(keys, kept);
  keys.resize(kept);
  in_halves(n, two, [&](int h, std::size_t lo, std::size_t hi) {
    std::vector<std::size_t>& next = at[h];
    for (std::size_t i = lo; i < hi; ++i)
      if (cands[i].kept()) keys[next[bucket(cands[i].t)]++] = {cands[i].t, i};
  });
  // The buckets sorted, split between the threads where the keys are halved.
  const std::size_t mid = static_cast<std::size_t>(
      std::upper_bound(first.begin(), first.end() - 1, kept / 2) - first.begin());
  auto sort_buckets = [&](std::size_t b0, std::size_t b1) {
    for (std::size_t b = b0; b < b1; ++b) std::sort(keys.begin() + static_cast<long>(first[b]),
                                                    keys.begin() + static_cast<long>(first[b + 1]));
  };
  side_by_side(two, [&] { sort_buckets(0, mid); }, [&] { sort_buckets(mid, buckets); });
  return keys;
}

}  // namespace

// Counts kept and left-out plots per source; returns the kept plots per sensor.
std::vector<long> ReportImporter::State::count_kept() {
  std::vector<long> kept(sensors.size(), 0);
  // by sensor and reason, then into the per-source and overall maps
  using Counts = std::vector<std::array<long, std::size(kReasons)>>;
  Counts halves[2] = {Counts(sensors.size()), Counts(sensors.size())};
  in_halves(cands.size(), split(opt, cands.size()), [&](int h, std::size_t lo, std::size_t hi) {
    Counts& by_reason = halves[h];
    for (std::size_t i = lo; i < hi; ++i)
      ++by_reason[static_cast<std::size_t>(cands[i].sensor)][static_cast<std::size_t>(cands[i].reason)];
  });
  Counts& by_reason = halves[0];
  for (std::size_t k = 0; k < sensors.size(); ++k)
    for (std::size_t r = 0; r < std::size(kReasons); ++r) by_reason[k][r] += halves[1][k][r];
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    PerSource& ps = per_source[{sensors[k].reference ? 1 : 0, sensors[k].source}];
    kept[k] = by_reason[k][0];
    ps.kept += kept[k];
    for (std::size_t r = 1; r < std::size(kReasons); ++r)
      if (by_reason[k][r] > 0) {
        ps.left_out[kReasons[r]] += by_reason[k][r];
        left_out[kReasons[r]] += by_reason[k][r];
      }
  }
  return kept;
}

// The sensors with kept plots, in the order radars then ADS-B, each by first appearance; returns
// each entry's index among them (-1: none).
std::vector<int> ReportImporter::State::make_sensors(const std::vector<long>& kept, Dataset& d) const {
  std::vector<int> index(sensors.size(), -1);
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t i = 0; i < sensors.size(); ++i) {
      if (kept[i] == 0 || sensors[i].reference != (pass == 1)) continue;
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
      index[i] = static_cast<int>(d.sensors.size());
      d.sensors.push_back(s);
    }
  return index;
}

// The target ids, numbered by first appearance in time order (`kept`), into target_id (by key)
// and out.target_names; returns how many Mode S addresses two or more radars saw.
long ReportImporter::State::number_targets(const std::vector<TimeIndex>& kept, std::vector<int>& target_id,
                                           ImportResult& out) const {
  target_id.assign(names.size(), -1);
  int next_target = 0;
  std::vector<std::vector<int>> radars_of_address(names.size());  // a few radars each
  for (const TimeIndex& k : kept) {
    const Candidate& c = cands[k.i];
    const auto key = static_cast<std::size_t>(c.key);
    int& id = target_id[key];
    if (id < 0) {
      id = next_target++;
      out.target_names[id] = names[key];
    }
    if (c.address && !sensors[static_cast<std::size_t>(c.sensor)].reference) {
      std::vector<int>& seen = radars_of_address[key];
      if (std::find(seen.begin(), seen.end(), c.sensor) == seen.end()) seen.push_back(c.sensor);
    }
  }
  long multi = 0;
  for (const auto& r : radars_of_address) multi += r.size() >= 2;
  return multi;
}

// The kept plots in time order (file order among equal times), in halves on two threads. The
// candidates' blocks are given back as their last kept candidate becomes a plot.
void ReportImporter::State::make_plots(const std::vector<TimeIndex>& kept, const std::vector<int>& index_of,
                                       const std::vector<int>& target_id, ImportResult& out) {
  Dataset& d = out.dataset;
  std::vector<char> measures_height;
  for (const Sensor& s : d.sensors) measures_height.push_back(s.measures_height());
  // How many of each block's kept candidates are still to become plots.
  std::vector<std::atomic<std::size_t>> left(cands.blocks());
  for (const TimeIndex& k : kept) left[CandidateStore::block_of(k.i)].fetch_add(1, std::memory_order_relaxed);
  for (std::size_t b = 0; b < left.size(); ++b)
    if (left[b].load(std::memory_order_relaxed) == 0) cands.release(b);
  auto used = [&](std::size_t b, std::size_t n) {
    if (left[b].fetch_sub(n, std::memory_order_acq_rel) == n) cands.release(b);
  };
  // A batch at a time: the plots' storage grows as the candidates' shrinks.
  constexpr std::size_t kBatch = std::size_t{1} << 20;
  for (std::size_t from = 0; from < kept.size(); from += kBatch) {
    const std::size_t to = std::min(kept.size(), from + kBatch);
    // Their storage (reserved) is first written here: the two side by side.
    side_by_side(split(opt, to - from), [&] { d.plots.resize(to); }, [&] { out.extras.resize(to); });
    in_parallel(to - from, split(opt, to - from), [&](std::size_t lo, std::size_t hi) {
      std::size_t block = 0, run = 0;  // the run of consecutive plots from one block
      for (std::size_t j = from + lo; j < from + hi; ++j) {
        const Candidate& c = cands[kept[j].i];
        Plot& p = d.plots[j];
        p.sensor = index_of[static_cast<std::size_t>(c.sensor)];
        p.target = target_id[static_cast<std::size_t>(c.key)];
        p.time_s = c.t;
        p.range_m = c.range_m;
        p.azimuth_deg = c.azimuth_deg;
        p.elevation_deg = c.elevation_deg;  // derived (radars) or exact (ADS-B); a height sensor ignores it
        if (measures_height[static_cast<std::size_t>(p.sensor)]) p.height_m = c.height_m;
        out.extras[j] = c.extras();
        const std::size_t b = CandidateStore::block_of(kept[j].i);
        if (run > 0 && b != block) {
          used(block, run);
          run = 0;
        }
        block = b;
        ++run;
      }
      if (run > 0) used(block, run);
    });
  }
}

std::vector<std::string> ReportImporter::State::warnings(const Dataset& d) const {
  std::vector<std::string> w;
  for (const auto& [key, ps] : per_source)
    if (key.first == 0 && ps.with_position > 0 && !site_of.count(key.second))
      w.push_back("radar SAC " + std::to_string(key.second.sac) + " / SIC " + std::to_string(key.second.sic) +
                  " has no site in the sites file: its " + std::to_string(ps.with_position) + " plots are left out");
  if (cat001 > 0)
    w.push_back(std::to_string(cat001) +
                " CAT001 reports decoded but not imported (no Mode S address to associate them; truncated time of day)");
  if (d.sensors.size() < 2)
    w.push_back("only " + std::to_string(d.sensors.size()) +
                " sensor with plots: `regbench solve` can estimate nothing from it (relative biases need two)");
  return w;
}

ImportResult ReportImporter::finish(const std::vector<FileContents>& files) {
  State& st = *s_;
  // ADS-B stations placed before the first radar was seen are moved to it.
  for (SensorEntry& e : st.sensors)
    if (e.reference && e.id.rfind("adsb-", 0) == 0 && st.first_site) e.site = st.first_site->antenna();
  st.distinct_adsb_ids();
  const std::size_t targets = st.names.size();
  const std::pair<long, long> heights = borrow_heights(st.cands, targets, st.opt.height_window_s);
  const std::size_t located = st.locator ? st.locator->stop() : 0;
  st.locator.reset();
  locate(st.cands, st.sensors, st.geometry, st.opt, located);
  const long gate_rejected = gate_and_duplicates(st.cands, targets, st.opt);
  ImportResult out;
  out.dataset.dimension = 3;
  out.dataset.frame = FrameKind::kWgs84;
  const std::vector<int> sensor_index = st.make_sensors(st.count_kept(), out.dataset);
  const std::vector<TimeIndex> kept = kept_in_time_order(st.cands, st.opt);
  std::vector<int> target_id;
  const long multi = st.number_targets(kept, target_id, out);
  huge_pages::reserve(out.dataset.plots, kept.size());
  huge_pages::reserve(out.extras, kept.size());
  st.make_plots(kept, sensor_index, target_id, out);
  st.cands.clear();
  out.warnings = st.warnings(out.dataset);
  out.summary = st.summary(files, out.dataset, out.target_names.size(), multi, heights, gate_rejected, out.warnings);
  return out;
}

nlohmann::json ReportImporter::State::summary(const std::vector<FileContents>& files, const Dataset& d,
                                              std::size_t targets, long multi, std::pair<long, long> heights,
                                              long gate_rejected, const std::vector<std::string>& warnings) const {
  const long radars = static_cast<long>(std::count_if(d.sensors.begin(), d.sensors.end(), [](const Sensor& s) { return !s.reference; }));
  nlohmann::json j;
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
  j["targets"] = targets;
  j["mode_s_addresses_seen_by_two_or_more_radars"] = multi;
  j["height"] = {{"own_mode_c", heights.first}, {"from_another_report_of_the_aircraft", heights.second},
                 {"model", "flight level -> pressure (ISA) -> geopotential height in the ISA with QNH " + format_number(opt.qnh_hpa) + " hPa and ISA deviation " + format_number(opt.isa_deviation_k) + " K -> geometric height, + geoid_m " + format_number(opt.geoid_m) + " (core/barometric.hpp)"},
                 {"radars", opt.derive_elevation ? "elevation derived from the height (--derive-elevation)"
                                                 : "range_azimuth_height, sigma_height_m " + format_number(opt.sigma_height_m)}};
  j["gate"] = {{"speed_mps", opt.gate_speed_mps}, {"distance_m", opt.gate_distance_m}, {"window_s", opt.gate_window_s},
               {"rejected", gate_rejected}};
  if (!d.plots.empty())
    j["time"] = {{"first_s", d.plots.front().time_s}, {"last_s", d.plots.back().time_s}, {"midnight_rollovers", unroll.rollovers}};
  j["warnings"] = warnings;
  return j;
}

ImportResult import_reports(const std::vector<FileContents>& files, const std::vector<RadarSite>& sites,
                            const ImportOptions& opt) {
  ReportImporter importer(sites, opt);
  for (const FileContents& fc : files)
    for (const DecodedBlock& b : fc.blocks) importer.add(b);
  return importer.finish(files);
}

ImportResult import_asterix_files(const std::vector<std::string>& paths, const std::vector<RadarSite>& sites,
                                  const ReadOptions& read, const ImportOptions& options) {
  ReportImporter importer(sites, options);
  std::vector<FileContents> files;
  for (const std::string& path : paths)
    files.push_back(stream_asterix_file(path, read, [&](const DecodedBlock& b) { importer.add(b); }));
  return importer.finish(files);
}

namespace {

// The longest text write_shortest writes (std::to_chars' shortest form of a double: 24).
constexpr std::size_t kMaxNumber = 24;

// The digits of 00 to 99, two at a time.
constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// v as [-]I.F at p when v = N / 2^16 exactly, |v| >= 1, not an integer, with at most 15 significant
// digits: then the exact decimal is the shortest form that reads back (any other decimal of as
// many digits is more than half an ulp away) and the fixed form is shorter than the scientific
// one. Returns the end, or null (nothing written that counts) otherwise.
char* write_dyadic(char* p, double v) {
  constexpr double kScale = 65536.0, kLimit = 9007199254740992.0;  // 2^16, 2^53
  const double scaled = std::abs(v) * kScale;
  if (!(scaled < kLimit) || scaled != std::floor(scaled)) return nullptr;
  const auto n = static_cast<std::uint64_t>(scaled);
  const std::uint64_t whole = n >> 16, frac = n & 0xFFFF;
  if (whole == 0 || frac == 0) return nullptr;
  // frac / 2^16 = m / 2^d with m odd: exactly d decimals, m · 5^d, the last one a 5.
  static constexpr std::uint64_t kPow5[17] = {1, 5, 25, 125, 625, 3125, 15625, 78125, 390625, 1953125, 9765625,
                                              48828125, 244140625, 1220703125, 6103515625, 30517578125,
                                              152587890625};
  const int shift = std::countr_zero(frac);
  const int fraction_digits = 16 - shift;
  std::uint64_t digits = (frac >> shift) * kPow5[fraction_digits];
  char* const start = p;
  if (v < 0) *p++ = '-';
  p = std::to_chars(p, p + 20, whole).ptr;
  if ((p - start) - (v < 0) + fraction_digits > 15) return nullptr;
  *p++ = '.';
  int k = fraction_digits;
  for (; k >= 2; k -= 2, digits /= 100) std::memcpy(p + k - 2, kDigitPairs + 2 * (digits % 100), 2);
  if (k == 1) p[0] = static_cast<char>('0' + digits);
  return p + fraction_digits;
}

// The shortest round-trip form of v at p (at most kMaxNumber characters); returns the end.
char* write_shortest(char* p, double v) {
  if (char* end = write_dyadic(p, v)) return end;
  return std::to_chars(p, p + kMaxNumber, v).ptr;
}

}  // namespace

void append_shortest(std::string& o, double v) {
  char tmp[kMaxNumber];
  o.append(tmp, write_shortest(tmp, v));
}

namespace {

constexpr const char* kPlotsHeader =
    "sensor,target,time_s,range_m,azimuth_deg,elevation_deg,flight_level,ground_speed_mps,heading_deg,height_m\n";

// The text of values that repeat, formatted once each: the heights, which come from a flight level's
// quarters (or ADS-B's 6.25 ft steps), take the longest to format. A direct-mapped table by the
// value's bits; a miss formats the value and replaces the entry.
class RepeatedNumbers {
 public:
  char* write(char* p, double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    Entry& e = table_[static_cast<std::size_t>(((bits ^ (bits >> 31)) * 0x9E3779B97F4A7C15ull) >> (64 - kBits))];
    if (!e.used || e.bits != bits) {
      char* end = write_shortest(p, v);
      e.used = true;
      e.bits = bits;
      e.len = static_cast<std::uint8_t>(end - p);
      std::memcpy(e.text, p, e.len);
      return end;
    }
    std::memcpy(p, e.text, kMaxNumber);  // the whole entry: a fixed-size copy (the row has room)
    return p + e.len;
  }

 private:
  static constexpr int kBits = 12;
  struct Entry {
    std::uint64_t bits = 0;
    bool used = false;
    std::uint8_t len = 0;
    char text[kMaxNumber];
  };
  std::vector<Entry> table_ = std::vector<Entry>(std::size_t{1} << kBits);
};

// PLOTS.csv rows of an import written into a buffer: numbers by write_shortest (the shortest
// round-trip form, as format_number), ids escaped once, no string per cell and no bounds check per
// character (a row's length is bounded: max_row()).
class PlotRows {
 public:
  explicit PlotRows(const ImportResult& r) : r_(r) {
    for (const Sensor& s : r.dataset.sensors) sensors_.push_back(csv_escape(s.id));
    for (const auto& [id, name] : r.target_names) {
      if (static_cast<std::size_t>(id) >= targets_.size()) targets_.resize(static_cast<std::size_t>(id) + 1);
      targets_[static_cast<std::size_t>(id)] = csv_escape(name);
    }
    std::size_t ids = 0, names = 0;
    for (const std::string& id : sensors_) ids = std::max(ids, id.size());
    for (const std::string& name : targets_) names = std::max(names, name.size());
    max_row_ = ids + names + 8 * kMaxNumber + 10;  // 8 numbers, 9 commas, the line break
  }
  std::size_t size() const { return r_.dataset.plots.size(); }
  std::size_t max_row() const { return max_row_; }

  // Rows [lo, hi) written at the start of buf, replaced by a larger one when it has not room for
  // them (a buffer reused batch after batch is neither cleared nor faulted again); returns their
  // length.
  std::size_t write(huge_pages::Mapping& buf, std::size_t lo, std::size_t hi, RepeatedNumbers& heights) const {
    if (buf.bytes() < (hi - lo) * max_row_) buf = huge_pages::Mapping((hi - lo) * max_row_);
    char* p = buf.data();
    for (std::size_t i = lo; i < hi; ++i) p = write(p, i, heights);
    return static_cast<std::size_t>(p - buf.data());
  }

 private:
  char* write(char* p, std::size_t i, RepeatedNumbers& heights) const {
    const Plot& pl = r_.dataset.plots[i];
    const PlotExtras& e = r_.extras[i];
    const bool height = !std::isnan(pl.height_m);
    const std::string& sensor = sensors_[static_cast<std::size_t>(pl.sensor)];
    const std::string& target = targets_.at(static_cast<std::size_t>(pl.target));
    p = std::copy(sensor.begin(), sensor.end(), p);
    *p++ = ',';
    p = std::copy(target.begin(), target.end(), p);
    for (double v : {pl.time_s, pl.range_m, pl.azimuth_deg}) {
      *p++ = ',';
      p = write_shortest(p, v);
    }
    *p++ = ',';
    if (!height) p = write_shortest(p, pl.elevation_deg);
    for (const std::optional<double>& v : {e.flight_level, e.ground_speed_mps, e.heading_deg}) {
      *p++ = ',';
      if (v) p = write_shortest(p, *v);
    }
    *p++ = ',';
    if (height) p = heights.write(p, pl.height_m);
    *p++ = '\n';
    return p;
  }

  const ImportResult& r_;
  std::vector<std::string> sensors_, targets_;
  std::size_t max_row_ = 0;
};

constexpr std::size_t kRowsBuffer = std::size_t{1} << 20;

// PLOTS.csv produced a buffer at a time as it is read.
class PlotsCsvBuf : public std::streambuf {
 public:
  explicit PlotsCsvBuf(const ImportResult& r) : rows_(r), header_(kPlotsHeader) {}

 protected:
  int_type underflow() override {
    if (gptr() != nullptr && gptr() < egptr()) return traits_type::to_int_type(*gptr());
    char* text = header_.data();  // the header, first
    std::size_t len = header_.size();
    if (started_) {
      const std::size_t n = std::max<std::size_t>(1, kRowsBuffer / 16 / rows_.max_row());
      const std::size_t hi = std::min(rows_.size(), next_ + n);
      len = rows_.write(buf_, next_, hi, heights_);
      text = buf_.data();
      next_ = hi;
    }
    started_ = true;
    if (len == 0) return traits_type::eof();
    setg(text, text, text + len);
    return traits_type::to_int_type(*gptr());
  }

 private:
  PlotRows rows_;
  RepeatedNumbers heights_;
  std::string header_;
  huge_pages::Mapping buf_;
  std::size_t next_ = 0;
  bool started_ = false;
};

class PlotsCsvStream : public std::istream {
 public:
  explicit PlotsCsvStream(const ImportResult& r) : std::istream(nullptr), buf_(r) { rdbuf(&buf_); }

 private:
  PlotsCsvBuf buf_;
};

}  // namespace

namespace {

// PLOTS.csv's rows written a batch at a time by two threads (this one and one more): each writes
// the next batch in row order when it is formatted and no thread is writing, and otherwise formats
// the next batch not yet formatted into a free buffer of the ring. Writing (the copy into the file)
// costs as much as formatting: side by side, the one overlaps the other.
void write_rows(const PlotRows& rows, std::ostream& out, bool two_threads) {
  constexpr std::size_t kBatch = 16384, kSlots = 4;
  const std::size_t batches = (rows.size() + kBatch - 1) / kBatch;
  struct Slot {
    huge_pages::Mapping text;  // its first `used` characters
    std::size_t used = 0;
    bool ready = false;
  };
  Slot slots[kSlots];
  std::mutex m;
  std::condition_variable changed;
  std::size_t next_format = 0, next_write = 0;
  bool writing = false;
  std::exception_ptr error;
  auto work = [&] {
    RepeatedNumbers heights;  // each thread its own (a cache: the text does not depend on it)
    std::unique_lock<std::mutex> lock(m);
    while (next_write < batches && !error) {
      Slot& w = slots[next_write % kSlots];
      if (!writing && w.ready) {
        writing = true;
        lock.unlock();
        try {
          out.write(w.text.data(), static_cast<std::streamsize>(w.used));
        } catch (...) {  // a stream that throws
          lock.lock();
          error = std::current_exception();
          break;
        }
        lock.lock();
        w.ready = false;
        ++next_write;
        writing = false;
      } else if (next_format < batches && next_format < next_write + kSlots) {
        const std::size_t k = next_format++;
        Slot& f = slots[k % kSlots];
        lock.unlock();
        try {
          f.used = rows.write(f.text, k * kBatch, std::min(rows.size(), (k + 1) * kBatch), heights);
        } catch (...) {
          lock.lock();
          error = std::current_exception();
          break;
        }
        lock.lock();
        f.ready = true;
      } else {
        changed.wait(lock);
        continue;
      }
      changed.notify_all();
    }
    changed.notify_all();
  };
  side_by_side(two_threads && batches >= 2, work, work);
  if (error) std::rethrow_exception(error);
}

}  // namespace

void write_import_plots_csv(const ImportResult& r, std::ostream& out, unsigned threads) {
  out << kPlotsHeader;
  ImportOptions o;
  o.threads = threads;
  write_rows(PlotRows(r), out, threads_of(o) >= 2);
}

void write_import_plots_csv(const ImportResult& r, const std::string& path, unsigned threads) {
  AtomicFile file(path);
  write_import_plots_csv(r, file.stream(), threads);
  file.commit();
}

std::unique_ptr<std::istream> import_plots_csv_stream(const ImportResult& r) {
  return std::make_unique<PlotsCsvStream>(r);
}

RecordedData import_as_recorded(const ImportResult& r, const std::string& sensors_name,
                                const std::string& plots_name, const PlotsReadOptions& options) {
  SensorsFile sf = parse_sensors_json(sensors_to_json(r.dataset), sensors_name);
  const std::unique_ptr<std::istream> csv = import_plots_csv_stream(r);
  PlotsFile pf = parse_plots_csv(*csv, plots_name, sf.sensors, sf.dimension, options);
  return assemble_recorded(std::move(sf), std::move(pf), sensors_name, plots_name);
}

void write_import(const ImportResult& r, const std::string& dir, unsigned threads) {
  // The three files are written (to temporary files) before any replaces its target: a file that
  // cannot be written leaves none of them behind.
  AtomicFile sensors(dir + "/SENSORS.json"), plots(dir + "/PLOTS.csv"), summary(dir + "/IMPORT.json");
  sensors.stream() << sensors_to_json(r.dataset).dump(2) << "\n";  // as write_sensors_json
  write_import_plots_csv(r, plots.stream(), threads);
  summary.stream() << r.summary.dump(2) << "\n";
  for (AtomicFile* f : {&sensors, &plots, &summary}) f->commit();
}

}  // namespace regbench::scenarios::asterix
