// Tests of the paper's GA (methods/src/paper_ga.cpp): encoding Eq. 9–12, selection Eq. 16,
// crossover and mutation, and the two methods on noise-free synthetic data.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "regbench/core/error.hpp"
#include "regbench/core/geometry.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/units.hpp"
#include "regbench/methods/paper_ga.hpp"
#include "support/accuracy_promises.hpp"

namespace regbench {
namespace {

using paper_ga::Digit;
using paper_ga::Encoding;
using paper_ga::Genome;

Genome digits(const std::string& s) {
  Genome g;
  for (char c : s) {
    if (c >= '0' && c <= '9') g.push_back(static_cast<Digit>(c - '0'));
  }
  return g;
}

// ---------------------------------------------------------------------------------------------
// Encoding.

TEST(PaperGaEncoding, AllZerosAndAllNinesAreTheBounds) {
  const Encoding e({-500.0, -2.0, -2.0, -1e-3, -2.0}, {500.0, 2.0, 2.0, 1e-3, 2.0}, {5, 3, 3, 4, 4});
  EXPECT_EQ(e.num_genes(), 19);
  const auto lo = e.decode(Genome(19, 0));
  const auto hi = e.decode(Genome(19, 9));
  const std::vector<double> v = {500.0, 2.0, 2.0, 1e-3, 2.0};
  for (std::size_t p = 0; p < v.size(); ++p) {
    EXPECT_EQ(lo[p], -v[p]) << p;
    EXPECT_EQ(hi[p], v[p]) << p;
  }
  // Asymmetric bounds: about the centre, still exactly lo and hi.
  const Encoding a({0.0, -1.0}, {10.0, 3.0}, {3, 2});
  EXPECT_EQ(a.decode(Genome(5, 0)), (std::vector<double>{0.0, -1.0}));
  EXPECT_EQ(a.decode(Genome(5, 9)), (std::vector<double>{10.0, 3.0}));
  // Mid code 50 of 99 on [−1, 3]: c + 50/99·2v − v with c = 1, v = 2.
  EXPECT_NEAR(a.decode(digits("000 50"))[1], 1.0 + 50.0 / 99.0 * 4.0 - 2.0, 1e-15);
}

TEST(PaperGaEncoding, PaperResolution) {
  // Eq. 17–18: 1000/(10^5 − 1) ≈ 0.01 m and 4/(10^3 − 1) ≈ 0.004°.
  const Encoding e({-500.0, -2.0}, {500.0, 2.0}, {5, 3});
  EXPECT_DOUBLE_EQ(e.steps()[0], 1000.0 / 99999.0);
  EXPECT_DOUBLE_EQ(e.steps()[1], 4.0 / 999.0);
  EXPECT_NEAR(e.steps()[0], 0.01, 1e-6);
  EXPECT_NEAR(e.steps()[1], 0.004, 1e-5);
}

TEST(PaperGaEncoding, WorkedExampleTwoSensors2D) {
  // N = 2, 2-D (the paper's experiment): genes r_1 (5) θ_1 (3) r_2 (5) θ_2 (3), Eq. 9: L = 16.
  const Encoding e({-500.0, -2.0, -500.0, -2.0}, {500.0, 2.0, 500.0, 2.0}, {5, 3, 5, 3});
  ASSERT_EQ(e.num_genes(), 16);
  // Offsets k_r, k_θ of Eq. 10–11: 0, 5 for sensor 1; 8, 13 for sensor 2.
  EXPECT_EQ(e.span(0).offset, 0);
  EXPECT_EQ(e.span(1).offset, 5);
  EXPECT_EQ(e.span(2).offset, 8);
  EXPECT_EQ(e.span(3).offset, 13);
  const Genome g = digits("12345 678 00000 999");
  EXPECT_EQ(e.integer(g.data(), 0), 12345u);
  EXPECT_EQ(e.integer(g.data(), 1), 678u);
  const auto x = e.decode(g);
  // Δr_1 = 12345/99999 × 2 × 500 − 500, Δθ_1 = 678/999 × 2 × 2 − 2.
  EXPECT_NEAR(x[0], -376.54876548765486, 1e-12);
  EXPECT_NEAR(x[1], 0.7147147147147148, 1e-15);
  EXPECT_EQ(x[2], -500.0);
  EXPECT_EQ(x[3], 2.0);
}

TEST(PaperGaEncoding, WorkedExampleThreeSensors3DMixedLengths) {
  // N = 3, 3-D, a different length for every parameter (Eq. 12's offsets in general).
  // Sensor 1: r 5, θ 3, φ 3; sensor 2: r 4, θ 2, φ 3; sensor 3: r 6, θ 3, φ 2. L = 31.
  const std::vector<int> len = {5, 3, 3, 4, 2, 3, 6, 3, 2};
  const std::vector<double> v = {500, 2, 2, 500, 2, 1.5, 1000, 1, 0.5};
  std::vector<double> lo, hi;
  for (double h : v) {
    lo.push_back(-h);
    hi.push_back(h);
  }
  const Encoding e(lo, hi, len);
  ASSERT_EQ(e.num_genes(), 31);
  // k_r = Σ_{j<i} (L_r + L_θ + L_φ)_j, k_θ = k_r + L_r,i, k_φ = k_θ + L_θ,i.
  const std::vector<int> offsets = {0, 5, 8, 11, 15, 17, 20, 26, 29};
  for (int p = 0; p < 9; ++p) EXPECT_EQ(e.span(p).offset, offsets[static_cast<std::size_t>(p)]) << p;
  const Genome g = digits("00000 999 500 | 4321 07 505 | 999999 000 99");
  ASSERT_EQ(g.size(), 31u);
  const auto x = e.decode(g);
  EXPECT_EQ(x[0], -500.0);
  EXPECT_EQ(x[1], 2.0);
  EXPECT_NEAR(x[2], 500.0 / 999.0 * 4.0 - 2.0, 1e-15);
  EXPECT_NEAR(x[3], -67.85678567856786, 1e-12);   // 4321/9999 × 1000 − 500
  EXPECT_NEAR(x[4], -1.7171717171717171, 1e-15);  // 7/99 × 4 − 2
  EXPECT_NEAR(x[5], 0.016516516516516644, 1e-15); // 505/999 × 3 − 1.5
  EXPECT_EQ(x[6], 1000.0);
  EXPECT_EQ(x[7], -1.0);
  EXPECT_EQ(x[8], 0.5);
}

TEST(PaperGaEncoding, EncodeRoundTripsAndRandomStaysInDigits) {
  const Encoding e({-500.0, -2.0, 0.0}, {500.0, 2.0, 1.0}, {5, 3, 4});
  Rng rng(7);
  for (int t = 0; t < 200; ++t) {
    const Genome g = e.random(rng);
    ASSERT_EQ(static_cast<int>(g.size()), e.num_genes());
    for (Digit d : g) ASSERT_LE(d, 9);
    EXPECT_EQ(e.encode(e.decode(g)), g);
  }
  // encode() rounds to the nearest code and clamps.
  const auto x = e.decode(e.encode({123.456, 5.0, -1.0}));
  EXPECT_NEAR(x[0], 123.456, e.steps()[0] / 2 + 1e-9);
  EXPECT_EQ(x[1], 2.0);
  EXPECT_EQ(x[2], 0.0);
}

TEST(PaperGaEncoding, FromLayoutFollowsTheLayoutOrder) {
  std::vector<Sensor> sensors(3);
  for (int i = 0; i < 3; ++i) {
    sensors[static_cast<std::size_t>(i)].id = std::string(1, static_cast<char>('A' + i));
    sensors[static_cast<std::size_t>(i)].free = {true, true, true, false, false};
  }
  sensors[1].free[3] = true;  // B's gain
  sensors[2].bounds[0] = {-100.0, 300.0};
  const BiasLayout layout(sensors);
  const Encoding e = Encoding::from_layout(layout, paper_ga::DigitsPerComponent{});
  ASSERT_EQ(e.num_parameters(), layout.size());
  EXPECT_EQ(e.num_genes(), 3 * 11 + 4);
  for (int p = 0; p < layout.size(); ++p) {
    EXPECT_EQ(e.span(p).lower, layout.parameter(p).bounds.lower);
    EXPECT_EQ(e.span(p).upper, layout.parameter(p).bounds.upper);
  }
  EXPECT_EQ(e.span(3).digits, 5);  // B.range follows A's three
  EXPECT_EQ(e.span(6).digits, 4);  // B.range_gain
  const auto x = e.decode(Genome(static_cast<std::size_t>(e.num_genes()), 0));
  EXPECT_EQ(x[7], -100.0);  // C.range lower bound
}

// ---------------------------------------------------------------------------------------------
// Random draws and operators.

TEST(PaperGaOperators, UniformBelowIsInRangeAndRoughlyUniform) {
  Rng rng(1);
  std::vector<int> count(9, 0);
  const int n = 90000;
  for (int i = 0; i < n; ++i) {
    const auto v = paper_ga::uniform_below(rng, 9);
    ASSERT_LT(v, 9u);
    ++count[v];
  }
  for (int c : count) EXPECT_NEAR(c, n / 9, 5 * std::sqrt(n / 9.0));
  for (int i = 0; i < 1000; ++i) {
    const double u = paper_ga::uniform01(rng);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
}

TEST(PaperGaOperators, EliminationFrequencyPerRankIsEq16) {
  const int npop = 50;
  const int draws = 20000;
  Rng rng(20211);
  std::vector<int> eliminated(npop, 0);
  for (int d = 0; d < draws; ++d) {
    const auto e = paper_ga::eliminate_by_rank(npop, rng);
    ASSERT_EQ(static_cast<int>(e.size()), npop);
    for (int r = 0; r < npop; ++r) eliminated[static_cast<std::size_t>(r)] += e[static_cast<std::size_t>(r)] ? 1 : 0;
  }
  double chi2 = 0.0;
  for (int rank = 1; rank <= npop; ++rank) {
    const double p = (rank - 1.0) / npop;
    const double f = eliminated[static_cast<std::size_t>(rank - 1)] / static_cast<double>(draws);
    const double sigma = std::sqrt(p * (1 - p) / draws);
    if (rank == 1) {
      EXPECT_EQ(eliminated[0], 0) << "the best is never eliminated";
      continue;
    }
    EXPECT_NEAR(f, p, 5 * sigma + 1e-12) << "rank " << rank;
    chi2 += (f - p) * (f - p) / (sigma * sigma);
  }
  // 49 degrees of freedom: mean 49, sd ≈ 9.9; far above 100 would be a wrong law.
  EXPECT_LT(chi2, 100.0);
  EXPECT_GT(chi2, 15.0);  // suspiciously perfect agreement would mean no randomness
}

TEST(PaperGaOperators, CrossoverSwapsTailsAndKeepsDigits) {
  Rng rng(3);
  const Encoding e({-500.0, -2.0, -500.0, -2.0}, {500.0, 2.0, 500.0, 2.0}, {5, 3, 5, 3});
  std::set<int> cuts;
  for (int t = 0; t < 500; ++t) {
    const Genome a0 = e.random(rng), b0 = e.random(rng);
    Genome a = a0, b = b0;
    const int cut = paper_ga::crossover(a, b, rng);
    ASSERT_GE(cut, 1);
    ASSERT_LT(cut, e.num_genes());
    cuts.insert(cut);
    ASSERT_EQ(a.size(), a0.size());
    ASSERT_EQ(b.size(), b0.size());
    for (int i = 0; i < e.num_genes(); ++i) {
      const auto u = static_cast<std::size_t>(i);
      ASSERT_LE(a[u], 9);
      ASSERT_LE(b[u], 9);
      if (i < cut) {
        EXPECT_EQ(a[u], a0[u]);
        EXPECT_EQ(b[u], b0[u]);
      } else {
        EXPECT_EQ(a[u], b0[u]);
        EXPECT_EQ(b[u], a0[u]);
      }
    }
  }
  EXPECT_EQ(static_cast<int>(cuts.size()), e.num_genes() - 1) << "every cut 1 … L−1 occurs";
  Genome one = {3}, other = {4};
  EXPECT_EQ(paper_ga::crossover(one, other, rng), 0);
  EXPECT_EQ(one, Genome{3});
  Genome a = digits("1111"), b = digits("2222");
  paper_ga::crossover_at(a, b, 3);
  EXPECT_EQ(a, digits("1112"));
  EXPECT_EQ(b, digits("2221"));
  EXPECT_THROW(paper_ga::crossover_at(a, b, 0), std::invalid_argument);
}

TEST(PaperGaOperators, MutationChangesExactlyNGenes) {
  Rng rng(11);
  const Encoding e({-500.0, -2.0, -2.0}, {500.0, 2.0, 2.0}, {5, 3, 3});
  std::vector<int> position_hits(static_cast<std::size_t>(e.num_genes()), 0);
  for (int n : {0, 1, 2, 5, 11}) {
    for (int t = 0; t < 300; ++t) {
      const Genome g0 = e.random(rng);
      Genome g = g0;
      const auto changed = paper_ga::mutate(g, n, rng);
      ASSERT_EQ(g.size(), g0.size());
      EXPECT_EQ(static_cast<int>(changed.size()), n);
      int diff = 0;
      for (std::size_t i = 0; i < g.size(); ++i) {
        ASSERT_LE(g[i], 9);
        diff += g[i] != g0[i] ? 1 : 0;
      }
      EXPECT_EQ(diff, n);
      EXPECT_EQ(static_cast<int>(std::set<int>(changed.begin(), changed.end()).size()), n);
      if (n == 1) ++position_hits[static_cast<std::size_t>(changed[0])];
    }
  }
  for (int h : position_hits) EXPECT_GT(h, 0) << "every position can mutate";
  // n larger than the genome: every gene changes.
  Genome g = digits("123");
  paper_ga::mutate(g, 10, rng);
  EXPECT_NE(g[0], 1);
  EXPECT_NE(g[1], 2);
  EXPECT_NE(g[2], 3);
  // The new digit is uniform over the other nine.
  std::vector<int> to(10, 0);
  for (int t = 0; t < 9000; ++t) {
    Genome s = {4};
    paper_ga::mutate(s, 1, rng);
    ++to[s[0]];
  }
  EXPECT_EQ(to[4], 0);
  for (int d = 0; d < 10; ++d) {
    if (d != 4) {
      EXPECT_NEAR(to[static_cast<std::size_t>(d)], 1000, 5 * std::sqrt(1000.0));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The methods on synthetic, noise-free data.

// Radars on a flat ENU frame observing one straight target track with synchronous scans;
// measured = true + bias, no noise.
struct Scene {
  int dimension = 2;
  std::vector<Vec3> sites;
  std::vector<SensorBias> biases;
  bool reference_first = false;
  std::array<bool, kNumBiasComponents> free = {true, true, false, false, false};
  Vec3 start = Vec3(-60e3, 70e3, 9e3);
  Vec3 velocity = Vec3(120.0, 40.0, 0.0);
  double scan_s = 4.0;
  int scans = 150;
};

Dataset make_dataset(const Scene& scene) {
  Dataset d;
  d.dimension = scene.dimension;
  d.frame = FrameKind::kFlatEnu;
  for (std::size_t i = 0; i < scene.sites.size(); ++i) {
    Sensor s;
    s.id = std::string(1, static_cast<char>('A' + i));
    s.site.enu = scene.sites[i];
    s.free = scene.free;
    s.reference = scene.reference_first && i == 0;
    d.sensors.push_back(s);
  }
  const auto placements = d.placements();
  for (int k = 0; k < scene.scans; ++k) {
    const double t = scene.scan_s * k;
    const Vec3 p = scene.start + scene.velocity * t;
    for (std::size_t i = 0; i < scene.sites.size(); ++i) {
      const Polar z = biased_polar(true_polar(placements[i], scene.dimension, p), scene.biases[i].value.data(),
                                   scene.dimension);
      Plot plot;
      plot.sensor = static_cast<int>(i);
      plot.target = 0;
      plot.time_s = t;
      plot.range_m = z.range_m;
      plot.azimuth_deg = wrap_deg_360(z.azimuth_deg);
      plot.elevation_deg = z.elevation_deg;
      d.plots.push_back(plot);
    }
  }
  return d;
}

Dataset make_dataset(int dimension, int scans, const std::vector<SensorBias>& biases,
                     const std::vector<Vec3>& sites, bool reference_first,
                     std::array<bool, kNumBiasComponents> free) {
  Scene s;
  s.dimension = dimension;
  s.scans = scans;
  s.biases = biases;
  s.sites = sites;
  s.reference_first = reference_first;
  s.free = free;
  return make_dataset(s);
}

SensorBias bias(double r, double az, double el = 0.0) {
  SensorBias b;
  b[BiasComponent::kRange] = r;
  b[BiasComponent::kAzimuth] = az;
  b[BiasComponent::kElevation] = el;
  return b;
}

// Skips (with the reason) where the method promises no resolution on the problem.
void expect_within_resolution(const Problem& problem, Method& method, const Result& result,
                              const std::vector<double>& truth) {
  if (const std::string why = test::unpromised(method.name(), method, problem); !why.empty())
    GTEST_SKIP() << method.name() << ": " << why;
  const auto res = method.stated_resolution(problem);
  ASSERT_EQ(res.size(), truth.size());
  ASSERT_EQ(result.params.size(), truth.size());
  for (std::size_t p = 0; p < truth.size(); ++p) {
    EXPECT_LE(std::abs(result.params[p] - truth[p]), res[p])
        << problem.layout().parameter(static_cast<int>(p)).name << ": estimate " << result.params[p]
        << ", truth " << truth[p] << ", resolution " << res[p] << "; " << result.message;
  }
}

TEST(PaperGaMethod, RegisteredWithHelpAndStrictOptions) {
  // The literal reading is the default; the tuned set is its own method.
  const std::vector<const char*> literal = {
      "population (50)", "generations (200)", "crossover_probability (1)", "mutation_probability (0.1)",
      "mutation_genes (1)", "mutation_scope (offspring)", "replacement (offspring)", "elitism (0)",
      "answer (final)", "digits_range (5)", "digits_azimuth (3)", "digits_elevation (3)",
      "digits_range_gain (4)", "digits_time (4)", "resolution_factor (0)", "9850 here"};
  const std::vector<const char*> tuned = {"generations (200)", "crossover_probability (0.9)",
                                          "mutation_probability (1)", "mutation_scope (all)",
                                          "elitism (5)", "resolution_factor (4)", "9050 here"};
  for (const std::string name : {"paper-ga", "paper-ga-tuned", "paper-ga+polish"}) {
    const MethodInfo* info = MethodRegistry::instance().find(name);
    ASSERT_NE(info, nullptr) << name;
    for (const char* key : name == "paper-ga-tuned" ? tuned : literal)
      EXPECT_NE(info->options_help.find(key), std::string::npos) << name << " lacks " << key;
    EXPECT_EQ(MethodRegistry::instance().create(name)->name(), name);
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"populaton", 10}}), InputError);
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"answer", "best"}}), InputError);
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"digits_range", 16}}), InputError);
  }
  EXPECT_NE(MethodRegistry::instance().find("paper-ga+polish")->options_help.find("polish_evaluations (100)"),
            std::string::npos);
  EXPECT_THROW(MethodRegistry::instance().create("paper-ga", {{"polish_evaluations", 10}}), InputError);
}

