#include "regbench/core/short_track_alignment.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/units.hpp"

namespace regbench {
namespace {

// One plot placed in the common frame with zero bias.
struct Placed {
  const Plot* plot = nullptr;
  int index = 0;  // into Dataset::plots
  Vec3 p = Vec3::Zero();
  Mat3 cov = Mat3::Zero();  // position covariance from the sensor's σ
};

const double kZeroBias[kNumBiasComponents] = {0.0, 0.0, 0.0, 0.0, 0.0};

// The elevation (rad) of a plot at zero bias: measured, or for a range–azimuth–height sensor the
// one its height gives (measurement_model.hpp).
double plot_elevation_rad(const SensorPlacement& pl, int dim, const Plot& p) {
  if (dim == 2) return 0.0;
  if (!pl.measures_height()) return deg_to_rad(p.elevation_deg);
  return std::asin(sin_elevation_from_height(pl, p.range_m, deg_to_rad(p.azimuth_deg), p.height_m));
}

// Position covariance of a measurement (r, θ, φ) with σ (σ_r, σ_θ, σ_φ), in the common frame:
// R G diag(σ²) Gᵀ Rᵀ, G = ∂(x, y, z)/∂(r, θ, φ) of the ENU map (docs/conventions.md §2). For a
// range–azimuth–height sensor σ_φ is the height's, σ_h / (r cos φ) (the vertical through the
// target taken as the sensor's up: the tilt over 250 km is 2°, a weighting detail).
Mat3 position_covariance(const SensorPlacement& pl, int dim, const Plot& p, const Sensor& sensor) {
  const NoiseSigma& s = sensor.sigma;
  const double th = deg_to_rad(p.azimuth_deg), ph = plot_elevation_rad(pl, dim, p);
  const double r = p.range_m;
  const double sigma_el_deg = pl.measures_height()
                                  ? rad_to_deg(s.height_m / std::max(r * std::cos(ph), 1.0))
                                  : s.elevation_deg;
  Mat3 G;
  G.col(0) << std::cos(ph) * std::sin(th), std::cos(ph) * std::cos(th), std::sin(ph);
  G.col(1) << r * std::cos(ph) * std::cos(th), -r * std::cos(ph) * std::sin(th), 0.0;
  G.col(2) << -r * std::sin(ph) * std::sin(th), -r * std::sin(ph) * std::cos(th), r * std::cos(ph);
  const Vec3 var(s.range_m * s.range_m, std::pow(deg_to_rad(s.azimuth_deg), 2),
                 dim == 3 ? std::pow(deg_to_rad(sigma_el_deg), 2) : 0.0);
  Mat3 c = G * var.asDiagonal() * G.transpose();
  if (dim == 2) c.row(2).setZero(), c.col(2).setZero();
  return pl.rotation * c * pl.rotation.transpose();
}

// Rotation from the local ENU of a common-frame point to the common frame (identity when flat).
Mat3 local_to_common(const Dataset& data, const Vec3& p) {
  if (data.frame != FrameKind::kWgs84 || data.sensors.empty()) return Mat3::Identity();
  const Geodetic o = data.has_common_origin ? data.common_origin : data.sensors.front().site.geodetic;
  return enu_to_ecef_rotation(o).transpose() * enu_to_ecef_rotation(common_enu_to_geodetic(o, p));
}

struct Velocity {
  bool ok = false;
  Vec3 v = Vec3::Zero();
  Mat3 cov = Mat3::Zero();
  std::string source;  // "fit", "reported", "fit+reported"
  double observed_acceleration = 0.0;  // m/s², from one sensor's successive reported velocities
};

// Pooled within-sensor straight-line slope of the window's plots (header, step 2).
Velocity fit_velocity(const std::vector<std::vector<Placed>>& by_sensor, int dim) {
  double stt = 0.0;
  Vec3 stp = Vec3::Zero();
  Mat3 scov = Mat3::Zero();
  for (const auto& plots : by_sensor) {
    if (plots.size() < 2) continue;
    double tm = 0.0;
    Vec3 pm = Vec3::Zero();
    for (const Placed& q : plots) tm += q.plot->time_s, pm += q.p;
    tm /= static_cast<double>(plots.size());
    pm /= static_cast<double>(plots.size());
    for (const Placed& q : plots) {
      const double dt = q.plot->time_s - tm;
      stt += dt * dt;
      stp += dt * (q.p - pm);
      scov += dt * dt * q.cov;
    }
  }
  Velocity v;
  if (!(stt > 0.0)) return v;
  v.ok = true;
  v.v = stp / stt;
  v.cov = scov / (stt * stt);
  if (dim == 2) v.v.z() = 0.0;
  v.source = "fit";
  return v;
}

// Mean reported ground velocity (common frame) and its information (horizontal only).
Velocity reported_velocity(const Dataset& data, const std::vector<std::vector<Placed>>& by_sensor,
                           const ShortTrackOptions& o, Mat3* info) {
  Vec3 sum = Vec3::Zero();
  Mat3 horiz = Mat3::Zero();
  int n = 0;
  double accel = 0.0;
  for (const auto& plots : by_sensor) {
    const Placed* first = nullptr;
    Vec3 first_v = Vec3::Zero();
    for (const Placed& q : plots) {
      if (o.reported.empty()) continue;
      const ReportedVelocity& rv = o.reported[static_cast<std::size_t>(q.index)];
      if (!rv.valid()) continue;
      const double h = deg_to_rad(rv.heading_deg);
      const Mat3 R = local_to_common(data, q.p);
      const Vec3 vq = R * Vec3(rv.ground_speed_mps * std::sin(h), rv.ground_speed_mps * std::cos(h), 0.0);
      sum += vq;
      horiz += R * Vec3(1.0, 1.0, 0.0).asDiagonal() * R.transpose();
      ++n;
      // One tracker's change of velocity between its reports: the aircraft's acceleration (a turn).
      if (!first) {
        first = &q;
        first_v = vq;
      } else if (q.plot->time_s > first->plot->time_s) {
        accel = std::max(accel, (vq - first_v).norm() / (q.plot->time_s - first->plot->time_s));
      }
    }
  }
  Velocity v;
  v.observed_acceleration = accel;
  if (n == 0) return v;
  v.ok = true;
  v.v = sum / n;
  if (data.dimension == 2) v.v.z() = 0.0;
  const double s2 = o.reported_velocity_sigma_mps * o.reported_velocity_sigma_mps;
  *info = horiz / n / s2;  // σ per horizontal axis, not shrunk by n (the trackers share errors)
  v.source = "reported";
  return v;
}

// The window's velocity by the chosen source (header, step 2). In 2-D the z axis carries a
// dummy unit information and zero velocity.
Velocity window_velocity(const Dataset& data, const std::vector<std::vector<Placed>>& by_sensor,
                         const ShortTrackOptions& o) {
  const int dim = data.dimension;
  Velocity fit = fit_velocity(by_sensor, dim);
  Mat3 rep_info = Mat3::Zero();
  Velocity rep = o.velocity == VelocitySource::kFit ? Velocity{} : reported_velocity(data, by_sensor, o, &rep_info);
  fit.observed_acceleration = rep.observed_acceleration;
  if (o.velocity == VelocitySource::kFit || (!rep.ok && o.velocity == VelocitySource::kAuto)) return fit;
  if (!rep.ok) return rep;
  Mat3 fit_info = Mat3::Zero();
  Vec3 fit_v = Vec3::Zero();
  if (fit.ok) {
    Mat3 c = fit.cov;
    if (dim == 2) c(2, 2) = 1.0;
    fit_info = c.inverse();
    fit_v = fit.v;
    if (o.velocity == VelocitySource::kReported) {  // only the fit's vertical rate
      fit_info = Mat3::Zero();
      fit_info(2, 2) = 1.0 / c(2, 2);
    }
  } else {
    fit_info(2, 2) = dim == 3 ? 1.0 / (o.vertical_rate_sigma_mps * o.vertical_rate_sigma_mps) : 1.0;
  }
  const Mat3 info = fit_info + rep_info;
  Velocity v;
  v.ok = true;
  v.observed_acceleration = rep.observed_acceleration;
  v.cov = info.inverse();
  v.v = v.cov * (fit_info * fit_v + rep_info * rep.v);
  if (dim == 2) v.v.z() = 0.0, v.cov.row(2).setZero(), v.cov.col(2).setZero();
  v.source = fit.ok && o.velocity == VelocitySource::kAuto ? "fit+reported" : "reported";
  return v;
}

// Variance per measured coordinate (range m², azimuth deg², elevation deg² or height m²) of a common-frame
// position covariance P at the common-frame point x seen from sensor placement pl.
Vec3 measurement_variance(const SensorPlacement& pl, int dim, const Vec3& x, const Mat3& P) {
  const Vec3 local = pl.rotation.transpose() * (x - pl.origin);
  const Mat3 Pl = pl.rotation.transpose() * P * pl.rotation;
  const Polar q = enu_to_polar(local);
  const double th = deg_to_rad(q.azimuth_deg), ph = dim == 3 ? deg_to_rad(q.elevation_deg) : 0.0;
  const double r = std::max(q.range_m, 1.0), rho = std::max(r * std::cos(ph), 1.0);
  const Vec3 ur(std::cos(ph) * std::sin(th), std::cos(ph) * std::cos(th), std::sin(ph));
  const Vec3 ut(std::cos(th), -std::sin(th), 0.0);
  const Vec3 up(-std::sin(ph) * std::sin(th), -std::sin(ph) * std::cos(th), std::cos(ph));
  const double k = rad_to_deg(1.0);
  const double third = dim == 2 ? 0.0 : pl.measures_height() ? Pl(2, 2) : up.dot(Pl * up) / (r * r) * k * k;
  return {ur.dot(Pl * ur), ut.dot(Pl * ut) / (rho * rho) * k * k, third};
}

// One sensor's constant-velocity model in one window (header, step 3).
struct SensorModel {
  bool active = false;
  Vec3 mean_p = Vec3::Zero();
  double mean_t = 0.0;
  std::vector<double> times;  // its plot times (sorted)
  Vec3 at(const Vec3& v, double t) const { return mean_p + v * (t - mean_t); }
};

// The model sampled as the sensor measures it, on a grid over [lo, hi] (azimuth unwrapped).
TrackSplines model_splines(const SensorPlacement& pl, int dim, const SensorModel& m, const Vec3& v, double lo,
                           double hi) {
  const int n = std::max(4, static_cast<int>(std::ceil((hi - lo) / 0.5)) + 1);
  std::vector<double> t(n), r(n), az(n), el(n);
  for (int k = 0; k < n; ++k) {
    t[k] = lo + (hi - lo) * k / (n - 1);
    const Vec3 x = m.at(v, t[k]);
    double h[3];
    const double xp[3] = {x.x(), x.y(), dim == 3 ? x.z() : 0.0};
    predict_measurement(pl, dim, xp, kZeroBias, h);
    r[k] = h[0];
    az[k] = k == 0 ? h[1] : az[k - 1] + wrap_deg_180(h[1] - az[k - 1]);
    el[k] = dim == 3 ? h[2] : 0.0;
  }
  TrackSplines s;
  s.active = true;
  s.measures_height = pl.measures_height();
  s.range_m = CubicSpline(t, r);
  s.azimuth_deg = CubicSpline(t, az);
  (s.measures_height ? s.height_m : s.elevation_deg) = CubicSpline(t, el);
  return s;
}

struct WindowInput {
  int target = 0;
  std::vector<Placed> plots;  // sorted by time
};

class Builder {
 public:
  Builder(const Dataset& data, const AlignmentOptions& options, AlignedData& out)
      : data_(data), o_(options.short_track), out_(out), placements_(data.placements()) {}

