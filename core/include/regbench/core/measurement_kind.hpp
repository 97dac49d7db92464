#pragma once
// What a sensor measures besides slant range r and azimuth θ.
//
//   kSlantRangeAzimuthElevation  (r, θ, φ): a 3-D radar (or the paper's model) measures the elevation
//                                φ itself; its bias b_φ is a bias component like the others.
//   kSlantRangeAzimuthHeight     (r, θ, h): an SSR / Mode S radar measures no elevation; the target's
//                                height h above the ellipsoid comes from the aircraft (Mode C flight
//                                level through the standard atmosphere, or ADS-B). The elevation
//                                follows from r and h by the Earth's curvature (measurement_model.hpp);
//                                it carries no bias of its own, so b_φ is never estimated.
// In files: "range_azimuth_elevation" (the default) and "range_azimuth_height".
#include <string_view>

namespace regbench {

enum class MeasurementKind : int { kSlantRangeAzimuthElevation = 0, kSlantRangeAzimuthHeight = 1 };

inline std::string_view measurement_kind_name(MeasurementKind k) {
  return k == MeasurementKind::kSlantRangeAzimuthHeight ? "range_azimuth_height"
                                                        : "range_azimuth_elevation";
}

}  // namespace regbench
