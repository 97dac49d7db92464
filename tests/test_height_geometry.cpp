// The range–azimuth–height model (measurement_model.hpp): forward ∘ inverse = identity in both
// frames, the sphere's height against GeographicLib's geodetic height within the bound the
// ellipsoid's changing curvature allows, the point Jacobian (point_jacobian.hpp) and the raw-plot
// measurement Jacobian (raw_plots.hpp) against central differences, and the input rules.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "regbench/core/point_jacobian.hpp"
#include "regbench/core/raw_plots.hpp"
#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

namespace {

Sensor ssr(const std::string& id, Geodetic site) {
  Sensor s;
  s.id = id;
  s.site.geodetic = site;
  s.measurement = MeasurementKind::kSlantRangeAzimuthHeight;
  return s;
}

// Three altitude-aided radars (one at 62° N, where M and N differ most among them) and an
// elevation-measuring one, WGS-84.
Dataset wgs84_sites() {
  Dataset d;
  d.dimension = 3;
  d.frame = FrameKind::kWgs84;
  d.sensors = {ssr("A", {40.4, -3.7, 700}), ssr("B", {41.3, -2.1, 250}), ssr("C", {62.0, 10.0, 1200})};
  Sensor e;
  e.id = "E";
  e.site.geodetic = {40.0, -4.5, 900};
  d.sensors.push_back(e);
  return d;
}

}  // namespace

TEST(HeightGeometry, ForwardThenInverseIsTheIdentityInWgs84AndFlatFrames) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Dataset flat;
  flat.dimension = 3;
  flat.sensors = {synth::radar("F", {1000, -2000, 350}), synth::radar("G", {0, 0, 0})};
  flat.sensors[0].measurement = MeasurementKind::kSlantRangeAzimuthHeight;
  for (const Dataset* d : {&flat}) ASSERT_NO_THROW(d->validate());
  for (const Dataset& d : {wgs84_sites(), flat}) {
    const auto pl = d.placements();
    for (std::size_t i = 0; i < d.sensors.size(); ++i) {
      if (!d.sensors[i].measures_height()) continue;
      ASSERT_TRUE(pl[i].measures_height());
      for (int trial = 0; trial < 200; ++trial) {
        const Vec3 x = pl[i].origin + pl[i].rotation * Vec3(250e3 * u(rng), 250e3 * u(rng), 6000 + 5000 * u(rng));
        const double bias[5] = {120.0 * u(rng), 0.5 * u(rng), 0.0, 3e-4 * u(rng), 0.0};
        double z[3];
        predict_measurement(pl[i], 3, x.data(), bias, z);
        const Vec3 back = corrected_point_direct(pl[i], 3, z[0], z[1], z[2], bias);
        EXPECT_LT((back - x).norm(), 1e-6) << d.sensors[i].id << " trial " << trial;
        // And the other way round: measurement → point → measurement.
        double z2[3];
        predict_measurement(pl[i], 3, back.data(), bias, z2);
        EXPECT_NEAR(z2[0], z[0], 1e-6);
        EXPECT_NEAR(z2[1], z[1], 1e-9);
        EXPECT_NEAR(z2[2], z[2], 1e-6);
      }
    }
  }
}

// The sphere tangent to the ellipsoid at the site in the azimuth's direction with Euler's radius
// follows the normal section to second order; the ellipsoid's curvature κ changes along it at
// dκ/ds ≈ 3e² sinφ cosφ / a² (from 1/M = W³/(a(1 − e²)), dφ/ds = 1/M), so at ground distance s the
// sphere and the ellipsoid part by about |dκ/ds| s³/6: 0.64 m at 250 km and 45° latitude. The test
// allows twice that plus 5 cm (the target's height and the non-meridional azimuths add terms of
// the same order at most).
TEST(HeightGeometry, SphereHeightAgreesWithGeodeticHeightWithinTheCurvatureChangeBound) {
  const double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2 - f);
  const Dataset d = wgs84_sites();
  const auto pl = d.placements();
  const Geodetic& origin = d.sensors[0].site.geodetic;
  double worst = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const Geodetic& site = d.sensors[i].site.geodetic;
    const double phi = site.lat_deg * kRadPerDeg;
    const double dkds = 3.0 * e2 * std::abs(std::sin(phi) * std::cos(phi)) / (a * a);
    for (double az : {0.0, 37.0, 90.0, 135.0, 200.0, 300.0})
      for (double dist : {20e3, 100e3, 250e3})
        for (double h : {300.0, 9000.0, 12500.0}) {
          // A target `dist` along the ground in direction az, by GeographicLib's geodesic via ENU:
          // place it on the tangent plane, then drop it to height h along its own normal.
          const Vec3 enu_dir(std::sin(az * kRadPerDeg), std::cos(az * kRadPerDeg), 0.0);
          const Mat3 R = enu_to_ecef_rotation(site);
          Geodetic g = ecef_to_geodetic(geodetic_to_ecef(site) + R * (dist * enu_dir));
          g.height_m = h;
          const Vec3 x = geodetic_to_common_enu(origin, g);
          const double bias[5] = {0, 0, 0, 0, 0};
          double z[3];
          predict_measurement(pl[i], 3, x.data(), bias, z);
          const double bound = 2.0 * dkds * dist * dist * dist / 6.0 + 0.05;
          EXPECT_LE(std::abs(z[2] - h), bound) << d.sensors[i].id << " az " << az << " s " << dist << " h " << h;
          worst = std::max(worst, std::abs(z[2] - h));
        }
  }
  std::cout << "largest |sphere height - geodetic height| within 250 km: " << worst << " m\n";
}