  // Returns a note when the window was left out.
  std::string add(const WindowInput& w) {
    const int n = static_cast<int>(data_.sensors.size()), dim = data_.dimension;
    std::vector<std::vector<Placed>> by_sensor(n);
    for (const Placed& q : w.plots) by_sensor[q.plot->sensor].push_back(q);
    int seen = 0;
    for (const auto& s : by_sensor) seen += s.empty() ? 0 : 1;
    if (seen < 2) return "seen by fewer than two sensors";
    const Velocity v = window_velocity(data_, by_sensor, o_);
    if (!v.ok) return "no velocity (no sensor with two plots, none reported)";
    ++sources_[v.source];
    std::vector<SensorModel> models(n);
    std::vector<TrackSplines> splines(n);
    TargetWindow tw;
    tw.target = w.target;
    tw.start_s = w.plots.front().plot->time_s;
    tw.end_s = w.plots.back().plot->time_s;
    for (int i = 0; i < n; ++i) {
      if (by_sensor[i].empty()) continue;
      SensorModel& m = models[i];
      m.active = true;
      for (const Placed& q : by_sensor[i]) m.mean_p += q.p, m.mean_t += q.plot->time_s, m.times.push_back(q.plot->time_s);
      m.mean_p /= static_cast<double>(m.times.size());
      m.mean_t /= static_cast<double>(m.times.size());
      const Sensor& s = data_.sensors[i];
      const bool time_free = s.is_free(BiasComponent::kTime);
      const double lo = time_free ? std::min(0.0, s.bound(BiasComponent::kTime).lower) : 0.0;
      const double hi = time_free ? std::max(0.0, s.bound(BiasComponent::kTime).upper) : 0.0;
      splines[i] = model_splines(placements_[i], dim, m, v.v, tw.start_s + lo - 0.5, tw.end_s + hi + 0.5);
      tw.sensors.push_back(i);
    }
    const int window_index = static_cast<int>(out_.windows.size());
    tw.first_epoch = out_.num_epochs();
    for (const Placed& q : w.plots) append_epoch(q, models, splines, v, window_index);
    tw.num_epochs = out_.num_epochs() - tw.first_epoch;
    if (tw.num_epochs == 0) return "no epoch with two sensors within carry_s";
    out_.windows.push_back(std::move(tw));
    out_.splines.push_back(std::move(splines));
    return "";
  }