// The worst case of a run: the initial population, then every individual but those sure to keep
// their genes. Literal: survivors unchanged and the best never eliminated (Eq. 16), so one is
// kept: 50 + 200 × 49. Tuned: the 5 elite: 50 + 200 × 45.
TEST(PaperGaMethod, PlannedEvaluationsFollowFromTheOperators) {
  paper_ga::Options literal;
  EXPECT_EQ(paper_ga::kept_per_generation(literal), 1);
  EXPECT_EQ(paper_ga::planned_evaluations(literal), 50 + 200 * 49);
  const paper_ga::Options tuned = paper_ga::tuned_options();
  EXPECT_EQ(paper_ga::kept_per_generation(tuned), 5);
  EXPECT_EQ(paper_ga::planned_evaluations(tuned), 50 + 200 * 45);
  paper_ga::Options clone = literal;
  clone.replacement = "clone";  // survivors are crossed too: nothing is sure to be kept
  EXPECT_EQ(paper_ga::planned_evaluations(clone), 50 + 200 * 50);
}

// The paper's 2-D form with a reference: A unbiased, B with range and azimuth offsets. The truth
// is off the encoding grid; the GA lands within its stated resolution.
TEST(PaperGaMethod, RecoversNoiseFree2DWithReference) {
  const std::vector<SensorBias> b = {bias(0, 0), bias(-315.27, 0.8159)};
  const Problem problem(make_dataset(2, 150, b, {Vec3(0, 0, 0), Vec3(80e3, 0, 0)}, true,
                                     {true, true, false, false, false}));
  ASSERT_EQ(problem.num_parameters(), 2);
  auto method = MethodRegistry::instance().create("paper-ga-tuned");
  Rng rng(42);
  const Result r = method->solve(problem, Budget{}, rng);
  expect_within_resolution(problem, *method, r, {-315.27, 0.8159});
  EXPECT_LE(r.evaluations, 10000);
  EXPECT_EQ(r.termination, Termination::kBudget);  // a fixed-length search
  EXPECT_FALSE(r.trace.empty());
}

