// The Monte Carlo driver and reports: determinism across threads and shards, resume, merge, the
// journal, and the statistics (Wilcoxon signed-rank, bootstrap, quantiles, CSV round trip).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/report.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace fs = std::filesystem;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

// A small well-posed scenario with a two-point sweep: two radars, one crossing track, 40 scans.
ScenarioSpec small_spec() {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "name": "mc-test",
    "dimension": 2,
    "duration_s": 400,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05},
       "bias": {"range_m": {"plus_minus": [100, 300]}, "azimuth_deg": {"plus_minus": [0.1, 0.5]}},
       "scan_period_s": 10},
      {"id": "B", "site": [80000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05},
       "bias": {"range_m": {"plus_minus": [100, 300]}, "azimuth_deg": {"plus_minus": [0.1, 0.5]}},
       "scan_period_s": 10, "scan_phase_s": [0, 10]}
    ],
    "targets": [{"count": 1, "motion": "constant_velocity",
                 "start": {"x_m": [30000, 50000], "y_m": -40000}, "heading_deg": [-5, 5],
                 "speed_mps": 200}],
    "sweep": {"parameter": "noise_scale", "values": [0.5, 2]}
  })");
  return parse_scenario(j, "mc-test.json");
}

// Cheap methods that are registered now (others are skipped, paper-ga always exists).
std::vector<MethodSpec> cheap_methods() {
  std::vector<MethodSpec> m;
  m.push_back({"paper-ga", {{"population", 12}, {"generations", 15}}, ""});
  for (const char* n : {"ls-linear", "ceres-ls", "rtqc"})
    if (MethodRegistry::instance().find(n)) m.push_back({n, nlohmann::json::object(), ""});
  return m;
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("regbench_test_mc_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

RunConfig config(const fs::path& out, int trials = 3, int threads = 1) {
  RunConfig c;
  c.spec = small_spec();
  c.scenario_source = "mc-test.json";
  c.methods = cheap_methods();
  c.trials = trials;
  c.seed = 7;
  c.max_evaluations = 2000;
  c.threads = threads;
  c.out_dir = out.string();
  c.progress = 0;
  return c;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// summary.json without its timing fields (wall times, and the time per evaluation made of them).
nlohmann::json summary_without_timing(const fs::path& dir) {
  nlohmann::json s = read_json_file((dir / "summary.json").string());
  for (auto& gp : s["grid_points"])
    for (auto& m : gp["methods"]) {
      m.erase("runtime_s");
      m.erase("seconds_per_evaluation");
    }
  return s;
}

class MonteCarlo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    reference_ = new fs::path(scratch("reference"));
    run_monte_carlo(config(*reference_, 3, 1));
  }
  static void TearDownTestSuite() {
    fs::remove_all(reference_->parent_path());
    delete reference_;
  }
  static fs::path* reference_;
};
fs::path* MonteCarlo::reference_ = nullptr;

}  // namespace

TEST_F(MonteCarlo, FinishedDirectoryHasEveryFileAndNoJournal) {
  for (const char* f : {"run.json", "trials.csv", "trace.csv", "summary.json", "summary.md"})
    EXPECT_TRUE(fs::exists(*reference_ / f)) << f;
  EXPECT_FALSE(fs::exists(*reference_ / "trials.partial.csv"));
  EXPECT_FALSE(fs::exists(*reference_ / "trace.partial.csv"));
  const CsvTable t = read_csv_file((*reference_ / "trials.csv").string());
  const std::size_t methods = cheap_methods().size();
  EXPECT_EQ(t.rows.size(), 2 * 3 * methods);  // grid points × trials × methods
  // Sorted by grid point, trial, method order; seeds are derive_seed(7, g, t).
  const int cg = t.column("grid_point"), ct = t.column("trial"), cs = t.column("seed"),
            cm = t.column("method"), cst = t.column("status");
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const long g = static_cast<long>(r / (3 * methods)), tr = static_cast<long>((r / methods) % 3);
    EXPECT_EQ(parse_long_cell(t.rows[r][cg]), g);
    EXPECT_EQ(parse_long_cell(t.rows[r][ct]), tr);
    EXPECT_EQ(t.rows[r][cs], std::to_string(derive_seed(7, static_cast<std::uint64_t>(g),
                                                        static_cast<std::uint64_t>(tr))));
    EXPECT_EQ(t.rows[r][cm], cheap_methods()[r % methods].id());
    EXPECT_EQ(t.rows[r][cst], "ok") << t.rows[r].back();
  }
}

