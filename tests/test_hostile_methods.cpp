// Hostile finite inputs through the methods that factorise an information matrix (`ceres-ml` in
// both forms, both covariance paths and with a robust loss; `askf`): a site at 1e155 m or a σ of
// 1e-160 makes squares overflow and products underflow, and ceres::Covariance's SVD of such a
// matrix crashed the process.
// Such a run must end in a Result (termination `failed`, or finite numbers), never in a signal,
// and scenarios::run_method must record it as a failed run and let the caller go on.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

// The first four are beyond the plausible ranges (now refused at input; kept so that a
// wider range cannot bring the crash back); the others lie inside them and must reach the method:
// a site at the 10,000 km edge, the smallest σ, the largest σ, a plot at the radar's own site
// (range 0: the azimuth's derivative is singular) and a plot at 100,000 km.
enum class Hostile {
  kFarSite, kTinyRangeSigma, kTinyAzimuthSigma, kHugeSigma,
  kEdgeSite, kSmallestSigmas, kLargestSigmas, kPlotAtSite, kFarPlot
};
bool within_plausible_ranges(Hostile kind) { return static_cast<int>(kind) >= static_cast<int>(Hostile::kEdgeSite); }

// Plots made for the sane geometry, then one field of sensor B made hostile (the plots no longer
// fit it, as in a fuzzed SENSORS.json).
Dataset hostile_dataset(Hostile kind, int dimension) {
  synth::SyntheticSpec spec = synth::crossing_spec(1.0, 11);
  spec.dimension = dimension;
  spec.duration_s = 300.0;
  spec.period_s = {5.0, 8.0};
  for (auto& s : spec.sensors)
    if (dimension == 3) s.free[static_cast<int>(BiasComponent::kElevation)] = true;
  Dataset d = synth::make_dataset(spec);
  Sensor& b = d.sensors[1];
  switch (kind) {
    case Hostile::kFarSite: b.site.enu = {1e155, 0.0, 0.0}; break;
    case Hostile::kTinyRangeSigma: b.sigma.range_m = 1e-160; break;
    case Hostile::kTinyAzimuthSigma: b.sigma.azimuth_deg = 1e-155; break;
    case Hostile::kHugeSigma: b.sigma.range_m = 1e160; break;
    case Hostile::kEdgeSite: b.site.enu = {1e7, -1e7, 0.0}; break;
    case Hostile::kSmallestSigmas: b.sigma = {1e-6, 1e-9, 1e-9}; break;
    case Hostile::kLargestSigmas: b.sigma = {1e5, 10.0, 10.0}; break;
    case Hostile::kPlotAtSite:
    case Hostile::kFarPlot:
      for (Plot& p : d.plots)
        if (p.sensor == 1) {
          p.range_m = kind == Hostile::kPlotAtSite ? 0.0 : 1e8;
          break;
        }
      break;
  }
  return d;
}

bool all_finite(const Result& r) {
  for (double v : r.params)
    if (!std::isfinite(v)) return false;
  if (r.covariance)
    for (Eigen::Index i = 0; i < r.covariance->size(); ++i)
      if (!std::isfinite(r.covariance->data()[i])) return false;
  return true;
}

class HostileInput : public ::testing::TestWithParam<std::tuple<Hostile, int, std::string>> {};

TEST_P(HostileInput, EndsInAResultNotASignal) {
  const auto [kind, dimension, method] = GetParam();
  std::unique_ptr<Problem> problem;
  try {
    problem = std::make_unique<Problem>(hostile_dataset(kind, dimension));
  } catch (const InputError& e) {
    EXPECT_FALSE(within_plausible_ranges(kind)) << "refused a plausible input: " << e.what();
    return;
  }
  scenarios::MethodSpec spec;
  spec.name = method.substr(0, method.find(':'));
  if (method == "ceres-ml:full") spec.options = {{"form", "joint"}, {"covariance", "full"}};
  if (method == "ceres-ml:joint") spec.options = {{"form", "joint"}};
  if (method == "ceres-ml:huber") spec.options = {{"loss", "huber"}};
  spec.label = method;
  const scenarios::MethodRun run = scenarios::run_method(*problem, spec, 2000, 5);
  if (run.ok) {
    EXPECT_TRUE(all_finite(run.result)) << run.result.message;
  } else {
    EXPECT_EQ(run.result.termination, Termination::kFailed) << run.result.message;
  }
  // The run goes on: the same problem still solves with another method afterwards.
  scenarios::MethodSpec next;
  next.name = "rtqc";
  (void)scenarios::run_method(*problem, next, 100, 6);
}

INSTANTIATE_TEST_SUITE_P(
    Methods, HostileInput,
    ::testing::Combine(::testing::Values(Hostile::kFarSite, Hostile::kTinyRangeSigma,
                                         Hostile::kTinyAzimuthSigma, Hostile::kHugeSigma,
                                         Hostile::kEdgeSite, Hostile::kSmallestSigmas,
                                         Hostile::kLargestSigmas, Hostile::kPlotAtSite,
                                         Hostile::kFarPlot),
                       ::testing::Values(2, 3),
                       ::testing::Values(std::string("ceres-ml"), std::string("ceres-ml:full"),
                                         std::string("ceres-ml:joint"), std::string("ceres-ml:huber"),
                                         std::string("askf"))));

}  // namespace
}  // namespace regbench
