#include "regbench/core/spline.hpp"

#include <stdexcept>

namespace regbench {

// Not-a-knot cubic spline through second derivatives M_i. The two end conditions (continuous third
// derivative at the second and the second-to-last node) are substituted into the first and last
// interior equations, which leaves a tridiagonal system in M_1 … M_{n−2}, solved by Thomas.
CubicSpline::CubicSpline(std::vector<double> t, const std::vector<double>& y) : t_(std::move(t)) {
  const std::size_t n = t_.size();
  if (n < 2 || y.size() != n) throw std::invalid_argument("CubicSpline: need >= 2 nodes and one value per node");
  for (std::size_t i = 1; i < n; ++i)
    if (!(t_[i] > t_[i - 1])) throw std::invalid_argument("CubicSpline: nodes must be strictly increasing");
  a_.assign(y.begin(), y.end() - 1);
  b_.assign(n - 1, 0.0);
  c_.assign(n - 1, 0.0);
  d_.assign(n - 1, 0.0);
  std::vector<double> h(n - 1), slope(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    h[i] = t_[i + 1] - t_[i];
    slope[i] = (y[i + 1] - y[i]) / h[i];
  }
  if (n == 2) {
    b_[0] = slope[0];
    return;
  }
  if (n == 3) {  // the interpolating parabola y = y0 + s0 (t − t0) + q (t − t0)(t − t1)
    const double q = (slope[1] - slope[0]) / (h[0] + h[1]);
    b_[0] = slope[0] - q * h[0];
    c_[0] = q;
    b_[1] = slope[0] + q * h[0];  // derivative at t1
    c_[1] = q;
    return;
  }
  const std::size_t m = n - 2;  // unknowns M_1 … M_{n−2}
  std::vector<double> lo(m, 0.0), di(m, 0.0), up(m, 0.0), rhs(m, 0.0);
  for (std::size_t r = 0; r < m; ++r) {
    const std::size_t i = r + 1;
    lo[r] = h[i - 1];
    di[r] = 2.0 * (h[i - 1] + h[i]);
    up[r] = h[i];
    rhs[r] = 6.0 * (slope[i] - slope[i - 1]);
  }
  // Left: M_0 = ((h0 + h1) M_1 − h0 M_2) / h1.
  di[0] += h[0] * (h[0] + h[1]) / h[1];
  up[0] -= h[0] * h[0] / h[1];
  lo[0] = 0.0;
  // Right: M_{n−1} = ((h_{n−3} + h_{n−2}) M_{n−2} − h_{n−2} M_{n−3}) / h_{n−3}.
  const double hl = h[n - 2], hp = h[n - 3];
  di[m - 1] += hl * (hp + hl) / hp;
  lo[m - 1] -= hl * hl / hp;
  up[m - 1] = 0.0;
  // Thomas.
  for (std::size_t r = 1; r < m; ++r) {
    const double w = lo[r] / di[r - 1];
    di[r] -= w * up[r - 1];
    rhs[r] -= w * rhs[r - 1];
  }
  std::vector<double> M(n, 0.0);
  M[m] = rhs[m - 1] / di[m - 1];
  for (std::size_t r = m - 1; r-- > 0;) M[r + 1] = (rhs[r] - up[r] * M[r + 2]) / di[r];
  M[0] = ((h[0] + h[1]) * M[1] - h[0] * M[2]) / h[1];
  M[n - 1] = ((hp + hl) * M[n - 2] - hl * M[n - 3]) / hp;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    b_[i] = slope[i] - h[i] * (2.0 * M[i] + M[i + 1]) / 6.0;
    c_[i] = 0.5 * M[i];
    d_[i] = (M[i + 1] - M[i]) / (6.0 * h[i]);
  }
}

double CubicSpline::gap_at(double t) const {
  const std::size_t i = interval(t);
  return t_[i + 1] - t_[i];
}

}  // namespace regbench
