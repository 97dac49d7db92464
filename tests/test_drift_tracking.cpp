// Drifting biases tracked against the posterior bound (drift_tracking.hpp): the bound's algebra on
// real windows, the bound holding for every estimator over Monte Carlo trials, and the filters'
// random-walk model (askf and ekf-bias's walk_* options, kalman.hpp) seen in their own σ.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/drift_tracking.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "support/two_radars.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using nlohmann::json;

namespace {

constexpr double kRate = 1e-3;  // B's azimuth walk, °/√s

// The scenario of test_windowed.cpp for 2000 s (four 500 s windows), B's azimuth drifting as a
// walk of kRate.
ScenarioSpec drifting() {
  json j = test_support::two_radars_four_targets("tracking", 2000);
  j["sensors"][1]["bias_variation"] = {{"azimuth_deg", {{"drift_rate", kRate}}}};
  return parse_scenario(j, "tracking.json");
}

MethodSpec method(const std::string& name, const std::string& label, json options = json::object()) {
  return MethodSpec{name, std::move(options), label};
}

int index_of(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return static_cast<int>(k);
  return -1;
}

const TrackingEstimate& find(const TrackingWindow& w, const std::string& label, const std::string& mode) {
  for (const TrackingEstimate& e : w.estimates)
    if (e.method == label && e.mode == mode) return e;
  throw std::runtime_error("no estimate " + label + " " + mode);
}

}  // namespace

TEST(DriftTracking, TheBoundOfRealWindowsRecursesFromTheWindowAlone) {
  const TrialTracking t = track_trial(drifting(), derive_seed(5, 0, 0), {method("gls", "gls")}, {500.0});
  ASSERT_EQ(t.windows.size(), 4u);
  const int b = index_of(t.parameters, "B.azimuth");
  ASSERT_GE(b, 0);
  EXPECT_EQ(t.walk_rate[static_cast<std::size_t>(b)], kRate);
  EXPECT_EQ(t.walk_rate[static_cast<std::size_t>(index_of(t.parameters, "A.azimuth"))], 0.0);
  // The first window's bound is its own information; later ones add the past's, so they lie
  // below the window alone (J_k ≥ I_k); never below the batch bound of every window so far.
  for (int k = 0; k < static_cast<int>(t.parameters.size()); ++k) {
    EXPECT_NEAR(t.windows[0].posterior_sigma[k] / t.windows[0].window_sigma[k], 1.0, 1e-9) << t.parameters[k];
    for (std::size_t w = 1; w < t.windows.size(); ++w) {
      ASSERT_TRUE(std::isfinite(t.windows[w].posterior_sigma[k]));
      EXPECT_LT(t.windows[w].posterior_sigma[k], t.windows[w].window_sigma[k]) << t.parameters[k] << " window " << w;
    }
  }
  // The truth at a window's end is the simulation's b(t_k).
  const Simulation sim = simulate(drifting(), derive_seed(5, 0, 0));
  EXPECT_EQ(t.windows[2].truth[static_cast<std::size_t>(b)], sim.bias_at(1, t.windows[2].end_s).azimuth_deg());
}

// A window longer than the trial (5000 s over 2000 s) or reaching past its end (1500 s: the second
// window) is judged at the trial's end: its plots know nothing of b(t) later.
TEST(DriftTracking, AWindowReachingPastTheTrialIsJudgedAtItsEnd) {
  const ScenarioSpec spec = drifting();
  const Simulation sim = simulate(spec, derive_seed(5, 0, 0));
  double last_plot = 0.0;
  for (const Plot& p : sim.dataset.plots) last_plot = std::max(last_plot, p.time_s);
  const double trial_end = std::max(spec.duration_s, last_plot);
  for (const double window : {5000.0, 1500.0}) {
    const TrialTracking t = track_trial(spec, derive_seed(5, 0, 0), {method("gls", "gls")}, {window});
    const int b = index_of(t.parameters, "B.azimuth");
    ASSERT_GE(b, 0);
    ASSERT_FALSE(t.windows.empty());
    const TrackingWindow& last = t.windows.back();
    EXPECT_EQ(last.end_s, trial_end) << window;
    EXPECT_EQ(last.truth[static_cast<std::size_t>(b)], sim.bias_at(1, trial_end).azimuth_deg()) << window;
  }
}