// Two biased radars in 2-D (the paper's experiment), 100 km apart, the target crossing the
// baseline: every component is observable. The truth lies on the grid, so the best code is the
// truth itself.
TEST(PaperGaMethod, RecoversNoiseFree2DBothBiasedOnGrid) {
  const Encoding enc({-500, -2, -500, -2}, {500, 2, 500, 2}, {5, 3, 5, 3});
  const auto truth = enc.decode(digits("28000 700 61234 350"));
  Scene scene;
  scene.sites = {Vec3(0, 0, 0), Vec3(100e3, 0, 0)};
  scene.biases = {bias(truth[0], truth[1]), bias(truth[2], truth[3])};
  scene.start = Vec3(50e3, -100e3, 0);
  scene.velocity = Vec3(0, 200, 0);
  scene.scan_s = 10.0;
  scene.scans = 100;
  const Problem problem(make_dataset(scene));
  auto method = MethodRegistry::instance().create("paper-ga-tuned");
  Rng rng(5);
  const Result r = method->solve(problem, Budget{}, rng);
  expect_within_resolution(problem, *method, r, truth);
  // The polish from there is exact.
  auto polish = MethodRegistry::instance().create("paper-ga+polish");
  Rng rng2(5);
  const Result p = polish->solve(problem, Budget{}, rng2);
  for (std::size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR(p.params[i], truth[i], 1e-6 * (1 + std::abs(truth[i])));
}

// 3-D, reference A, B with range, azimuth and elevation offsets, off the grid.
Problem reference_and_one_3d() {
  const std::vector<SensorBias> b = {bias(0, 0, 0), bias(212.3, -0.52, 0.231)};
  return Problem(make_dataset(3, 150, b, {Vec3(0, 0, 0), Vec3(70e3, -20e3, 300)}, true,
                              {true, true, true, false, false}));
}

TEST(PaperGaMethod, RecoversNoiseFree3DWithReference) {
  const Problem problem = reference_and_one_3d();
  ASSERT_EQ(problem.num_parameters(), 3);
  auto ga = MethodRegistry::instance().create("paper-ga-tuned");
  Rng rng(9);
  const Result r = ga->solve(problem, Budget{}, rng);
  expect_within_resolution(problem, *ga, r, {212.3, -0.52, 0.231});
}

TEST(PaperGaMethod, PolishIsExactIn3DWithReference) {
  const Problem problem = reference_and_one_3d();
  ASSERT_EQ(problem.num_parameters(), 3);
  const std::vector<double> truth = {212.3, -0.52, 0.231};
  auto polish = MethodRegistry::instance().create("paper-ga+polish");
  Rng rng2(9);
  const Result p = polish->solve(problem, Budget{}, rng2);
  EXPECT_LE(p.evaluations, 10000);
  EXPECT_EQ(p.evaluations, problem.evaluations());
  expect_within_resolution(problem, *polish, p, truth);
  EXPECT_LT(std::abs(p.params[1] - truth[1]), 1e-7) << p.message;
  EXPECT_LT(p.objective, 1e-3) << p.message;
}

// Two biased radars 80 km apart and a target far off the baseline: a long, weak valley
// (condition ≈ 1e3). Whatever the GA leaves, the least-squares polish from it reaches the truth.
TEST(PaperGaMethod, PolishReachesTheFloorOfAnIllConditionedValley) {
  const std::vector<SensorBias> b = {bias(123.4, 0.41), bias(-315.27, 0.8159)};
  const Problem problem(make_dataset(2, 150, b, {Vec3(0, 0, 0), Vec3(80e3, 0, 0)}, false,
                                     {true, true, false, false, false}));
  const std::vector<double> truth = {123.4, 0.41, -315.27, 0.8159};
  auto ga = MethodRegistry::instance().create("paper-ga-tuned");
  auto polish = MethodRegistry::instance().create("paper-ga+polish");
  Rng rng(2), rng2(2);
  const Result g = ga->solve(problem, Budget{}, rng);
  const Result p = polish->solve(problem, Budget{}, rng2);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(p.params[i], truth[i], 1e-5 * (1 + std::abs(truth[i]))) << p.message;
  }
  EXPECT_LT(p.objective, g.objective);
  EXPECT_LT(p.objective, 1e-3);
  EXPECT_EQ(p.termination, Termination::kConverged) << p.message;
  EXPECT_LE(p.evaluations, 10000);
}

