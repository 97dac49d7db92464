// `median`: a robust registration estimator (docs/methods.md §8).
//
// The aligned epochs are split into windows of `window` epochs. On each window the biases are
// estimated by a small linearised generalised least squares (the `gls` model of closed_form.cpp
// restricted to the window, relinearised `iterations` times from zero). A gross error in one plot
// spoils the epochs that use it; to keep one bad plot from spoiling its whole window, each window
// fit is followed by a χ² gate: while the largest per-epoch statistic dᵀ Cov⁻¹ d (at the window's
// estimate) exceeds the χ² quantile at the standard-normal level `gate`, that epoch
// is dropped and the window refitted from zero, at most max_drop_fraction of its epochs (gate = 0
// turns the gate off). The answer is the component-wise median of the window estimates whose
// normal equations are full rank: up to half of the windows may be arbitrarily wrong without
// moving it, where one gross outlier moves a least-squares estimate in proportion to its size.
// On a rank-deficient problem every window fit steps within the problem's observable subspace and
// the median is taken in its coordinates (observable_subspace.hpp): the unobservable part stays at
// zero, the observable part is the median of the window estimates'.
//
// Windows (option `windows`):
//  - "interleaved" (default): with W = M / window windows, window w takes epochs w, w + W, w + 2W,
//    ... — every window sees the whole geometry, so each window estimate is a GLS estimate on 1/W
//    of the data and the median costs only the median's efficiency (2/π asymptotically), so its
//    error stays close to GLS's on clean data.
//  - "consecutive": runs of `window` consecutive epochs of one target (a short arc each; the
//    classic form, which also survives bursts of bad plots). Each short arc sees almost nothing of
//    the common modes, so the window estimates, and their median, are far poorer than GLS.
//
// Cost: every window pass over its epochs is charged as a fraction of one full pass over the
// problem; the total (rounded up) is counted on the problem, plus one pass for the objective (the
// GLS cost of all epochs at the answer).
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/batch_means.hpp"
#include "regbench/core/statistics.hpp"
#include "regbench/methods/linearised.hpp"
#include "regbench/methods/stopwatch.hpp"

