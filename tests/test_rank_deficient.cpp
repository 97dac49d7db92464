// Rank-deficient problems keep their observable part (docs/methods.md §10), stamped over every
// registered method: on co-located radars only the differences between the sensors are
// identifiable (docs/bounds.md §1). Whatever a method does along the unobservable directions, its error
// projected on the observable subspace must be as small as on a full-rank problem, its answer
// within the bounds and its termination not `failed`.
//
// Tolerance, from the problem and not from any method's output: for every unit vector u of an
// orthonormal basis of the observable subspace (core observability at the truth), the CRLB variance
// along it is σ_u² = uᵀ J_b⁺ u (well defined for u in the range of J_b whatever generalised inverse
// is used). An efficient estimator's error along u is then N(0, σ_u²) to first order; the test
// allows kSigmas·σ_u (six: the least efficient methods here, the GA and the unweighted and robust
// classics, are within 1.5× the bound on full-rank problems, which leaves 4 σ of theirs, and with
// about 200 checks per run a false alarm stays below 1e-3), plus the method's stated noise-free
// resolution projected on u (Σ_k |u_k| res_k). A method that promises no resolution on a problem
// (tests/support/accuracy_promises.hpp) would make that tolerance the bounds' width: its
// observable part is not checked there, and the test is skipped with the reason once the checks
// that need no promise (termination, bounds) have run.
//
// Geometries: two co-located radars in 2-D (rank 2 of 4) with asymmetric bounds that put the
// valley's minimum-norm point outside them (so the estimate must move along the valley to get in),
// two co-located radars in 3-D (rank 3 of 6), and three co-located radars in 2-D (rank 4 of 6).
// Scans are synchronous, where the epoch-form CRLB is the bound of the raw plots.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "regbench/core/regbench.hpp"
#include "support/accuracy_promises.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

constexpr double kSigmas = 6.0;

// The methods that step in the observable subspace (and ekf-bias) that must also say
// `rank_deficient` themselves (the harness says it for every ok result on a rank-deficient problem).
const std::set<std::string> kMustSayRankDeficient = {"ceres-ls", "gls", "ls-linear", "rtqc",
                                                     "median", "ekf-bias"};

struct Case {
  std::string name;
  synth::SyntheticSpec spec;
  int rank = 0;
};

synth::SyntheticSpec colocated(int sensors, int dimension) {
  synth::SyntheticSpec s;
  s.dimension = dimension;
  const char* ids[] = {"A", "B", "C"};
  for (int i = 0; i < sensors; ++i) {
    s.sensors.push_back(synth::radar(ids[i], {0, 0, 0}, 50.0, 0.05, 0.05));
    if (dimension == 3) s.sensors.back().free[static_cast<int>(BiasComponent::kElevation)] = true;
  }
  s.truth.resize(static_cast<std::size_t>(sensors));
  const double range[] = {400.0, -50.0, 120.0};
  const double azimuth[] = {0.6, -0.3, 0.2};
  const double elevation[] = {0.25, -0.1, 0.0};
  for (int i = 0; i < sensors; ++i) {
    s.truth[i][BiasComponent::kRange] = range[i];
    s.truth[i][BiasComponent::kAzimuth] = azimuth[i];
    if (dimension == 3) s.truth[i][BiasComponent::kElevation] = elevation[i];
  }
  if (dimension == 3) {
    s.targets = {{{-60e3, 50e3, 8000}, {220, 30, 0}}, {{40e3, 120e3, 10000}, {-20, -200, -2}}};
  } else {
    s.targets = {{{-60e3, 50e3, 0}, {220, 30, 0}}, {{40e3, 120e3, 0}, {-20, -200, 0}}};
  }
  s.duration_s = 400.0;
  s.noise_scale = 1.0;
  s.seed = 11;
  return s;
}

std::vector<Case> cases() {
  Case two_2d{"two co-located radars, 2-D", colocated(2, 2), 2};
  // B's range offset may not go below −100 m: the valley's minimum-norm point (225, −225) lies
  // outside, the truth (400, −50) and the point (350, −100) of the valley inside.
  two_2d.spec.sensors[1].bounds[static_cast<int>(BiasComponent::kRange)] = {-100.0, 500.0};
  Case two_3d{"two co-located radars, 3-D", colocated(2, 3), 3};
  Case three_2d{"three co-located radars, 2-D", colocated(3, 2), 4};
  three_2d.spec.seed = 12;
  return {two_2d, two_3d, three_2d};
}

class RankDeficient : public ::testing::TestWithParam<std::string> {};

TEST_P(RankDeficient, KeepsTheObservablePartWithinTheBoundOnColocatedRadars) {
  const std::string name = GetParam();
  std::string unchecked;  // the cases whose observable part is not checked, and why
  for (const Case& c : cases()) {
    const Problem p(synth::make_dataset(c.spec));
    const std::vector<double> truth = p.layout().to_params(c.spec.truth);
    const Observability obs = analyse_observability(p, c.spec.truth);
    ASSERT_EQ(obs.rank, c.rank) << c.name;
    auto method = MethodRegistry::instance().create(name);
    const std::vector<double> res = method->stated_resolution(p);
    Rng rng(5);
    p.reset_evaluations();
    const Result r = method->solve(p, Budget{10000, 1}, rng);
    ASSERT_EQ(r.params.size(), truth.size()) << c.name;
    EXPECT_NE(r.termination, Termination::kFailed) << c.name << ": " << r.message;
    if (kMustSayRankDeficient.count(name)) {
      EXPECT_EQ(r.termination, Termination::kRankDeficient) << c.name << ": " << r.message;
    }
    EXPECT_TRUE(p.layout().within_bounds(r.params, 1e-9)) << c.name << ": " << r.message;
    if (const std::string why = test::unpromised(name, *method, p); !why.empty()) {
      unchecked += "; " + c.name + ": " + why;
      continue;
    }
    const Eigen::Map<const Eigen::VectorXd> est(r.params.data(), static_cast<Eigen::Index>(truth.size()));
    const Eigen::Map<const Eigen::VectorXd> tru(truth.data(), static_cast<Eigen::Index>(truth.size()));
    const Eigen::VectorXd error = est - tru;
    for (int j = 0; j < obs.observable_basis.cols(); ++j) {
      const Eigen::VectorXd u = obs.observable_basis.col(j);
      const double sigma = std::sqrt(u.dot(obs.crlb * u));
      double resolution = 0.0;
      for (int k = 0; k < u.size(); ++k) resolution += std::abs(u[k]) * res[static_cast<std::size_t>(k)];
      EXPECT_LE(std::abs(u.dot(error)), kSigmas * sigma + resolution)
          << c.name << ", observable direction " << describe_direction(p.layout(), p.sensors(), u)
          << ": error " << u.dot(error) << ", CRLB sigma " << sigma << " (" << r.message << ")";
    }
  }
  if (!unchecked.empty()) GTEST_SKIP() << name << ", observable part not checked" << unchecked;
}

std::vector<std::string> all_methods() { return MethodRegistry::instance().names(); }

INSTANTIATE_TEST_SUITE_P(EveryMethod, RankDeficient, ::testing::ValuesIn(all_methods()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string s = param_info.param;
                           for (char& ch : s)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return s;
                         });

}  // namespace
}  // namespace regbench