// Range gain and clock offset free too, with asymmetric range bounds: the encoding quantum covers
// components the paper does not have (gain via the mean range, clock via the mean target speed).
TEST(PaperGaMethod, RecoversGainAndClockOffsetWithAsymmetricBounds) {
  Scene scene;
  scene.sites = {Vec3(0, 0, 0), Vec3(100e3, 0, 0)};
  SensorBias b = bias(-200.0, -0.3);
  b[BiasComponent::kRangeGain] = 2e-4;
  scene.biases = {bias(0, 0), b};
  scene.reference_first = true;
  scene.free = {true, true, false, true, false};
  scene.start = Vec3(50e3, -100e3, 0);
  scene.velocity = Vec3(0, 200, 0);
  scene.scan_s = 10.0;
  scene.scans = 100;
  Dataset d = make_dataset(scene);
  d.sensors[1].free[static_cast<int>(BiasComponent::kTime)] = true;
  d.sensors[1].bounds[0] = {-300.0, 600.0};
  for (Plot& p : d.plots) {
    if (p.sensor == 1) p.time_s += 0.7;  // B's clock runs 0.7 s ahead
  }
  const Problem problem(std::move(d));
  ASSERT_EQ(problem.num_parameters(), 4);
  const std::vector<double> truth = {-200.0, -0.3, 2e-4, 0.7};
  auto method = MethodRegistry::instance().create("paper-ga-tuned");
  Rng rng(0);
  const Result r = method->solve(problem, Budget{}, rng);
  expect_within_resolution(problem, *method, r, truth);
  const auto q = paper_ga::encoding_quantum(problem, Encoding::from_layout(problem.layout(), {}));
  EXPECT_NEAR(q[0], 0.004 * kRadPerDeg * 100e3, 0.004 * kRadPerDeg * 60e3) << "azimuth step in metres";
  EXPECT_GT(q[2], 2e-3 / 9999);  // the gain's own step is finer than the coupled quantum
}