TEST(HeightGeometry, PointJacobianMatchesCentralDifferences) {
  synth::SyntheticSpec spec;
  spec.dimension = 3;
  spec.frame = FrameKind::kWgs84;
  spec.sensors = {ssr("A", {40.4, -3.7, 700}), ssr("B", {41.3, -2.1, 250}), ssr("C", {42.0, -4.0, 1200})};
  spec.sensors[0].reference = true;
  for (int c : {3, 4}) spec.sensors[1].free[c] = true;  // gain and clock offset of B
  spec.truth.resize(3);
  spec.targets = {{{60e3, 70e3, 9000}, {-180, 40, 2}}, {{-30e3, 120e3, 11000}, {150, -160, 0}}};
  spec.period_s = {5.0, 8.0, 11.0};
  spec.phase_s = {0.0, 1.5, 3.7};
  spec.duration_s = 400.0;
  const Problem p(synth::make_dataset(spec));
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < p.num_epochs(); k += 7) {
      if (p.aligned().sensors[i].present[k] == 0.0) continue;
      double b[5] = {80.0, -0.3, 0.0, 2e-4, 0.4};
      if (i != 1) b[3] = b[4] = 0.0;  // only B's gain and clock are free
      const PointJacobian J = point_jacobian(p, i, k, b);
      const SensorBias sb = [&] {
        SensorBias s;
        for (int c = 0; c < 5; ++c) s.value[c] = b[c];
        return s;
      }();
      EXPECT_LT((J.p - p.corrected_point(i, k, sb)).norm(), 1e-6);
      // ∂p/∂b by central differences of the problem's corrected point.
      const double steps[5] = {0.5, 1e-5, 1e-5, 1e-7, 1e-3};
      for (int c = 0; c < 5; ++c) {
        SensorBias plus = sb, minus = sb;
        plus.value[c] += steps[c];
        minus.value[c] -= steps[c];
        const Vec3 fd = (p.corrected_point(i, k, plus) - p.corrected_point(i, k, minus)) / (2 * steps[c]);
        const Vec3 an = J.d_bias.col(c);
        if (c == 4 && i != 1) continue;  // no clock offset: ∂p/∂b_t is set to zero
        EXPECT_LE((fd - an).norm(), 1e-5 * std::max(1.0, an.norm())) << "sensor " << i << " epoch " << k << " bias " << c;
      }
      // ∂p/∂z by central differences of the direct formula.
      double z[3];
      measurement_at(p, i, k, b[4], z);
      const double zs[3] = {0.5, 1e-5, 0.5};
      for (int c = 0; c < 3; ++c) {
        double zp[3] = {z[0], z[1], z[2]}, zm[3] = {z[0], z[1], z[2]};
        zp[c] += zs[c];
        zm[c] -= zs[c];
        const Vec3 fd = (corrected_point_direct(p.placements()[i], 3, zp[0], zp[1], zp[2], b) -
                         corrected_point_direct(p.placements()[i], 3, zm[0], zm[1], zm[2], b)) / (2 * zs[c]);
        EXPECT_LE((fd - J.d_meas.col(c)).norm(), 1e-5 * std::max(1.0, J.d_meas.col(c).norm()))
            << "sensor " << i << " epoch " << k << " coordinate " << c;
      }
    }
}

