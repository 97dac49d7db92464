#pragma once
// The noise-free promise (Method::stated_resolution) of a global searcher that stops at its
// evaluation budget without a convergence test (DIRECT-L, ISRES, ESCH, DE, PSO, SGA, the GA): no
// finite number of evaluations of a black box guarantees a parameter accuracy, so the promise is
// stated against the problem's own scale instead — the search error stays below `fraction` of the
// statistical error the same data would have at the sensors' stated noise (the CRLB σ, at zero
// biases), and never below the exact solvers' default. fraction 1: the search costs at most as
// much as the noise. Where the problem is rank deficient the bound is infinite and so is the
// promise (nothing is promised along an unobservable direction).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/observability.hpp"

namespace regbench {

inline std::vector<double> crlb_fraction_resolution(const Method& method, const Problem& problem,
                                                    double fraction) {
  std::vector<double> r = method.Method::stated_resolution(problem);
  const Biases zero = problem.layout().to_biases(std::vector<double>(r.size(), 0.0));
  const Observability obs = analyse_observability(problem, zero);
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double s = k < obs.crlb_sigma.size() ? obs.crlb_sigma[k] : std::numeric_limits<double>::quiet_NaN();
    r[k] = std::isfinite(s) && obs.full_rank ? std::max(r[k], fraction * s)
                                             : std::numeric_limits<double>::infinity();
  }
  return r;
}

// No promise: the bounds' width per parameter. For the searchers whose noise-free error exceeds the
// CRLB scale on some well-posed problem (a 6-parameter 3-D one in tests/test_conformance.cpp).
inline std::vector<double> bounds_width_resolution(const Problem& problem) {
  const std::vector<double> lo = problem.layout().lower(), hi = problem.layout().upper();
  std::vector<double> r(lo.size());
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = hi[k] - lo[k];
  return r;
}

}  // namespace regbench
