// `ekf-bias`: a sequential (iterated) extended Kalman filter over the bias vector alone, on the
// aligned epochs — the bias-only registration filter of Nabaa & Bishop (1999, "Solution to a
// multisensor tracking problem with sensor registration errors", IEEE T-AES 35(1)) and Helmick &
// Rice (1993, "Removal of alignment errors in an integrated system of two 3-D sensors", IEEE T-AES
// 29(4)), in which the measurement is the difference of two sensors' corrected positions of one
// target, so the target itself never enters the state.
//
// State: b, the free biases in BiasLayout order (interface units m, °, 1, s). Constant: no process
// noise by default; `process_noise` and `walk_*` add a random walk, P += Q Δt before each epoch
// (kalman.hpp BiasWalk: Q from a fraction of the prior σ and per-component rates per √s; Δt the
// time since the previous epoch in seconds).
//
// Prior (see kalman.hpp): b ~ N(0 clamped into the bounds, diag σ0²), σ0² = range²/12 (the uniform
// variance of the bounds) by default or (range/6)² (`prior = three-sigma`); `prior_scale` scales σ0.
//
// Order: all aligned epochs sorted by their time (stable, so the epochs of one time stamp keep the
// alignment's order: window, then owner sensor).
//
// Measurement at epoch k with sensors S_k present: one sensor ρ ∈ S_k is the pivot (a reference
// sensor if one is present, else the first present in dataset order), and
//     y_k = [p_i(b_i) − p_ρ(b_ρ)]_{i ∈ S_k \ ρ} = 0 + v_k,
// p_i the corrected common-frame point of sensor i (Problem::corrected_point: the measurement — the
// spline at t + b_t when the clock offset is free — corrected by b_i and placed in the common frame);
// d = 2 rows per pair in 2-D (east, north), 3 in 3-D. Differences against one pivot carry all the
// information of the epoch: the other pairs are linear combinations of these (an all-pairs stack with
// its exact covariance is singular), and eliminating the target position by differencing gives, to
// first order, exactly the Schur-complement information of docs/bounds.md §2.
// H_k = ∂y/∂b from the per-sensor Jacobian ∂p_i/∂b_i of the core (point_jacobian.hpp).
// Since p_i depends on the measurement z_i = (r, θ, φ) only through z_i − b_i (range through
// (r − b_r)/(1 + g)), ∂p_i/∂z_i = −∂p_i/∂(b_r, b_θ, b_φ) (per degree), and the noise covariance is
//     R_k = G_k Σ G_kᵀ / w_k,   G_k = ∂y/∂[z_i]_{i∈S_k},   Σ = blockdiag_i diag(σ_r², σ_θ², σ_φ²),
// which correlates the pairs through the shared pivot. w_k = 1/|S_k| is the alignment's information
// weight: aligned epochs are interpolated onto every sensor's nodes, so each raw plot enters |S_k|
// epochs; dividing R by w_k counts every plot once and keeps the filter from being overconfident
// (`inflate = false` turns it off; then P is too small by about that factor).
//
// Update (iterated EKF, Bell & Cathey 1993): with b⁻, P⁻ the state before the epoch, iterate
//     H_j, R_j at b_j;  S = H_j P⁻ H_jᵀ + R_j;  K = P⁻ H_jᵀ S⁻¹;  b_{j+1} = b⁻ + K (0 − y(b_j) − H_j (b⁻ − b_j))
// from b_0 = b⁻, `iterations` times (1 = the plain EKF) or until the step is below 1e-9 prior σ;
// then P = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ (Joseph form) with the last linearisation.
//
// Output: params = the final estimate clamped into the bounds (the covariance is the filter's, not
// adjusted by the clamp), covariance = the final P, objective = the mean normalised innovation
// squared per degree of freedom over the processed epochs (≈ 1 for a consistent filter; the NIS of
// each epoch is taken at the first linearisation, b_0 = b⁻, against H P⁻ Hᵀ + G Σ Gᵀ, i.e. the
// epoch's own noise without the information-weight inflation). The message names the directions in
// which the posterior variance is still ≥ half the prior's: unobservable or very weak directions,
// where the filter has kept its prior (e.g. the common range offset and common rotation of two
// co-located radars).
// Stated resolution: a Bayesian filter returns the posterior mean, which on noise-free data is the
// truth shrunk towards the prior mean by about C·P0⁻¹·truth (C the posterior covariance): with the
// default prior and the conformance problem that is 7–10 cm in range and 6e-5° in azimuth, more
// than an exact solver's 5 cm. stated_resolution() therefore promises the default resolution plus
// 1.5 × the worst case of that shrinkage over the bounds, computed from the problem's Fisher
// information (kalman::prior_shrinkage_resolution); a wider prior (prior_scale) shrinks it as 1/s².
// Trace: TracePoint{evaluations = epochs processed, objective = running mean NIS per dof,
// params = the estimate (clamped)} after every epoch (`trace = every`, the default: one small vector
// per epoch) or at the log-spaced checkpoints of TraceRecorder (`trace = log`).
// Evaluations: one per epoch processed (each is one evaluation of the measurement model and its
// Jacobian at up to `iterations` linearisation points). When the budget is smaller than the number
// of epochs the filter stops there and says so.
#include "regbench/methods/kalman.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <cmath>
#include <numeric>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/point_jacobian.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/row_reduce.hpp"
#include "regbench/methods/stopwatch.hpp"

