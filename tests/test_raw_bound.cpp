// The raw-plot bound against an independent computation: the Fisher information of the raw-plot
// Gaussian likelihood as J = FᵀF of the stacked whitened residual vector, F by central differences
// over every parameter (biases and each target's CV position and velocity), the trajectories then
// eliminated by a Schur complement. Nothing of raw_plots.hpp or raw_plot_bound.hpp is used for it:
// the residual is written out here from docs/conventions.md §4 (measured = true + bias, t_meas = t_true + b_t,
// r = (1 + g)ρ + b_r), with the placements of geometry.hpp for the frames only.
//
// Tolerance. The plots are noise-free, the residual is smooth; central differences with steps h
// have truncation error ~ (h/L)² (L ≥ 10 km for positions and for the distance a 1 ms clock step moves the target: ≤ 1e-9 relative) and
// rounding ~ ε·|z|/(h·σ) (≤ 1e-9 relative). An element's relative error ε_J then reaches the CRLB σ
// amplified at most by the condition number κ of the Jacobi-scaled full information, so the test
// asserts κ·1e-9 ≤ 1e-4 and compares σ to 1e-4 relative.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>
#include <random>
#include <type_traits>

#include "regbench/core/regbench.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/raw_plots.hpp"
#include "regbench/scenarios/experiment/truth_bound.hpp"

using namespace regbench;

namespace {

struct CvTarget {
  int id;
  Vec3 p0, v;  // common frame, at t0 = 0
  double t_end;
  Vec3 a = Vec3::Zero();  // an acceleration, for the model-selection test only
};

struct Case {
  int dimension = 2;
  FrameKind frame = FrameKind::kFlatEnu;
  std::vector<Sensor> sensors;
  std::vector<double> periods, phases;
  std::vector<SensorBias> truth;
  std::vector<CvTarget> targets;
  int drop_every = 0;  // Pd < 1: every drop_every-th scan of a sensor misses the target
  unsigned noise_seed = 0;  // 0: noise-free plots
};

Sensor radar(const std::string& id, Vec3 enu, double sr, double sa) {
  Sensor s;
  s.id = id;
  s.site.enu = enu;
  s.sigma = {sr, sa, sa};
  return s;
}

// The independent measurement: polar of a common-frame point in the sensor's local frame, biased.
// Written out here on purpose, not taken from measurement_model.hpp (which the simulator, the test
// and benchmark data and the estimators share): the bound's check is against a second, independent
// statement of the model, so a slip in the shared one cannot hide by appearing on both sides.
// A range–azimuth–height sensor's third coordinate is the point's distance from the centre of the
// sphere of Euler's radius R(θ) = 1/(cos²θ/M + sin²θ/N) below the antenna, minus R (M, N of WGS-84
// at the site's latitude, written out here), or the common up coordinate in the flat frame.
Eigen::Vector3d measure(const Sensor& sensor, FrameKind frame, const SensorPlacement& pl, int dim,
                        const Vec3& x, const double* b) {
  Vec3 d = x - pl.origin;
  Vec3 l = pl.rotation.transpose() * d;
  if (dim == 2) l.z() = 0.0;
  const double horiz = std::hypot(l.x(), l.y());
  const double rho = std::sqrt(horiz * horiz + l.z() * l.z());
  const double deg = 180.0 / M_PI;
  const double az = std::atan2(l.x(), l.y());
  double third = std::atan2(l.z(), horiz) * deg + b[2];
  if (dim == 3 && sensor.measures_height()) {
    if (frame == FrameKind::kFlatEnu) {
      third = x.z();
    } else {
      const double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2 - f);
      const double sl = std::sin(sensor.site.geodetic.lat_deg / deg), w2 = 1 - e2 * sl * sl;
      const double M = a * (1 - e2) / (w2 * std::sqrt(w2)), N = a / std::sqrt(w2);
      const double R = 1.0 / (std::cos(az) * std::cos(az) / M + std::sin(az) * std::sin(az) / N);
      third = (l + Vec3(0, 0, R + sensor.site.geodetic.height_m)).norm() - R;
    }
  }
  return {(1.0 + b[3]) * rho + b[0], az * deg + b[1], third};
}