namespace regbench {
namespace {

using namespace linearised;

struct MedianOptions {
  int window = 10;
  int iterations = 5;
  double gate = 3.5;
  double max_drop_fraction = 0.5;
  bool interleaved = true;
};

struct Whitened {
  Eigen::MatrixXd W;  // w · Cov⁻¹
  double chi2 = 0.0;  // dᵀ Cov⁻¹ d (without w)
};

Whitened whiten(const EpochSystem& sys) {
  Eigen::MatrixXd inv;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(sys.covariance);
  if (ldlt.info() == Eigen::Success && ldlt.isPositive() &&
      ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff()) {
    inv = ldlt.solve(Eigen::MatrixXd::Identity(sys.covariance.rows(), sys.covariance.cols()));
  } else {
    inv = sys.covariance.completeOrthogonalDecomposition().pseudoInverse();
  }
  Whitened out;
  out.chi2 = sys.d.dot(inv * sys.d);
  out.W = sys.weight * inv;
  return out;
}

// One window's fit: its estimate, whether its own normal equations were full rank on the observable
// subspace, and the epochs the gate dropped.
struct WindowFit {
  std::vector<double> x;
  bool full_rank = false;
  int drops = 0;
};

// The component-wise median of window estimates, taken in the observable subspace's coordinates
// (the estimates' entries at its pivots, observable_subspace.hpp): where the problem is full rank
// these are the parameters themselves; where it is not, the median of e.g. A.range (with B's
// following from the minimum-norm constraint), so that the answer stays in the valley's
// minimum-norm plane and its unobservable part at the start point's.
std::vector<double> median_point(const observable::Subspace& s, const std::vector<double>& x0,
                                 const std::vector<std::vector<double>>& pool) {
  const int P = static_cast<int>(x0.size());
  const Eigen::Map<const Eigen::VectorXd> origin(x0.data(), P);
  Eigen::VectorXd y(static_cast<Eigen::Index>(s.pivots.size()));
  std::vector<Eigen::VectorXd> coords;
  for (const auto& x : pool)
    coords.push_back(s.project(Eigen::Map<const Eigen::VectorXd>(x.data(), P) - origin));
  for (std::size_t j = 0; j < s.pivots.size(); ++j) {
    std::vector<double> v;
    for (const auto& c : coords) v.push_back(c[s.pivots[j]]);
    y[static_cast<Eigen::Index>(j)] = median(std::move(v));
  }
  const Eigen::VectorXd x = origin + s.coordinates * y;
  return std::vector<double>(x.data(), x.data() + P);
}

// The component-wise median's asymptotic covariance (Bahadur's representation of a sample
// quantile): Cov(m_i, m_j) = Cov(1[x_i < m_i], 1[x_j < m_j]) / (n f_i f_j), f_i the density of
// component i of the window estimates at its median, taken as a normal's of σ_i = 1.4826 · MAD_i
// (for independent normal estimates: σ_i² · (π/2) / n on the diagonal, the median's 2/π
// efficiency). Neighbouring windows are not independent: window w + 1 takes the epochs next to
// window w's, which interpolate the same plots. So the indicators' covariance is taken by batch
// means (batch_means.hpp), which counts the correlation between neighbours. Empty for fewer than kMinWindowsForCovariance estimates or a
// component that does not vary.
constexpr std::size_t kMinWindowsForCovariance = 100;

std::optional<Eigen::MatrixXd> median_covariance(const std::vector<std::vector<double>>& pool,
                                                 const std::vector<double>& m) {
  const std::size_t n = pool.size(), P = m.size();
  if (n < kMinWindowsForCovariance) return std::nullopt;
  Eigen::MatrixXd below(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(P));
  Eigen::VectorXd density(static_cast<Eigen::Index>(P));
  for (std::size_t i = 0; i < P; ++i) {
    std::vector<double> deviation;
    for (std::size_t w = 0; w < n; ++w) {
      deviation.push_back(std::abs(pool[w][i] - m[i]));
      below(static_cast<Eigen::Index>(w), static_cast<Eigen::Index>(i)) = pool[w][i] < m[i] ? 1.0 : 0.0;
    }
    const double sigma = 1.4826 * median(std::move(deviation));
    if (!(sigma > 0.0)) return std::nullopt;
    density[static_cast<Eigen::Index>(i)] = 1.0 / (std::sqrt(2.0 * M_PI) * sigma);
  }
  const Eigen::MatrixXd signs = batch_means_covariance(below);
  const Eigen::VectorXd scale = density.cwiseInverse() / std::sqrt(static_cast<double>(n));
  return scale.asDiagonal() * signs * scale.asDiagonal();
}

class MedianMethod : public Method {
 public:
  explicit MedianMethod(MedianOptions o) : o_(o) {}
  std::string name() const override { return "median"; }
  Result solve(const Problem& problem, const Budget& budget, Rng& /*deterministic*/) override;
  void check(const Problem& problem, const Budget& /*budget*/) const override {
    std::vector<double> x0(static_cast<std::size_t>(problem.num_parameters()), 0.0);
    problem.layout().clamp(x0);
    require_window_can_fit(problem, observable::of_problem(problem, x0).rank());
  }