TEST_F(MonteCarlo, EstimatesAreCloseToTheTruthAndTheSummaryIsConsistent) {
  const nlohmann::json s = read_json_file((*reference_ / "summary.json").string());
  ASSERT_EQ(s["grid_points"].size(), 2u);
  for (const auto& gp : s["grid_points"]) {
    EXPECT_TRUE(gp["observability"]["full_rank"].get<bool>());
    for (const auto& m : gp["methods"]) {
      ASSERT_EQ(m["parameters"].size(), 4u);
      for (const auto& p : m["parameters"]) {
        const double rmse = p["rmse"].get<double>();
        EXPECT_LE(p["rmse_ci95"][0].get<double>(), rmse + 1e-12);
        EXPECT_GE(p["rmse_ci95"][1].get<double>(), rmse - 1e-12);
        EXPECT_GT(p["crlb_sigma"].get<double>(), 0.0);
        // Range biases are hundreds of metres and azimuths tenths of degrees: the classical methods
        // must beat doing nothing by far (the GA runs on a tiny budget here).
        if (m["method"] == "paper-ga") continue;
        const bool range = p["parameter"].get<std::string>().find("range") != std::string::npos;
        EXPECT_LT(rmse, range ? 150.0 : 0.1) << m["method"] << " " << p["parameter"];
      }
      EXPECT_LT(m["residual_rms_m"]["after"].get<double>(), m["residual_rms_m"]["before"].get<double>());
      if (m["method"] != "paper-ga") {
        ASSERT_TRUE(m.contains("vs_reference"));
        EXPECT_EQ(m["vs_reference"]["pairs"].get<int>(), 3);
      }
    }
  }
  const std::string md = slurp(*reference_ / "summary.md");
  EXPECT_NE(md.find("## Grid point 1: noise_scale=2"), std::string::npos) << md;
  EXPECT_NE(md.find("CRLB σ"), std::string::npos);
}

// The few-trials warning counts the trials a method answered: a method that failed in most trials
// has intervals from the rest, and summary.md names it (the figures do the same: plot_run.py).
TEST_F(MonteCarlo, AMethodThatAnsweredFewTrialsIsNamedInTheWarning) {
  nlohmann::json s = read_json_file((*reference_ / "summary.json").string());
  s["trials"] = kFewTrials;
  for (auto& gp : s["grid_points"])
    for (auto& m : gp["methods"])
      for (auto& p : m["parameters"]) p["n"] = kFewTrials;
  EXPECT_EQ(summary_markdown(s).find("⚠"), std::string::npos);
  auto& first = s["grid_points"][1]["methods"][0];
  for (auto& p : first["parameters"]) p["n"] = 5;
  const std::string whose = first["method"].get<std::string>() + " answered 5 of 20 at grid point 1";
  EXPECT_NE(summary_markdown(s).find(few_trials_warning(5, whose)), std::string::npos) << summary_markdown(s);
}

TEST_F(MonteCarlo, BitIdenticalWithTwoThreads) {
  const fs::path out = scratch("two-threads");
  run_monte_carlo(config(out, 3, 2));
  const Comparison c = compare_runs(reference_->string(), out.string());
  EXPECT_TRUE(c.identical) << (c.differences.empty() ? "" : c.differences.front());
  EXPECT_EQ(summary_without_timing(*reference_), summary_without_timing(out));
}

TEST_F(MonteCarlo, TwoShardsMergedAreBitIdentical) {
  const fs::path s1 = scratch("shard1"), s2 = scratch("shard2"), merged = scratch("merged");
  RunConfig c1 = config(s1, 3, 2), c2 = config(s2, 3, 1);
  c1.shard_index = 1;
  c1.shard_count = 2;
  c2.shard_index = 2;
  c2.shard_count = 2;
  const RunStats a = run_monte_carlo(c1), b = run_monte_carlo(c2);
  EXPECT_EQ(a.jobs_total, 3);  // jobs 0, 2, 4 of 6
  EXPECT_EQ(b.jobs_total, 3);
  // Merging one shard alone reports the missing jobs.
  EXPECT_EQ(merge_runs(scratch("half").string(), {s1.string()}), 3);
  EXPECT_EQ(merge_runs(merged.string(), {s2.string(), s1.string()}), 0);
  const Comparison c = compare_runs(reference_->string(), merged.string());
  EXPECT_TRUE(c.identical) << (c.differences.empty() ? "" : c.differences.front());
  EXPECT_EQ(summary_without_timing(*reference_), summary_without_timing(merged));
}