Sensor ssr(const std::string& id, double sr, double sa, double sh) {
  Sensor s;
  s.id = id;
  s.measurement = MeasurementKind::kSlantRangeAzimuthHeight;
  s.sigma.range_m = sr;
  s.sigma.azimuth_deg = sa;
  s.sigma.height_m = sh;
  return s;
}

Dataset make_data(const Case& c) {
  Dataset d;
  d.dimension = c.dimension;
  d.frame = c.frame;
  d.sensors = c.sensors;
  const auto pl = d.placements();
  std::mt19937_64 rng(c.noise_seed);
  std::normal_distribution<double> n01;
  auto noise = [&](double sigma) { return c.noise_seed ? sigma * n01(rng) : 0.0; };
  for (std::size_t s = 0; s < c.sensors.size(); ++s)
    for (const CvTarget& tg : c.targets) {
      int k = 0;
      for (double tau = c.phases[s]; tau <= tg.t_end; tau += c.periods[s], ++k) {
        if (c.drop_every > 0 && k % c.drop_every == c.drop_every - 1) continue;
        const Vec3 x = tg.p0 + tau * tg.v + 0.5 * tau * tau * tg.a;
        Eigen::Vector3d z = measure(c.sensors[s], c.frame, pl[s], c.dimension, x, c.truth[s].value.data());
        z += Eigen::Vector3d(noise(c.sensors[s].sigma.range_m), noise(c.sensors[s].sigma.azimuth_deg),
                             noise(c.sensors[s].third_sigma()));
        Plot p;
        p.sensor = static_cast<int>(s);
        p.target = tg.id;
        p.time_s = tau + c.truth[s].time_s();
        p.range_m = z[0];
        p.azimuth_deg = z[1] < 0 ? z[1] + 360.0 : z[1];
        if (c.sensors[s].measures_height())
          p.height_m = z[2];
        else
          p.elevation_deg = c.dimension == 3 ? z[2] : 0.0;
        d.plots.push_back(p);
      }
    }
  return d;
}

// Stacked whitened residuals for all plots at parameters (biases in layout order, then per target
// p0 and v in the model's coordinates).
Eigen::VectorXd residuals(const Dataset& d, const BiasLayout& layout, const std::vector<CvTarget>& tg,
                          const Eigen::VectorXd& x) {
  const auto pl = d.placements();
  const int dim = d.dimension, P = layout.size();
  Biases b = layout.to_biases(std::vector<double>(x.data(), x.data() + P));
  Eigen::VectorXd e(static_cast<int>(d.plots.size()) * dim);
  for (std::size_t j = 0; j < d.plots.size(); ++j) {
    const Plot& p = d.plots[j];
    std::size_t t = 0;
    while (tg[t].id != p.target) ++t;
    const int off = P + static_cast<int>(t) * 2 * dim;
    Vec3 p0 = Vec3::Zero(), v = Vec3::Zero();
    for (int k = 0; k < dim; ++k) {
      p0[k] = x[off + k];
      v[k] = x[off + dim + k];
    }
    const SensorBias& sb = b[static_cast<std::size_t>(p.sensor)];
    const double tau = p.time_s - sb.time_s();
    const Sensor& sensor = d.sensors[static_cast<std::size_t>(p.sensor)];
    const Eigen::Vector3d z = measure(sensor, d.frame, pl[static_cast<std::size_t>(p.sensor)], dim, p0 + tau * v,
                                      sb.value.data());
    const NoiseSigma& s = sensor.sigma;
    double daz = p.azimuth_deg - z[1];
    daz -= 360.0 * std::round(daz / 360.0);
    const int r = static_cast<int>(j) * dim;
    e[r] = (p.range_m - z[0]) / s.range_m;
    e[r + 1] = daz / s.azimuth_deg;
    if (dim == 3) e[r + 2] = (third_coordinate(p, sensor.measurement) - z[2]) / sensor.third_sigma();
  }
  return e;
}