TEST(DriftTracking, NoEstimatorBeatsTheBoundAndAFilterToldTheWalkKnowsItsError) {
  // N trials. Per window and estimator the mean of error² / bound² is, for an estimator at least
  // as variable as the bound, at least χ²_N / N in distribution: below its 0.1 % quantile
  // (Bonferroni over the checks) would mean the bound is not one here. The recursion placing each
  // window's plots at its end is checked so for every window, and for scale in the first window,
  // where it is the window's own raw-plot bound, which ml-track attains on constant biases. The
  // filter told the truth's walk: its mean of (error / σ)² (NEES) is χ²_N / N when its σ is right
  // (two-sided 0.1 % range), and it attains the recursion with each window's information spread
  // over it; the same filter with constant biases claims a σ that shrinks as 1/√plots while the
  // truth walks away, and its NEES is far above that range.
  const int n = 60;
  const json walk = {{"walk_azimuth_deg", kRate}, {"walk_sensors", "B"}};
  const std::vector<MethodSpec> methods = {method("ml-track", "ml-track"), method("askf", "askf-walk", walk),
                                           method("askf", "askf-constant")};
  const ScenarioSpec spec = drifting();
  std::vector<TrialTracking> trials;
  for (int t = 0; t < n; ++t) trials.push_back(track_trial(spec, derive_seed(7, 0, t), methods, {500.0}));
  const int b = index_of(trials[0].parameters, "B.azimuth");
  const std::size_t windows = trials[0].windows.size();
  const int checks = static_cast<int>(windows * 2 + 6);
  const double alpha = 1e-3 / checks;
  const double low = chi_square_quantile(alpha, n) / n, high = chi_square_quantile(1 - alpha, n) / n;
  enum class Scale { kEndBound, kSpreadBound, kOwnSigma };
  auto mean_square = [&](std::size_t w, const std::string& label, const std::string& mode, Scale by) {
    double sum = 0.0;
    int used = 0;
    for (const TrialTracking& t : trials) {
      const TrackingEstimate& e = find(t.windows[w], label, mode);
      const double err = e.error[static_cast<std::size_t>(b)];
      const auto k = static_cast<std::size_t>(b);
      const double scale = by == Scale::kOwnSigma      ? e.sigma[k]
                           : by == Scale::kSpreadBound ? t.windows[w].spread_sigma[k]
                                                       : t.windows[w].posterior_sigma[k];
      EXPECT_TRUE(std::isfinite(err) && scale > 0) << label << " " << mode << " window " << w << ": " << e.message;
      sum += err * err / (scale * scale);
      ++used;
    }
    return sum / used;
  };
  // The walk within the first window adds q² W / 3 to ml-track's error variance, 4 % of the
  // bound's here: a bound of the wrong scale would leave the range.
  const double first = mean_square(0, "ml-track", "window", Scale::kEndBound);
  EXPECT_GT(first, low);
  EXPECT_LT(first, high);
  for (std::size_t w = 0; w < windows; ++w) {
    EXPECT_GT(mean_square(w, "ml-track", "window", Scale::kEndBound), low) << "window " << w;
    EXPECT_GT(mean_square(w, "askf-walk", "to_date", Scale::kEndBound), low) << "window " << w;
  }
  const std::size_t last = windows - 1;
  const double walk_nees = mean_square(last, "askf-walk", "to_date", Scale::kOwnSigma);
  EXPECT_GT(walk_nees, low);
  EXPECT_LT(walk_nees, high);
  EXPECT_GT(mean_square(last, "askf-constant", "to_date", Scale::kOwnSigma), high);
  // Told the truth's walk, the filter attains the recursion with each window's information spread
  // over it (its mean square over that bound² within the two-sided range).
  const double attained = mean_square(last, "askf-walk", "to_date", Scale::kSpreadBound);
  EXPECT_GT(attained, low);
  EXPECT_LT(attained, high);
}

