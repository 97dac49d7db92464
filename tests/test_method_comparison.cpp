// The paired comparison of methods (`regbench compare`): Holm's adjustment, the bootstrap interval
// of an RMS ratio against its large-sample width, and compare_methods on constructed run
// directories whose answers are known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/method_comparison.hpp"

namespace fs = std::filesystem;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

TEST(MethodComparison, HolmAdjustsInStepDownOrder) {
  // Sorted 0.01, 0.03, 0.04 → 3·0.01, max(0.03, 2·0.03), max(0.06, 1·0.04); back in input order.
  const std::vector<double> adj = holm_adjust({0.01, 0.04, 0.03});
  ASSERT_EQ(adj.size(), 3u);
  EXPECT_DOUBLE_EQ(adj[0], 0.03);
  EXPECT_DOUBLE_EQ(adj[1], 0.06);
  EXPECT_DOUBLE_EQ(adj[2], 0.06);
  EXPECT_DOUBLE_EQ(holm_adjust({0.9, 0.8})[0], 1.0);  // capped at 1
}

TEST(MethodComparison, RatioIntervalHasTheLargeSampleWidth) {
  // Exactly proportional pairs: every resample has the same ratio.
  const std::vector<double> b = {1, -2, 3, 0.5, -1.5};
  std::vector<double> a;
  for (double x : b) a.push_back(2 * x);
  const Interval exact = bootstrap_rms_ratio_interval(a, b, 7);
  EXPECT_NEAR(exact.lo, 2.0, 1e-12);
  EXPECT_NEAR(exact.hi, 2.0, 1e-12);
  // Independent normal errors, σ ratio 1.5, n = 400: log RMS has variance ≈ 1/(2n) for each, so
  // the log ratio has standard error √(1/n) = 0.05 and a 95 % interval ≈ 2 · 1.96 · 0.05 wide in
  // logs. The bootstrap's width must agree within 25 % (its own sampling error at n = 400 is a
  // few per cent), and the interval must hold the true ratio within 3 standard errors.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> z;
  std::vector<double> x, y;
  for (int i = 0; i < 400; ++i) {
    x.push_back(1.5 * z(rng));
    y.push_back(z(rng));
  }
  const Interval iv = bootstrap_rms_ratio_interval(x, y, 3);
  const double se = std::sqrt(1.0 / 400);
  EXPECT_NEAR(std::log(iv.hi / iv.lo), 2 * 1.96 * se, 0.25 * 2 * 1.96 * se);
  EXPECT_LT(std::log(iv.lo), std::log(1.5) + 3 * se);
  EXPECT_GT(std::log(iv.hi), std::log(1.5) - 3 * se);
}

// A run directory with one grid point, parameters A.range and A.azimuth and the given rows
// (method, trial, error scale, status); errors are e_t · scale with e_t fixed per trial.
struct Row {
  std::string method;
  int trial;
  double scale;
  bool ok = true;
};

void write_run(const fs::path& dir, const std::vector<Row>& rows, double truth_shift = 0.0) {
  fs::create_directories(dir);
  std::ofstream(dir / "run.json") << R"({"parameters": ["A.range", "A.azimuth"],
      "grid_points": [{"index": 0, "label": "", "values": []}]})";
  std::ofstream t(dir / "trials.csv");
  t << "grid_point,trial,seed,method,status,obs_norm_error,true_A.range,err_A.range,true_A.azimuth,"
       "err_A.azimuth\n";
  for (const Row& r : rows) {
    // Distinct magnitudes per trial (no ties), alternating signs.
    const double e = (r.trial % 2 ? -1.0 : 1.0) * (1.0 + 0.1 * r.trial);
    const std::string err = r.ok ? std::to_string(e * r.scale) : "nan";
    t << "0," << r.trial << "," << 1000 + r.trial << "," << r.method << "," << (r.ok ? "ok" : "error") << ","
      << (r.ok ? std::to_string(std::fabs(e) * r.scale) : "nan") << "," << 100 + r.trial + truth_shift << ","
      << err << "," << 0.1 * r.trial << "," << err << "\n";
  }
}