double step_for(const BiasLayout::Parameter& p) {
  switch (p.component) {
    case BiasComponent::kRange: return 0.1;
    case BiasComponent::kAzimuth:
    case BiasComponent::kElevation: return 1e-4;
    case BiasComponent::kRangeGain: return 1e-7;
    case BiasComponent::kTime: return 1e-3;
  }
  return 1e-4;
}

struct Independent {
  Eigen::MatrixXd Jb;
  double kappa;  // condition of the Jacobi-scaled full information
};

Independent finite_difference_information(const Dataset& d, const BiasLayout& layout, const Case& c) {
  const int P = layout.size(), dim = c.dimension;
  const int n = P + static_cast<int>(c.targets.size()) * 2 * dim;
  Eigen::VectorXd x(n), h(n);
  const auto tb = layout.to_params(c.truth);
  for (int k = 0; k < P; ++k) {
    x[k] = tb[static_cast<std::size_t>(k)];
    h[k] = step_for(layout.parameter(k));
  }
  for (std::size_t t = 0; t < c.targets.size(); ++t)
    for (int k = 0; k < dim; ++k) {
      const int off = P + static_cast<int>(t) * 2 * dim;
      x[off + k] = c.targets[t].p0[k];
      h[off + k] = 0.1;
      x[off + dim + k] = c.targets[t].v[k];
      h[off + dim + k] = 1e-3;
    }
  Eigen::MatrixXd F(static_cast<int>(d.plots.size()) * dim, n);
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd xp = x, xm = x;
    xp[k] += h[k];
    xm[k] -= h[k];
    F.col(k) = (residuals(d, layout, c.targets, xp) - residuals(d, layout, c.targets, xm)) / (2 * h[k]);
  }
  const Eigen::MatrixXd J = F.transpose() * F;
  const Eigen::VectorXd s = J.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd Js = s.asDiagonal() * J * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Js);
  Independent out;
  out.kappa = eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
  const int q = n - P;
  out.Jb = J.topLeftCorner(P, P) -
           J.topRightCorner(P, q) * J.bottomRightCorner(q, q).ldlt().solve(J.bottomLeftCorner(q, P));
  return out;
}

std::vector<TargetTrajectory> cv_trajectories(const Case& c) {
  std::vector<TargetTrajectory> out;
  for (const CvTarget& tg : c.targets) {
    TargetTrajectory t;
    t.target = tg.id;
    t.model = TrajectoryModel::constant_velocity(c.dimension, 0.0);
    for (const Vec3* q : {&tg.p0, &tg.v})
      for (int k = 0; k < c.dimension; ++k) t.params.push_back((*q)[k]);
    out.push_back(t);
  }
  return out;
}

// The spline model over each target's true-time span, fitted to the true CV positions (which it
// reproduces exactly).
std::vector<TargetTrajectory> spline_trajectories(const Case& c, const Dataset& d, double spacing) {
  std::vector<TargetTrajectory> out;
  for (const CvTarget& tg : c.targets) {
    double lo = INFINITY, hi = -INFINITY;
    for (const Plot& p : d.plots)
      if (p.target == tg.id) {
        const double tau = p.time_s - c.truth[static_cast<std::size_t>(p.sensor)].time_s();
        lo = std::min(lo, tau);
        hi = std::max(hi, tau);
      }
    TargetTrajectory t;
    t.target = tg.id;
    t.model = TrajectoryModel::cubic_spline(c.dimension, lo, hi, spacing);
    std::vector<double> times;
    std::vector<Vec3> pts;
    for (double tau = lo; tau <= hi; tau += 1.0) {
      times.push_back(tau);
      pts.push_back(tg.p0 + tau * tg.v);
    }
    t.params = fit_trajectory(t.model, times, pts);
    out.push_back(t);
  }
  return out;
}

std::vector<double> sigmas(const Eigen::MatrixXd& J) {
  const Eigen::MatrixXd C = J.inverse();
  std::vector<double> s;
  for (int k = 0; k < C.rows(); ++k) s.push_back(std::sqrt(C(k, k)));
  return s;
}

