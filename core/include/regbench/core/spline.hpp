#pragma once
// CubicSpline: piecewise cubic interpolation with not-a-knot end conditions, so that data sampled
// from any cubic polynomial is reproduced exactly (a natural spline would bend the ends). With 3
// nodes it is the interpolating parabola, with 2 the straight line. No extrapolation: evaluating
// outside [front, back] is the caller's error (contains() tells).
//
// evaluate() is a template so that automatic differentiation (Ceres jets) can flow through a
// shifted evaluation time t + b_t; the interval is found from the scalar part of t.
#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <vector>

namespace regbench {

template <class T>
inline double scalar_part(const T& v) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(v);
  } else {
    return v.a;  // ceres::Jet
  }
}

class CubicSpline {
 public:
  CubicSpline() = default;
  // t strictly increasing, y.size() == t.size() >= 2. Throws std::invalid_argument otherwise.
  CubicSpline(std::vector<double> t, const std::vector<double>& y);

  bool empty() const { return t_.empty(); }
  double front() const { return t_.front(); }
  double back() const { return t_.back(); }
  bool contains(double t) const { return !t_.empty() && t >= t_.front() && t <= t_.back(); }
  const std::vector<double>& nodes() const { return t_; }
  // Length of the node interval that contains t (the gap the interpolation bridges there).
  double gap_at(double t) const;

  template <class T>
  T evaluate(const T& t) const {
    const std::size_t i = interval(scalar_part(t));
    const T h = t - T(t_[i]);
    return T(a_[i]) + h * (T(b_[i]) + h * (T(c_[i]) + h * T(d_[i])));
  }
  // dy/dt.
  template <class T>
  T derivative(const T& t) const {
    const std::size_t i = interval(scalar_part(t));
    const T h = t - T(t_[i]);
    return T(b_[i]) + h * (T(2.0 * c_[i]) + h * T(3.0 * d_[i]));
  }

 private:
  std::size_t interval(double t) const {
    auto it = std::upper_bound(t_.begin(), t_.end(), t);
    std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
    return std::min(i, t_.size() - 2);
  }
  std::vector<double> t_, a_, b_, c_, d_;
};

}  // namespace regbench