TEST(MethodComparison, VerdictsOnKnownPairs) {
  const fs::path root = fs::temp_directory_path() / ("regbench_test_compare_" + std::to_string(::getpid()));
  fs::remove_all(root);
  std::vector<Row> rows, other;
  const int n = 20;
  for (int t = 0; t < n; ++t) {
    rows.push_back({"good", t, 1.0});
    rows.push_back({"bad", t, 2.0, t != 3});  // twice the error; trial 3 without an answer
    other.push_back({"same", t, -1.0});       // the same magnitudes, signs flipped
  }
  write_run(root / "a", rows);
  write_run(root / "b", other);
  const MethodComparisonReport r = compare_methods({(root / "a").string(), (root / "b").string()});
  EXPECT_EQ(r.reference, "good");  // the smallest normalised error among those that never failed
  EXPECT_TRUE(r.reference_chosen);
  ASSERT_EQ(r.grid_points.size(), 1u);
  const auto& methods = r.grid_points[0].methods;
  ASSERT_EQ(methods.size(), 2u);
  const PairedMethod& bad = methods[0];
  EXPECT_EQ(bad.method, "bad");
  EXPECT_EQ(bad.trials, n);
  EXPECT_EQ(bad.unpaired, 1);
  ASSERT_EQ(bad.components.size(), 3u);  // A.range, A.azimuth, total
  for (const auto& c : bad.components) {
    EXPECT_EQ(c.pairs, n - 1);
    EXPECT_NEAR(c.ratio, 2.0, 1e-12);
    EXPECT_NEAR(c.ratio_ci.lo, 2.0, 1e-12);
    // All 19 differences positive: exact two-sided p = 2 / 2^19; Holm doubles it for two components.
    EXPECT_NEAR(c.test.p_value, 2.0 / std::ldexp(1.0, n - 1), 1e-15);
    EXPECT_EQ(c.verdict, "larger");
  }
  EXPECT_NEAR(bad.components[0].p_adjusted, 4.0 / std::ldexp(1.0, n - 1), 1e-15);
  const PairedMethod& same = methods[1];
  EXPECT_EQ(same.method, "same");
  for (const auto& c : same.components) {
    EXPECT_NEAR(c.ratio, 1.0, 1e-12);
    EXPECT_EQ(c.test.n, 0);  // |e| equal: every difference is zero
    EXPECT_EQ(c.verdict, "no significant difference");
  }
  // Any reference; an unknown one names the choices; too few pairs say so.
  EXPECT_EQ(compare_methods({(root / "a").string()}, {"bad"}).grid_points[0].methods[0].components[0].verdict,
            "smaller");
  EXPECT_THROW(compare_methods({(root / "a").string()}, {"nope"}), InputError);
  write_run(root / "c", {{"good", 0, 1.0}, {"bad", 0, 2.0}, {"good", 1, 1.0}, {"bad", 1, 2.0}});
  const MethodComparisonReport few = compare_methods({(root / "c").string()});
  EXPECT_EQ(few.grid_points[0].methods[0].components[0].verdict, "too few pairs");
  // Intervals from fewer than kFewTrials trials carry the warning; from n = 20 they do not.
  EXPECT_NE(comparison_markdown(few).find(few_trials_warning(2)), std::string::npos);
  EXPECT_FALSE(few_trials_warning(2).empty());
  EXPECT_TRUE(few_trials_warning(kFewTrials).empty());
  EXPECT_EQ(comparison_markdown(r).find("⚠"), std::string::npos);
  // The same seed with other true biases is not the same trial: refused, naming the file.
  write_run(root / "d", other, 5.0);
  try {
    compare_methods({(root / "a").string(), (root / "d").string()});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trials.csv"), std::string::npos) << e.what();
  }
  // A method in two directories is compared as label@DIR.
  fs::copy(root / "a", root / "a2");
  const auto twice = compare_methods({(root / "a").string(), (root / "a2").string()});
  EXPECT_EQ(twice.methods.back(), "bad@" + (root / "a2").string());
  // One directory given twice (under any spelling) would compare each method with itself: refused.
  try {
    compare_methods({(root / "a").string(), (root / "a").string() + "/."});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the same directory as"), std::string::npos) << e.what();
  }
  // Runs with no trial in common give no pair: no test, so no p (not p = 1, "no difference").
  std::vector<Row> early, late;
  for (int t = 0; t < 8; ++t) {
    early.push_back({"good", t, 1.0});
    late.push_back({"late", t + 8, 2.0});
  }
  write_run(root / "f", early);
  write_run(root / "g", late);
  const MethodComparisonReport apart = compare_methods({(root / "f").string(), (root / "g").string()}, {"good"});
  const PairedMethod& none = apart.grid_points[0].methods.at(0);
  EXPECT_EQ(none.trials, 0);
  for (const auto& c : none.components) {
    EXPECT_EQ(c.pairs, 0);
    EXPECT_TRUE(std::isnan(c.test.p_value)) << c.parameter << " p " << c.test.p_value;
    EXPECT_TRUE(std::isnan(c.p_adjusted)) << c.parameter;
    EXPECT_EQ(c.verdict, "no pairs: no test possible");
  }
  EXPECT_TRUE(to_json(apart)["grid_points"][0]["methods"][0]["components"][0]["wilcoxon_p"].is_null());
  const std::string md = comparison_markdown(apart);
  EXPECT_NE(md.find("no trial in common"), std::string::npos) << md;
  EXPECT_NE(md.find("| late | A.range | 0 | – [–, –] | – | no pairs: no test possible |"), std::string::npos) << md;
  // A method's row missing for one trial is damage too (a method that fails writes its row).
  write_run(root / "h", {{"good", 0, 1.0}, {"bad", 0, 2.0}, {"good", 1, 1.0}});
  try {
    compare_methods({(root / "h").string()});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trials.csv:4: field 'method': no row of method 'bad' for seed 1001"),
              std::string::npos)
        << e.what();
  }
  // A repeated row of one method and seed is a damaged file, not a second answer.
  write_run(root / "e", {{"good", 0, 1.0}, {"bad", 0, 2.0}, {"good", 0, 3.0}});
  try {
    compare_methods({(root / "e").string()});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trials.csv:4: field 'method': 'good' twice"), std::string::npos)
        << e.what();
  }
  fs::remove_all(root);
}

}  // namespace