void check_against_finite_differences(const Case& c) {
  const Dataset d = make_data(c);
  const BiasLayout layout(d.sensors);
  const Independent ind = finite_difference_information(d, layout, c);
  ASSERT_LT(ind.kappa * 1e-9, 1e-4) << "finite differences not accurate enough for this geometry";
  const Eigen::MatrixXd J = raw_plot_information(d, d.placements(), layout, c.truth, cv_trajectories(c));
  const auto s_ref = sigmas(ind.Jb), s = sigmas(J);
  for (int k = 0; k < layout.size(); ++k)
    EXPECT_NEAR(s[k] / s_ref[k], 1.0, 1e-4) << layout.parameter(k).name;
  // The spline contains the CV motion: its information is never above the CV model's (60 s knots:
  // the dense Schur path; 4 s knots: over 120 trajectory parameters, the sparse path).
  for (double spacing : {60.0, 4.0}) {
    const Eigen::MatrixXd Js =
        raw_plot_information(d, d.placements(), layout, c.truth, spline_trajectories(c, d, spacing));
    Eigen::VectorXd scale = J.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd diff = scale.asDiagonal() * (J - Js) * scale.asDiagonal();
    const double lowest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(diff).eigenvalues().minCoeff();
    EXPECT_GE(lowest, -1e-9) << "spline bound below the CV bound, knots " << spacing << " s";
  }
}

Case two_radars_2d(double period_a, double period_b) {
  Case c;
  c.sensors = {radar("A", {0, 0, 0}, 50, 0.05), radar("B", {40000, 5000, 0}, 80, 0.08)};
  c.periods = {period_a, period_b};
  c.phases = {0.0, 1.3};
  c.truth.resize(2);
  c.truth[0][BiasComponent::kRange] = 300;
  c.truth[0][BiasComponent::kAzimuth] = 0.4;
  c.truth[1][BiasComponent::kRange] = -150;
  c.truth[1][BiasComponent::kAzimuth] = -0.2;
  c.targets = {{7, {-30000, 70000, 0}, {180, -40, 0}, 600.0}};
  return c;
}

void free_gain_and_clock(Case& c, int sensor) {
  c.sensors[sensor].free[static_cast<int>(BiasComponent::kRangeGain)] = true;
  c.sensors[sensor].free[static_cast<int>(BiasComponent::kTime)] = true;
  c.truth[sensor][BiasComponent::kRangeGain] = 2e-4;
  c.truth[sensor][BiasComponent::kTime] = 0.8;
}

Case three_radars_3d() {
  Case c;
  c.dimension = 3;
  c.sensors = {radar("A", {0, 0, 0}, 50, 0.05), radar("B", {50000, 0, 100}, 60, 0.06),
               radar("C", {20000, 45000, 300}, 70, 0.05)};
  for (auto& s : c.sensors) s.free[static_cast<int>(BiasComponent::kElevation)] = true;
  c.periods = {5.0, 8.0, 10.0};
  c.phases = {0.0, 2.1, 4.7};
  c.truth.resize(3);
  c.truth[0][BiasComponent::kRange] = 200;
  c.truth[1][BiasComponent::kAzimuth] = 0.3;
  c.truth[2][BiasComponent::kElevation] = 0.2;
  c.targets = {{1, {-20000, 60000, 9000}, {150, -60, 2}, 700.0},
               {2, {70000, 30000, 7000}, {-120, 90, -1}, 500.0}};
  return c;
}

}  // namespace

TEST(RawPlotBound, MatchesFiniteDifferences2dEqualRates) { check_against_finite_differences(two_radars_2d(5, 5)); }

TEST(RawPlotBound, MatchesFiniteDifferences2dUnequalRatesWithPdBelowOne) {
  Case c = two_radars_2d(5, 8);
  c.drop_every = 7;
  check_against_finite_differences(c);
}

TEST(RawPlotBound, MatchesFiniteDifferences2dGainAndClockFree) {
  Case c = two_radars_2d(4, 10);
  free_gain_and_clock(c, 1);
  check_against_finite_differences(c);
}

TEST(RawPlotBound, MatchesFiniteDifferences3dThreeRadarsGainAndClockFree) {
  Case c = three_radars_3d();
  free_gain_and_clock(c, 2);
  check_against_finite_differences(c);
}