TEST(PaperGaMethod, DeterministicWhateverTheThreads) {
  const std::vector<SensorBias> b = {bias(100, 0.3, 0.1), bias(-250, -0.7, -0.2)};
  const Problem problem(make_dataset(3, 100, b, {Vec3(0, 0, 0), Vec3(60e3, 30e3, 0)}, false,
                                     {true, true, true, false, false}));
  for (const std::string name : {"paper-ga", "paper-ga-tuned", "paper-ga+polish"}) {
    std::vector<Result> results;
    for (int threads : {1, 2, 3}) {
      auto m = MethodRegistry::instance().create(name, {{"generations", 40}});
      Rng rng(123);
      Budget budget;
      budget.threads = threads;
      results.push_back(m->solve(problem, budget, rng));
    }
    for (std::size_t i = 1; i < results.size(); ++i) {
      EXPECT_EQ(results[i].params, results[0].params) << name;
      EXPECT_EQ(results[i].objective, results[0].objective) << name;
      EXPECT_EQ(results[i].evaluations, results[0].evaluations) << name;
      ASSERT_EQ(results[i].trace.size(), results[0].trace.size()) << name;
      for (std::size_t k = 0; k < results[i].trace.size(); ++k) {
        EXPECT_EQ(results[i].trace[k].evaluations, results[0].trace[k].evaluations);
        EXPECT_EQ(results[i].trace[k].params, results[0].trace[k].params);
      }
    }
    // Another seed, another run.
    auto m = MethodRegistry::instance().create(name, {{"generations", 40}});
    Rng rng(124);
    EXPECT_NE(m->solve(problem, Budget{}, rng).params, results[0].params);
  }
}

