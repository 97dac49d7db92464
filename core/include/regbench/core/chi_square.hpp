#pragma once
// The χ² distribution, exactly: its upper tail (a p-value) and its quantile.
//
// With k degrees of freedom, P(χ² > x) = Q(k/2, x/2), Q the regularised upper incomplete gamma
// function; Q is computed by its power series (x < a + 1) or its continued fraction (otherwise),
// both to a relative 1e-14. The quantile inverts the lower tail by bisection (the CDF is
// monotone), to a relative 1e-12. Used where a test needs a stated false-alarm rate (the window
// consistency and change-point tests, windowed.hpp); not the Wilson–Hilferty approximation the
// raw-plot bound's model selection uses for its large degrees of freedom.

namespace regbench {

// P(χ²_k > x); 1 for x <= 0. k > 0.
double chi_square_survival(double x, double k);
// The x with P(χ²_k <= x) = p, for p in (0, 1) and k > 0.
double chi_square_quantile(double p, double k);

}  // namespace regbench