  const std::map<std::string, int>& sources() const { return sources_; }

 private:
  void append_epoch(const Placed& owner, const std::vector<SensorModel>& models,
                    const std::vector<TrackSplines>& splines, const Velocity& v, int window_index) {
    const int n = static_cast<int>(data_.sensors.size()), dim = data_.dimension;
    const double tau = owner.plot->time_s;
    std::vector<char> present(n, 0);
    int count = 0;
    double factor_sum = 0.0, worst_sigma = 0.0;
    int factor_terms = 0;
    const double sigma_a = std::max(o_.acceleration_sigma_mps2, v.observed_acceleration);
    for (int i = 0; i < n; ++i) {
      const SensorModel& m = models[i];
      if (!m.active) continue;
      double nearest = INFINITY, farthest = 0.0;
      for (double t : m.times) nearest = std::min(nearest, std::abs(t - tau)), farthest = std::max(farthest, std::abs(t - tau));
      if (!(nearest <= o_.carry_s) && i != owner.plot->sensor) continue;
      present[i] = 1;
      ++count;
      // Propagation covariance (header): velocity error over τ − t̄, acceleration over the carry.
      const double dt = tau - m.mean_t;
      const double accel = 0.5 * sigma_a * farthest * farthest;
      Mat3 P = v.cov * dt * dt + accel * accel * Mat3::Identity();
      if (dim == 2) P.row(2).setZero(), P.col(2).setZero();
      worst_sigma = std::max(worst_sigma, std::sqrt(std::max(0.0, P.diagonal().head(dim).maxCoeff())));
      const Vec3 var = measurement_variance(placements_[i], dim, m.at(v.v, tau), P);
      const Sensor& sensor = data_.sensors[i];
      const double s2[3] = {sensor.sigma.range_m * sensor.sigma.range_m,
                            sensor.sigma.azimuth_deg * sensor.sigma.azimuth_deg,
                            sensor.third_sigma() * sensor.third_sigma()};
      for (int c = 0; c < dim; ++c) factor_sum += s2[c] / (s2[c] + var[c]), ++factor_terms;
    }
    if (count < 2) return;
    out_.time_s.push_back(tau);
    out_.window.push_back(window_index);
    out_.owner.push_back(owner.plot->sensor);
    out_.num_present.push_back(count);
    out_.info_weight.push_back(factor_sum / factor_terms / count);
    out_.propagation_sigma_m.push_back(worst_sigma);
    for (int j = 0; j < n; ++j)
      append_sample(out_.sensors[j], dim, placements_[j], present[j] ? &splines[j] : nullptr, tau, true);
  }