// Options that need more evaluations than the budget are refused with a message naming both;
// options that fit run within the budget, whatever the replacement.
TEST(PaperGaMethod, RefusesOptionsBeyondTheBudgetAndKeepsWithinItOtherwise) {
  const std::vector<SensorBias> b = {bias(100, 0.3), bias(-250, -0.7)};
  const Problem problem(make_dataset(2, 60, b, {Vec3(0, 0, 0), Vec3(60e3, 30e3, 0)}, false,
                                     {true, true, false, false, false}));
  for (const std::string name : {"paper-ga", "paper-ga-tuned", "paper-ga+polish"}) {
    {
      auto m = MethodRegistry::instance().create(name);
      Rng rng(1);
      Budget small;
      small.max_evaluations = 9000;  // below both default plans (9,850 and 9,050)
      try {
        m->solve(problem, small, rng);
        ADD_FAILURE() << name << ": ran with options beyond the budget";
      } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("9000"), std::string::npos) << what;
        EXPECT_NE(what.find(name == "paper-ga-tuned" ? "9050" : "9850"), std::string::npos) << what;
      }
    }
    for (long max : {20L, 49L, 50L, 51L, 333L, 1000L}) {
      for (const char* replacement : {"offspring", "clone"}) {
        // Population 10; as many generations as the plan allows (polish: its reserve taken off).
        paper_ga::Options o = name == "paper-ga-tuned" ? paper_ga::tuned_options() : paper_ga::Options{};
        o.population = 10;
        o.elitism = std::min(o.elitism, 9);
        o.replacement = replacement;
        const long ga_budget = name == "paper-ga+polish" ? max - std::min(100L, max / 2) : max;
        const long per = 10 - paper_ga::kept_per_generation(o);
        const long generations = (ga_budget - 10) / per;
        auto m = MethodRegistry::instance().create(
            name, {{"population", 10}, {"generations", generations}, {"replacement", replacement},
                   {"elitism", o.elitism}});
        const long before = problem.evaluations();
        Rng rng(static_cast<std::uint64_t>(max));
        Budget budget;
        budget.max_evaluations = max;
        const Result r = m->solve(problem, budget, rng);
        EXPECT_EQ(r.evaluations, problem.evaluations() - before);
        EXPECT_LE(r.evaluations, max) << name << " " << replacement;
        EXPECT_TRUE(problem.layout().within_bounds(r.params)) << name;
        EXPECT_EQ(static_cast<int>(r.params.size()), problem.num_parameters());
        if (name != "paper-ga+polish") {
          EXPECT_EQ(r.termination, Termination::kBudget) << "its generations end: " << r.message;
          EXPECT_NE(r.message.find(std::to_string(generations + 1) + " populations"), std::string::npos)
              << r.message;
        }
        for (std::size_t k = 1; k < r.trace.size(); ++k) {
          EXPECT_GT(r.trace[k].evaluations, r.trace[k - 1].evaluations);
          EXPECT_LE(r.trace[k].evaluations, max);
        }
      }
    }
  }
}

