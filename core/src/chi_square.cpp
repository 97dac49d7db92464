#include "regbench/core/chi_square.hpp"

#include <cmath>
#include <limits>

namespace regbench {

namespace {

constexpr double kRelative = 1e-14;

// exp(−x) x^a / Γ(a), the prefactor of both expansions.
double prefactor(double a, double x) { return std::exp(-x + a * std::log(x) - std::lgamma(a)); }

// P(a, x) = prefactor · Σ_n x^n / (a (a+1) … (a+n)), for x < a + 1.
double lower_series(double a, double x) {
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < 100000 && std::abs(term) > kRelative * std::abs(sum); ++n) {
    term *= x / (a + n);
    sum += term;
  }
  return prefactor(a, x) * sum;
}

// Q(a, x) by the continued fraction 1/(x+1−a− 1(1−a)/(x+3−a− 2(2−a)/(x+5−a− …))), evaluated
// by the modified Lentz method, for x >= a + 1.
double upper_fraction(double a, double x) {
  constexpr double tiny = std::numeric_limits<double>::min() / kRelative;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < kRelative) break;
  }
  return prefactor(a, x) * h;
}

// Q(a, x), the regularised upper incomplete gamma function.
double upper_gamma(double a, double x) {
  if (x <= 0.0) return 1.0;
  return x < a + 1.0 ? 1.0 - lower_series(a, x) : upper_fraction(a, x);
}

// The x with P(χ²_k > x) = tail, for tail in (0, 1).
double upper_quantile(double tail, double k) {
  double lo = 0.0, hi = k + 10.0;
  while (upper_gamma(0.5 * k, 0.5 * hi) > tail) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (upper_gamma(0.5 * k, 0.5 * mid) > tail ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double chi_square_survival(double x, double k) { return upper_gamma(0.5 * k, 0.5 * x); }

double chi_square_quantile(double p, double k) {
  if (!(p > 0.0 && p < 1.0) || !(k > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return upper_quantile(1.0 - p, k);
}

double chi_square_quantile_at_z(double z, double k) {
  if (!(k > 0.0) || std::isnan(z)) return std::numeric_limits<double>::quiet_NaN();
  if (z > 0.0) {
    const double tail = 0.5 * std::erfc(z / std::sqrt(2.0));
    return tail > 0.0 ? upper_quantile(tail, k) : std::numeric_limits<double>::infinity();
  }
  const double p = 0.5 * std::erfc(-z / std::sqrt(2.0));
  return p > 0.0 ? chi_square_quantile(p, k) : 0.0;
}

double chi_square_quantile_wilson_hilferty(double z, double k) {
  if (k <= 0) return 0.0;
  const double a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}

}  // namespace regbench
