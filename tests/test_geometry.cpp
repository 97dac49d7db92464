// Geometry: polar ↔ ENU, WGS-84 round trips and the composed per-sensor rotations, 2-D = 3-D at zero
// elevation.
#include <GeographicLib/LocalCartesian.hpp>
#include <gtest/gtest.h>

#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

TEST(Geometry, PolarEnuRoundTrip) {
  for (double az : {0.0, 10.0, 89.0, 180.0, 271.5, 359.9})
    for (double el : {-5.0, 0.0, 3.0, 45.0}) {
      const Vec3 p = polar_to_enu(123456.0, az, el);
      const Polar q = enu_to_polar(p);
      EXPECT_NEAR(q.range_m, 123456.0, 1e-6);
      EXPECT_NEAR(wrap_deg_180(q.azimuth_deg - az), 0.0, 1e-10);
      EXPECT_NEAR(q.elevation_deg, el, 1e-10);
    }
  // Azimuth clockwise from north: 90° is east.
  const Vec3 east = polar_to_enu(1000.0, 90.0, 0.0);
  EXPECT_NEAR(east.x(), 1000.0, 1e-9);
  EXPECT_NEAR(east.y(), 0.0, 1e-9);
}

TEST(Geometry, Wgs84EcefRoundTrip) {
  const Geodetic g{31.82, 117.23, 152.0};
  const Geodetic back = ecef_to_geodetic(geodetic_to_ecef(g));
  EXPECT_NEAR(back.lat_deg, g.lat_deg, 1e-10);
  EXPECT_NEAR(back.lon_deg, g.lon_deg, 1e-10);
  EXPECT_NEAR(back.height_m, g.height_m, 1e-6);
  // The ENU→ECEF rotation is orthonormal and its third column is the local vertical.
  const Mat3 r = enu_to_ecef_rotation(g);
  EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-12);
  const Vec3 up = geodetic_to_ecef({g.lat_deg, g.lon_deg, g.height_m + 1.0}) - geodetic_to_ecef(g);
  EXPECT_LT((r.col(2) - up).norm(), 1e-6);
}

TEST(Geometry, Wgs84PlacementsAgreeWithEachSitesOwnLocalFrame) {
  const std::vector<Site> sites = {{Vec3::Zero(), {31.0, 117.0, 50.0}},
                                   {Vec3::Zero(), {31.9, 118.1, 400.0}}};
  const auto placements = place_sensors(FrameKind::kWgs84, sites);
  EXPECT_TRUE(placements[0].identity_rotation);
  EXPECT_FALSE(placements[1].identity_rotation);
  // A target at a known geodetic position: its local ENU at site 1 from GeographicLib directly must
  // equal R_1ᵀ (x − o_1) with x its position in the common frame (site 0's ENU).
  const Geodetic target{31.5, 117.6, 9000.0};
  const Vec3 x = geodetic_to_common_enu(sites[0].geodetic, target);
  GeographicLib::LocalCartesian lc(31.9, 118.1, 400.0);
  double e, n, u;
  lc.Forward(target.lat_deg, target.lon_deg, target.height_m, e, n, u);
  const Vec3 local = placements[1].rotation.transpose() * (x - placements[1].origin);
  EXPECT_NEAR(local.x(), e, 1e-6);
  EXPECT_NEAR(local.y(), n, 1e-6);
  EXPECT_NEAR(local.z(), u, 1e-6);
  const Geodetic back = common_enu_to_geodetic(sites[0].geodetic, x);
  EXPECT_NEAR(back.lat_deg, target.lat_deg, 1e-10);
  EXPECT_NEAR(back.height_m, target.height_m, 1e-5);
}

TEST(Geometry, TwoDEqualsThreeDAtZeroElevation) {
  synth::SyntheticSpec spec = synth::crossing_spec(1.0, 7);
  const Dataset d2 = synth::make_dataset(spec);
  Dataset d3 = d2;
  d3.dimension = 3;  // all elevations are zero, all sites at height 0
  Problem p2(d2), p3(d3);
  ASSERT_EQ(p2.num_epochs(), p3.num_epochs());
  std::vector<double> x2 = {120.0, 0.3, -80.0, -0.2};
  std::vector<double> x3 = {120.0, 0.3, 0.0, -80.0, -0.2, 0.0};  // elevation free in 3-D, held 0
  ASSERT_EQ(p3.num_parameters(), 4);  // the default estimate set is range+azimuth
  std::vector<double> x3b = {120.0, 0.3, -80.0, -0.2};
  EXPECT_NEAR(PaperObjective(p2).mean_distance(x2), PaperObjective(p3).mean_distance(x3b), 1e-9);
  EXPECT_NEAR(residual_rms(p2, p2.layout().to_biases(x2)), residual_rms(p3, p3.layout().to_biases(x3b)), 1e-9);
  (void)x3;
}
