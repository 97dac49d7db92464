// ceres-ml with a free range gain and a free clock offset on asynchronous scans:
// two radars 100 km apart, 5 s / 8 s scans, a track crossing the baseline, B with a range gain of
// 2e-4 and a clock offset of 0.8 s, both free. On a straight track the clock offset trades
// against a common rotation, so its information is weak and comes from geometry only; the stated
// σ must match the spread of the estimates over independent trials (an independent computation:
// the sample variance), and the estimate must be unbiased within that spread.
//
// The spline clock model (`clock: spline`, MlResiduals: the sensor's own noisy samples
// re-interpolated at τ + b_t) states a σ from the interpolant's noise slope, several times below
// the spread; the test checks that it fails the same check, so that the check can fail.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/registry.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

constexpr int kTrials = 30;

struct Spread {
  double variance_ratio;  // sample variance of the errors / mean stated variance
  double mean_z;          // mean error / (stated σ / √n)
};

// Over kTrials seeds: per parameter of B (gain, time) the spread against the stated σ.
std::vector<Spread> spread_of(const nlohmann::json& options) {
  const std::vector<BiasComponent> comps = {BiasComponent::kRangeGain, BiasComponent::kTime};
  std::vector<std::vector<double>> err(comps.size()), var(comps.size());
  for (int t = 0; t < kTrials; ++t) {
    const synth::SyntheticSpec spec = synth::gain_clock_crossing_spec(100 + t);
    const Problem p(synth::make_dataset(spec));
    auto m = MethodRegistry::instance().create("ceres-ml", options);
    Rng rng(1);
    Budget budget;
    budget.max_evaluations = 2000;
    const Result r = m->solve(p, budget, rng);
    EXPECT_TRUE(r.covariance.has_value()) << r.message;
    if (!r.covariance) continue;
    const std::vector<double> truth = p.layout().to_params(spec.truth);
    for (std::size_t c = 0; c < comps.size(); ++c) {
      const int i = p.layout().index_of(1, comps[c]);
      err[c].push_back(r.params[i] - truth[i]);
      var[c].push_back((*r.covariance)(i, i));
    }
  }
  std::vector<Spread> out;
  for (std::size_t c = 0; c < comps.size(); ++c) {
    const double n = static_cast<double>(err[c].size());
    double mean = 0.0, mean_var = 0.0, ss = 0.0;
    for (std::size_t k = 0; k < err[c].size(); ++k) {
      mean += err[c][k] / n;
      mean_var += var[c][k] / n;
    }
    for (double e : err[c]) ss += (e - mean) * (e - mean);
    out.push_back({ss / (n - 1.0) / mean_var, mean / std::sqrt(mean_var / n)});
  }
  return out;
}

// (n−1)·ratio ~ χ²(n−1) when the stated σ is right; the 0.1 % and 99.9 % quantiles of χ²(29)
// are 11.59 and 58.30. The upper limit allows a further factor 1.3 in variance: the aligned
// epochs reuse and correlate the plots (interpolation), which the pseudo-likelihood's curvature
// does not see (docs/bounds.md §2).
constexpr double kRatioLow = 11.59 / 29.0;
constexpr double kRatioHigh = 1.3 * 58.30 / 29.0;

TEST(CeresMlClock, StatedSigmaOfGainAndClockMatchesTheSpreadOverTrials) {
  const std::vector<Spread> s = spread_of(nlohmann::json::object());
  const char* names[] = {"B.range_gain", "B.time"};
  for (std::size_t c = 0; c < s.size(); ++c) {
    std::printf("%s: spread variance / stated variance %.3f, mean error %.2f stated sigma/sqrt(n)\n", names[c],
                s[c].variance_ratio, s[c].mean_z);
    EXPECT_GT(s[c].variance_ratio, kRatioLow) << names[c];
    EXPECT_LT(s[c].variance_ratio, kRatioHigh) << names[c];
    EXPECT_LT(std::abs(s[c].mean_z), 3.3 * std::sqrt(kRatioHigh)) << names[c] << ": biased";
  }
}

TEST(CeresMlClock, TheSplineClockModelUnderstatesItsSigma) {
  const std::vector<Spread> s = spread_of({{"clock", "spline"}});
  std::printf("spline clock model, B.time: spread variance / stated variance %.3f\n", s[1].variance_ratio);
  EXPECT_GT(s[1].variance_ratio, kRatioHigh) << "B.time: the check above cannot fail";
}

TEST(CeresMlClock, RecoversGainAndClockOnNoiseFreeData) {
  synth::SyntheticSpec spec = synth::gain_clock_crossing_spec(1);
  spec.noise_scale = 0.0;
  const Problem p(synth::make_dataset(spec));
  auto m = MethodRegistry::instance().create("ceres-ml", nlohmann::json::object());
  Rng rng(1);
  Budget budget;
  budget.max_evaluations = 2000;
  const Result r = m->solve(p, budget, rng);
  const std::vector<double> truth = p.layout().to_params(spec.truth);
  // The spline interpolation of a straight track's polar coordinates and the clock model's local
  // velocity fit are exact to well below a millisecond / 1e-7 of gain on noise-free plots.
  EXPECT_NEAR(r.params[p.layout().index_of(1, BiasComponent::kTime)], truth[p.layout().index_of(1, BiasComponent::kTime)], 1e-3);
  EXPECT_NEAR(r.params[p.layout().index_of(1, BiasComponent::kRangeGain)],
              truth[p.layout().index_of(1, BiasComponent::kRangeGain)], 1e-7);
}

}  // namespace
}  // namespace regbench
