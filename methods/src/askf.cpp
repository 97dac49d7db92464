// `askf`: the augmented-state Kalman filter on the raw, unaligned plots — every target's kinematic
// state and all free biases in one state vector, updated plot by plot in time order (Okello &
// Ristic 2003, "Maximum likelihood registration for multiple dissimilar sensors", IEEE T-AES 39(3),
// whose sequential form is this filter; Lin, Bar-Shalom & Kirubarajan 2004, "Exact multisensor
// dynamic bias estimation with local tracks", IEEE T-AES 40(2)). It needs no spline alignment: the
// target dynamics carry each plot to the others' times.
//
// State  s = [x_1, …, x_T, b]: for each target (Dataset plot target ids, ascending) a
// constant-velocity state x_t = (position, velocity) in the common frame (2-D: east, north; 3-D:
// east, north, up), then the free biases b in BiasLayout order (interface units).
// Each target's state lives at the time of its last plot and is propagated lazily when its next plot
// arrives — exact, since the targets' dynamics are independent: x_t ← F x_t, with
//     F = [I  Δt·I; 0  I],   Q = q [Δt³/3·I  Δt²/2·I; Δt²/2·I  Δt·I]
// (continuous white-noise acceleration, Bar-Shalom, Li & Kirubarajan 2001 §6.2.2; q = accel_noise²
// in m²/s³), applied to the target's rows and columns of P (cross-covariances included). Biases are
// constant by default; with `process_noise` or `walk_*` (kalman.hpp BiasWalk) they follow a random
// walk, P_bb += Q Δt whenever the plots' time advances by Δt (every target's cross-covariance
// with b is unchanged: the walk's increment is independent of everything before it).
//
// Prior on b: as ekf-bias (kalman.hpp): zero mean clamped into the bounds, σ0² = range²/12 by default.
//
// Plots are processed in order of their recorded time (stable: ties keep the dataset order).
// Initialisation (first plot of target t, from sensor i): the plot's corrected point with the current
// bias estimate, p = g(z, b̂_i) (corrected_point_direct), velocity zero with σ_v = init_speed_sigma
// per axis. The new block is a function of (b, the plot's noise e, the unknown velocity v), so it is
// appended with its exact linearised covariance:
//     P_tt = G_b P_bb G_bᵀ + G_z Σ_i G_zᵀ + (b̂_t σ_v)² I,   P_t,· = G_b P_b,·,
// G_b = ∂p/∂b_i, G_z = ∂p/∂z = −∂p/∂(b_r, b_θ, b_φ) (Jets), and the position at the recorded time
// τ = τ_true + b_t being p + b_t·v. The first plot of a target teaches nothing about the biases; the
// later plots of every sensor do.
// Update, per plot z = (r, θ[, φ]) of sensor i at recorded time τ: the target was at its state's
// position at true time τ − b_t, i.e. at x_pos − b_t·x_vel (exact for constant velocity), so
//     h(s) = predict_measurement(placement_i, pos − b_t·vel, b_i)   (measurement_model.hpp),
// the azimuth innovation wrapped by azimuth_difference, R = diag(σ_r², σ_θ², σ_φ²) of the sensor.
// With a free clock offset ∂h/∂b_t = −H_pos·vel = −(the measurement rate): supported. H by
// forward-mode AD (ceres::Jet) over (position, velocity, five bias components). Iterated EKF
// (`iterations`, default 3): s_{j+1} = s⁻ + K_j (z ⊖ h(s_j) − H_j (s⁻ − s_j)), then
// P = P⁻ − K S Kᵀ with the last linearisation (symmetrised; O(n²) per plot, n = 2dT + P).
//
// Output: params = the bias block of s, clamped into the bounds; covariance = the bias block of P;
// objective = mean NIS per degree of freedom over the update plots (taken at the first
// linearisation); the message names the bias directions still at ≥ half their prior variance.
// Trace: TracePoint{evaluations = plots processed, objective = running mean NIS/dof, params = the
// bias estimate} at log-spaced counts (`trace = log`, default, as every other method's TraceRecorder)
// or after every plot (`trace = every`; a trace that grows with the data).
// Evaluations: one per plot processed (initialisations included); with a budget smaller than the
// number of plots the filter stops there and says so.
//
// Stated resolution, coarser than the exact solvers' and said so: the prior (on the biases and on
// the new targets' velocities) is informative, so even on noise-free data the estimate is the
// posterior mean, the truth shrunk towards the prior by about C·P0⁻¹·(truth − prior mean) (7–10 cm
// and 6e-5° on the conformance problem), and the process noise, which a straight-line truth does not
// need, discards information that would shrink it further. stated_resolution() promises the default
// resolution plus 3 × the worst-case shrinkage over the bounds computed from the aligned problem's
// Fisher information (kalman::prior_shrinkage_resolution); the factor 3 (1.5 for ekf-bias) covers
// the difference between the filter's own information (raw plots, CV dynamics with process noise)
// and the per-epoch Schur information J_b.
#include <ceres/jet.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/kalman.hpp"
#include "regbench/methods/stopwatch.hpp"

