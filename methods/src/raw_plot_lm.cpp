#include "regbench/methods/raw_plot_lm.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <unordered_set>

#include "regbench/core/banded_spd.hpp"
#include "regbench/core/raw_plots.hpp"
#include "regbench/core/evaluation_pool.hpp"

namespace regbench::raw_plot_lm {
namespace {

constexpr int kC = kNumBiasComponents;
// Ceres' LevenbergMarquardtStrategy and TrustRegionMinimizer defaults.
constexpr double kInitialRadius = 1e10, kMaxRadius = 1e16, kMinRadius = 1e-32;
constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;
constexpr double kMinRelativeDecrease = 1e-3;
// A damping 1/μ below which a step is Gauss–Newton's to within 1e-6 of each diagonal entry.
constexpr double kUndampedBelow = 1e-6;
// How many chunks the targets are cut into (by their plots): enough to share the cores, few enough
// that the chunks' reduced systems (P × P each) stay small.
constexpr int kTargetChunks = 64;
// A target spoils a trial when its cost rises by more than this share of the decrease the step's
// model predicts for all of them (and by more than kSpoiltFloor): one target far off its linear model
// (a few plots and many parameters, a pass a few km from a radar) then decides the acceptance of a
// step that suits every other. Its trajectory is re-fitted at the trial's biases instead
// (refit_at_trial_biases), in at most kRefitPasses passes over its own plots.
constexpr double kSpoiltFraction = 0.01, kSpoiltFloor = 1.0;
constexpr int kRefitPasses = 8;

struct LossValue {
  double rho = 0.0, weight = 1.0;  // ρ(s) and ρ'(s)
};

LossValue loss_at(const Options& o, double s) {
  const double a2 = o.loss_scale * o.loss_scale;
  switch (o.loss) {
    case Loss::kHuber:
      if (s <= a2) return {s, 1.0};
      return {2.0 * o.loss_scale * std::sqrt(s) - a2, o.loss_scale / std::sqrt(s)};
    case Loss::kCauchy: return {a2 * std::log1p(s / a2), 1.0 / (1.0 + s / a2)};
    default: return {s, 1.0};
  }
}

double damping_of(double diagonal) { return std::clamp(diagonal, kMinDiagonal, kMaxDiagonal); }

// The factor of a + D/μ into m (`damping` = 1/μ, D = diag a clamped by damping_of); m's storage
// is reused.
void damped_factor(const BandedSpd& a, double damping, BandedSpd& m) {
  m = a;
  for (int i = 0; i < m.size(); ++i) m.lower(i, i) += damping_of(a.lower(i, i)) * damping;
  m.factor();
}

// One target's damped factor and its eliminated blocks (Y = M⁻¹A_tb, z = M⁻¹g_t with
// M = A_tt + D/μ), and its trajectory at the trial point.
struct TargetSystem {
  std::vector<int> sensors;  // the sensors that see it, ascending; slot a ↔ columns 5a … 5a+4
  BandedSpd factor;
  Eigen::MatrixXd y;
  Eigen::VectorXd z, step;
  std::vector<double> trial;
};

// What one pass over a chunk of targets adds to the sums over all of them.
struct PassSums {
  double cost = 0.0;
  std::vector<Eigen::Matrix<double, kC, kC>> bb;  // per sensor: Σ EᵀE
  std::vector<Eigen::Matrix<double, kC, 1>> gb;   // per sensor: Σ Eᵀe
  double max_gradient = 0.0;
};

// The normal equations at one point: per target A_tt (banded), A_tb and g_t; per sensor the bias
// blocks. The solver holds two, the current point's and the trial's: a trial is linearised where
// its cost is evaluated, so that an accepted one is the current point without another pass.
struct Normals {
  std::vector<BandedSpd> att;
  std::vector<Eigen::MatrixXd> atb;
  std::vector<Eigen::VectorXd> gt;
  std::vector<double> cost_of;  // per target: ½ Σ ρ over its plots
  std::vector<PassSums> chunks;
  std::vector<Eigen::Matrix<double, kC, kC>> bb;
  std::vector<Eigen::Matrix<double, kC, 1>> gb;
  double max_gradient = 0.0;
};

// What a chunk of targets adds to the reduced system and to the step's norms.
struct ChunkSums {
  Eigen::MatrixXd s;  // −Σ A_bt Y over the free columns
  Eigen::VectorXd r;  // −Σ A_bt z
  double g_dot_step = 0.0, damped_step = 0.0, step_norm2 = 0.0, x_norm2 = 0.0;
  bool finite = true;
};

class Solver {
 public:
  Solver(const Problem& problem, const std::vector<std::vector<int>>& plots, std::vector<TargetTrajectory>& tracks,
         std::vector<std::array<double, kC>>& bias, const Options& options)
      : problem_(problem), data_(problem.dataset()), layout_(problem.layout()), plots_(plots), tracks_(tracks),
        bias_(bias), o_(options), P_(layout_.size()), S_(problem.num_sensors()),
        systems_(tracks.size()), pool_(std::max(1, options.threads)) {
    cut_chunks();
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      std::vector<int>& s = systems_[t].sensors;
      for (int j : plots_[t]) s.push_back(data_.plots[static_cast<std::size_t>(j)].sensor);
      std::sort(s.begin(), s.end());
      s.erase(std::unique(s.begin(), s.end()), s.end());
    }
  }