TEST(HeightGeometry, MeasurementJacobianMatchesCentralDifferences) {
  const Dataset d = wgs84_sites();
  const auto pl = d.placements();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < d.sensors.size(); ++i)
    for (int trial = 0; trial < 30; ++trial) {
      const Vec3 x = pl[i].origin + pl[i].rotation * Vec3(200e3 * u(rng), 200e3 * u(rng), 8000 + 4000 * u(rng));
      double rho = 0.0;
      const Eigen::Matrix3d H = measurement_jacobian(pl[i], 3, x, 1e-4, &rho);
      const double bias[5] = {0, 0, 0, 1e-4, 0};
      for (int c = 0; c < 3; ++c) {
        Vec3 xp = x, xm = x;
        xp[c] += 1.0;
        xm[c] -= 1.0;
        double zp[3], zm[3];
        predict_measurement(pl[i], 3, xp.data(), bias, zp);
        predict_measurement(pl[i], 3, xm.data(), bias, zm);
        const Vec3 fd((zp[0] - zm[0]) / 2, wrap_deg_180(zp[1] - zm[1]) / 2, (zp[2] - zm[2]) / 2);
        for (int r = 0; r < 3; ++r)
          EXPECT_NEAR(H(r, c), fd[r], 1e-7 * std::max(1.0, std::abs(fd[r])) + 1e-10)
              << d.sensors[i].id << " row " << r << " column " << c;
      }
    }
}

TEST(HeightGeometry, InputRulesNameTheField) {
  Dataset d = wgs84_sites();
  Plot p;
  p.sensor = 0;
  p.range_m = 50e3;
  p.height_m = 9000;
  d.plots = {p};
  EXPECT_NO_THROW(d.validate());
  auto message = [](const Dataset& x) {
    try {
      x.validate();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  Dataset free_el = d;
  free_el.sensors[1].free[static_cast<int>(BiasComponent::kElevation)] = true;
  EXPECT_NE(message(free_el).find("sensors[1].estimate"), std::string::npos) << message(free_el);
  Dataset no_height = d;
  no_height.plots[0].height_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(no_height).find("plots[0].height_m"), std::string::npos) << message(no_height);
  Dataset flat2d;
  flat2d.dimension = 2;
  flat2d.sensors = {synth::radar("F", {0, 0, 0}), synth::radar("G", {1000, 0, 0})};
  flat2d.sensors[1].measurement = MeasurementKind::kSlantRangeAzimuthHeight;
  EXPECT_NE(message(flat2d).find("sensors[1].measurement"), std::string::npos) << message(flat2d);
  Dataset bad_sigma = d;
  bad_sigma.sensors[2].sigma.height_m = -1.0;
  EXPECT_NE(message(bad_sigma).find("sensors[2].sigma.height_m"), std::string::npos) << message(bad_sigma);
}

// The objectives' trig-free kernel for height sensors (objectives.cpp) against the direct formula,
// on WGS-84 (rotated sites) and flat problems, two sensors (the fused two-sensor path is bypassed)
// and three, with random biases.
TEST(HeightGeometry, FastObjectiveKernelEqualsTheDirectFormula) {
  for (FrameKind frame : {FrameKind::kWgs84, FrameKind::kFlatEnu})
    for (std::size_t n : {2u, 3u}) {
      synth::SyntheticSpec spec;
      spec.dimension = 3;
      spec.frame = frame;
      spec.sensors = {ssr("A", {40.4, -3.7, 700}), ssr("B", {41.3, -2.1, 250}), ssr("C", {42.0, -4.0, 1200})};
      spec.sensors[1].site.enu = {90e3, 20e3, 250};
      spec.sensors[2].site.enu = {-30e3, 80e3, 1200};
      spec.sensors[0].site.enu = {0, 0, 700};
      spec.sensors.resize(n);
      spec.truth.resize(n);
      spec.targets = {{{60e3, 70e3, 9000}, {-180, 40, 2}}, {{-30e3, 120e3, 11000}, {150, -160, 0}}};
      spec.period_s = {5.0, 8.0, 11.0};
      spec.duration_s = 300.0;
      spec.noise_scale = 1.0;
      const Problem p(synth::make_dataset(spec));
      const PaperObjective f(p);
      const PairwiseResiduals ls(p);
      std::mt19937_64 rng(5);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (int trial = 0; trial < 5; ++trial) {
        std::vector<double> x(static_cast<std::size_t>(p.num_parameters()));
        for (int k = 0; k < p.num_parameters(); ++k)
          x[static_cast<std::size_t>(k)] =
              p.layout().parameter(k).component == BiasComponent::kRange ? 300 * u(rng) : 0.5 * u(rng);
        const double fast = f.mean_distance(x), direct = f.mean_distance_direct(x.data());
        EXPECT_NEAR(fast, direct, 1e-9 * direct) << "n " << n << " trial " << trial;
        const Biases b = p.layout().to_biases(x);
        double sum = 0.0;
        for (int k = 0; k < p.num_epochs(); ++k)
          for (int i = 0; i < p.num_sensors(); ++i)
            for (int j = i + 1; j < p.num_sensors(); ++j)
              if (p.aligned().sensors[i].present[k] != 0.0 && p.aligned().sensors[j].present[k] != 0.0)
                sum += (p.corrected_point(i, k, b[i]) - p.corrected_point(j, k, b[j])).squaredNorm();
        EXPECT_NEAR(ls.sum_of_squares(x.data()), sum, 1e-9 * sum);
      }
    }
}
