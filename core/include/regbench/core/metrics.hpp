#pragma once
// Metrics (docs/bounds.md §5): bias error, error on the observable subspace, residual RMS, and the paper's
// Table 1 figures (Eq. 19–20).
#include <vector>

#include "regbench/core/observability.hpp"

namespace regbench {

// estimate − truth, per parameter (layout order).
std::vector<double> parameter_error(const std::vector<double>& estimate,
                                    const std::vector<double>& truth);

// The error projected on the observable subspace (equal to the error where J_b is full rank): the
// part of the error that the data could have told. Its norm is what rank-deficient problems judge.
std::vector<double> observable_error(const Observability& obs, const std::vector<double>& error);

// RMS over epochs and sensor pairs of the distance between corrected common-frame points (m).
double residual_rms(const Problem& problem, const Biases& biases);

// Sensor i's corrected point of epoch k relative to a common-frame origin (flat in 2-D): the frame
// of the paper's Eq. 19–20, whose polar coordinates (enu_to_polar) are taken about that origin in the
// common frame's axes, not in any sensor's own frame (that is measurement_model.hpp's true_polar).
Vec3 corrected_point_about(const Problem& problem, int sensor, int epoch, const SensorBias& bias,
                           const Vec3& origin);

// The paper's Eq. 19–20 for sensors a and b: both sensors' corrected points re-expressed in polar
// coordinates about one common origin (by default the site of sensor a), then the signed mean and
// the RMS over the aligned epochs where both are present of (r_a − r_b) and (θ_a − θ_b), the
// azimuth difference wrapped into (−180°, 180°]. The paper prints the signed mean for range.
struct PairFigures {
  int epochs = 0;
  double range_mean_m = 0.0, range_rms_m = 0.0;
  double azimuth_mean_deg = 0.0, azimuth_rms_deg = 0.0;
};
PairFigures pair_figures(const Problem& problem, const Biases& biases, int sensor_a = 0,
                         int sensor_b = 1, const Vec3* origin = nullptr);

}  // namespace regbench