// Directories that hold the same trial must agree on it (timing columns excepted): otherwise the
// merged result would depend on the order the directories are given in. A finished trials.csv with a
// method's row twice is damaged, not an incomplete trial to drop.
TEST_F(MonteCarlo, MergeRefusesOverlapsThatDisagreeAndRepeatedRows) {
  const fs::path again = scratch("again"), other = scratch("other-result"), twice = scratch("row-twice"),
                 overlap = scratch("overlap");
  run_monte_carlo(config(again, 3, 2));  // the same trials, other wall times
  EXPECT_EQ(merge_runs(overlap.string(), {reference_->string(), again.string()}), 0);
  EXPECT_TRUE(compare_runs(reference_->string(), overlap.string()).identical);

  auto altered_copy = [&](const fs::path& to, auto&& edit) {
    fs::copy(*reference_, to, fs::copy_options::recursive);
    CsvTable t = read_csv_file((to / "trials.csv").string());
    edit(t);
    std::ofstream(to / "trials.csv", std::ios::trunc) << t.text();
  };
  const int est = [&] {
    const CsvTable t = read_csv_file((*reference_ / "trials.csv").string());
    for (std::size_t k = 0; k < t.header.size(); ++k)
      if (t.header[k].rfind("est_", 0) == 0) return static_cast<int>(k);
    return -1;
  }();
  ASSERT_GE(est, 0);
  altered_copy(other, [&](CsvTable& t) { t.rows[1][static_cast<std::size_t>(est)] = "12.5"; });
  for (const auto& order : {std::vector<fs::path>{*reference_, other}, std::vector<fs::path>{other, *reference_}}) {
    const fs::path out = scratch("disagree");
    try {
      merge_runs(out.string(), {order[0].string(), order[1].string()});
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("trials.csv:2: field 'est_"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("other results for the same trial"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out / "trials.csv"));
  }
  altered_copy(twice, [](CsvTable& t) { t.rows.push_back(t.rows.front()); });
  try {
    merge_runs(scratch("twice-merged").string(), {twice.string()});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("field 'method': grid point 0, trial 0: 2 rows of method"), std::string::npos)
        << e.what();
  }
  // A method that fails still writes its row (status "error"), so a finished file without one
  // method's row of a trial is damaged too: refused, not dropped as an incomplete trial.
  const fs::path lacking = scratch("row-missing");
  altered_copy(lacking, [](CsvTable& t) { t.rows.erase(t.rows.begin() + 1); });
  const std::string second_method = read_csv_file((*reference_ / "trials.csv").string()).rows[1][3];
  for (const bool via_load : {false, true}) {
    const fs::path out = scratch("missing-merged");
    try {
      if (via_load)
        check_finished_run(lacking.string());
      else
        merge_runs(out.string(), {lacking.string()});
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("trials.csv:2: field 'method': grid point 0, trial 0: no row of method " +
                                           second_method),
                std::string::npos)
          << e.what();
    }
    EXPECT_FALSE(fs::exists(out / "trials.csv"));
  }
}

TEST_F(MonteCarlo, ComparisonSeesADifferenceOutsideTimingColumns) {
  const fs::path out = scratch("other-seed");
  RunConfig c = config(out, 3, 1);
  c.seed = 8;
  run_monte_carlo(c);
  EXPECT_FALSE(compare_runs(reference_->string(), out.string()).identical);
}

TEST_F(MonteCarlo, ResumeAddsTrialsAndContinuesAnInterruptedJournal) {
  // A finished run of 2 trials, resumed with 3, equals the 3-trial run.
  const fs::path out = scratch("resume");
  run_monte_carlo(config(out, 2, 1));
  RunConfig more = config(out, 3, 2);
  more.resume = true;
  const RunStats s = run_monte_carlo(more);
  EXPECT_EQ(s.jobs_skipped, 4);
  EXPECT_EQ(s.jobs_run, 2);
  EXPECT_TRUE(compare_runs(reference_->string(), out.string()).identical);

  // An interrupted run: the journal holds the first jobs in some order plus a torn record.
  const fs::path cut = scratch("interrupted");
  fs::create_directories(cut);
  fs::copy_file(*reference_ / "run.json", cut / "run.json");
  const CsvTable t = read_csv_file((*reference_ / "trials.csv").string());
  const CsvTable r = read_csv_file((*reference_ / "trace.csv").string());
  const std::size_t methods = cheap_methods().size();
  CsvTable tj{t.header, {}, false}, rj{r.header, {}, false};
  for (std::size_t i = 0; i < 2 * methods + 1; ++i) tj.rows.push_back(t.rows[i]);  // job 2 partial
  for (const auto& row : r.rows)
    if (row[0] == "0") rj.rows.push_back(row);
  std::string text = tj.text();
  text += "1,0,123,paper-ga,o";  // torn record of an interrupted write
  {
    std::ofstream(cut / "trials.partial.csv") << text;
    std::ofstream(cut / "trace.partial.csv") << rj.text();
  }
  RunConfig without_resume = config(cut, 3, 1);
  EXPECT_THROW(run_monte_carlo(without_resume), InputError);  // refuses to clobber the journal
  RunConfig resume = config(cut, 3, 2);
  resume.resume = true;
  const RunStats rs = run_monte_carlo(resume);
  EXPECT_EQ(rs.jobs_skipped, 2);
  EXPECT_EQ(rs.jobs_run, 4);
  const Comparison c = compare_runs(reference_->string(), cut.string());
  EXPECT_TRUE(c.identical) << (c.differences.empty() ? "" : c.differences.front());
  EXPECT_EQ(summary_without_timing(*reference_), summary_without_timing(cut));

  // Resuming with another seed is a different experiment.
  RunConfig other = config(cut, 3, 1);
  other.resume = true;
  other.seed = 99;
  EXPECT_THROW(run_monte_carlo(other), InputError);
}