 private:
  // The answer from the window estimates (the median of the full-rank ones, else of the deficient
  // ones), with its covariance where it has one.
  void answer_from(const observable::Subspace& subspace, const std::vector<double>& x0,
                   const std::vector<std::vector<double>>& full_rank, const std::vector<std::vector<double>>& deficient,
                   Result& result, std::ostringstream& msg) const;
  // Windows as lists of epochs: interleaved (window w of W takes epochs w, w + W, w + 2W, ...,
  // each window spread over the whole geometry), or consecutive.
  std::vector<std::vector<int>> windows_of(const Problem& problem) const {
    std::vector<std::vector<int>> windows;
    if (o_.interleaved) {
      const int count = std::max(1, problem.num_epochs() / std::max(1, o_.window));
      windows.resize(static_cast<std::size_t>(count));
      for (int k = 0; k < problem.num_epochs(); ++k)
        windows[static_cast<std::size_t>(k % count)].push_back(k);
    } else {
      for (const auto& [begin, end] : epoch_windows(problem, o_.window)) {
        windows.emplace_back();
        for (int k = begin; k < end; ++k) windows.back().push_back(k);
      }
    }
    return windows;
  }

  // GLS on the window's epochs from x0, then the χ² gate: drop the worst epoch and refit while its
  // statistic exceeds the quantile, at most max_drops times. Adds the epochs of every pass to
  // *epoch_passes (the cost).
  WindowFit fit_window(const Problem& problem, const observable::Subspace& subspace,
                       const std::vector<double>& x0, std::vector<int> active, int iterations,
                       int max_drops, double* epoch_passes) const {
    const int n = problem.num_parameters();
    WindowFit fit;
    GaussNewton gn;
    // The gate's χ² threshold per epoch size (memoised: an epoch has one of a few sizes).
    std::vector<double> thresholds;
    auto gate_threshold = [&](int dof) {
      if (thresholds.size() <= static_cast<std::size_t>(dof)) thresholds.resize(static_cast<std::size_t>(dof) + 1, -1.0);
      double& t = thresholds[static_cast<std::size_t>(dof)];
      if (t < 0.0) t = chi_square_quantile_at_z(o_.gate, dof);
      return t;
    };
    while (true) {
      auto assemble = [&](const std::vector<double>& x) {
        *epoch_passes += static_cast<double>(active.size());
        const Biases b = biases_of(problem, x);
        Normal normal(n);
        for (int k : active) {
          const EpochSystem sys = epoch_system(problem, k, b, Contrasts::kFirst, true);
          if (sys.d.size() == 0) continue;
          normal.add(sys.d, sys.G, whiten(sys).W);
        }
        return normal;
      };
      gn = gauss_newton(problem.layout(), subspace, x0, iterations, assemble);
      if (max_drops == 0 || fit.drops >= max_drops) break;
      // The gate, at the window's estimate.
      *epoch_passes += static_cast<double>(active.size());
      const Biases b = biases_of(problem, gn.x);
      double worst_ratio = 0.0;
      std::size_t worst_at = 0;
      for (std::size_t a = 0; a < active.size(); ++a) {
        const EpochSystem sys = epoch_system(problem, active[a], b, Contrasts::kFirst, true);
        if (sys.d.size() == 0) continue;
        const double ratio =
            whiten(sys).chi2 / gate_threshold(static_cast<int>(sys.d.size()));
        if (ratio > worst_ratio) {
          worst_ratio = ratio;
          worst_at = a;
        }
      }
      if (worst_ratio <= 1.0) break;
      active.erase(active.begin() + static_cast<long>(worst_at));
      ++fit.drops;
    }
    fit.full_rank = gn.solution.rank == subspace.rank() && gn.passes > 0;
    fit.x = std::move(gn.x);
    return fit;
  }

  // The GLS cost of all epochs at x (the objective), and the whole problem's normal equations.
  NormalSolution whole_problem(const Problem& problem, const observable::Subspace& subspace,
                               const std::vector<double>& x, double* cost) const {
    problem.count_evaluations(1);
    const Biases b = biases_of(problem, x);
    Normal normal(problem.num_parameters());
    for (int k = 0; k < problem.num_epochs(); ++k) {
      const EpochSystem sys = epoch_system(problem, k, b, Contrasts::kFirst, true);
      if (sys.d.size() == 0) continue;
      normal.add(sys.d, sys.G, whiten(sys).W);
    }
    *cost = normal.cost;
    return solve_observable(subspace, normal);
  }

