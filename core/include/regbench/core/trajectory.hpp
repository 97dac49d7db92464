#pragma once
// Target trajectory models: a target's common-frame position as a function of (true) time, linear
// in a small set of parameters ("points" of `dimension` coordinates each, point-major layout:
// parameter index = point · dimension + coordinate).
//
//  - Constant velocity (CV): points p (position at t0) and v (velocity),
//        x(t) = p + (t − t0)·v,      basis weights (1, t − t0) on points (0, 1).
//  - Uniform cubic B-spline: knots t0 + iΔ (i = 0 … L), control points c_0 … c_{L+2}. On interval
//    i (t0 + iΔ ≤ t < t0 + (i+1)Δ), with u = (t − t0)/Δ − i ∈ [0, 1),
//        x(t) = Σ_{j=0..3} B_j(u) c_{i+j},
//        B_0 = (1−u)³/6, B_1 = (3u³ − 6u² + 4)/6, B_2 = (−3u³ + 3u² + 3u + 1)/6, B_3 = u³/6,
//    and ẋ(t) = Σ B_j'(u) c_{i+j} / Δ. The basis reproduces every cubic polynomial exactly, so the
//    spline model contains the CV motion (and its Fisher information of the biases is never above
//    the CV model's). Outside [t0, t0 + LΔ] the end interval's polynomial is extrapolated (a clock
//    offset may move a plot's true time a little past the ends).
//
// Evaluation is templated on the scalar so that Ceres jets can flow through the time when the
// clock offset is free; the interval is chosen from the scalar part of t.
//
// Knot rule (choose_knot_spacing). The spacing is no denser than the data support and the scan
// periods allow: every sensor that sees the target has on average at least `min_plots_per_interval`
// plots in a knot interval, Δ = min_plots_per_interval · max_s (span_s / (n_s − 1)) over the
// sensors s with n_s ≥ min_plots_to_count plots of the target in span_s (else over those with
// n_s ≥ 2). With that, every interval is determined by each such sensor on its own, the spline
// cannot follow one sensor's noise, and the extra freedom costs the biases little information. A
// sensor with only a few plots of the target (at the edge of its coverage) cannot fill an interval
// anyway: its plots ride on the trajectory the others determine, and counting it would hold a
// turning track of many plots to one interval. It is no sparser than the track: Δ ≤ the track's span (one
// interval at least). The rule assumes the acceleration changes little over Δ; manoeuvring targets
// need denser knots — pass a smaller spacing, or let the data choose (raw_plot_bound.hpp,
// selected_trajectories: nested CV and spline candidates down to 2 plots of every sensor per
// interval, chosen by χ² and likelihood-ratio tests).
#include "regbench/core/eigen_abi.hpp"
#include <algorithm>
#include <cmath>
#include <vector>

#include "regbench/core/geometry.hpp"
#include "regbench/core/spline.hpp"  // scalar_part

namespace regbench {

enum class TrajectoryKind { kConstantVelocity, kCubicSpline };

struct TrajectoryModel {
  TrajectoryKind kind = TrajectoryKind::kConstantVelocity;
  int dimension = 2;          // coordinates modelled: 2 (x, y; z ≡ 0) or 3
  double t0 = 0.0;            // CV: reference time; spline: first knot
  double knot_spacing = 1.0;  // spline: Δ
  int num_intervals = 1;      // spline: L

  static TrajectoryModel constant_velocity(int dimension, double t0);
  // A spline over [t_begin, t_end] with spacing close to `spacing` (the span divided into
  // ceil(span / spacing) equal intervals).
  static TrajectoryModel cubic_spline(int dimension, double t_begin, double t_end, double spacing);

  int num_points() const { return kind == TrajectoryKind::kConstantVelocity ? 2 : num_intervals + 3; }
  int num_parameters() const { return num_points() * dimension; }
  int support() const { return kind == TrajectoryKind::kConstantVelocity ? 2 : 4; }

