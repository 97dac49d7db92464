#pragma once
// Geometry: sensor-local polar measurements, sensor-local ENU, and the one common Cartesian frame in
// which every sensor's points are compared.
//
// Sensor-local ENU (docs/conventions.md §2): azimuth θ clockwise from north, elevation φ above the local
// horizontal, slant range r:
//     x = r cosφ sinθ (east),  y = r cosφ cosθ (north),  z = r sinφ (up).
// Each sensor i maps its local ENU into the common frame by p = R_i · p_local + o_i.
//  - Flat frame: sites are given in common ENU metres and R_i = I.
//  - WGS-84 frame: sites are geodetic (lat, lon, h). The common frame is the local ENU tangent frame
//    at a common origin (by default the first sensor's site); R_i = R_0ᵀ R_i^ecef, where R^ecef
//    rotates a site's local ENU into ECEF (GeographicLib's LocalCartesian rotation), and o_i is the
//    site's position in the common ENU frame. Refraction and the Earth's curvature along the ray are
//    not modelled: a plot is a straight line of sight in its own local ENU.
//
// A range–azimuth–height sensor (measurement_kind.hpp) needs the Earth's curvature at its site to
// turn (r, h) into an elevation: SensorPlacement carries the site's height and the WGS-84 principal
// radii of curvature there (measurement_model.hpp uses them; see earth_radius_along()).
#include "regbench/core/eigen_abi.hpp"
#include <string>
#include <vector>

#include "regbench/core/measurement_kind.hpp"

namespace regbench {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double height_m = 0.0;
};

enum class FrameKind { kFlatEnu, kWgs84 };

// A sensor's site: ENU metres in the flat frame, or geodetic in the WGS-84 frame.
struct Site {
  Vec3 enu = Vec3::Zero();  // used when the frame is flat
  Geodetic geodetic;        // used when the frame is WGS-84
};

// Local ENU → common frame, per sensor.
struct SensorPlacement {
  Mat3 rotation = Mat3::Identity();  // R_i
  Vec3 origin = Vec3::Zero();        // o_i, the site in the common frame
  bool identity_rotation = true;     // lets hot paths skip the 3×3 product
  // What the sensor measures as its third coordinate (elevation or target height).
  MeasurementKind kind = MeasurementKind::kSlantRangeAzimuthElevation;
  // Range–azimuth–height sensors only. flat_earth: the flat frame (R = ∞, h is the common up
  // coordinate). Otherwise the antenna's height above the ellipsoid h_s and the WGS-84 meridional
  // and prime-vertical radii of curvature M, N at the site, both already multiplied by the sensor's
  // effective-Earth factor k (Sensor::earth_radius_factor, 1 = geometric).
  bool flat_earth = true;
  double site_height_m = 0.0;
  double meridian_radius_m = 0.0;
  double normal_radius_m = 0.0;

  bool measures_height() const { return kind == MeasurementKind::kSlantRangeAzimuthHeight; }
};

// Sets placement's range–azimuth–height fields for a site (flat frame: h_s = the site's up
// coordinate; WGS-84: h_s its geodetic height, M and N at its latitude, times factor k).
void place_height_geometry(FrameKind frame, const Site& site, double earth_radius_factor,
                           SensorPlacement* placement);

// Measurement → local ENU, in the units of the interface (metres, degrees).
Vec3 polar_to_enu(double range_m, double azimuth_deg, double elevation_deg);

struct Polar {
  double range_m = 0.0;
  double azimuth_deg = 0.0;    // [0, 360)
  double elevation_deg = 0.0;  // (-90, 90)
};
Polar enu_to_polar(const Vec3& local);

// Placements of all sites in one common frame. For WGS-84 the common origin is `origin` when given,
// otherwise the first site.
std::vector<SensorPlacement> place_sensors(FrameKind frame, const std::vector<Site>& sites,
                                           const Geodetic* origin = nullptr);

// WGS-84 helpers (GeographicLib): geodetic ↔ ECEF, and the rotation from a site's local ENU to ECEF.
Vec3 geodetic_to_ecef(const Geodetic& g);
Geodetic ecef_to_geodetic(const Vec3& ecef);
Mat3 enu_to_ecef_rotation(const Geodetic& g);

// Geodetic of a point given in the common ENU frame anchored at `origin` (the inverse of placing).
Geodetic common_enu_to_geodetic(const Geodetic& origin, const Vec3& enu);
Vec3 geodetic_to_common_enu(const Geodetic& origin, const Geodetic& g);

}  // namespace regbench