  // A window of fewer equations (dimension × (sensors present − 1) per epoch) than observable
  // parameters cannot be fitted on any epochs: the option is refused before any work.
  void require_window_can_fit(const Problem& problem, int rank) const {
    int most_present = 0;
    for (int n : problem.aligned().num_present) most_present = std::max(most_present, n);
    const long rows = static_cast<long>(problem.dimension()) * std::max(0, most_present - 1);
    if (static_cast<long>(o_.window) * rows >= rank) return;
    throw InputError("", 0, "median.window",
                     std::to_string(o_.window) + " epochs give at most " + std::to_string(o_.window * rows) +
                         " equations, fewer than the " + std::to_string(rank) +
                         " observable bias parameters: no window could be fitted" +
                         (rows > 0 ? "; at least " + std::to_string((rank + rows - 1) / rows) + " epochs" : ""));
  }

  MedianOptions o_;
};

Result MedianMethod::solve(const Problem& problem, const Budget& budget, Rng& /*deterministic*/) {
  const Stopwatch clock;
  const long start = problem.evaluations();
  const BiasLayout& layout = problem.layout();
  const int n = layout.size();
  const double M = static_cast<double>(std::max(1, problem.num_epochs()));
  Result result;
  const std::vector<std::vector<int>> windows = windows_of(problem);

  // Budget: a window costs at most (iterations + 1)·drops + iterations passes over its epochs
  // (every gated round a fit and a gate pass, the last one a fit), so all windows together at
  // most that many full passes; one more pass for the objective at the answer.
  const long limit = std::max<long>(1, budget.max_evaluations);
  int iterations = o_.iterations;
  int max_drops = o_.gate > 0.0 ? static_cast<int>(std::floor(o_.max_drop_fraction * o_.window)) : 0;
  auto worst = [&] { return static_cast<long>(iterations + 1) * max_drops + iterations + 1; };
  while (worst() > limit && max_drops > 0) --max_drops;
  while (worst() > limit && iterations > 1) --iterations;
  const bool final_pass = worst() <= limit;

  std::vector<double> x0(static_cast<std::size_t>(n), 0.0);
  layout.clamp(x0);
  const observable::Subspace subspace = observable::of_problem(problem, x0);
  double epoch_passes = 0.0;  // Σ (epochs in a pass) over all window passes
  std::vector<std::vector<double>> full_rank, deficient;
  int dropped_total = 0, windows_gated = 0;
  for (const auto& window : windows) {
    WindowFit fit = fit_window(problem, subspace, x0, window, iterations, max_drops, &epoch_passes);
    if (fit.drops > 0) ++windows_gated;
    dropped_total += fit.drops;
    (fit.full_rank ? full_rank : deficient).push_back(std::move(fit.x));
  }
  problem.count_evaluations(static_cast<long>(std::ceil(epoch_passes / M - 1e-9)));

  std::ostringstream msg;
  msg << "median of " << full_rank.size() << " full-rank window estimates (" << windows.size()
      << (o_.interleaved ? " interleaved" : "") << " windows of " << o_.window << " epochs; "
      << iterations << " passes each";
  if (o_.gate > 0.0) {
    msg << "; gate z=" << o_.gate << " dropped " << dropped_total << " epochs in " << windows_gated
        << " windows";
  }
  msg << ")";
  // On a full-rank problem a median of deficient windows holds nothing but their start point.
  const bool no_answer = full_rank.empty() && subspace.full_rank();
  if (no_answer) msg << "; every window's normal equations are rank-deficient: no estimate (a larger window)";
  answer_from(subspace, x0, full_rank, deficient, result, msg);
  const observable::BoundsMove moved = observable::into_bounds(layout, subspace, result.params);
  result.termination = no_answer                                   ? Termination::kFailed
                       : full_rank.empty() || !subspace.full_rank() ? Termination::kRankDeficient
                                                                    : Termination::kConverged;
  if (final_pass) {
    const NormalSolution s = whole_problem(problem, subspace, result.params, &result.objective);
    msg << "; whole problem: normal equations " << describe_rank(problem, subspace, s);
  } else if (!subspace.full_rank()) {
    msg << "; the problem is rank " << subspace.rank() << " of " << n << " (unobservable: "
        << subspace.words << "), held at the start point's";
  }
  const std::string at_bounds = parameters_at_bounds(layout, result.params);
  if (moved.clamped || !at_bounds.empty()) msg << "; clamped to the bounds: " << at_bounds;
  if (moved.along_null && !moved.clamped) msg << "; moved along the unobservable directions into the bounds";
  result.message = msg.str();
  TraceRecorder trace;
  trace.finish(problem.evaluations() - start, result.objective, result.params);
  result.trace = trace.take();
  finalise_result(problem, result, start, clock.seconds());
  return result;
}

void MedianMethod::answer_from(const observable::Subspace& subspace, const std::vector<double>& x0,
                               const std::vector<std::vector<double>>& full_rank,
                               const std::vector<std::vector<double>>& deficient, Result& result,
                               std::ostringstream& msg) const {
  const auto& pool = full_rank.empty() ? deficient : full_rank;
  if (pool.empty()) {
    result.params = x0;
    msg << "; no window could be fitted, the start point is returned";
    return;
  }
  result.params = median_point(subspace, x0, pool);
  if (full_rank.empty()) msg << "; every window is rank-deficient: median of minimum-norm window estimates";
  if (o_.interleaved && subspace.full_rank() && !full_rank.empty()) {
    result.covariance = median_covariance(full_rank, result.params);
    msg << (result.covariance ? "; covariance: the median's asymptotic covariance from the window estimates' spread"
                              : "; covariance: not available (too few window estimates, or one that does not vary)");
  }
}

std::unique_ptr<Method> make(const nlohmann::json& json) {
  const std::string name = "median";
  OptionReader r(name, json);
  MedianOptions o;
  const long w = r.integer("window", o.window, 1, 1e9);
  o.window = static_cast<int>(w);
  const long it = r.integer("iterations", o.iterations, 1, 1000);
  o.iterations = static_cast<int>(it);
  o.gate = r.number("gate", o.gate, 0.0, 100.0);
  o.max_drop_fraction = r.number("max_drop_fraction", o.max_drop_fraction);
  o.interleaved = r.choice<bool>("windows", o.interleaved ? "interleaved" : "consecutive",
                                 {{"interleaved", true}, {"consecutive", false}});
  OptionReader::require_range(name, "max_drop_fraction", o.max_drop_fraction, 0.0, 0.9);
  r.finish();
  return std::make_unique<MedianMethod>(o);
}

// The options' help, each default taken from MedianOptions.
std::string options_help() {
  const MedianOptions d;
  return help_lines({
      option_line("window", d.window, "epochs per window estimate"),
      option_line("iterations", d.iterations, "linearisation passes per window fit"),
      option_line("gate", d.gate, "standard-normal level of the per-epoch chi-square gate; 0 = off"),
      option_line("max_drop_fraction", d.max_drop_fraction,
                  "at most this fraction of a window's epochs is dropped by the gate"),
      option_line("windows", d.interleaved ? "interleaved" : "consecutive",
                  "'interleaved' = window w of W takes every W-th epoch, so that every window sees the whole "
                  "geometry; 'consecutive' = runs of consecutive epochs of one target (robust to bursts of "
                  "outliers, but each window sees a short arc and little of the common modes: far poorer "
                  "than GLS)")});
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "median",
    "Robust registration: linearised GLS on small windows of epochs (chi-square gate on gross "
    "errors), then the component-wise median of the window estimates (docs/methods.md §8)",
    options_help(), [](const nlohmann::json& o) { return make(o); }});

}  // namespace regbench
