#pragma once
// The χ² distribution, exactly: its upper tail (a p-value) and its quantile.
//
// With k degrees of freedom, P(χ² > x) = Q(k/2, x/2), Q the regularised upper incomplete gamma
// function; Q is computed by its power series (x < a + 1) or its continued fraction (otherwise),
// both to a relative 1e-14. The quantile inverts the lower tail by bisection (the CDF is
// monotone), to a relative 1e-12. Used wherever a test needs a stated false-alarm rate (the window
// consistency and change-point tests, windowed.hpp; the median method's per-epoch gate; the
// statistical tolerances of the tests).
//
// One approximation stands beside it, for the raw-plot bound's model selection, which evaluates a
// quantile per target and candidate at degrees of freedom in the hundreds to hundreds of
// thousands, where the bisection's cost grows with √k: Wilson–Hilferty, (χ²_k / k)^(1/3) ≈ normal
// with mean 1 − 2/(9k) and variance 2/(9k), whose relative error falls as k^(−3/2) (test_windowed).
// The selection's likelihood-ratio thresholds (a handful of degrees of freedom) use it too: one
// approximation keeps the selection's decisions, and ml-track's outputs, as they were.

namespace regbench {

// P(χ²_k > x); 1 for x <= 0. k > 0.
double chi_square_survival(double x, double k);
// The x with P(χ²_k <= x) = p, for p in (0, 1) and k > 0.
double chi_square_quantile(double p, double k);
// The χ² quantile at the probability Φ(z) that a standard-normal level z names (z = 3.5: the upper
// 2.3e-4 tail), computed from the smaller tail so that a large |z| keeps its precision; +inf where
// the upper tail underflows (z beyond about 37), 0 where the lower one does.
double chi_square_quantile_at_z(double z, double k);
// Wilson–Hilferty's approximation of chi_square_quantile_at_z, for large k (above); 0 for k <= 0.
double chi_square_quantile_wilson_hilferty(double z, double k);

}  // namespace regbench
