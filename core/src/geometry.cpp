#include "regbench/core/geometry.hpp"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>

#include "regbench/core/units.hpp"

namespace regbench {

Vec3 polar_to_enu(double range_m, double azimuth_deg, double elevation_deg) {
  const double az = deg_to_rad(azimuth_deg);
  const double el = deg_to_rad(elevation_deg);
  const double ce = std::cos(el);
  return {range_m * ce * std::sin(az), range_m * ce * std::cos(az), range_m * std::sin(el)};
}

Polar enu_to_polar(const Vec3& local) {
  const double horizontal = std::hypot(local.x(), local.y());
  Polar p;
  p.range_m = local.norm();
  p.azimuth_deg = wrap_deg_360(rad_to_deg(std::atan2(local.x(), local.y())));
  p.elevation_deg = rad_to_deg(std::atan2(local.z(), horizontal));
  return p;
}

Vec3 geodetic_to_ecef(const Geodetic& g) {
  double x, y, z;
  GeographicLib::Geocentric::WGS84().Forward(g.lat_deg, g.lon_deg, g.height_m, x, y, z);
  return {x, y, z};
}

Geodetic ecef_to_geodetic(const Vec3& ecef) {
  Geodetic g;
  GeographicLib::Geocentric::WGS84().Reverse(ecef.x(), ecef.y(), ecef.z(), g.lat_deg, g.lon_deg,
                                             g.height_m);
  return g;
}

Mat3 enu_to_ecef_rotation(const Geodetic& g) {
  // GeographicLib returns M row-major such that ecef_delta = M · enu.
  std::vector<double> m(9);
  double x, y, z;
  GeographicLib::Geocentric::WGS84().Forward(g.lat_deg, g.lon_deg, g.height_m, x, y, z, m);
  Mat3 r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

Vec3 geodetic_to_common_enu(const Geodetic& origin, const Geodetic& g) {
  GeographicLib::LocalCartesian lc(origin.lat_deg, origin.lon_deg, origin.height_m,
                                   GeographicLib::Geocentric::WGS84());
  double x, y, z;
  lc.Forward(g.lat_deg, g.lon_deg, g.height_m, x, y, z);
  return {x, y, z};
}

Geodetic common_enu_to_geodetic(const Geodetic& origin, const Vec3& enu) {
  GeographicLib::LocalCartesian lc(origin.lat_deg, origin.lon_deg, origin.height_m,
                                   GeographicLib::Geocentric::WGS84());
  Geodetic g;
  lc.Reverse(enu.x(), enu.y(), enu.z(), g.lat_deg, g.lon_deg, g.height_m);
  return g;
}

std::vector<SensorPlacement> place_sensors(FrameKind frame, const std::vector<Site>& sites,
                                           const Geodetic* origin) {
  std::vector<SensorPlacement> out(sites.size());
  if (frame == FrameKind::kFlatEnu) {
    for (std::size_t i = 0; i < sites.size(); ++i) out[i].origin = sites[i].enu;
    return out;
  }
  if (sites.empty()) return out;
  const Geodetic o = origin ? *origin : sites.front().geodetic;
  const Mat3 r0 = enu_to_ecef_rotation(o);
  for (std::size_t i = 0; i < sites.size(); ++i) {
    out[i].origin = geodetic_to_common_enu(o, sites[i].geodetic);
    out[i].rotation = r0.transpose() * enu_to_ecef_rotation(sites[i].geodetic);
    out[i].identity_rotation = (out[i].rotation - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-15;
  }
  return out;
}

void place_height_geometry(FrameKind frame, const Site& site, double earth_radius_factor,
                           SensorPlacement* pl) {
  pl->kind = MeasurementKind::kSlantRangeAzimuthHeight;
  if (frame == FrameKind::kFlatEnu) {
    pl->flat_earth = true;
    pl->site_height_m = site.enu.z();
    return;
  }
  // WGS-84 principal radii at the site's latitude: M = a(1 − e²)/W³, N = a/W, W = √(1 − e² sin²φ).
  const double a = GeographicLib::Constants::WGS84_a();
  const double f = GeographicLib::Constants::WGS84_f();
  const double e2 = f * (2.0 - f);
  const double s = std::sin(deg_to_rad(site.geodetic.lat_deg));
  const double w = std::sqrt(1.0 - e2 * s * s);
  pl->flat_earth = false;
  pl->site_height_m = site.geodetic.height_m;
  pl->meridian_radius_m = earth_radius_factor * a * (1.0 - e2) / (w * w * w);
  pl->normal_radius_m = earth_radius_factor * a / w;
}

}  // namespace regbench