TEST(RawPlotBound, MatchesFiniteDifferencesWgs84) {
  Case c;
  c.dimension = 3;
  c.frame = FrameKind::kWgs84;
  c.sensors = {radar("A", {}, 50, 0.05), radar("B", {}, 60, 0.05), radar("C", {}, 60, 0.06)};
  c.sensors[0].site.geodetic = {48.0, 11.0, 500};
  c.sensors[1].site.geodetic = {48.3, 11.6, 300};
  c.sensors[2].site.geodetic = {47.7, 11.5, 800};
  for (auto& s : c.sensors) s.free[static_cast<int>(BiasComponent::kElevation)] = true;
  c.periods = {4.0, 10.0, 5.0};
  c.phases = {0.0, 3.0, 1.0};
  c.truth.resize(3);
  c.truth[0][BiasComponent::kRange] = 250;
  c.truth[1][BiasComponent::kAzimuth] = -0.3;
  c.truth[2][BiasComponent::kElevation] = 0.1;
  free_gain_and_clock(c, 1);
  c.targets = {{3, {-20000, 50000, 10000}, {200, -50, 0}, 600.0}};
  check_against_finite_differences(c);
}

// Altitude-aided radars (range, azimuth, height) in WGS-84 with a gain and a clock offset free, one
// elevation-measuring reference: the bound of the height model against finite differences.
TEST(RawPlotBound, MatchesFiniteDifferencesWgs84RangeAzimuthHeight) {
  Case c;
  c.dimension = 3;
  c.frame = FrameKind::kWgs84;
  c.sensors = {radar("A", {}, 50, 0.05), ssr("B", 60, 0.05, 25), ssr("C", 40, 0.06, 15)};
  c.sensors[0].reference = true;
  c.sensors[0].site.geodetic = {48.0, 11.0, 500};
  c.sensors[1].site.geodetic = {48.3, 11.6, 300};
  c.sensors[2].site.geodetic = {47.7, 11.5, 800};
  c.periods = {4.0, 10.0, 5.0};
  c.phases = {0.0, 3.0, 1.0};
  c.truth.resize(3);
  c.truth[1][BiasComponent::kAzimuth] = -0.3;
  c.truth[2][BiasComponent::kRange] = 150;
  free_gain_and_clock(c, 1);
  c.targets = {{3, {-20000, 50000, 10000}, {200, -50, 3}, 600.0}, {4, {60000, -10000, 7000}, {-150, 120, 0}, 500.0}};
  check_against_finite_differences(c);
}

TEST(RawPlotBound, MatchesFiniteDifferencesFlatRangeAzimuthHeight) {
  Case c = three_radars_3d();
  for (int i : {1, 2}) {
    Sensor s = ssr(c.sensors[static_cast<std::size_t>(i)].id, 60, 0.05, 20);
    s.site = c.sensors[static_cast<std::size_t>(i)].site;
    c.sensors[static_cast<std::size_t>(i)] = s;
  }
  c.truth[2][BiasComponent::kElevation] = 0.0;
  free_gain_and_clock(c, 2);
  check_against_finite_differences(c);
}