TEST_F(MonteCarlo, RowsOfOneMethodDoNotDependOnTheOtherMethods) {
  const fs::path out = scratch("ga-only");
  RunConfig c = config(out, 3, 1);
  c.methods = {cheap_methods().front()};
  run_monte_carlo(c);
  const CsvTable all = read_csv_file((*reference_ / "trials.csv").string());
  const CsvTable one = read_csv_file((out / "trials.csv").string());
  const int cm = all.column("method"), cw = all.column("wall_s");
  std::vector<std::vector<std::string>> ga;
  for (auto row : all.rows)
    if (row[cm] == "paper-ga") ga.push_back(row);
  ASSERT_EQ(ga.size(), one.rows.size());
  for (std::size_t i = 0; i < ga.size(); ++i) {
    auto a = ga[i], b = one.rows[i];
    a[cw] = b[cw] = "";
    EXPECT_EQ(a, b);
  }
}

TEST(MonteCarloInput, RejectsBadConfigurationBeforeWritingAnything) {
  const fs::path out = scratch("bad");
  RunConfig c = config(out, 2, 1);
  c.methods = {{"no-such-method", nlohmann::json::object(), ""}};
  EXPECT_THROW(run_monte_carlo(c), InputError);
  c.methods = {{"paper-ga", {{"no_such_option", 1}}, ""}};
  EXPECT_THROW(run_monte_carlo(c), InputError);
  EXPECT_FALSE(fs::exists(out / "run.json"));
  int k = 0, n = 0;
  EXPECT_THROW(parse_shard("3/2", k, n), InputError);
  EXPECT_THROW(parse_shard("1-2", k, n), InputError);
  parse_shard("2/5", k, n);
  EXPECT_EQ(k, 2);
  EXPECT_EQ(n, 5);
  fs::remove_all(out.parent_path());
}

TEST(MonteCarloSeeds, MethodSeedDependsOnLabelAndTrialOnly) {
  EXPECT_EQ(method_seed(5, "paper-ga"), method_seed(5, "paper-ga"));
  EXPECT_NE(method_seed(5, "paper-ga"), method_seed(6, "paper-ga"));
  EXPECT_NE(method_seed(5, "paper-ga"), method_seed(5, "ceres-ls"));
  EXPECT_NE(derive_seed(1, 0, 1), derive_seed(1, 1, 0));
}

// ---- statistics ---------------------------------------------------------------------------------

TEST(Statistics, WilcoxonMatchesTheTextbookExample) {
  // Hollander & Wolfe (1973), p. 29 (R's wilcox.test example, paired): V = 40, p = 0.03906.
  const std::vector<double> x = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  std::vector<double> d;
  for (std::size_t i = 0; i < x.size(); ++i) d.push_back(x[i] - y[i]);
  const SignedRankTest t = wilcoxon_signed_rank(d);
  EXPECT_EQ(t.n, 9);
  EXPECT_DOUBLE_EQ(t.w_plus, 40.0);
  EXPECT_TRUE(t.exact);
  EXPECT_NEAR(t.p_value, 0.0390625, 1e-12);  // 2 · 10 / 512
}