  Summary run(long limit, const std::function<void(double)>& on_iteration) {
    Summary sum;
    double radius = kInitialRadius, decrease_factor = 2.0;
    if (!admit(limit, sum)) return stopped(sum, Stop::kBudget, "the evaluation budget allows no pass");
    // Each pass's cost goes through Problem::checked: a non-finite one is a failed evaluation.
    double cost = problem_.checked(linearise(point_, bias_, [&](std::size_t t) { return tracks_[t].params.data(); }));
    sum.initial_cost = sum.final_cost = cost;
    if (!std::isfinite(cost)) return stopped(sum, Stop::kFailed, "the cost at the start is not finite");
    while (true) {
      if (point_.max_gradient <= o_.gradient_tolerance) return stopped(sum, Stop::kConverged, "gradient tolerance");
      if (sum.iterations >= o_.max_iterations) return stopped(sum, Stop::kIterations, "maximum iterations");
      ++sum.iterations;
      const Step step = propose(1.0 / radius);
      if (!step.finite) return stopped(sum, Stop::kFailed, "the step is not finite");
      if (std::sqrt(step.step_norm2) <= o_.parameter_tolerance * (std::sqrt(step.x_norm2) + o_.parameter_tolerance))
        return stopped(sum, Stop::kConverged, "parameter tolerance");
      if (step.undamped && step.bias_sigma2 <= o_.bias_tolerance_sigma * o_.bias_tolerance_sigma) {
        sum.final_bias_step_sigma = std::sqrt(std::max(0.0, step.bias_sigma2));
        return stopped(sum, Stop::kConverged, "bias step tolerance");
      }
      if (!admit(limit, sum)) return stopped(sum, Stop::kBudget, "the evaluation budget");
      trial_bias_ = trial_biases();
      const auto acceptable = [&](double c) {
        return std::isfinite(c) && step.model_decrease > 0.0 && (cost - c) / step.model_decrease > kMinRelativeDecrease;
      };
      double trial_cost = linearise(trial_, trial_bias_, [&](std::size_t t) { return systems_[t].trial.data(); });
      if (!acceptable(trial_cost)) trial_cost = refit_spoilt_targets(step.model_decrease, limit, sum, trial_cost);
      trial_cost = problem_.checked(trial_cost);
      const double ratio = (cost - trial_cost) / step.model_decrease;
      if (acceptable(trial_cost)) {
        const double decrease = cost - trial_cost;
        accept_trial();
        ++sum.successful_steps;
        sum.final_cost = trial_cost;
        if (on_iteration) on_iteration(trial_cost);
        radius = std::min(kMaxRadius, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3)));
        decrease_factor = 2.0;
        const bool small = std::abs(decrease) <= o_.function_tolerance * cost;
        cost = trial_cost;
        if (small) return stopped(sum, Stop::kConverged, "function tolerance");
      } else {
        radius /= decrease_factor;
        decrease_factor *= 2.0;
        if (radius < kMinRadius) return stopped(sum, Stop::kConverged, "minimum trust region radius");
      }
    }
  }

 private:
  struct Step {
    double model_decrease = 0.0, step_norm2 = 0.0, x_norm2 = 0.0;
    double bias_sigma2 = 0.0;  // δbᵀ S δb, S the undamped reduced system
    bool undamped = false;     // the damping too small to shorten the step (a Gauss–Newton step)
    bool finite = true;
  };

  static Summary stopped(Summary s, Stop stop, const char* reason) {
    s.stop = stop;
    s.reason = reason;
    return s;
  }

  bool admit(long limit, Summary& sum) const {
    if (problem_.evaluations() + 1 > limit) return false;
    problem_.count_evaluations(1);
    ++sum.passes;
    return true;
  }

  // Chunks of consecutive targets with about equal plots.
  void cut_chunks() {
    std::size_t total = 0;
    for (const auto& p : plots_) total += p.size();
    const std::size_t per_chunk = std::max<std::size_t>(1, total / kTargetChunks);
    chunk_begin_.push_back(0);
    std::size_t in_chunk = 0;
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      in_chunk += plots_[t].size();
      if (in_chunk >= per_chunk && t + 1 < tracks_.size()) {
        chunk_begin_.push_back(t + 1);
        in_chunk = 0;
      }
    }
    chunk_begin_.push_back(tracks_.size());
    chunks_.resize(chunk_begin_.size() - 1);
    total_plots_ = total;
  }

  int num_chunks() const { return static_cast<int>(chunks_.size()); }

  void for_each_chunk(const std::function<void(int chunk, std::size_t t)>& job) {
    pool_.run(num_chunks(), [&](int c) {
      for (std::size_t t = chunk_begin_[static_cast<std::size_t>(c)]; t < chunk_begin_[static_cast<std::size_t>(c) + 1]; ++t)
        job(c, t);
    });
  }

  // ---- linearisation: every target's normal equations and the bias blocks ---------------------
  // One pass at the biases `bias` and each target's parameters params(t), into `n`; returns the cost.
  template <class Params>
  double linearise(Normals& n, const std::vector<std::array<double, kC>>& bias, const Params& params) {
    n.att.resize(tracks_.size());
    n.atb.resize(tracks_.size());
    n.gt.resize(tracks_.size());
    n.cost_of.resize(tracks_.size());
    n.chunks.resize(chunks_.size());
    pool_.run(num_chunks(), [&](int c) { linearise_chunk(n, c, bias, params); });
    return add_chunks(n);
  }

  template <class Params>
  void linearise_chunk(Normals& n, int chunk, const std::vector<std::array<double, kC>>& bias, const Params& params) {
    PassSums& c = n.chunks[static_cast<std::size_t>(chunk)];
    c.cost = 0.0;
    c.bb.assign(static_cast<std::size_t>(S_), Eigen::Matrix<double, kC, kC>::Zero());
    c.gb.assign(static_cast<std::size_t>(S_), Eigen::Matrix<double, kC, 1>::Zero());
    c.max_gradient = 0.0;
    for (std::size_t t = chunk_begin_[static_cast<std::size_t>(chunk)]; t < chunk_begin_[static_cast<std::size_t>(chunk) + 1]; ++t)
      n.cost_of[t] = linearise_target(n.att[t], n.atb[t], n.gt[t], &c, t, params(t), bias);
  }

  // The chunks' sums, in order, into n's bias blocks; returns the cost.
  double add_chunks(Normals& n) const {
    n.bb.assign(static_cast<std::size_t>(S_), Eigen::Matrix<double, kC, kC>::Zero());
    n.gb.assign(static_cast<std::size_t>(S_), Eigen::Matrix<double, kC, 1>::Zero());
    double cost = 0.0;
    n.max_gradient = 0.0;
    for (const PassSums& c : n.chunks) {
      cost += c.cost;
      n.max_gradient = std::max(n.max_gradient, c.max_gradient);
      for (int s = 0; s < S_; ++s) {
        n.bb[static_cast<std::size_t>(s)] += c.bb[static_cast<std::size_t>(s)];
        n.gb[static_cast<std::size_t>(s)] += c.gb[static_cast<std::size_t>(s)];
      }
    }
    for (int k = 0; k < P_; ++k) {
      const auto& par = layout_.parameter(k);
      const double g = n.gb[static_cast<std::size_t>(par.sensor)](static_cast<int>(par.component));
      n.max_gradient = std::max(n.max_gradient, std::abs(g));
    }
    return cost;
  }

  // Target t's normal equations at (params, bias) into att, atb, gt and, when c is given, its bias
  // blocks and gradient into c; returns its cost.
  double linearise_target(BandedSpd& att, Eigen::MatrixXd& atb, Eigen::VectorXd& gt, PassSums* c, std::size_t t,
                          const double* params, const std::vector<std::array<double, kC>>& bias) const {
    const TargetSystem& sys = systems_[t];
    const TrajectoryModel& model = tracks_[t].model;
    const int p = model.num_parameters(), d = model.dimension, dim = data_.dimension;
    const int k = static_cast<int>(sys.sensors.size());
    att.reset(p, model.support() * d);
    atb.setZero(p, kC * k);
    gt.setZero(p);
    double cost = 0.0;
    RawPlotLinearisation lin;
    for (int j : plots_[t]) {
      const Plot& plot = data_.plots[static_cast<std::size_t>(j)];
      const auto s = static_cast<std::size_t>(plot.sensor);
      linearise_raw_plot(problem_.placements()[s], dim, plot, data_.sensors[s].sigma, model, params, bias[s].data(), &lin);
      const LossValue l = loss_at(o_, lin.residual.squaredNorm());
      cost += 0.5 * l.rho;
      const int slot = static_cast<int>(std::lower_bound(sys.sensors.begin(), sys.sensors.end(), plot.sensor) -
                                        sys.sensors.begin());
      const int off = lin.first_point * d;
      with_point_products(lin, d, l.weight, [&](const auto& pp) {
        constexpr int W = std::decay_t<decltype(pp)>::W;
        att.add_block(off, pp.information(), W);
        atb.template block<W, kC>(off, kC * slot) += pp.rows(lin.d_bias);
        gt.template segment<W>(off) += pp.rows(lin.residual);
      });
      if (!c) continue;
      c->cost += 0.5 * l.rho;
      c->bb[s].noalias() += l.weight * lin.d_bias.transpose().lazyProduct(lin.d_bias);
      c->gb[s].noalias() += l.weight * lin.d_bias.transpose().lazyProduct(lin.residual);
    }
    if (c && p > 0) c->max_gradient = std::max(c->max_gradient, gt.cwiseAbs().maxCoeff());
    return cost;
  }

  // ---- the spoilt targets of a trial ----------------------------------------------------------
  // A trial the acceptance test would reject: its cost once every target that spoils it
  // (kSpoiltFraction) has been re-fitted at the trial's biases. The trial point is then the step's
  // biases with, for those targets, a better trajectory than the step's. The acceptance test still
  // compares the decrease with the step's model, so the solve stays a descent; an accepted trial is
  // never touched. The re-fits' passes over those targets' plots and the chunks linearised again
  // are counted as evaluations by the plots they touch, rounded up.
  double refit_spoilt_targets(double model_decrease, long limit, Summary& sum, double trial_cost) {
    const double threshold = std::max(kSpoiltFloor, kSpoiltFraction * std::max(0.0, model_decrease));
    std::vector<std::size_t> spoilt;
    for (std::size_t t = 0; t < tracks_.size(); ++t)
      if (!(trial_.cost_of[t] - point_.cost_of[t] <= threshold) && !plots_[t].empty()) spoilt.push_back(t);
    if (spoilt.empty()) return trial_cost;
    // The most the round can touch: every re-fit's passes and every chunk holding a spoilt target.
    std::vector<char> dirty(chunks_.size(), 0);
    std::size_t most = 0;
    for (std::size_t t : spoilt) {
      most += kRefitPasses * plots_[t].size();
      dirty[chunk_of(t)] = 1;
    }
    for (std::size_t c = 0; c < dirty.size(); ++c) most += dirty[c] ? chunk_plots(c) : 0;
    if (problem_.evaluations() + passes_for(most) > limit) return trial_cost;
    std::vector<int> passes(spoilt.size(), 0);
    pool_.run(static_cast<int>(spoilt.size()), [&](int i) {
      passes[static_cast<std::size_t>(i)] = refit_at_trial_biases(spoilt[static_cast<std::size_t>(i)]);
    });
    std::fill(dirty.begin(), dirty.end(), 0);
    std::size_t touched = 0;
    for (std::size_t i = 0; i < spoilt.size(); ++i) {
      touched += static_cast<std::size_t>(std::abs(passes[i])) * plots_[spoilt[i]].size();
      if (passes[i] <= 0) continue;
      dirty[chunk_of(spoilt[i])] = 1;
      ++sum.refitted_targets;
    }
    pool_.run(num_chunks(), [&](int c) {
      if (dirty[static_cast<std::size_t>(c)])
        linearise_chunk(trial_, c, trial_bias_, [&](std::size_t t) { return systems_[t].trial.data(); });
    });
    for (std::size_t c = 0; c < dirty.size(); ++c) touched += dirty[c] ? chunk_plots(c) : 0;
    const long counted = passes_for(touched);
    problem_.count_evaluations(counted);
    sum.passes += counted;
    return add_chunks(trial_);
  }

  // Passes over every plot that `plots` plot linearisations make, rounded up.
  long passes_for(std::size_t plots) const {
    return static_cast<long>((plots + total_plots_ - 1) / std::max<std::size_t>(1, total_plots_));
  }

  std::size_t chunk_plots(std::size_t c) const {
    std::size_t n = 0;
    for (std::size_t t = chunk_begin_[c]; t < chunk_begin_[c + 1]; ++t) n += plots_[t].size();
    return n;
  }

  std::size_t chunk_of(std::size_t t) const {
    return static_cast<std::size_t>(std::upper_bound(chunk_begin_.begin(), chunk_begin_.end(), t) - chunk_begin_.begin()) - 1;
  }

  // Levenberg–Marquardt on target t's trajectory alone, the biases held at the trial's, from the
  // better of its current parameters and the step's. Where it finds parameters of lower cost than
  // the step's, they become the target's trial. Returns the passes it made over the target's plots,
  // negated when it found none.
  int refit_at_trial_biases(std::size_t t) {
    TargetSystem& sys = systems_[t];
    BandedSpd att;
    Eigen::MatrixXd atb;
    Eigen::VectorXd gt;
    std::vector<double> best = tracks_[t].params;
    double best_cost = linearise_target(att, atb, gt, nullptr, t, best.data(), trial_bias_);
    int passes = 1;
    const double step_cost = trial_.cost_of[t];
    if (!(best_cost < step_cost)) {
      if (!std::isfinite(step_cost)) return -passes;
      best = sys.trial;
      best_cost = step_cost;
      att = trial_.att[t];
      gt = trial_.gt[t];
    }
    double damping = 1e-4;
    BandedSpd m;
    while (passes < kRefitPasses) {
      damped_factor(att, damping, m);
      Eigen::VectorXd step = gt;
      m.solve_in_place(step);
      std::vector<double> next = best;
      for (int i = 0; i < m.size(); ++i) next[static_cast<std::size_t>(i)] -= step[i];
      BandedSpd next_att;
      Eigen::VectorXd next_gt;
      const double next_cost = linearise_target(next_att, atb, next_gt, nullptr, t, next.data(), trial_bias_);
      ++passes;
      if (next_cost < best_cost) {
        const bool small = best_cost - next_cost <= 1e-6 * best_cost;
        best = std::move(next);
        best_cost = next_cost;
        att = std::move(next_att);
        gt = std::move(next_gt);
        damping = std::max(1e-12, damping / 10.0);
        if (small) break;
      } else {
        damping *= 10.0;
      }
    }
    if (!(best_cost < step_cost)) return -passes;
    sys.trial = std::move(best);
    return passes;
  }

 public:
  // The plain-Gaussian J_b at the current point (Summary::information); empty with a robust loss.
  Eigen::MatrixXd information_at_point() {
    if (o_.loss != Loss::kNone) return {};
    for (ChunkSums& c : chunks_) c.s.setZero(P_, P_);
    for_each_chunk([&](int c, std::size_t t) { marginalise_target(chunks_[static_cast<std::size_t>(c)], t); });
    Eigen::MatrixXd J = bias_block();
    for (const ChunkSums& c : chunks_) J += c.s;
    return 0.5 * (J + J.transpose());
  }

 private:
  // Σ EᵀE over the layout's free components (the sensors' blocks, nothing between sensors).
  Eigen::MatrixXd bias_block() const {
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(P_, P_);
    for (int a = 0; a < P_; ++a) {
      const auto& pa = layout_.parameter(a);
      const auto s = static_cast<std::size_t>(pa.sensor);
      for (int b = 0; b < P_; ++b) {
        const auto& pb = layout_.parameter(b);
        if (pb.sensor == pa.sensor) S(a, b) = point_.bb[s](static_cast<int>(pa.component), static_cast<int>(pb.component));
      }
    }
    return S;
  }

  // −A_bt A_tt⁻¹ A_tb of one target into c.s, undamped: A_tt Jacobi-scaled with a relative ridge of
  // 1e-12, as raw_plot_information does, so that a direction no plot determines carries no information.
  void marginalise_target(ChunkSums& c, std::size_t t) const {
    const TargetSystem& sys = systems_[t];
    const BandedSpd& att = point_.att[t];
    const int p = att.size();
    if (p == 0) return;
    Eigen::VectorXd sc(p);
    for (int i = 0; i < p; ++i) sc[i] = att.lower(i, i) > 0.0 ? 1.0 / std::sqrt(att.lower(i, i)) : 1.0;
    BandedSpd f = att;
    f.scale(sc);
    f.add_to_diagonal(1e-12);
    f.factor();
    const Eigen::MatrixXd bs = sc.asDiagonal() * point_.atb[t];
    Eigen::MatrixXd x = bs;
    f.solve_columns_in_place(x);
    subtract_scattered(c.s, sys, bs.transpose() * x);
  }

  // s −= sub over the free columns of the target's sensors.
  void subtract_scattered(Eigen::MatrixXd& s, const TargetSystem& sys, const Eigen::MatrixXd& sub) const {
    const int n = static_cast<int>(sub.rows());
    for (int a = 0; a < n; ++a) {
      const int ca = column(sys, a);
      if (ca < 0) continue;
      for (int b = 0; b < n; ++b)
        if (const int cb = column(sys, b); cb >= 0) s(ca, cb) -= sub(a, b);
    }
  }

  // ---- the damped step ------------------------------------------------------------------------
  Step propose(double damping) {
    for (ChunkSums& c : chunks_) {
      c.s.setZero(P_, P_);
      c.r.setZero(P_);
      c.finite = true;
    }
    for_each_chunk([&](int c, std::size_t t) { eliminate_target(chunks_[static_cast<std::size_t>(c)], t, damping); });
    Eigen::MatrixXd S = bias_block();
    Eigen::VectorXd r = Eigen::VectorXd::Zero(P_), diag = Eigen::VectorXd::Zero(P_);
    for (int a = 0; a < P_; ++a) {
      const auto& pa = layout_.parameter(a);
      r[a] = point_.gb[static_cast<std::size_t>(pa.sensor)](static_cast<int>(pa.component));
    }
    for (const ChunkSums& c : chunks_) {
      S += c.s;
      r += c.r;
    }
    // The biases are damped on the scale of their reduced system: what the plots say about them
    // once the trajectories are eliminated is a small part of Σ EᵀE, and damping by the latter
    // would hold every step back.
    for (int a = 0; a < P_; ++a) diag[a] = damping_of(S(a, a)) * damping;
    S.diagonal() += diag;
    Step step;
    bias_step_ = Eigen::VectorXd::Zero(P_);
    if (P_ > 0) bias_step_ = -S.ldlt().solve(r);
    if (!bias_step_.allFinite()) {
      step.finite = false;
      return step;
    }
    // δbᵀ(S − D/μ)δb: the step in the metric of the undamped reduced system.
    step.bias_sigma2 = bias_step_.dot(S * bias_step_) - bias_step_.dot(diag.cwiseProduct(bias_step_));
    step.undamped = damping <= kUndampedBelow;
    for (ChunkSums& c : chunks_) c.g_dot_step = c.damped_step = c.step_norm2 = c.x_norm2 = 0.0;
    for_each_chunk([&](int c, std::size_t t) { back_substitute(chunks_[static_cast<std::size_t>(c)], t, damping); });
    double g_dot = 0.0, damped = 0.0;
    for (int a = 0; a < P_; ++a) {
      const auto& pa = layout_.parameter(a);
      g_dot += point_.gb[static_cast<std::size_t>(pa.sensor)](static_cast<int>(pa.component)) * bias_step_[a];
      damped += diag[a] * bias_step_[a] * bias_step_[a];
      step.step_norm2 += bias_step_[a] * bias_step_[a];
      const double x = bias_[static_cast<std::size_t>(pa.sensor)][static_cast<std::size_t>(pa.component)];
      step.x_norm2 += x * x;
    }
    for (const ChunkSums& c : chunks_) {
      g_dot += c.g_dot_step;
      damped += c.damped_step;
      step.step_norm2 += c.step_norm2;
      step.x_norm2 += c.x_norm2;
      step.finite = step.finite && c.finite;
    }
    // m(δ) = cost + gᵀδ + ½δᵀAδ with (A + D/μ)δ = −g: the predicted decrease −gᵀδ − ½δᵀAδ equals
    // ½(−gᵀδ + δᵀ(D/μ)δ).
    step.model_decrease = 0.5 * (-g_dot + damped);
    return step;
  }

  // The bias columns of slot a, component c, in the layout (−1 for a fixed component).
  int column(const TargetSystem& sys, int col) const {
    return layout_.index_of(sys.sensors[static_cast<std::size_t>(col / kC)], static_cast<BiasComponent>(col % kC));
  }

  void eliminate_target(ChunkSums& c, std::size_t t, double damping) {
    TargetSystem& sys = systems_[t];
    const BandedSpd& att = point_.att[t];
    const Eigen::MatrixXd& atb = point_.atb[t];
    const int p = att.size();
    if (p == 0) return;
    damped_factor(att, damping, sys.factor);
    sys.y = atb;
    sys.factor.solve_columns_in_place(sys.y);
    sys.z = point_.gt[t];
    sys.factor.solve_in_place(sys.z);
    const Eigen::VectorXd rsub = atb.transpose() * sys.z;
    for (int a = 0; a < static_cast<int>(rsub.size()); ++a)
      if (const int ca = column(sys, a); ca >= 0) c.r[ca] -= rsub[a];
    subtract_scattered(c.s, sys, atb.transpose() * sys.y);
  }

  void back_substitute(ChunkSums& c, std::size_t t, double damping) {
    TargetSystem& sys = systems_[t];
    const TargetTrajectory& tr = tracks_[t];
    const BandedSpd& att = point_.att[t];
    const int p = att.size();
    sys.trial = tr.params;
    if (p == 0) return;
    Eigen::VectorXd db = Eigen::VectorXd::Zero(point_.atb[t].cols());
    for (int a = 0; a < db.size(); ++a)
      if (const int ca = column(sys, a); ca >= 0) db[a] = bias_step_[ca];
    sys.step = -(sys.z + sys.y * db);
    if (!sys.step.allFinite()) c.finite = false;
    for (int i = 0; i < p; ++i) {
      const double s = sys.step[i];
      c.g_dot_step += point_.gt[t][i] * s;
      c.damped_step += damping_of(att.lower(i, i)) * damping * s * s;
      c.step_norm2 += s * s;
      const double x = tr.params[static_cast<std::size_t>(i)];
      c.x_norm2 += x * x;
      sys.trial[static_cast<std::size_t>(i)] = x + s;
    }
  }

  // ---- the trial point ------------------------------------------------------------------------
  std::vector<std::array<double, kC>> trial_biases() const {
    std::vector<std::array<double, kC>> b = bias_;
    for (int a = 0; a < P_; ++a) {
      const auto& pa = layout_.parameter(a);
      double& v = b[static_cast<std::size_t>(pa.sensor)][static_cast<std::size_t>(pa.component)];
      v += bias_step_[a];
      if (pa.bounds.lower < pa.bounds.upper) v = std::clamp(v, pa.bounds.lower, pa.bounds.upper);
    }
    return b;
  }

  void accept_trial() {
    std::swap(point_, trial_);
    bias_ = trial_bias_;
    for (std::size_t t = 0; t < tracks_.size(); ++t)
      if (!systems_[t].trial.empty()) tracks_[t].params = systems_[t].trial;
  }

  const Problem& problem_;
  const Dataset& data_;
  const BiasLayout& layout_;
  const std::vector<std::vector<int>>& plots_;
  std::vector<TargetTrajectory>& tracks_;
  std::vector<std::array<double, kC>>& bias_;
  const Options& o_;
  const int P_, S_;
  std::vector<TargetSystem> systems_;
  std::vector<std::size_t> chunk_begin_;
  std::size_t total_plots_ = 0;
  std::vector<ChunkSums> chunks_;
  Normals point_, trial_;  // the normal equations at the current point and at the trial
  Eigen::VectorXd bias_step_;
  std::vector<std::array<double, kC>> trial_bias_;
  EvaluationPool pool_;
};

}  // namespace

std::vector<std::vector<int>> plots_of_tracks(const Problem& problem, const std::vector<TargetTrajectory>& tracks) {
  const PlotsByTarget& by_target = problem.plots_by_target();
  std::vector<std::vector<int>> out(tracks.size());
  std::unordered_set<int> seen;  // a target's plots go to its first track only
  for (std::size_t t = 0; t < tracks.size(); ++t)
    if (seen.insert(tracks[t].target).second) out[t] = by_target.of(tracks[t].target);
  return out;
}

Summary solve(const Problem& problem, const std::vector<std::vector<int>>& plots,
              std::vector<TargetTrajectory>& tracks, std::vector<std::array<double, 5>>& bias,
              const Options& options, long limit, const std::function<void(double cost)>& on_iteration) {
  Solver solver(problem, plots, tracks, bias, options);
  Summary summary = solver.run(limit, on_iteration);
  if (summary.usable()) summary.information = solver.information_at_point();
  return summary;
}

}  // namespace regbench::raw_plot_lm