namespace regbench::kalman {

// ---------------------------------------------------------------------------------------------
// Shared with askf.cpp (declared in kalman.hpp).

namespace {

// The words of options "prior" and "trace". Functions' statics: askf's help asks for them while
// its own file's registrations are initialised, which may come before this file's.
const std::vector<std::pair<std::string, PriorKind>>& prior_words() {
  static const std::vector<std::pair<std::string, PriorKind>> words = {{"uniform", PriorKind::kUniform},
                                                                       {"three-sigma", PriorKind::kThreeSigma}};
  return words;
}

const std::vector<std::pair<std::string, bool>>& trace_words() {
  static const std::vector<std::pair<std::string, bool>> words = {{"every", true}, {"log", false}};
  return words;
}

}  // namespace

PriorKind read_prior_kind(OptionReader& options, PriorKind fallback) {
  return options.choice("prior", word_for(prior_words(), fallback), prior_words());
}

bool read_trace_every(OptionReader& options, bool fallback) {
  return options.choice("trace", trace_word(fallback), trace_words());
}

std::string trace_word(bool every) { return word_for(trace_words(), every); }

std::string prior_help(PriorKind fallback) {
  return option_line("prior", word_for(prior_words(), fallback),
                     "bias prior from the bounds, 'uniform' sigma = range/sqrt(12) or 'three-sigma' sigma = "
                     "range/6, zero mean");
}

bool BiasWalk::any() const {
  return fraction_of_prior > 0.0 || std::any_of(rate.begin(), rate.end(), [](double r) { return r > 0.0; });
}

Eigen::VectorXd BiasWalk::variance_per_second(const BiasLayout& layout, const BiasPrior& prior,
                                              const std::vector<Sensor>& all) const {
  std::vector<char> walks(all.size(), sensors.empty() ? 1 : 0);
  for (const std::string& id : sensors) {
    const auto it = std::find_if(all.begin(), all.end(), [&](const Sensor& s) { return s.id == id; });
    if (it == all.end()) throw InputError("", 0, method + ".walk_sensors", "no sensor '" + excerpt(id) + "' in the data");
    walks[static_cast<std::size_t>(it - all.begin())] = 1;
  }
  Eigen::VectorXd q(layout.size());
  for (int k = 0; k < layout.size(); ++k) {
    const auto& p = layout.parameter(k);
    const double f = fraction_of_prior * prior.sigma[k];
    const double r = walks[static_cast<std::size_t>(p.sensor)] ? rate[static_cast<std::size_t>(p.component)] : 0.0;
    q[k] = f * f + r * r;
  }
  return q;
}

std::string BiasWalk::describe(const BiasLayout& layout, const BiasPrior& prior, const std::vector<Sensor>& all) const {
  if (!any()) return "";
  std::ostringstream msg;
  const bool rates = std::any_of(rate.begin(), rate.end(), [](double r) { return r > 0.0; });
  msg << "bias model: random walk, sigma per sqrt(s) ";
  if (!rates) msg << fraction_of_prior << " x prior sigma ";
  msg << "(";
  const Eigen::VectorXd q = variance_per_second(layout, prior, all);
  for (int c = 0; c < layout.size(); ++c) msg << (c ? ", " : "") << layout.parameter(c).name << " " << std::sqrt(q[c]);
  msg << ")";
  return msg.str();
}

BiasWalk read_bias_walk(OptionReader& options, const std::string& method) {
  BiasWalk w;
  w.method = method;
  w.fraction_of_prior = options.number("process_noise", 0.0, 0.0, 1e3);
  const char* keys[kNumBiasComponents] = {"walk_range_m", "walk_azimuth_deg", "walk_elevation_deg", "walk_gain",
                                          "walk_clock_s"};
  for (int c = 0; c < kNumBiasComponents; ++c) w.rate[static_cast<std::size_t>(c)] = options.number(keys[c], 0.0, 0.0, 1e6);
  std::stringstream ids(options.text("walk_sensors", ""));
  for (std::string id; std::getline(ids, id, ',');) {
    if (id.empty()) throw InputError("", 0, method + ".walk_sensors", "an empty sensor id (give ids as A,B)");
    w.sensors.push_back(id);
  }
  return w;
}

std::string bias_walk_help() {
  return "process_noise (0): random walk on the biases, sigma per sqrt(s) as a fraction of the "
         "prior sigma\n"
         "walk_range_m, walk_azimuth_deg, walk_elevation_deg, walk_gain, walk_clock_s (0): random walk "
         "of that component, sigma per sqrt(s) in its unit (the generator's drift_rate); added to "
         "process_noise's variance\n"
         "walk_sensors (all): the sensor ids, comma-separated, whose components walk_* applies to\n";
}

BiasPrior make_bias_prior(const BiasLayout& layout, PriorKind kind, double scale) {
  const int P = layout.size();
  BiasPrior prior;
  prior.mean = Eigen::VectorXd::Zero(P);
  prior.sigma = Eigen::VectorXd::Zero(P);
  for (int k = 0; k < P; ++k) {
    const Bounds& b = layout.parameter(k).bounds;
    const double range = b.upper - b.lower;
    double sigma = kind == PriorKind::kUniform ? range / std::sqrt(12.0) : range / 6.0;
    sigma *= scale;
    // Degenerate bounds (lower == upper) pin the parameter: a tiny positive σ keeps P invertible.
    if (!(sigma > 0.0)) sigma = 1e-12 * std::max(1.0, std::abs(b.lower));
    prior.sigma[k] = sigma;
    prior.mean[k] = std::clamp(0.0, b.lower, b.upper);
  }
  return prior;
}

std::string budget_stop_words(long max_evaluations, const std::string& units, std::size_t total) {
  std::ostringstream s;
  s << " (stopped: budget of " << max_evaluations << " evaluations reached; the estimate and covariance are "
    << "those of these " << units << " only: a budget of " << total << " evaluations uses them all)";
  return s.str();
}

void forget_unobserved_sensors(const Problem& problem, const std::vector<char>& observed,
                               Eigen::MatrixXd& covariance) {
  const BiasLayout& layout = problem.layout();
  for (int k = 0; k < layout.size(); ++k)
    if (!observed[static_cast<std::size_t>(layout.parameter(k).sensor)]) {
      covariance.row(k).setConstant(std::numeric_limits<double>::quiet_NaN());
      covariance.col(k).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
}

std::vector<UnresolvedDirection> unresolved_directions(const Problem& problem,
                                                       const BiasPrior& prior,
                                                       const Eigen::MatrixXd& posterior,
                                                       double min_ratio) {
  std::vector<UnresolvedDirection> out;
  const int P = static_cast<int>(prior.sigma.size());
  if (P == 0 || posterior.rows() != P) return out;
  const Eigen::VectorXd inv = prior.sigma.cwiseInverse();
  const Eigen::MatrixXd W = inv.asDiagonal() * posterior * inv.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (W + W.transpose()));
  std::vector<int> idx;
  for (int k = 0; k < P; ++k)
    if (eig.eigenvalues()[k] >= min_ratio) idx.push_back(k);
  if (idx.empty()) return out;
  // A sparse basis of the eigenspace: row reduction in prior-whitened coordinates (so that metres
  // and degrees weigh alike), then mapped back to parameter space by D.
  Eigen::MatrixXd Nw(static_cast<int>(idx.size()), P);
  for (std::size_t r = 0; r < idx.size(); ++r)
    Nw.row(static_cast<int>(r)) = eig.eigenvectors().col(idx[r]).transpose();
  row_reduce(Nw);
  for (int r = 0; r < Nw.rows(); ++r) {
    const Eigen::VectorXd v = prior.sigma.asDiagonal() * Nw.row(r).transpose();
    if (!(v.norm() > 0.0)) continue;
    UnresolvedDirection d;
    d.vector = v.normalized();
    const Eigen::VectorXd u = Nw.row(r).transpose().normalized();
    d.variance_ratio = u.dot(W * u);
    d.words = describe_direction(problem.layout(), problem.sensors(), d.vector);
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<double> prior_shrinkage_resolution(const Problem& problem, const BiasPrior& prior,
                                               const std::vector<double>& base, double factor) {
  const int P = problem.num_parameters();
  std::vector<double> res = base;
  if (P == 0) return res;
  const Observability obs = analyse_observability(problem, Biases(problem.num_sensors()));
  // In prior-whitened coordinates (D = diag σ0) the data information is D J_b D with eigenpairs
  // (λ_i, u_i), and the posterior mean keeps the fraction 1/(1 + λ_i) of the prior mean's offset
  // along u_i. Directions whose information is below 1e-4 of the strongest (the observability
  // analysis's weak ratio) are nearly unobservable: there the linearised picture does not hold (a
  // filter may wander along the valley), so nothing is promised (fraction 1).
  const Eigen::MatrixXd Jw = prior.sigma.asDiagonal() * obs.fisher * prior.sigma.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (Jw + Jw.transpose()));
  const double lmax = std::max(eig.eigenvalues().maxCoeff(), 0.0);
  Eigen::VectorXd keep(P);
  for (int i = 0; i < P; ++i) {
    const double l = std::max(eig.eigenvalues()[i], 0.0);
    keep[i] = l < 1e-4 * lmax ? 1.0 : 1.0 / (1.0 + l);
  }
  const Eigen::MatrixXd Sw = eig.eigenvectors() * keep.asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::MatrixXd shrink =
      prior.sigma.asDiagonal() * Sw * prior.sigma.cwiseInverse().asDiagonal();
  for (int k = 0; k < P; ++k) {
    double worst = 0.0;
    for (int j = 0; j < P; ++j) {
      const Bounds& b = problem.layout().parameter(j).bounds;
      const double reach = std::max(std::abs(b.lower - prior.mean[j]), std::abs(b.upper - prior.mean[j]));
      worst += std::abs(shrink(k, j)) * reach;
    }
    res[static_cast<std::size_t>(k)] += factor * worst;
  }
  return res;
}

std::string describe_unresolved(const std::vector<UnresolvedDirection>& directions) {
  if (directions.empty()) return "";
  std::ostringstream os;
  os.precision(3);
  os << "not resolved by the data (posterior/prior variance >= 0.5): ";
  for (std::size_t i = 0; i < directions.size(); ++i) {
    if (i > 0) os << "; ";
    os << directions[i].words << " (ratio " << directions[i].variance_ratio << ")";
  }
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// ekf-bias

namespace {

struct EkfOptions {
  PriorKind prior = PriorKind::kUniform;
  double prior_scale = 1.0;
  int iterations = 3;
  bool inflate = true;
  BiasWalk walk;  // process_noise and walk_*
  bool trace_every = true;
};

// The filter's state between epochs and what it has counted.
struct FilterState {
  Eigen::VectorXd x;   // estimate
  Eigen::MatrixXd Pm;  // covariance
  double nis_sum = 0.0;
  long dof_sum = 0;
  long processed = 0;
  long skipped = 0;
  double mean_nis() const {
    return dof_sum > 0 ? nis_sum / static_cast<double>(dof_sum) : std::numeric_limits<double>::quiet_NaN();
  }
};

// One epoch's measurement y = [p_i − p_pivot] (i ≠ pivot) linearised at b: y(b), H = ∂y/∂x and
// G = ∂y/∂z (z the measured coordinates of the sensors present, dz per sensor).
struct EpochMeasurement {
  Eigen::VectorXd h;
  Eigen::MatrixXd H, G;
};

EpochMeasurement measure(const Problem& problem, int k, const std::vector<int>& present, int pivot,
                         const Biases& b) {
  const BiasLayout& layout = problem.layout();
  const int d = problem.dimension(), dz = d;
  const int np = static_cast<int>(present.size());
  std::vector<PointJacobian> pj(static_cast<std::size_t>(np));
  int pivot_slot = 0;
  for (int s = 0; s < np; ++s) {
    pj[s] = point_jacobian(problem, present[s], k, b[present[s]]);
    if (present[s] == pivot) pivot_slot = s;
  }
  EpochMeasurement m;
  const int rows = d * (np - 1);
  m.h.resize(rows);
  m.H = Eigen::MatrixXd::Zero(rows, layout.size());
  m.G = Eigen::MatrixXd::Zero(rows, dz * np);
  int row = 0;
  for (int s = 0; s < np; ++s) {
    if (s == pivot_slot) continue;
    const int i = present[s];
    m.h.segment(row, d) = (pj[s].p - pj[pivot_slot].p).head(d);
    for (BiasComponent c : kAllBiasComponents) {
      const int ci = static_cast<int>(c);
      if (const int col = layout.index_of(i, c); col >= 0)
        m.H.block(row, col, d, 1) += pj[s].d_bias.block(0, ci, d, 1);
      if (const int col = layout.index_of(pivot, c); col >= 0)
        m.H.block(row, col, d, 1) -= pj[pivot_slot].d_bias.block(0, ci, d, 1);
    }
    m.G.block(row, dz * s, d, dz) = pj[s].d_meas.block(0, 0, d, dz);
    m.G.block(row, dz * pivot_slot, d, dz) = -pj[pivot_slot].d_meas.block(0, 0, d, dz);
    row += d;
  }
  return m;
}

// The sensors present at epoch k, and the pivot: a reference sensor if present, else the first.
std::vector<int> present_at(const Problem& problem, int k, int* pivot) {
  std::vector<int> present;
  for (int i = 0; i < problem.num_sensors(); ++i)
    if (problem.aligned().sensors[i].present[k] != 0.0) present.push_back(i);
  *pivot = present.empty() ? -1 : present[0];
  for (int i : present)
    if (problem.sensors()[i].reference) {
      *pivot = i;
      break;
    }
  return present;
}

class EkfBias final : public Method {
 public:
  explicit EkfBias(EkfOptions o) : o_(o) {}
  std::string name() const override { return "ekf-bias"; }
  Result solve(const Problem& problem, const Budget& budget, Rng& rng) override;
  // The posterior mean's noise-free error, see kalman.hpp (factor 1.5 for the linearisation).
  std::vector<double> stated_resolution(const Problem& problem) const override {
    return prior_shrinkage_resolution(problem,
                                      make_bias_prior(problem.layout(), o_.prior, o_.prior_scale),
                                      Method::stated_resolution(problem), 1.5);
  }

 private:
  // The iterated update of one epoch (the header comment's equations). False, with the state
  // untouched, when the innovation covariance is not positive definite.
  bool update(const Problem& problem, int k, const std::vector<int>& present, int pivot,
              const Eigen::VectorXd& prior_sigma, FilterState& f) const;
  // The epochs in time order through the filter, one evaluation each, the walk's growth between
  // them, up to `limit` epochs; returns whether the limit stopped it.
  bool filter_epochs(const Problem& problem, const BiasPrior& prior, long limit, FilterState& f,
                     FilterTrace& trace) const;
  EkfOptions o_;
};

bool EkfBias::update(const Problem& problem, int k, const std::vector<int>& present, int pivot,
                     const Eigen::VectorXd& prior_sigma, FilterState& f) const {
  const BiasLayout& layout = problem.layout();
  const int P = layout.size(), dz = problem.dimension();
  const int np = static_cast<int>(present.size());
  Eigen::VectorXd sig2(dz * np);
  for (int s = 0; s < np; ++s) {
    const Sensor& sen = problem.sensors()[present[s]];
    sig2[dz * s] = sen.sigma.range_m * sen.sigma.range_m;
    sig2[dz * s + 1] = sen.sigma.azimuth_deg * sen.sigma.azimuth_deg;
    if (dz == 3) sig2[dz * s + 2] = sen.third_sigma() * sen.third_sigma();
  }
  const double inflation = o_.inflate ? 1.0 / problem.aligned().info_weight[k] : 1.0;
  const Eigen::VectorXd x_prior = f.x;
  Eigen::VectorXd xj = f.x;
  Eigen::MatrixXd K, H, R;
  for (int it = 0; it < std::max(1, o_.iterations); ++it) {
    const EpochMeasurement m = measure(problem, k, present, pivot, layout.to_biases(xj.data()));
    H = m.H;
    R = inflation * (m.G * sig2.asDiagonal() * m.G.transpose());
    const Eigen::MatrixXd PHt = f.Pm * H.transpose();
    Eigen::MatrixXd S = H * PHt + R;
    S = 0.5 * (S + S.transpose());
    Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success) return false;
    K = llt.solve(PHt.transpose()).transpose();
    const Eigen::VectorXd nu = -m.h - H * (x_prior - xj);
    if (it == 0) {
      // NIS against the uninflated noise (one epoch's own statistics): ≈ 1 per dof if consistent.
      Eigen::MatrixXd S1 = S - R + R / inflation;
      S1 = 0.5 * (S1 + S1.transpose());
      Eigen::LLT<Eigen::MatrixXd> llt1(S1);
      f.nis_sum += llt1.info() == Eigen::Success ? nu.dot(llt1.solve(nu)) : nu.dot(llt.solve(nu));
      f.dof_sum += H.rows();
    }
    const Eigen::VectorXd x_next = x_prior + K * nu;
    const double step = ((x_next - xj).array() / prior_sigma.array()).abs().maxCoeff();
    xj = x_next;
    if (step < 1e-9) break;
  }
  f.x = xj;
  const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(P, P) - K * H;
  f.Pm = IKH * f.Pm * IKH.transpose() + K * R * K.transpose();
  f.Pm = 0.5 * (f.Pm + f.Pm.transpose());
  return true;
}

// The aligned epochs in time order (stable: one time stamp keeps the alignment's order).
std::vector<int> epochs_in_time_order(const AlignedData& a) {
  std::vector<int> order(a.time_s.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int i, int j) { return a.time_s[i] < a.time_s[j]; });
  return order;
}

std::vector<double> clamped(const BiasLayout& layout, const Eigen::VectorXd& v) {
  std::vector<double> p(v.data(), v.data() + v.size());
  layout.clamp(p);
  return p;
}

// A sensor present at no aligned epoch keeps its prior: unknown, not the prior's σ.
std::vector<char> sensors_at_some_epoch(const Problem& problem) {
  std::vector<char> observed(static_cast<std::size_t>(problem.num_sensors()), 0);
  for (int i = 0; i < problem.num_sensors(); ++i)
    for (double p : problem.aligned().sensors[static_cast<std::size_t>(i)].present) observed[i] |= p != 0.0;
  return observed;
}

bool EkfBias::filter_epochs(const Problem& problem, const BiasPrior& prior, long limit, FilterState& f,
                            FilterTrace& trace) const {
  const BiasLayout& layout = problem.layout();
  const AlignedData& a = problem.aligned();
  const Eigen::VectorXd walk = o_.walk.variance_per_second(layout, prior, problem.sensors());  // Q's diagonal
  const std::vector<int> order = epochs_in_time_order(a);
  double last_time = order.empty() ? 0.0 : a.time_s[order[0]];
  for (int k : order) {
    if (f.processed >= limit) return true;
    int pivot = -1;
    const std::vector<int> present = present_at(problem, k, &pivot);
    problem.count_evaluations(1);
    ++f.processed;
    if (present.size() < 2 || layout.size() == 0) continue;  // nothing to learn (alignment drops such epochs)
    if (o_.walk.any()) {
      const double dt = std::max(0.0, a.time_s[k] - last_time);
      f.Pm.diagonal() += walk * dt;
    }
    last_time = a.time_s[k];
    if (!update(problem, k, present, pivot, prior.sigma, f)) ++f.skipped;
    trace.offer(f.processed, f.dof_sum > 0 ? f.mean_nis() : 0.0, clamped(layout, f.x));
  }
  return false;
}

Result EkfBias::solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) {
  const Stopwatch clock;
  const long evals0 = problem.evaluations();
  const BiasLayout& layout = problem.layout();
  const int P = layout.size();
  const int M = problem.num_epochs();

  const BiasPrior prior = make_bias_prior(layout, o_.prior, o_.prior_scale);
  FilterState f;
  f.x = prior.mean;
  f.Pm = prior.sigma.array().square().matrix().asDiagonal();
  FilterTrace trace(o_.trace_every);
  const bool stopped_by_budget = filter_epochs(problem, prior, std::max(0L, budget.max_evaluations), f, trace);

  Result result;
  result.trace = trace.finish(f.processed, f.mean_nis(), clamped(layout, f.x));
  result.params = clamped(layout, f.x);
  const bool was_clamped = std::vector<double>(f.x.data(), f.x.data() + f.x.size()) != result.params;
  result.covariance = f.Pm;
  forget_unobserved_sensors(problem, sensors_at_some_epoch(problem), *result.covariance);
  result.objective = f.mean_nis();
  const std::vector<UnresolvedDirection> unresolved = unresolved_directions(problem, prior, f.Pm);
  // The prior makes the filter's own information full rank; whether the data's is, the problem's
  // Fisher information says (a direction it lacks keeps the prior).
  const bool deficient = P > 0 && !analyse_observability(problem, layout.to_biases(result.params)).full_rank;
  result.termination = f.processed == 0    ? Termination::kFailed
                       : stopped_by_budget ? Termination::kBudget
                       : f.skipped > 0     ? Termination::kStalled
                       : deficient         ? Termination::kRankDeficient
                                           : Termination::kConverged;
  std::ostringstream msg;
  msg << "processed " << f.processed << " of " << M << " epochs";
  if (stopped_by_budget) msg << budget_stop_words(budget.max_evaluations, "epochs", static_cast<std::size_t>(M));
  msg << "; mean NIS/dof " << result.objective;
  if (o_.walk.any()) msg << "; " << o_.walk.describe(layout, prior, problem.sensors());  // the bias model, stated
  if (f.skipped > 0) msg << "; " << f.skipped << " epoch(s) skipped: innovation covariance not positive";
  if (was_clamped) msg << "; estimate clamped into the bounds";
  if (!unresolved.empty()) msg << "; " << describe_unresolved(unresolved);
  result.message = msg.str();
  finalise_result(problem, result, evals0, clock.seconds());
  return result;
}

// The options' help, each default taken from EkfOptions.
std::string ekf_options_help() {
  const EkfOptions d;
  return help_lines({prior_help(d.prior), option_line("prior_scale", d.prior_scale, "multiplies the prior sigmas"),
                     option_line("iterations", d.iterations, "iterated-EKF relinearisations per epoch (1 = plain EKF)"),
                     option_line("inflate", d.inflate,
                                 "divide the measurement covariance by the epoch's information weight 1/num_present "
                                 "(interpolated epochs reuse every plot)")}) +
         "\n" + bias_walk_help() +
         option_line("trace", trace_word(d.trace_every), "'every' epoch or 'log'-spaced epochs");
}

std::unique_ptr<Method> make_ekf(const nlohmann::json& options) {
  OptionReader r("ekf-bias", options);
  EkfOptions o;
  o.prior = kalman::read_prior_kind(r, o.prior);
  o.prior_scale = r.number("prior_scale", o.prior_scale, 1e-6, 1e6);
  o.iterations = static_cast<int>(r.integer("iterations", o.iterations, 1, 100));
  o.inflate = r.boolean("inflate", o.inflate);
  o.walk = read_bias_walk(r, "ekf-bias");
  o.trace_every = read_trace_every(r, o.trace_every);
  r.finish();
  return std::make_unique<EkfBias>(o);
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ekf-bias",
    "Bias-only iterated EKF over the aligned epochs in time order (Nabaa & Bishop 1999; Helmick & "
    "Rice 1993): measurement = corrected position differences against one sensor, noise from the "
    "measurement Jacobians, prior from the bounds",
    ekf_options_help(), make_ekf});

}  // namespace regbench::kalman