namespace regbench::kalman {
namespace {

using Jet11 = ceres::Jet<double, 11>;  // position (3), velocity (3), bias (5)
using Jet5 = ceres::Jet<double, 5>;
using Jet3 = ceres::Jet<double, 3>;  // the plot's measured coordinates

struct AskfOptions {
  PriorKind prior = PriorKind::kUniform;
  double prior_scale = 1.0;
  double accel_noise = 1.0;        // √q, m/s²/√Hz
  double init_speed_sigma = 500.0; // m/s per axis
  int iterations = 3;
  BiasWalk walk;             // process_noise and walk_*: constant biases by default
  bool trace_every = false;  // log-spaced by default: a trace per plot grows with the data
  // Refuse when plots × (state size)² exceeds this: every update touches the whole covariance.
  double max_covariance_work = 1e10;
};

// Throws InputError when the filter's covariance work, plots × n² (n = 2·dim·targets + biases),
// exceeds the option: it would take minutes, and a windowed or per-target method fits such data.
void require_covariance_work(const Problem& problem, int targets, double limit) {
  const double n = 2.0 * problem.dimension() * targets + problem.num_parameters();
  const double plots = static_cast<double>(problem.dataset().plots.size());
  if (!(plots * n * n > limit)) return;
  std::ostringstream os;
  os << "askf: option 'max_covariance_work': " << plots << " plots x state size " << n << "^2 (" << targets
     << " targets) = " << plots * n * n << " > " << limit
     << " (every plot updates the whole state covariance: minutes); use ekf-bias, ceres-ml or ml-track for "
        "data of this size, a time window of the data (fewer targets at once), or raise max_covariance_work";
  throw InputError(os.str());
}

class Askf final : public Method {
 public:
  explicit Askf(AskfOptions o) : o_(o) {}
  std::string name() const override { return "askf"; }
  Result solve(const Problem& problem, const Budget& budget, Rng& rng) override;
  std::vector<double> stated_resolution(const Problem& problem) const override;