TEST(DriftTracking, AShortWindowBeatsItsBoundOnlyThroughTheSearchBoundsOrAFiltersPrior) {
  // A 250 s window at the start of the targets' passage (far from both radars: a range bound that
  // is a sizeable fraction of the gap between true range biases up to ±400 m and the default
  // search bounds of ±500 m). The
  // raw-plot bound is that of an unconstrained estimator; ml-track's estimate is confined to the
  // search bounds, and where it would leave them it stops on them, closer to the truth than the
  // unconstrained estimate: the window's RMS then falls below its bound. With bounds ten times
  // wider nothing is cut, and ml-track attains the bound (mean of error² / bound² within the
  // two-sided 0.1 % range of χ²_N / N, Bonferroni over the four parameters); with the default
  // bounds some trials stop on a bound, and every trial that does not gives the wide run's
  // estimate: the two runs differ only by the cut. A filter beats the bound there for another
  // reason: its Gaussian prior from the bounds (σ = 289 m, uniform's variance, kalman.hpp) is
  // information the bound, without a prior, does not have; with the prior 100 times wider the
  // filter no longer beats it (its mean square above the one-sided 0.1 % quantile), and with its
  // default prior its mean square is the smaller.
  const int n = 100;
  json narrow = test_support::two_radars_four_targets("short-window", 250);
  json wide = narrow;
  for (auto& s : wide["sensors"]) s["bounds"] = {{"range", {-5000, 5000}}, {"azimuth", {-10, 10}}};
  const std::vector<MethodSpec> ml = {method("ml-track", "ml-track")};
  const std::vector<MethodSpec> with_filters = {method("ml-track", "ml-track"), method("askf", "askf"),
                                                method("askf", "askf-wide-prior", {{"prior_scale", 100}})};
  std::vector<TrialTracking> cut, wide_run;
  for (int t = 0; t < n; ++t) {
    cut.push_back(track_trial(parse_scenario(narrow, "narrow.json"), derive_seed(11, 0, t), with_filters, {250.0}));
    wide_run.push_back(track_trial(parse_scenario(wide, "wide.json"), derive_seed(11, 0, t), ml, {250.0}));
  }
  const std::vector<std::string>& names = cut[0].parameters;
  const std::size_t np = names.size();
  const double alpha = 1e-3 / static_cast<double>(np);
  const double low = chi_square_quantile(alpha / 2, n) / n, high = chi_square_quantile(1 - alpha / 2, n) / n;
  std::vector<double> free_ms(np, 0.0), cut_ms(np, 0.0), prior_ms(np, 0.0), wide_prior_ms(np, 0.0);
  int on_bound = 0;
  for (int t = 0; t < n; ++t) {
    ASSERT_EQ(cut[t].windows.size(), 1u);
    const TrackingWindow &c = cut[t].windows[0], &f = wide_run[t].windows[0];
    const TrackingEstimate &ce = find(c, "ml-track", "window"), &fe = find(f, "ml-track", "window");
    bool stopped = false;
    for (std::size_t k = 0; k < np; ++k) {
      ASSERT_TRUE(std::isfinite(ce.error[k]) && std::isfinite(fe.error[k])) << ce.message << fe.message;
      const double limit = names[k].find("range") != std::string::npos ? 500.0 : 2.0;
      stopped = stopped || std::abs(std::abs(c.truth[k] + ce.error[k]) - limit) < 1e-9 * limit;
      free_ms[k] += fe.error[k] * fe.error[k] / (f.window_sigma[k] * f.window_sigma[k]) / n;
      cut_ms[k] += ce.error[k] * ce.error[k] / (c.window_sigma[k] * c.window_sigma[k]) / n;
      const double prior_err = find(c, "askf", "window").error[k], wide_err = find(c, "askf-wide-prior", "window").error[k];
      prior_ms[k] += prior_err * prior_err / (c.window_sigma[k] * c.window_sigma[k]) / n;
      wide_prior_ms[k] += wide_err * wide_err / (c.window_sigma[k] * c.window_sigma[k]) / n;
    }
    on_bound += stopped ? 1 : 0;
    if (!stopped) {  // the same estimate, up to the solver's tolerance (a thousandth of the bound)
      for (std::size_t k = 0; k < np; ++k)
        EXPECT_NEAR(ce.error[k], fe.error[k], 1e-3 * c.window_sigma[k]) << names[k] << " trial " << t;
    }
  }
  EXPECT_GT(on_bound, 0);
  for (std::size_t k = 0; k < np; ++k) {
    EXPECT_GT(free_ms[k], low) << names[k];
    EXPECT_LT(free_ms[k], high) << names[k];
    EXPECT_LT(cut_ms[k], free_ms[k]) << names[k] << ": the cut estimates are the closer";
    EXPECT_GT(wide_prior_ms[k], chi_square_quantile(alpha, n) / n) << names[k];
    EXPECT_LT(prior_ms[k], wide_prior_ms[k]) << names[k] << ": the prior's information";
  }
}

TEST(DriftTracking, AWalkOnASensorTheDataLackIsRefusedNamingTheOption) {
  const Simulation sim = simulate(drifting(), derive_seed(5, 0, 0));
  const Problem problem(sim.dataset);
  for (const char* filter : {"askf", "ekf-bias"}) {
    const MethodRun run = run_method(problem, method(filter, filter, {{"walk_azimuth_deg", kRate}, {"walk_sensors", "B,Z"}}),
                                     100000, 1);
    ASSERT_TRUE(run.refused) << filter;
    try {
      std::rethrow_exception(run.refused);
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), std::string(filter) + ".walk_sensors");
      EXPECT_NE(std::string(e.what()).find("'Z'"), std::string::npos) << e.what();
    }
    // Told the walk of B, the filter says so in its message, with B.azimuth's rate.
    const MethodRun told = run_method(problem, method(filter, filter, {{"walk_azimuth_deg", kRate}, {"walk_sensors", "B"}}),
                                      100000, 1);
    ASSERT_TRUE(told.ok) << told.result.message;
    EXPECT_NE(told.result.message.find("random walk"), std::string::npos) << told.result.message;
    EXPECT_NE(told.result.message.find("B.azimuth 0.001"), std::string::npos) << told.result.message;
    EXPECT_NE(told.result.message.find("A.azimuth 0,"), std::string::npos) << told.result.message;
  }
}