TEST(PaperGaMethod, AnswerFinalAndBestEverAndTrace) {
  const std::vector<SensorBias> b = {bias(100, 0.3), bias(-250, -0.7)};
  const Problem problem(make_dataset(2, 60, b, {Vec3(0, 0, 0), Vec3(60e3, 30e3, 0)}, false,
                                     {true, true, false, false, false}));
  const PaperObjective objective(problem);
  for (const char* answer : {"final", "best_ever"}) {
    // A high mutation rate makes the final population's best differ from the best ever.
    auto m = MethodRegistry::instance().create(
        "paper-ga", {{"answer", answer}, {"elitism", 0}, {"mutation_probability", 1.0},
                     {"mutation_genes", 3}, {"mutation_scope", "all"}, {"generations", 30}});
    Rng rng(77);
    const Result r = m->solve(problem, Budget{}, rng);
    ASSERT_FALSE(r.trace.empty());
    EXPECT_EQ(r.trace.back().evaluations, r.evaluations);
    for (std::size_t k = 1; k < r.trace.size(); ++k) {
      EXPECT_LE(r.trace[k].objective, r.trace[k - 1].objective) << "best so far";
    }
    // The reported objective is the answer's D̄.
    EXPECT_DOUBLE_EQ(objective.mean_distance(r.params), r.objective);
    if (std::string(answer) == "best_ever") {
      EXPECT_EQ(r.params, r.trace.back().params);
      EXPECT_DOUBLE_EQ(r.objective, r.trace.back().objective);
    } else {
      EXPECT_GE(r.objective, r.trace.back().objective);
    }
  }
  // Survivors passed on unchanged: Eq. 16 never eliminates the best, so it is never lost.
  {
    auto m = MethodRegistry::instance().create(
        "paper-ga", {{"elitism", 0}, {"mutation_scope", "offspring"}, {"generations", 30}});
    Rng rng(78);
    const Result r = m->solve(problem, Budget{}, rng);
    EXPECT_EQ(r.params, r.trace.back().params);
  }
  // Elitism: the final best is the best ever.
  auto m = MethodRegistry::instance().create(
      "paper-ga", {{"elitism", 2}, {"mutation_probability", 1.0}, {"generations", 30}});
  Rng rng(77);
  const Result r = m->solve(problem, Budget{}, rng);
  EXPECT_EQ(r.params, r.trace.back().params);
}

