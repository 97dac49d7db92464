// Closed-form classics of radar registration on the linearised model (docs/methods.md §8,
// regbench/methods/linearised.hpp): every contrast of corrected common-frame points of two sensors
// at one epoch, d = p_i − p_j, is linear in the biases to first order, d(b̂ + δ) ≈ d(b̂) + G δ. In
// the classic 2-D two-radar case this is x′₁ − x′₂ ≈ A_k β (Leung 1994; Dana 1990).
//
//  - `ls-linear` (Leung et al. 1994, "Least squares fusion of multiple radar data"):
//    unweighted least squares over the contrasts of every pair (option pairs = all) or of every
//    sensor against the first one present (pairs = first), δ = −(GᵀG)⁻¹Gᵀd. iterations = 1 is the
//    classic one-shot estimate with A_k at the measured points; more iterations relinearise about
//    the current estimate (Gauss–Newton), which recovers the noise-free truth exactly. Covariance:
//    the sandwich (GᵀG)⁻¹ (Σ_k Gᵀ Cov_k G / w_k) (GᵀG)⁻¹ from the sensors' σ.
//  - `gls` (Dana 1990, "Registration: a prerequisite for multiple sensor tracking"): generalised
//    least squares, each epoch's contrasts weighted by the inverse of their measurement covariance
//    (R_k = J_i Σ_i J_iᵀ + J_j Σ_j J_jᵀ on the diagonal blocks; the N−1 contrasts against the first
//    sensor present with their full covariance, so the estimate does not depend on which sensor is
//    first), times the epoch's information weight w_k. Iterated like ls-linear. Covariance
//    (Σ_k w_k Gᵀ R_k⁻¹ G)⁻¹, the first-order CRLB of the problem.
//  - `rtqc` (the FAA's real-time quality control routine, as compared by Leung et al. 1994): averaged
//    position differences. Our exact formulation: the epochs of each target are cut into windows of
//    `window` consecutive epochs; per window and sensor pair the contrasts d and their Jacobians G
//    are averaged over the epochs where both sensors are present; the biases solve the unweighted
//    least squares of these averaged equations, relinearised like ls-linear. (One average over all
//    the data gives only 2–3 equations for 2N unknowns, hence the windows.)
//
// Rank-deficient problems (co-located radars, common modes; observable_subspace.hpp): the steps stay
// in the problem's observable subspace, so the unobservable part stays at the start point (zero),
// and bounds are met along the null directions where possible; a singular system within that
// subspace gets the minimum-norm solution of a rank-revealing eigen-decomposition of its
// Jacobi-scaled normal matrix. Both are named in the message, with termination rank_deficient and
// no covariance. Whatever is still outside the bounds is clamped, and the message says so. One
// relinearisation pass over the data counts as one evaluation on the problem.
#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <limits>
#include <map>
#include <sstream>

#include "regbench/core/batch_means.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/linearised.hpp"
#include "regbench/methods/stopwatch.hpp"

namespace regbench {
namespace {

using namespace linearised;

enum class Kind { kRtqc, kLs, kGls };

struct LinearOptions {
  int iterations = 5;
  Contrasts pairs = Contrasts::kAllPairs;
  int window = 10;  // rtqc only
};

// W = w · Cov⁻¹ (pseudo-inverse when Cov is singular).
Eigen::MatrixXd gls_weight(const EpochSystem& sys) {
  Eigen::LDLT<Eigen::MatrixXd> ldlt(sys.covariance);
  Eigen::MatrixXd inv;
  if (ldlt.info() == Eigen::Success && ldlt.isPositive() &&
      ldlt.vectorD().minCoeff() > 1e-12 * ldlt.vectorD().maxCoeff()) {
    inv = ldlt.solve(Eigen::MatrixXd::Identity(sys.covariance.rows(), sys.covariance.cols()));
  } else {
    inv = sys.covariance.completeOrthogonalDecomposition().pseudoInverse();
  }
  return sys.weight * inv;
}

// rtqc's equations of one window: per sensor pair the contrasts and their Jacobians averaged over
// the window's epochs where the pair is present.
std::vector<std::pair<Eigen::VectorXd, Eigen::MatrixXd>> rtqc_equations(const Problem& problem,
                                                                       const std::pair<int, int>& window,
                                                                       const Biases& b) {
  const int dim = problem.dimension() == 2 ? 2 : 3, n = problem.num_parameters();
  std::map<std::pair<int, int>, std::pair<Eigen::VectorXd, Eigen::MatrixXd>> sums;
  std::map<std::pair<int, int>, int> counts;
  for (int k = window.first; k < window.second; ++k) {
    const EpochSystem sys = epoch_system(problem, k, b, Contrasts::kAllPairs, false);
    for (std::size_t c = 0; c < sys.pairs.size(); ++c) {
      const int row = static_cast<int>(c) * dim;
      auto it = sums.find(sys.pairs[c]);
      if (it == sums.end())
        it = sums.emplace(sys.pairs[c], std::make_pair(Eigen::VectorXd::Zero(dim).eval(), Eigen::MatrixXd::Zero(dim, n).eval()))
                 .first;
      it->second.first += sys.d.segment(row, dim);
      it->second.second += sys.G.middleRows(row, dim);
      ++counts[sys.pairs[c]];
    }
  }
  std::vector<std::pair<Eigen::VectorXd, Eigen::MatrixXd>> out;
  for (const auto& [pair, sum] : sums) {
    const double m = static_cast<double>(counts[pair]);
    out.emplace_back(sum.first / m, sum.second / m);
  }
  return out;
}

// rtqc's covariance at x: the sandwich N⁺ M N⁺ with M the variance of the score Σ_w s_w,
// s_w = Σ_pairs Ḡᵀ d̄ a window's share at the answer (its residuals), taken by batch means
// (batch_means.hpp): consecutive windows share plots at their edges. The residuals, not the sensors' σ: an
// average over consecutive epochs of splines through the same plots has no simple covariance.
// Empty below kMinRtqcWindows windows.
constexpr std::size_t kMinRtqcWindows = 100;

std::optional<Eigen::MatrixXd> rtqc_covariance(const Problem& problem, const std::vector<std::pair<int, int>>& windows,
                                               const std::vector<double>& x, const Eigen::MatrixXd& pinv) {
  const std::size_t W = windows.size();
  if (W < kMinRtqcWindows) return std::nullopt;
  const int n = problem.num_parameters();
  const Biases b = biases_of(problem, x);
  Eigen::MatrixXd scores(static_cast<Eigen::Index>(W), n);
  for (std::size_t w = 0; w < W; ++w) {
    Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
    for (const auto& [d, G] : rtqc_equations(problem, windows[w], b)) s.noalias() += G.transpose() * d;
    scores.row(static_cast<Eigen::Index>(w)) = s.transpose();
  }
  const Eigen::MatrixXd meat = static_cast<double>(W) * batch_means_covariance(scores);
  return pinv * meat * pinv;
}

class LinearMethod : public Method {
 public:
  LinearMethod(Kind kind, LinearOptions o) : kind_(kind), o_(o) {}