 private:
  AskfOptions o_;
};

std::vector<double> Askf::stated_resolution(const Problem& problem) const {
  return prior_shrinkage_resolution(problem,
                                    make_bias_prior(problem.layout(), o_.prior, o_.prior_scale),
                                    Method::stated_resolution(problem), 3.0);
}

// The filter's state over one solve: s = [x_1, …, x_T, b] and its covariance, and the steps that
// change them (see the header comment for the maths of each).
class AskfFilter {
 public:
  AskfFilter(const Problem& problem, const AskfOptions& o, const BiasPrior& prior, int targets)
      : problem_(problem), o_(o), prior_(prior), d_(problem.dimension()), bs_(2 * d_),
        P_(problem.layout().size()), B_(targets * bs_), n_(B_ + P_),
        s_(Eigen::VectorXd::Zero(n_)), Pm_(Eigen::MatrixXd::Zero(n_, n_)),
        target_time_(static_cast<std::size_t>(targets), 0.0),
        started_(static_cast<std::size_t>(targets), 0), col_(problem.num_sensors()) {
    s_.tail(P_) = prior.mean;
    Pm_.bottomRightCorner(P_, P_) = prior.sigma.array().square().matrix().asDiagonal();
    walk_ = o.walk.variance_per_second(problem.layout(), prior, problem.sensors());
    for (int i = 0; i < problem.num_sensors(); ++i)
      for (int c = 0; c < 5; ++c) col_[i][c] = problem.layout().index_of(i, static_cast<BiasComponent>(c));
  }

  // Processes one plot of target block t: starts the block or propagates and updates it. False
  // when the plot was skipped (innovation covariance not positive, or not finite).
  bool process(const Plot& plot, int t) {
    walk_bias_to(plot.time_s);
    if (!started_[t]) return start_target(plot, t);
    propagate(t, plot.time_s);
    return update(plot, t);
  }