// The tuned set mutates every non-elite individual (n = 1 always changes a gene), so it evaluates
// exactly its plan; the literal reading evaluates only what changed among the offspring, never
// more than its plan. Both run all 201 populations.
TEST(PaperGaMethod, EvaluatesWhatChangedWithinThePlan) {
  const std::vector<SensorBias> b = {bias(100, 0.3), bias(-250, -0.7)};
  const Problem problem(make_dataset(2, 60, b, {Vec3(0, 0, 0), Vec3(60e3, 30e3, 0)}, false,
                                     {true, true, false, false, false}));
  auto tuned = MethodRegistry::instance().create("paper-ga-tuned");
  Rng rng(1);
  const Result t = tuned->solve(problem, Budget{}, rng);
  EXPECT_EQ(t.termination, Termination::kBudget);
  EXPECT_EQ(t.evaluations, paper_ga::planned_evaluations(paper_ga::tuned_options()));
  EXPECT_NE(t.message.find("201 populations"), std::string::npos) << t.message;
  auto literal = MethodRegistry::instance().create("paper-ga");
  Rng rng2(1);
  const Result l = literal->solve(problem, Budget{}, rng2);
  EXPECT_EQ(l.termination, Termination::kBudget);
  EXPECT_LE(l.evaluations, paper_ga::planned_evaluations(paper_ga::Options{}));
  EXPECT_GT(l.evaluations, 50);
  EXPECT_NE(l.message.find("201 populations"), std::string::npos) << l.message;
  // No iterations: the initial population alone.
  auto zero = MethodRegistry::instance().create("paper-ga", {{"generations", 0}});
  Rng rng3(1);
  EXPECT_EQ(zero->solve(problem, Budget{}, rng3).evaluations, 50);
}

}  // namespace
}  // namespace regbench