  std::string name() const override {
    switch (kind_) {
      case Kind::kRtqc: return "rtqc";
      case Kind::kLs: return "ls-linear";
      case Kind::kGls: return "gls";
    }
    return "";
  }

  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng: deterministic*/) override {
    const Stopwatch clock;
    const long start = problem.evaluations();
    const BiasLayout& layout = problem.layout();
    const int n = layout.size();
    Result result;
    TraceRecorder trace;
    const std::vector<std::pair<int, int>> windows = epoch_windows(problem, o_.window);

    long passes_made = 0;
    double best_cost = std::numeric_limits<double>::infinity();
    std::vector<double> best_x;
    auto assemble = [&](const std::vector<double>& x) {
      problem.count_evaluations(1);
      ++passes_made;
      Normal normal = assemble_at(problem, windows, x);
      problem.checked(normal.cost);
      if (normal.cost < best_cost) {
        best_cost = normal.cost;
        best_x = x;
      }
      trace.offer(problem.evaluations() - start, best_cost, best_x);
      return normal;
    };

    std::vector<double> x0(static_cast<std::size_t>(n), 0.0);
    layout.clamp(x0);
    const observable::Subspace subspace = observable::of_problem(problem, x0);
    const long max_budget = std::max<long>(1, budget.max_evaluations);
    // One pass per iteration, and one more at the end for the objective and the covariance.
    const int steps = static_cast<int>(
        std::min<long>(o_.iterations, max_budget >= 2 ? max_budget - 1 : 1));
    GaussNewton gn = gauss_newton(layout, subspace, x0, steps, assemble);
    std::ostringstream msg;
    msg << name() << ": " << gn.passes << " linearisation pass" << (gn.passes == 1 ? "" : "es")
        << (gn.converged ? " (converged)"
            : gn.passes == steps ? " (stopped at the pass limit, option 'iterations' or the budget, before "
                                   "the steps fell below 1e-9 of the bounds' width)"
                                 : "");
    Normal final_normal = gn.normal;
    NormalSolution final_solution = gn.solution;
    bool final_at_answer = false;
    if (problem.evaluations() - start < max_budget) {
      final_normal = assemble(gn.x);
      final_solution = solve_observable(subspace, final_normal);
      final_at_answer = true;
    }
    result.params = gn.x;
    result.objective = final_at_answer ? final_normal.cost : std::numeric_limits<double>::quiet_NaN();
    const bool deficient = !subspace.full_rank() || final_solution.rank < subspace.rank();
    result.termination = deficient      ? Termination::kRankDeficient
                         : gn.converged ? Termination::kConverged
                                        : Termination::kBudget;
    msg << "; normal equations " << describe_rank(problem, subspace, final_solution);
    if (deficient) {
      msg << "; rank-deficient: no covariance";
    } else {
      msg << ", condition " << final_solution.condition;
      if (kind_ == Kind::kGls) {
        result.covariance = final_solution.pinv;
      } else if (kind_ == Kind::kLs && final_normal.meat.size() > 0) {
        result.covariance = final_solution.pinv * final_normal.meat * final_solution.pinv;
      } else if (kind_ == Kind::kRtqc && final_at_answer) {
        result.covariance = rtqc_covariance(problem, windows, gn.x, final_solution.pinv);
        msg << (result.covariance ? "; covariance: the sandwich with the windows' scores at the answer (batch means)"
                                  : "; no covariance (fewer than 100 windows)");
      }
    }
    const std::string at_bounds = parameters_at_bounds(layout, result.params);
    if (gn.ever_clamped || !at_bounds.empty()) msg << "; clamped to the bounds: " << at_bounds;
    if (gn.bounds.along_null && !gn.bounds.clamped)
      msg << "; moved along the unobservable directions into the bounds";
    if (!final_at_answer) msg << "; no evaluation left for the objective at the answer";
    result.message = msg.str();
    if (final_at_answer) trace.finish(problem.evaluations() - start, final_normal.cost, result.params);
    result.trace = trace.take();
    finalise_result(problem, result, start, clock.seconds());
    return result;
  }