  bool started(int t) const { return started_[t] != 0; }
  std::vector<double> clamped_bias() const {
    std::vector<double> p(s_.data() + B_, s_.data() + n_);
    problem_.layout().clamp(p);
    return p;
  }
  std::vector<double> raw_bias() const { return {s_.data() + B_, s_.data() + n_}; }
  Eigen::MatrixXd bias_covariance() const { return Pm_.bottomRightCorner(P_, P_); }
  bool finite() const { return s_.allFinite() && Pm_.allFinite(); }
  double mean_nis() const {
    return dof_sum_ > 0 ? nis_sum_ / static_cast<double>(dof_sum_) : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  std::array<double, 5> bias5(const Eigen::VectorXd& state, int sensor) const {
    std::array<double, 5> v = {0, 0, 0, 0, 0};
    for (int c = 0; c < 5; ++c)
      if (col_[sensor][c] >= 0) v[c] = state[B_ + col_[sensor][c]];
    return v;
  }
  std::array<double, 3> noise_variances(int sensor) const {
    const Sensor& sensor_ = problem_.sensors()[sensor];
    const Eigen::Vector3d v = sensor_.measurement_variance(3);  // third: elevation or height
    return {v[0], v[1], v[2]};
  }

  // Initialises the target's block from this plot (corrected point, exact linearised covariance).
  bool start_target(const Plot& plot, int t) {
    const int i = plot.sensor, t0 = t * bs_, d = d_;
    const std::array<double, 3> sig2 = noise_variances(i);
    const std::array<double, 5> bv = bias5(s_, i);
    Jet5 b[5];
    for (int c = 0; c < 5; ++c) b[c] = Jet5(bv[c], c);
    const SensorPlacement& pl = problem_.placements()[i];
    const double third = third_coordinate(plot, problem_.sensors()[i].measurement);
    const Vec3T<Jet5> p = corrected_point_direct(pl, d, Jet5(plot.range_m), Jet5(plot.azimuth_deg),
                                                 Jet5(third), b);
    // ∂p/∂z by its own pass: for a height sensor ∂p/∂h is not −∂p/∂b_φ (which is zero).
    Jet3 bz[5];
    for (int c = 0; c < 5; ++c) bz[c] = Jet3(bv[c]);
    const Vec3T<Jet3> pz = corrected_point_direct(pl, d, Jet3(plot.range_m, 0), Jet3(plot.azimuth_deg, 1),
                                                  Jet3(third, 2), bz);
    Eigen::MatrixXd Gb = Eigen::MatrixXd::Zero(bs_, P_);  // wrt the bias block
    Eigen::MatrixXd Gz = Eigen::MatrixXd::Zero(bs_, d);   // wrt the plot's measured coordinates
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(bs_);
    for (int r = 0; r < d; ++r) {
      x0[r] = p[r].a;
      for (int c = 0; c < 5; ++c)
        if (col_[i][c] >= 0) Gb(r, col_[i][c]) = p[r].v[c];
      for (int c = 0; c < d; ++c) Gz(r, c) = pz[r].v[c];
    }
    if (!x0.allFinite() || !Gb.allFinite() || !Gz.allFinite()) return false;  // try the next plot
    s_.segment(t0, bs_) = x0;
    const Eigen::MatrixXd GbP = Gb * Pm_.bottomRows(P_);  // bs × n: covariance with everything
    Pm_.middleRows(t0, bs_) = GbP;
    Pm_.middleCols(t0, bs_) = GbP.transpose();
    Eigen::MatrixXd Ptt = Gb * GbP.rightCols(P_).transpose();
    Eigen::VectorXd sz(d);
    for (int c = 0; c < d; ++c) sz[c] = sig2[c];
    Ptt += Gz * sz.asDiagonal() * Gz.transpose();
    const double sv2 = o_.init_speed_sigma * o_.init_speed_sigma;
    const double bt = bv[4];
    for (int r = 0; r < d; ++r) {
      Ptt(r, r) += bt * bt * sv2;
      Ptt(r, d + r) += bt * sv2;
      Ptt(d + r, r) += bt * sv2;
      Ptt(d + r, d + r) += sv2;
    }
    Pm_.block(t0, t0, bs_, bs_) = 0.5 * (Ptt + Ptt.transpose());
    started_[t] = 1;
    target_time_[t] = plot.time_s;
    return true;
  }

  // The bias random walk from the previous plot's time to `time_s`: P_bb += Q Δt (nothing for
  // constant biases, the first plot, or a plot at the same time).
  void walk_bias_to(double time_s) {
    if (o_.walk.any() && walked_ && time_s > bias_time_)
      Pm_.bottomRightCorner(P_, P_).diagonal() += walk_ * (time_s - bias_time_);
    if (!walked_ || time_s > bias_time_) bias_time_ = time_s;
    walked_ = true;
  }

  // x_t ← F x_t and P ← F P Fᵀ + Q on the target's rows and columns, to time `time_s`.
  void propagate(int t, double time_s) {
    const double dt = time_s - target_time_[t];
    if (!(dt > 0.0)) return;
    const int t0 = t * bs_, d = d_;
    for (int r = 0; r < d; ++r) s_[t0 + r] += dt * s_[t0 + d + r];
    for (int r = 0; r < d; ++r) Pm_.row(t0 + r) += dt * Pm_.row(t0 + d + r);
    for (int r = 0; r < d; ++r) Pm_.col(t0 + r) += dt * Pm_.col(t0 + d + r);
    const double q = o_.accel_noise * o_.accel_noise;
    const double q11 = q * dt * dt * dt / 3.0, q12 = q * dt * dt / 2.0, q22 = q * dt;
    for (int r = 0; r < d; ++r) {
      Pm_(t0 + r, t0 + r) += q11;
      Pm_(t0 + r, t0 + d + r) += q12;
      Pm_(t0 + d + r, t0 + r) += q12;
      Pm_(t0 + d + r, t0 + d + r) += q22;
    }
    target_time_[t] = time_s;
  }

  // The iterated-EKF update with one plot; false (state untouched) when the innovation covariance
  // is not positive definite or the linearisation is not finite.
  bool update(const Plot& plot, int t) {
    const int i = plot.sensor, t0 = t * bs_, d = d_, m = d_;  // m: (r, θ) or (r, θ, φ)
    // Columns the measurement depends on: the target's block and sensor i's free biases.
    std::vector<int> cols;
    for (int c = 0; c < bs_; ++c) cols.push_back(t0 + c);
    for (int c = 0; c < 5; ++c)
      if (col_[i][c] >= 0) cols.push_back(B_ + col_[i][c]);
    const int nc = static_cast<int>(cols.size());
    Eigen::MatrixXd Pc(n_, nc);
    for (int c = 0; c < nc; ++c) Pc.col(c) = Pm_.col(cols[c]);
    Eigen::MatrixXd Pcc(nc, nc);
    for (int c = 0; c < nc; ++c) Pcc.row(c) = Pc.row(cols[c]);
    const std::array<double, 3> sig2 = noise_variances(i);
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(m, m);
    for (int c = 0; c < m; ++c) R(c, c) = sig2[c];
    const double zmeas[3] = {plot.range_m, plot.azimuth_deg,
                             third_coordinate(plot, problem_.sensors()[i].measurement)};

    const Eigen::VectorXd& s_prior = s_;
    Eigen::VectorXd sj = s_;
    Eigen::MatrixXd Hl(m, nc), K(n_, m), S(m, m);
    double nis_first = 0.0;
    for (int it = 0; it < std::max(1, o_.iterations); ++it) {
      Jet11 x[3], v[3], b[5];
      for (int r = 0; r < 3; ++r) {
        x[r] = Jet11(r < d ? sj[t0 + r] : 0.0, r);
        v[r] = Jet11(r < d ? sj[t0 + d + r] : 0.0, 3 + r);
      }
      const std::array<double, 5> bv = bias5(sj, i);
      for (int c = 0; c < 5; ++c) b[c] = Jet11(bv[c], 6 + c);
      Jet11 xe[3];
      for (int r = 0; r < 3; ++r) xe[r] = x[r] - b[4] * v[r];
      Jet11 h[3];
      predict_measurement(problem_.placements()[i], d, xe, b, h);
      Eigen::VectorXd resid(m);
      resid[0] = zmeas[0] - h[0].a;
      resid[1] = azimuth_difference(zmeas[1], h[1].a);
      if (m == 3) resid[2] = zmeas[2] - h[2].a;
      Hl.setZero();
      for (int r = 0; r < m; ++r) {
        for (int c = 0; c < d; ++c) {
          Hl(r, c) = h[r].v[c];
          Hl(r, d + c) = h[r].v[3 + c];
        }
        int k = bs_;
        for (int c = 0; c < 5; ++c)
          if (col_[i][c] >= 0) Hl(r, k++) = h[r].v[6 + c];
      }
      Eigen::VectorXd dl(nc);  // (s⁻ − s_j) on the measurement's columns
      for (int c = 0; c < nc; ++c) dl[c] = s_prior[cols[c]] - sj[cols[c]];
      const Eigen::VectorXd nu = resid - Hl * dl;
      S = Hl * Pcc * Hl.transpose() + R;
      S = 0.5 * (S + S.transpose());
      if (!S.allFinite() || !nu.allFinite()) return false;
      Eigen::LLT<Eigen::MatrixXd> llt(S);
      if (llt.info() != Eigen::Success) return false;
      const Eigen::MatrixXd PHt = Pc * Hl.transpose();
      K = llt.solve(PHt.transpose()).transpose();
      if (it == 0) nis_first = nu.dot(llt.solve(nu));
      const Eigen::VectorXd s_next = s_prior + K * nu;
      double step = 0.0;
      for (int c = 0; c < P_; ++c)
        step = std::max(step, std::abs(s_next[B_ + c] - sj[B_ + c]) / prior_.sigma[c]);
      for (int c = 0; c < B_; ++c) step = std::max(step, std::abs(s_next[c] - sj[c]) * 1e-3);
      sj = s_next;
      if (step < 1e-9) break;
    }
    if (!sj.allFinite() || !K.allFinite()) return false;
    nis_sum_ += nis_first;
    dof_sum_ += m;
    s_ = sj;
    Pm_ -= K * S * K.transpose();
    Pm_ = 0.5 * (Pm_ + Pm_.transpose());
    return true;
  }

  const Problem& problem_;
  const AskfOptions& o_;
  const BiasPrior& prior_;
  const int d_, bs_, P_, B_, n_;  // dimension, target block size, biases, bias offset, state size
  Eigen::VectorXd s_;
  Eigen::MatrixXd Pm_;
  std::vector<double> target_time_;
  std::vector<char> started_;
  std::vector<std::array<int, 5>> col_;  // per sensor and component: layout index or −1
  Eigen::VectorXd walk_;                   // Q's diagonal (per second), layout order
  double bias_time_ = 0.0;                 // the time the bias block's covariance is at
  bool walked_ = false;                    // bias_time_ set (a plot was processed)
  double nis_sum_ = 0.0;
  long dof_sum_ = 0;
};

// Target id → its state block (ascending id).
std::map<int, int> target_blocks(const Dataset& data) {
  std::map<int, int> block_of;
  for (const Plot& p : data.plots) block_of.emplace(p.target, 0);
  int T = 0;
  for (auto& [id, b] : block_of) b = T++;
  return block_of;
}

// The plots' indices in time order (stable: one time stamp keeps the file's order).
std::vector<int> plots_in_time_order(const Dataset& data) {
  std::vector<int> order(data.plots.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int i, int j) { return data.plots[i].time_s < data.plots[j].time_s; });
  return order;
}

struct PlotRun {
  long processed = 0, updates = 0, skipped = 0;
  bool stopped_by_budget = false;
};

// The plots in time order through the filter, one evaluation each, up to `limit` plots.
PlotRun run_plots(const Problem& problem, AskfFilter& filter, const std::map<int, int>& block_of, long limit,
                  FilterTrace& trace) {
  const Dataset& data = problem.dataset();
  PlotRun run;
  for (int pi : plots_in_time_order(data)) {
    if (run.processed >= limit) {
      run.stopped_by_budget = true;
      break;
    }
    const Plot& plot = data.plots[pi];
    const int t = block_of.at(plot.target);
    const bool an_update = filter.started(t);
    if (filter.process(plot, t)) {
      run.updates += an_update ? 1 : 0;
    } else {
      ++run.skipped;
    }
    problem.count_evaluations(1);
    ++run.processed;
    const double nis = filter.mean_nis();
    trace.offer(run.processed, std::isnan(nis) ? 0.0 : nis, filter.clamped_bias());
  }
  return run;
}

Result Askf::solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) {
  const Stopwatch clock;
  const long evals0 = problem.evaluations();
  const Dataset& data = problem.dataset();

  const std::map<int, int> block_of = target_blocks(data);
  const int T = static_cast<int>(block_of.size());
  require_covariance_work(problem, T, o_.max_covariance_work);
  const BiasPrior prior = make_bias_prior(problem.layout(), o_.prior, o_.prior_scale);
  AskfFilter filter(problem, o_, prior, T);
  FilterTrace trace(o_.trace_every);
  const PlotRun run = run_plots(problem, filter, block_of, std::max(0L, budget.max_evaluations), trace);
  const double mean_nis = filter.mean_nis();
  Result result;
  result.trace = trace.finish(run.processed, mean_nis, filter.clamped_bias());
  const bool finite = filter.finite();
  result.params = filter.clamped_bias();
  const Eigen::MatrixXd Pb = filter.bias_covariance();
  if (finite) {
    // A sensor without plots kept its prior: unknown, not the prior's σ.
    std::vector<char> observed(static_cast<std::size_t>(problem.num_sensors()), 0);
    for (const Plot& p : data.plots) observed[static_cast<std::size_t>(p.sensor)] = 1;
    Eigen::MatrixXd C = Pb;
    forget_unobserved_sensors(problem, observed, C);
    result.covariance = std::move(C);
  }
  result.objective = mean_nis;
  result.termination = run.updates == 0 || !finite ? Termination::kFailed
                       : run.stopped_by_budget     ? Termination::kBudget
                       : run.skipped > 0           ? Termination::kStalled
                                                   : Termination::kConverged;
  std::ostringstream msg;
  msg << "processed " << run.processed << " of " << data.plots.size() << " plots (" << T << " target(s), "
      << run.updates << " updates)";
  if (run.stopped_by_budget) msg << budget_stop_words(budget.max_evaluations, "plots", data.plots.size());
  msg << "; mean NIS/dof " << mean_nis;
  if (o_.walk.any()) msg << "; " << o_.walk.describe(problem.layout(), prior, problem.sensors());
  if (run.skipped > 0)
    msg << "; " << run.skipped << " plot(s) skipped: innovation covariance not positive, or linearisation not finite";
  if (!finite) msg << "; filter state not finite";
  if (filter.raw_bias() != result.params) msg << "; estimate clamped into the bounds";
  if (finite) {
    const std::string unresolved = describe_unresolved(unresolved_directions(problem, prior, Pb));
    if (!unresolved.empty()) msg << "; " << unresolved;
  }
  result.message = msg.str();
  finalise_result(problem, result, evals0, clock.seconds());
  return result;
}

// The options' help, each default taken from AskfOptions.
std::string askf_options_help() {
  const AskfOptions d;
  return help_lines({prior_help(d.prior), option_line("prior_scale", d.prior_scale, "multiplies the prior sigmas"),
                     option_line("accel_noise", d.accel_noise,
                                 "white-acceleration intensity sqrt(q), m/s^2/sqrt(Hz), of each target's "
                                 "constant-velocity model"),
                     option_line("init_speed_sigma", d.init_speed_sigma,
                                 "prior sigma of a new target's velocity per axis, m/s"),
                     option_line("iterations", d.iterations, "iterated-EKF relinearisations per plot (1 = plain EKF)")}) +
         "\n" + bias_walk_help() +
         help_lines({option_line("trace", trace_word(d.trace_every),
                                 "'log'-spaced plots (TraceRecorder, as the other methods) or 'every' plot"),
                     option_line("max_covariance_work", d.max_covariance_work,
                                 "refuse (InputError, before filtering) when plots x (state size)^2 exceeds this, "
                                 "state size = 2 x dimension x targets + biases: every plot updates the whole "
                                 "covariance, so the filter would take minutes; use ekf-bias, ceres-ml or ml-track, "
                                 "a time window of the data, or raise this limit. A budget below the number of "
                                 "plots stops the filter there (termination budget; the estimate and covariance "
                                 "are those of the plots used)")});
}

std::unique_ptr<Method> make_askf(const nlohmann::json& options) {
  OptionReader r("askf", options);
  AskfOptions o;
  o.prior = kalman::read_prior_kind(r, o.prior);
  o.prior_scale = r.number("prior_scale", o.prior_scale, 1e-6, 1e6);
  o.accel_noise = r.number("accel_noise", o.accel_noise, 0.0, 1e3);
  o.init_speed_sigma = r.number("init_speed_sigma", o.init_speed_sigma, 1e-3, 1e5);
  o.iterations = static_cast<int>(r.integer("iterations", o.iterations, 1, 100));
  o.walk = read_bias_walk(r, "askf");
  o.trace_every = read_trace_every(r, o.trace_every);
  o.max_covariance_work = r.number("max_covariance_work", o.max_covariance_work, 0.0, 1e300);
  r.finish();
  return std::make_unique<Askf>(o);
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "askf",
    "Augmented-state iterated EKF on the raw plots in time order (Okello & Ristic 2003; Lin, "
    "Bar-Shalom & Kirubarajan 2004): constant-velocity state per target plus all biases, no "
    "spline alignment",
    askf_options_help(), make_askf});

}  // namespace regbench::kalman
