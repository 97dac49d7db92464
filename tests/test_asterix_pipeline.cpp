// The import's fast paths: the height radars' positions (HeightLocator) against the exact
// inversion; the pipelined import (decoding on one thread, the reports' conversion on another)
// against the blocks imported one after the other, whatever the threads, with the errors of a
// truncated or corrupt file at their byte offsets.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "regbench/core/error.hpp"
#include "regbench/core/geometry.hpp"
#include "regbench/scenarios/asterix/container.hpp"
#include "regbench/scenarios/asterix/import.hpp"
#include "regbench/scenarios/asterix/simulation_export.hpp"
#include "regbench/scenarios/scenario.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using namespace regbench::scenarios::asterix;
namespace fs = std::filesystem;

namespace {

// The point's exact WGS-84 height, and its elevation seen from the site.
double exact_height(const Vec3& ecef) { return ecef_to_geodetic(ecef).height_m; }

}  // namespace

// Sites from the equator to high latitudes, ranges up to 250 NM, heights from below the site to
// FL 600: the position is at the height asked for (exact inversion) and on the line of the
// elevation given, which is elevation_for_height's to the accuracy of its own stopping rule.
TEST(AsterixPipeline, HeightLocatorMatchesTheExactInversion) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int located = 0;
  for (double lat : {0.0, 28.3, 40.5, -37.0, 63.9, 78.2}) {
    const Geodetic site{lat, -3.5 + 10.0 * u(rng), 50.0 + 1500.0 * u(rng)};
    const HeightLocator locator(site);
    const Vec3 o = geodetic_to_ecef(site);
    const Mat3 R = enu_to_ecef_rotation(site);
    for (int k = 0; k < 400; ++k) {
      const double range = 500.0 + 463000.0 * u(rng), az = 360.0 * u(rng), h = -200.0 + 18500.0 * u(rng);
      double e_fast = 0.0, e_exact = 0.0;
      Vec3 ecef;
      const bool fast = locator.locate(range, az, h, e_fast, ecef);
      const bool exact = elevation_for_height(site, range, az, h, e_exact);
      ASSERT_EQ(fast, exact) << lat << ' ' << range << ' ' << az << ' ' << h;
      if (!fast) continue;
      ++located;
      EXPECT_NEAR(exact_height(ecef), h, 1e-6);
      EXPECT_LT((ecef - (o + R * polar_to_enu(range, az, e_fast))).norm(), 1e-6);
      // elevation_for_height stops within 0.1 mm of the height, which moves by r cos φ per radian.
      EXPECT_NEAR((e_fast - e_exact) * M_PI / 180.0 * range * std::cos(e_fast * M_PI / 180.0), 0.0, 2e-4);
    }
  }
  EXPECT_GT(located, 2000);
}

// No elevation reaches a height beyond the site's ± range: refused as by the exact form.
TEST(AsterixPipeline, HeightLocatorRefusesUnreachableHeights) {
  const Geodetic site{40.5, -3.2, 700.0};
  const HeightLocator locator(site);
  double e = 0.0;
  Vec3 ecef;
  EXPECT_FALSE(locator.locate(1000.0, 10.0, 700.0 + 1500.0, e, ecef));
  EXPECT_FALSE(locator.locate(1000.0, 10.0, 700.0 - 1500.0, e, ecef));
  EXPECT_TRUE(locator.locate(1000.0, 10.0, 700.0 + 999.0, e, ecef));
  EXPECT_NEAR(e, 90.0, 3.0);
}