  // Weights of position (w) and velocity (dw) on points first … first + support() − 1.
  template <class T>
  int basis(const T& t, T* w, T* dw) const {
    if (kind == TrajectoryKind::kConstantVelocity) {
      w[0] = T(1.0);
      w[1] = t - T(t0);
      dw[0] = T(0.0);
      dw[1] = T(1.0);
      return 0;
    }
    const double s = (scalar_part(t) - t0) / knot_spacing;
    const int i = std::clamp(static_cast<int>(std::floor(s)), 0, num_intervals - 1);
    const T u = (t - T(t0)) / T(knot_spacing) - T(static_cast<double>(i));
    const T v = T(1.0) - u, u2 = u * u, u3 = u2 * u;
    w[0] = v * v * v / T(6.0);
    w[1] = (T(3.0) * u3 - T(6.0) * u2 + T(4.0)) / T(6.0);
    w[2] = (T(-3.0) * u3 + T(3.0) * u2 + T(3.0) * u + T(1.0)) / T(6.0);
    w[3] = u3 / T(6.0);
    const T inv = T(1.0 / knot_spacing);
    dw[0] = -v * v / T(2.0) * inv;
    dw[1] = (T(3.0) * u2 - T(4.0) * u) / T(2.0) * inv;
    dw[2] = (T(-3.0) * u2 + T(2.0) * u + T(1.0)) / T(2.0) * inv;
    dw[3] = u2 / T(2.0) * inv;
    return i;
  }

  // Position (and velocity when `vel` is given) at time t; three coordinates, z = 0 in 2-D.
  template <class T>
  void evaluate(const T* params, const T& t, T* pos, T* vel = nullptr) const {
    T w[4], dw[4];
    const int first = basis(t, w, dw);
    for (int k = 0; k < 3; ++k) {
      pos[k] = T(0.0);
      if (vel) vel[k] = T(0.0);
    }
    for (int j = 0; j < support(); ++j)
      for (int k = 0; k < dimension; ++k) {
        const T& c = params[(first + j) * dimension + k];
        pos[k] += w[j] * c;
        if (vel) vel[k] += dw[j] * c;
      }
  }
};

struct KnotRule {
  int min_plots_per_interval = 8;  // per sensor that sees the target, on average
  int min_plots_to_count = 8;      // a sensor with fewer plots of the target does not set Δ
};

// Δ of the knot rule above for one target; `times_by_sensor` holds each sensor's plot times of it.
double choose_knot_spacing(const std::vector<std::vector<double>>& times_by_sensor, const KnotRule& rule);

// Linear least-squares fit of a model to points p_j at times t_j (unweighted), with a faint
// second-difference penalty on the spline's control points so that intervals without points are
// bridged smoothly instead of being undetermined. Returns the parameters. The normal matrix is
// banded (banded_spd.hpp): time and memory linear in the number of points.
std::vector<double> fit_trajectory(const TrajectoryModel& model, const std::vector<double>& times,
                                   const std::vector<Vec3>& points);

// The parameters under `to` of the trajectory `params` under `from`, exactly, where `to` contains
// `from` (nested model selection starts each candidate at the previous one's answer):
//  - CV → any spline: a cubic B-spline reproduces a line with c_k = x(t0 + (k − 1)Δ), since
//    Σ_j B_j(u)·j = u + 1;
//  - spline → the spline over the same knots' span with half the spacing (uniform subdivision,
//    c_k tied to t0 + (k − 1)Δ): c'_{2j−1} = (c_{j−1} + 6c_j + c_{j+1})/8, c'_{2j} = (c_j + c_{j+1})/2;
//  - CV → CV with another t0: p' = p + (t0' − t0)·v, v' = v; the same model: a copy.
// Returns an empty vector when `to` does not contain `from` in one of these ways.
std::vector<double> embed_trajectory(const TrajectoryModel& from, const std::vector<double>& params,
                                     const TrajectoryModel& to);

}  // namespace regbench
