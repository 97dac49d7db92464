#pragma once
// The cases in which a registered method, with its default options, promises no noise-free
// accuracy (Method::stated_resolution of half the bounds' width or more, or infinite: the bounds'
// centre is that close to every truth within them), each with the reason: the one list. A test that needs a promise asks `unpromised` and GTEST_SKIPs such a case with the
// reason, so that a method without a promise shows as skipped instead of passing a check that only
// says "inside the bounds". `unpromised` also fails the test when the list and the method disagree
// on the problem at hand, so that the list cannot go stale in either direction.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"

namespace regbench::test {

enum class PromiseScope {
  kEveryProblem,
  k3D,             // problems in 3-D
  kRankDeficient,  // problems whose bias information is rank deficient at zero biases
};

struct NoAccuracyPromise {
  std::string method;
  PromiseScope scope;
  std::string reason;
};

inline const std::vector<NoAccuracyPromise>& no_accuracy_promises() {
  static const std::string budget_search =
      "a global search that stops at its evaluation budget with no convergence test, and its "
      "noise-free error exceeds the CRLB scale on a well-posed 3-D problem: no accuracy promised "
      "(option polish: true promises the exact optimum)";
  static const std::string crlb_scale =
      "its promise is the CRLB sigma of the problem, infinite along an unobservable direction: "
      "nothing promised on a rank-deficient problem";
  static const std::string posterior_mean =
      "a Bayesian filter returns the posterior mean, which keeps the prior's offset along an "
      "unobservable direction: nothing promised on a rank-deficient problem";
  static const std::vector<NoAccuracyPromise> list = {
      {"nlopt-direct-l", PromiseScope::kEveryProblem, budget_search},
      {"nlopt-isres", PromiseScope::kEveryProblem, budget_search},
      {"nlopt-esch", PromiseScope::kEveryProblem, budget_search},
      {"paper-ga", PromiseScope::kEveryProblem,
       "the paper's literal GA (resolution_factor 0) runs its generations with no convergence "
       "test and promises nothing finer than its bounds"},
      {"paper-ga-tuned", PromiseScope::k3D,
       "in 3-D the GA's search stops at decimal cliffs of the elevation genes, above its encoding "
       "quantum and the CRLB scale: no accuracy promised"},
      {"pagmo-de", PromiseScope::kRankDeficient, crlb_scale},
      {"pagmo-pso", PromiseScope::kRankDeficient, crlb_scale},
      {"pagmo-pso-gen", PromiseScope::kRankDeficient, crlb_scale},
      {"pagmo-sga", PromiseScope::kRankDeficient, crlb_scale},
      {"ekf-bias", PromiseScope::kRankDeficient, posterior_mean},
      {"askf", PromiseScope::kRankDeficient, posterior_mean},
  };
  return list;
}

// Why `method` promises no accuracy on `problem` according to the list; empty when it promises.
inline std::string listed_reason(const std::string& method, const Problem& problem) {
  for (const NoAccuracyPromise& n : no_accuracy_promises()) {
    if (n.method != method) continue;
    switch (n.scope) {
      case PromiseScope::kEveryProblem: return n.reason;
      case PromiseScope::k3D:
        if (problem.dimension() == 3) return n.reason;
        break;
      case PromiseScope::kRankDeficient: {
        const Biases zero = problem.layout().to_biases(std::vector<double>(problem.num_parameters(), 0.0));
        if (!analyse_observability(problem, zero).full_rank) return n.reason;
        break;
      }
    }
  }
  return "";
}

// A stated resolution promises something when every entry is finite and below half its bounds'
// width (the centre of the bounds meets half the width for every truth within them).
inline bool is_a_promise(const std::vector<double>& resolution, const Problem& problem) {
  const std::vector<double> lo = problem.layout().lower(), hi = problem.layout().upper();
  for (std::size_t k = 0; k < resolution.size(); ++k)
    if (!std::isfinite(resolution[k]) || !(resolution[k] < 0.5 * (hi[k] - lo[k]))) return false;
  return true;
}

// The reason to skip an accuracy check of `method` (an instance of the registered `name`, default
// options) on `problem`, empty when it promises; a failure when the list and the method disagree.
inline std::string unpromised(const std::string& name, const Method& method, const Problem& problem) {
  const std::string reason = listed_reason(name, problem);
  const bool promises = is_a_promise(method.stated_resolution(problem), problem);
  if (promises && !reason.empty())
    ADD_FAILURE() << name << " states a resolution below half its bounds' width here but is listed as "
                  << "promising none (tests/support/accuracy_promises.hpp): " << reason;
  if (!promises && reason.empty())
    ADD_FAILURE() << name << " states no resolution below half its bounds' width here but is not listed "
                  << "in tests/support/accuracy_promises.hpp";
  return promises ? "" : (reason.empty() ? "no accuracy promised (not listed)" : reason);
}

}  // namespace regbench::test