// The normal equations' products from the point Jacobian's factors (PointProducts) are those of
// the dense Jacobian F, F_{:,(i,k)} = −w_i Ŵ_{:,k}, for every plot shape (CV and spline, 2-D and 3-D).
template <int S, int D>
void check_point_products() {
  RawPlotLinearisation lin;
  lin.support = S;
  lin.whitened_h = Eigen::Matrix3d::Random();
  if (D == 2) lin.whitened_h.row(2).setZero();
  lin.d_bias = Eigen::Matrix<double, 3, 5>::Random();
  lin.residual = Eigen::Vector3d::Random();
  for (int i = 0; i < S; ++i) lin.weights[i] = 0.1 + 0.3 * i;
  Eigen::MatrixXd F(3, S * D);
  for (int i = 0; i < S; ++i)
    for (int k = 0; k < D; ++k) F.col(i * D + k) = -lin.weights[i] * lin.whitened_h.col(k);
  const double scale = 0.7;
  with_point_products(lin, D, scale, [&](const auto& pp) {
    ASSERT_EQ(std::decay_t<decltype(pp)>::W, S * D);
    // Entries of order one: rounding of a few products.
    EXPECT_LT((Eigen::MatrixXd(pp.information()) - scale * F.transpose() * F).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((Eigen::MatrixXd(pp.rows(lin.d_bias)) - scale * F.transpose() * lin.d_bias).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((Eigen::MatrixXd(pp.rows(lin.residual)) - scale * F.transpose() * lin.residual).cwiseAbs().maxCoeff(), 1e-14);
  });
}

TEST(RawPlotBound, PointProductsFromFactorsAreTheDenseProducts) {
  check_point_products<2, 2>();
  check_point_products<2, 3>();
  check_point_products<4, 2>();
  check_point_products<4, 3>();
}

// The bug being fixed: on 4 s / 10 s scans the epoch model's bound is below the raw plots' bound
// (it claims more information than the plots hold). Same plots, same truth.
TEST(RawPlotBound, EpochModelBoundIsBelowTheRawPlotBoundOnUnequalRates) {
  Case c = two_radars_2d(4, 10);
  c.targets[0].t_end = 900.0;
  const Dataset d = make_data(c);
  Problem problem(d);
  const Observability epoch = analyse_observability(problem, c.truth);
  const RawPlotBound raw = raw_plot_bound(problem, c.truth, cv_trajectories(c), "CV");
  ASSERT_TRUE(epoch.full_rank && raw.information.full_rank);
  bool any_below = false;
  for (int k = 0; k < problem.num_parameters(); ++k) {
    // The epoch model frees the target at every epoch — more nuisance than CV, so an honest figure
    // would be at or above the CV bound in every component; on unequal rates it is below in some.
    any_below |= epoch.crlb_sigma[k] < 0.97 * raw.information.crlb_sigma[k];
    std::cout << "  " << problem.layout().parameter(k).name << " epoch / raw-plot bound "
              << epoch.crlb_sigma[k] / raw.information.crlb_sigma[k] << "\n";
  }
  EXPECT_TRUE(any_below) << "the epoch model's figure is expected below the raw-plot bound here";
}

// Model selection (what `solve` reports): on noisy straight targets the plots do not reject constant
// velocity, so the reported bound is the CV bound; with an acceleration CV is rejected and a spline
// chosen, whose bound is wider than the (wrong) CV figure.
TEST(RawPlotBound, SelectedModelIsCvOnStraightTargetsAndASplineOnAcceleratingOnes) {
  Case c = three_radars_3d();
  c.noise_seed = 11;
  Problem straight(make_data(c));
  const RawPlotBound cv = raw_plot_bound(straight, c.truth, cv_trajectories(c), "CV");
  const RawPlotBound sel = selected_raw_plot_bound(straight, c.truth);
  for (const auto& t : sel.trajectories) EXPECT_EQ(t.model.kind, TrajectoryKind::kConstantVelocity) << sel.model;
  // Same model, linearised at the fitted instead of the true trajectory: the noise moves it by
  // ~σ/√n relative to a range of ~50 km, far below a per cent.
  for (int k = 0; k < straight.num_parameters(); ++k)
    EXPECT_NEAR(sel.information.crlb_sigma[k] / cv.information.crlb_sigma[k], 1.0, 0.01);

  c.targets[0].a = Vec3(0.5, 0.3, 0.0);  // a gentle manoeuvre: 0.06 g
  Problem turning(make_data(c));
  const RawPlotBound sel2 = selected_raw_plot_bound(turning, c.truth);
  bool any_spline = false;
  for (const auto& t : sel2.trajectories) any_spline |= t.model.kind == TrajectoryKind::kCubicSpline;
  EXPECT_TRUE(any_spline) << sel2.model;
}

// The bound at an estimator's answer takes the estimator's J_b and replaces only the terms of the
// targets whose selected trajectory differs (J_b is a sum over targets): the same J_b as a pass over
// every plot. One accelerating target leaves CV, the straight ones keep their start.
TEST(RawPlotBound, SelectedBoundFromAStartsInformationEqualsTheFullPass) {
  Case c = three_radars_3d();
  c.noise_seed = 11;
  c.targets[0].a = Vec3(0.5, 0.3, 0.0);
  c.targets.push_back({3, {10000, 20000, 8000}, {100, 120, 0}, 1500.0});  // straight: most plots kept
  Problem turning(make_data(c));
  const std::vector<TargetTrajectory> start = cv_trajectories(c);
  const Eigen::MatrixXd start_information = raw_plot_information(
      turning.dataset(), turning.placements(), turning.layout(), c.truth, start);
  const ModelSelection selection;
  const RawPlotBound full = selected_raw_plot_bound(turning, c.truth, selection, {}, &start, nullptr);
  const RawPlotBound reused = selected_raw_plot_bound(turning, c.truth, selection, {}, &start, &start_information);
  int kept = 0, changed = 0;
  std::size_t changed_plots = 0;
  for (std::size_t t = 0; t < start.size(); ++t) {
    const bool same = reused.trajectories[t].params == start[t].params;
    (same ? kept : changed) += 1;
    if (!same) changed_plots += turning.plots_by_target().of(start[t].target).size();
  }
  ASSERT_GT(kept, 0);
  ASSERT_GT(changed, 0);
  // The exchange is taken only where the changed targets hold fewer than half the plots (else one
  // full pass is cheaper): this case must take it.
  ASSERT_LT(2 * changed_plots, turning.dataset().plots.size());
  ASSERT_TRUE(full.information.full_rank && reused.information.full_rank);
  // Both sums are of the same terms, in another order: equal to rounding (J_b's entries ~1e4–1e10).
  for (int k = 0; k < turning.num_parameters(); ++k)
    EXPECT_NEAR(reused.information.crlb_sigma[k] / full.information.crlb_sigma[k], 1.0, 1e-9);
}

// The knot rule's spline is never tighter than CV on a straight target (it contains CV).
TEST(RawPlotBound, KnotRuleSplineBoundIsNeverBelowTheCvBound) {
  Case c = three_radars_3d();
  const Dataset d = make_data(c);
  Problem problem(d);
  const RawPlotBound cv = raw_plot_bound(problem, c.truth, cv_trajectories(c), "CV");
  const RawPlotBound sp = spline_raw_plot_bound(problem, c.truth);
  for (int k = 0; k < problem.num_parameters(); ++k)
    EXPECT_GE(sp.information.crlb_sigma[k], cv.information.crlb_sigma[k] * (1 - 1e-9));
}

// The simulator's motion as a function (truth_bound.hpp) gives the CV bound for a CV target: the
// function form (finite differences over start, speed, heading, climb) against the linear model.
TEST(RawPlotBound, TruthFunctionFormOfACvTargetGivesTheCvBound) {
  Case c = three_radars_3d();
  c.targets.resize(1);
  const Dataset d = make_data(c);
  const BiasLayout layout(d.sensors);
  scenarios::TargetTruth t;
  t.id = c.targets[0].id;
  t.motion = scenarios::Motion::kConstantVelocity;
  t.start_s = 0.0;
  t.end_s = c.targets[0].t_end;
  t.start = c.targets[0].p0;
  const Vec3 v = c.targets[0].v;
  t.speed_mps = std::hypot(v.x(), v.y());
  t.heading_deg = std::atan2(v.x(), v.y()) * 180.0 / M_PI;
  t.climb_mps = v.z();
  t.dimension = 3;
  const Eigen::MatrixXd Jcv = raw_plot_information(d, d.placements(), layout, c.truth, cv_trajectories(c));
  const Eigen::MatrixXd Jfn =
      raw_plot_information(d, d.placements(), layout, c.truth, {}, {scenarios::truth_trajectory(t)});
  const auto a = sigmas(Jcv), b = sigmas(Jfn);
  for (int k = 0; k < layout.size(); ++k) EXPECT_NEAR(b[k] / a[k], 1.0, 1e-4) << layout.parameter(k).name;
}