TEST(Statistics, WilcoxonTiesZerosAndLargeSamples) {
  // Zeros are dropped; symmetric differences give p = 1.
  const SignedRankTest sym = wilcoxon_signed_rank({0.0, 1.0, -1.0, 2.0, -2.0});
  EXPECT_EQ(sym.zeros, 1);
  EXPECT_EQ(sym.n, 4);
  EXPECT_DOUBLE_EQ(sym.p_value, 1.0);
  // All positive, n = 5 (no ties): exact p = 2 / 32.
  EXPECT_NEAR(wilcoxon_signed_rank({1, 2, 3, 4, 5}).p_value, 0.0625, 1e-12);
  // Large n: normal approximation, consistent with the exact value at the boundary.
  std::vector<double> d;
  for (int i = 1; i <= 60; ++i) d.push_back((i % 3 == 0 ? -1.0 : 1.0) * i);
  const SignedRankTest big = wilcoxon_signed_rank(d);
  EXPECT_FALSE(big.exact);
  EXPECT_GT(big.p_value, 0.0);
  EXPECT_LT(big.p_value, 0.05);
  std::vector<double> d50(d.begin(), d.begin() + 50);
  const SignedRankTest exact50 = wilcoxon_signed_rank(d50);
  EXPECT_TRUE(exact50.exact);
  std::vector<double> d51(d.begin(), d.begin() + 51);
  EXPECT_NEAR(wilcoxon_signed_rank(d51).p_value, exact50.p_value, 0.05);
  EXPECT_DOUBLE_EQ(wilcoxon_signed_rank({}).p_value, 1.0);
}

TEST(Statistics, QuantilesAndBootstrap) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4}, 0.25), 1.75);
  EXPECT_TRUE(std::isnan(median({})));
  EXPECT_DOUBLE_EQ(rms({3, 4}), std::sqrt(12.5));
  std::vector<double> v;
  for (int i = 0; i < 200; ++i) v.push_back(std::sin(i * 1.3) * 10.0);
  const Interval a = bootstrap_rms_interval(v, 42), b = bootstrap_rms_interval(v, 42);
  EXPECT_EQ(a.lo, b.lo);  // fixed seed
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_LT(a.lo, rms(v));
  EXPECT_GT(a.hi, rms(v));
  EXPECT_LT(a.hi - a.lo, 0.5 * rms(v));
}

TEST(CsvTable, RoundTripsQuotesAndNumbers) {
  CsvTable t;
  t.header = {"a", "b", "c"};
  t.rows = {{"x,y", "say \"hi\"", cell(0.1)}, {"line\nbreak", cell(-715.12), cell(std::nan(""))}};
  const CsvTable back = parse_csv(t.text(), "t.csv");
  EXPECT_EQ(back.header, t.header);
  EXPECT_EQ(back.rows, t.rows);
  EXPECT_EQ(parse_double_cell(back.rows[0][2]), 0.1);
  EXPECT_TRUE(std::isnan(parse_double_cell(back.rows[1][2])));
  // A torn last record is an error unless tolerated.
  const std::string torn = t.text() + "1,2";
  EXPECT_THROW(parse_csv(torn, "t.csv"), InputError);
  const CsvTable tol = parse_csv(torn, "t.csv", true);
  EXPECT_TRUE(tol.dropped_tail);
  EXPECT_EQ(tol.rows.size(), 2u);
  try {
    parse_csv("a,b\n1,2\n3\n4,5\n", "bad.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.file(), "bad.csv");
  }
}

TEST(CsvReader, GivesEachRecordItsLineAndBytes) {
  // The journal is re-ordered by copying byte ranges, so the ranges must be exact, also for a
  // quoted field that spans lines and for CRLF line ends.
  const std::string text = "a,b\r\n1,\"two\nlines\"\r\n\n3,4\n5,\"x\"\"y\"\n";
  std::istringstream in(text);
  CsvReader reader(in, "j.csv");
  EXPECT_EQ(reader.header(), (std::vector<std::string>{"a", "b"}));
  std::vector<std::string> row;
  std::vector<std::string> bytes;
  std::vector<long> lines;
  std::vector<std::vector<std::string>> rows;
  while (reader.next(row)) {
    rows.push_back(row);
    bytes.push_back(text.substr(reader.record_begin(), reader.record_end() - reader.record_begin()));
    lines.push_back(reader.record_line());
  }
  EXPECT_EQ(bytes, (std::vector<std::string>{"1,\"two\nlines\"\r\n", "3,4\n", "5,\"x\"\"y\"\n"}));
  EXPECT_EQ(lines, (std::vector<long>{2, 5, 6}));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"1", "two\nlines"}));
  EXPECT_EQ(rows[2], (std::vector<std::string>{"5", "x\"y"}));
  EXPECT_FALSE(reader.dropped_tail());
  EXPECT_EQ(reader.require_column("b"), 1);
  EXPECT_THROW(reader.require_column("c"), InputError);
}

TEST(CsvReader, NamesTheFileOfAMissingOne) {
  try {
    CsvReader reader("/nonexistent/trials.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/trials.csv");
  }
}