  const Dataset& data_;
  const ShortTrackOptions& o_;
  AlignedData& out_;
  std::vector<SensorPlacement> placements_;
  std::map<std::string, int> sources_;
};

// The aircraft's plots cut into windows (header: max_gap_s, max_window_s); repeated time stamps
// of one sensor are dropped (counted in *dropped).
std::vector<WindowInput> cut_windows(int target, std::vector<Placed> plots, const ShortTrackOptions& o,
                                     int* dropped) {
  std::stable_sort(plots.begin(), plots.end(),
                   [](const Placed& a, const Placed& b) { return a.plot->time_s < b.plot->time_s; });
  std::vector<WindowInput> out;
  std::set<std::pair<int, double>> stamps;
  for (const Placed& q : plots) {
    if (!stamps.insert({q.plot->sensor, q.plot->time_s}).second) {
      ++*dropped;
      continue;
    }
    const double t = q.plot->time_s;
    if (out.empty() || t - out.back().plots.back().plot->time_s > o.max_gap_s ||
        t - out.back().plots.front().plot->time_s > o.max_window_s)
      out.push_back({target, {}});
    out.back().plots.push_back(q);
  }
  return out;
}

void check_options(const Dataset& data, const ShortTrackOptions& o) {
  if (!o.reported.empty() && o.reported.size() != data.plots.size())
    throw InputError("", 0, "alignment.short_track.reported",
                     "has " + std::to_string(o.reported.size()) + " entries for " +
                         std::to_string(data.plots.size()) + " plots");
  const std::pair<const char*, double> positive[] = {
      {"max_gap_s", o.max_gap_s}, {"max_window_s", o.max_window_s}, {"carry_s", o.carry_s},
      {"reported_velocity_sigma_mps", o.reported_velocity_sigma_mps},
      {"vertical_rate_sigma_mps", o.vertical_rate_sigma_mps}};
  for (const auto& [name, value] : positive)
    if (!(std::isfinite(value) && value > 0.0))
      throw InputError("", 0, std::string("alignment.short_track.") + name, "must be a finite number > 0");
  if (!(std::isfinite(o.acceleration_sigma_mps2) && o.acceleration_sigma_mps2 >= 0.0))
    throw InputError("", 0, "alignment.short_track.acceleration_sigma_mps2", "must be a finite number >= 0");
}

}  // namespace

AlignedData align_short_tracks(const Dataset& data, const AlignmentOptions& options, const std::vector<int>* targets) {
  const ShortTrackOptions& o = options.short_track;
  check_options(data, o);
  const int n = static_cast<int>(data.sensors.size());
  AlignedData out;
  out.dimension = data.dimension;
  out.num_sensors = n;
  out.sensors.resize(n);
  out.mode_used = "short-track";
  for (int i = 0; i < n; ++i) out.sensors[i].measures_height = data.sensors[i].measures_height();
  const std::vector<SensorPlacement> placements = data.placements();
  std::set<int> wanted;
  if (targets) wanted.insert(targets->begin(), targets->end());
  std::map<int, std::vector<Placed>> by_target;
  for (std::size_t k = 0; k < data.plots.size(); ++k) {
    const Plot& p = data.plots[k];
    if (targets && !wanted.count(p.target)) continue;
    const SensorPlacement& pl = placements[p.sensor];
    Placed q;
    q.plot = &p;
    q.index = static_cast<int>(k);
    const Vec3 x = corrected_point_direct(pl, data.dimension, p.range_m, p.azimuth_deg,
                                          third_coordinate(p, data.sensors[p.sensor].measurement), kZeroBias);
    q.p = x;
    q.cov = position_covariance(pl, data.dimension, p, data.sensors[p.sensor]);
    by_target[p.target].push_back(q);
  }
  Builder builder(data, options, out);
  std::map<std::string, int> left_out;
  int windows_total = 0, dropped = 0;
  for (auto& [target, plots] : by_target)
    for (const WindowInput& w : cut_windows(target, std::move(plots), o, &dropped)) {
      ++windows_total;
      const std::string why = builder.add(w);
      if (!why.empty()) ++left_out[why];
    }
  std::ostringstream os;
  os << "short-track alignment: " << out.windows.size() << " of " << windows_total << " window(s) of "
     << by_target.size() << " target(s) kept, " << out.num_epochs() << " epochs; velocity from";
  for (const auto& [source, count] : builder.sources()) os << " " << source << " (" << count << ")";
  out.notes.push_back(os.str());
  for (const auto& [why, count] : left_out)
    out.notes.push_back("short-track alignment: " + std::to_string(count) + " window(s) left out: " + why);
  if (dropped > 0)
    out.notes.push_back("short-track alignment: " + std::to_string(dropped) + " plot(s) with a repeated time stamp ignored");
  if (out.num_epochs() == 0)
    throw InputError("", 0, "time_s",
                     "no time overlap: the short-track alignment found no window in which two or more sensors "
                     "observe a target");
  return out;
}

}  // namespace regbench