 private:
  Normal assemble_at(const Problem& problem, const std::vector<std::pair<int, int>>& windows,
                     const std::vector<double>& x) const {
    const int n = problem.num_parameters();
    const Biases b = biases_of(problem, x);
    Normal normal(n);
    switch (kind_) {
      case Kind::kLs: {
        normal.meat = Eigen::MatrixXd::Zero(n, n);
        for (int k = 0; k < problem.num_epochs(); ++k) {
          const EpochSystem sys = epoch_system(problem, k, b, o_.pairs, true, false);
          if (sys.d.size() == 0) continue;
          normal.add(sys.d, sys.G, Eigen::MatrixXd());
          normal.meat.noalias() += contrast_sandwich(sys) / sys.weight;
        }
        break;
      }
      case Kind::kGls: {
        for (int k = 0; k < problem.num_epochs(); ++k) {
          const EpochSystem sys = epoch_system(problem, k, b, Contrasts::kFirst, true);
          if (sys.d.size() == 0) continue;
          normal.add(sys.d, sys.G, gls_weight(sys));
        }
        break;
      }
      case Kind::kRtqc: {
        for (const auto& window : windows)
          for (const auto& [d, G] : rtqc_equations(problem, window, b)) normal.add(d, G, Eigen::MatrixXd());
        break;
      }
    }
    return normal;
  }

  Kind kind_;
  LinearOptions o_;
};

const char* pairs_word(Contrasts c) { return c == Contrasts::kAllPairs ? "all" : "first"; }

std::unique_ptr<Method> make(Kind kind, const std::string& name, const nlohmann::json& json) {
  OptionReader r(name, json);
  LinearOptions o;
  const long it = r.integer("iterations", o.iterations, 1, 1000);
  o.iterations = static_cast<int>(it);
  if (kind != Kind::kGls)
    o.pairs = r.choice<Contrasts>("pairs", pairs_word(o.pairs),
                                  {{"all", Contrasts::kAllPairs}, {"first", Contrasts::kFirst}});
  if (kind == Kind::kRtqc) {
    const long w = r.integer("window", o.window, 1, 1e9);
    o.window = static_cast<int>(w);
  }
  r.finish();
  return std::make_unique<LinearMethod>(kind, o);
}

// The options' help of each kind, each default taken from LinearOptions.
std::string options_help(Kind kind) {
  const LinearOptions d;
  std::string s = option_line("iterations", d.iterations,
                              "linearisation passes (Gauss-Newton); 1 = the classic one-shot estimate with the "
                              "Jacobian at the measured points; one more pass evaluates the objective at the answer");
  if (kind != Kind::kGls)
    s += "\n" + option_line("pairs", pairs_word(d.pairs),
                            "'all' = contrasts of every sensor pair; 'first' = every sensor against the first one "
                            "present");
  if (kind == Kind::kRtqc)
    s += "\n" + option_line("window", d.window,
                            "consecutive epochs (of one target) averaged into one equation per sensor pair");
  return s;
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ls-linear",
    "Linearised least squares of the pairwise position differences x'1 - x'2 = A_k b (Leung et al. "
    "1994), N sensors, 2-D/3-D, relinearised (Gauss-Newton); sandwich covariance",
    options_help(Kind::kLs), [](const nlohmann::json& o) { return make(Kind::kLs, "ls-linear", o); }});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "gls",
    "Generalised least squares of the position differences weighted by their measurement "
    "covariance R_k = J1 S1 J1' + J2 S2 J2' (Dana 1990), relinearised; covariance (A'WA)^-1",
    options_help(Kind::kGls), [](const nlohmann::json& o) { return make(Kind::kGls, "gls", o); }});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "rtqc",
    "Real-time quality control (FAA RTQC, as compared by Leung et al. 1994): least squares on "
    "position differences and Jacobians averaged over windows of consecutive epochs, relinearised",
    options_help(Kind::kRtqc), [](const nlohmann::json& o) { return make(Kind::kRtqc, "rtqc", o); }});

}  // namespace regbench
