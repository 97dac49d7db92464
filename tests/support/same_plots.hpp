#pragma once
// Two plot lists equal field by field, to the bit (a NaN height equal to a NaN height): what "the
// same seed gives the same plots" means for the simulator and the readers.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "regbench/core/sensor.hpp"

namespace regbench::test_support {

inline bool same_value(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

inline void expect_same_plots(const std::vector<Plot>& a, const std::vector<Plot>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    const Plot &p = a[k], &q = b[k];
    ASSERT_EQ(p.sensor, q.sensor) << "plot " << k;
    ASSERT_EQ(p.target, q.target) << "plot " << k;
    ASSERT_EQ(p.time_s, q.time_s) << "plot " << k;
    ASSERT_EQ(p.range_m, q.range_m) << "plot " << k;
    ASSERT_EQ(p.azimuth_deg, q.azimuth_deg) << "plot " << k;
    ASSERT_TRUE(same_value(p.elevation_deg, q.elevation_deg)) << "plot " << k;
    ASSERT_TRUE(same_value(p.height_m, q.height_m)) << "plot " << k;
  }
}

}  // namespace regbench::test_support
