#pragma once
// Shared pieces of the two Kalman methods (`ekf-bias`, methods/src/ekf_bias.cpp, and `askf`,
// methods/src/askf.cpp), exposed for their tests: the Gaussian prior on the biases derived from the
// bounds, and the directions in which a filter's posterior has learnt (almost) nothing.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/problem.hpp"

namespace regbench::kalman {

// How the bounds become a Gaussian prior N(mean, diag(σ²)) on the free biases.
//   kUniform     σ² = (upper − lower)² / 12: the variance of the uniform distribution on the bounds
//                (σ = 289 m and 1.15° for the default ±500 m, ±2°). The default: it claims no more
//                than the bounds do.
//   kThreeSigma  σ = (upper − lower) / 6: the bounds read as ±3σ (σ = 167 m, 0.67°).
// The mean is zero (no bias expected) clamped into the bounds.
enum class PriorKind { kUniform, kThreeSigma };

// Option "prior": "uniform" or "three-sigma" (OptionReader::choice), `fallback` when not given;
// prior_help is its line of `regbench help`.
PriorKind read_prior_kind(OptionReader& options, PriorKind fallback);
std::string prior_help(PriorKind fallback);
// Option "trace": "every" step (true) or "log"-spaced (false), `fallback` when not given; the word of
// a value for the help.
bool read_trace_every(OptionReader& options, bool fallback);
std::string trace_word(bool every);

// A filter's anytime trace: a point after every step (`every`) or at TraceRecorder's log-spaced
// checkpoints, which alone add the final point.
class FilterTrace {
 public:
  explicit FilterTrace(bool every) : every_(every) {}
  void offer(long steps, double value, std::vector<double> params) {
    if (every_)
      points_.push_back({steps, value, std::move(params)});
    else
      recorder_.offer(steps, value, params);
  }
  std::vector<TracePoint> finish(long steps, double value, const std::vector<double>& params) {
    if (every_) return std::move(points_);
    recorder_.finish(steps, value, params);
    return recorder_.take();
  }

 private:
  bool every_;
  std::vector<TracePoint> points_;
  TraceRecorder recorder_;
};

// The message's words for a filter stopped by its budget after part of its `total` units (epochs,
// plots): " (stopped: budget of B evaluations reached; the estimate and covariance are those of these
// UNITS only: a budget of TOTAL evaluations uses them all)".
std::string budget_stop_words(long max_evaluations, const std::string& units, std::size_t total);

struct BiasPrior {
  Eigen::VectorXd mean;   // layout order, interface units
  Eigen::VectorXd sigma;  // prior standard deviations (> 0)
};

// scale multiplies every σ (prior_scale option).
BiasPrior make_bias_prior(const BiasLayout& layout, PriorKind kind, double scale = 1.0);

// The filters' random-walk bias model (the generator's drift, models.md §9; the posterior bound of
// docs/bounds.md §7): between two filter steps Δt seconds apart the bias covariance grows by Q Δt,
// Q diagonal with, for free parameter k of component c,
//     Q_kk = (process_noise · σ0_k)² + walk_c²,
// σ0 the prior σ and walk_c the option walk_range_m, walk_azimuth_deg, walk_elevation_deg,
// walk_gain or walk_clock_s: the walk's σ per √s in interface units, for that component of every
// sensor, or of the sensors `walk_sensors` names ("A,B"; a filter need not know which radar
// drifts). All zero (the default): constant biases.
struct BiasWalk {
  double fraction_of_prior = 0.0;                     // process_noise
  std::array<double, kNumBiasComponents> rate = {};  // walk_*, per √s
  std::vector<std::string> sensors;                   // walk_sensors: the ids walk_* applies to (empty: all)
  std::string method;                                 // the filter's name, for the errors

  bool any() const;
  // Q's diagonal, per second, in layout order. InputError naming the option when walk_sensors
  // names no sensor of `sensors`.
  Eigen::VectorXd variance_per_second(const BiasLayout& layout, const BiasPrior& prior,
                                      const std::vector<Sensor>& sensors) const;
  // The model stated for Result::message ("" for constant biases).
  std::string describe(const BiasLayout& layout, const BiasPrior& prior, const std::vector<Sensor>& sensors) const;
};
// `method` names the filter in the errors of walk_sensors.
BiasWalk read_bias_walk(OptionReader& options, const std::string& method);
std::string bias_walk_help();  // the options' lines of `regbench help`

// A direction of parameter space along which the posterior variance is still a large fraction of the
// prior's: the data said (almost) nothing there (docs/bounds.md §1: an unobservable direction keeps its
// prior uncertainty in a filter).
struct UnresolvedDirection {
  Eigen::VectorXd vector;      // unit vector in parameter space (layout order)
  double variance_ratio = 0.0; // posterior / prior variance along it, in prior-whitened coordinates
  std::string words;           // describe_direction()
};

// Eigen-decomposes W = D⁻¹ P D⁻¹ (D = diag(prior σ)); every eigenvalue ≥ min_ratio is a direction
// the data did not resolve. The returned vectors are a sparse basis of that eigenspace (row-reduced,
// mapped back by D), described in words, ordered as the row reduction leaves them.
std::vector<UnresolvedDirection> unresolved_directions(const Problem& problem,
                                                       const BiasPrior& prior,
                                                       const Eigen::MatrixXd& posterior,
                                                       double min_ratio = 0.5);

// What a filter with this prior promises on noise-free data (Method::stated_resolution). A Bayesian
// filter returns the posterior mean, not the truth: linearised, its noise-free error is
// −C·P0⁻¹·(truth − prior mean), C = (J_b + P0⁻¹)⁻¹ the posterior covariance and J_b the bias Fisher
// information (analyse_observability at zero bias); in prior-whitened coordinates the fraction
// 1/(1 + λ_i) of the offset survives along each eigenvector of the whitened information, and all of
// it along directions with λ_i < 1e-4 λ_max (nearly unobservable: the linearised picture does not
// hold there). Over every truth within the bounds that is at most
// Σ_j |shrink_kj| · max(|lower_j − mean_j|, |upper_j − mean_j|) for parameter k. The promise is the
// exact solvers' default resolution plus `factor` times that worst case (factor > 1 covers the
// linearisation and, for askf, the difference between its own information and J_b's). Where a
// direction is unobservable the promise is about the half-range of the bounds: nothing is promised.
std::vector<double> prior_shrinkage_resolution(const Problem& problem, const BiasPrior& prior,
                                               const std::vector<double>& base, double factor);

// NaN ("unknown") in the rows and columns of the parameters of every sensor whose `observed` entry
// is 0: a filter keeps its prior there, which is no knowledge of that sensor (RESULT.json's σ is
// null for it, as for every method). observed: one entry per sensor.
void forget_unobserved_sensors(const Problem& problem, const std::vector<char>& observed,
                               Eigen::MatrixXd& covariance);

// One line for Result::message: "unresolved by the data (posterior/prior variance ≥ 0.5): ...".
std::string describe_unresolved(const std::vector<UnresolvedDirection>& directions);

}  // namespace regbench::kalman
