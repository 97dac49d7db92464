#include "regbench/core/metrics.hpp"

#include <cmath>

#include "regbench/core/units.hpp"

namespace regbench {

std::vector<double> parameter_error(const std::vector<double>& estimate,
                                    const std::vector<double>& truth) {
  std::vector<double> e(estimate.size());
  for (std::size_t k = 0; k < e.size(); ++k) e[k] = estimate[k] - truth[k];
  return e;
}

std::vector<double> observable_error(const Observability& obs, const std::vector<double>& error) {
  if (obs.full_rank) return error;
  const Eigen::Map<const Eigen::VectorXd> e(error.data(), static_cast<Eigen::Index>(error.size()));
  const Eigen::VectorXd p = obs.observable_basis * (obs.observable_basis.transpose() * e);
  return std::vector<double>(p.data(), p.data() + p.size());
}

double residual_rms(const Problem& problem, const Biases& biases) {
  const AlignedData& a = problem.aligned();
  const int n = problem.num_sensors();
  double sum = 0.0;
  long count = 0;
  std::vector<Vec3> p(n);
  for (int k = 0; k < problem.num_epochs(); ++k) {
    for (int i = 0; i < n; ++i)
      if (a.sensors[i].present[k] != 0.0) p[i] = problem.corrected_point(i, k, biases[i]);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (a.sensors[i].present[k] != 0.0 && a.sensors[j].present[k] != 0.0) {
          sum += (p[i] - p[j]).squaredNorm();
          ++count;
        }
  }
  return count ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

Vec3 corrected_point_about(const Problem& problem, int sensor, int epoch, const SensorBias& bias,
                           const Vec3& origin) {
  Vec3 q = problem.corrected_point(sensor, epoch, bias) - origin;
  if (problem.dimension() == 2) q.z() = 0.0;
  return q;
}

PairFigures pair_figures(const Problem& problem, const Biases& biases, int sensor_a, int sensor_b,
                         const Vec3* origin) {
  const AlignedData& a = problem.aligned();
  const Vec3 o = origin ? *origin : problem.placements()[sensor_a].origin;
  PairFigures f;
  double sr = 0, srr = 0, sa = 0, saa = 0;
  for (int k = 0; k < problem.num_epochs(); ++k) {
    if (a.sensors[sensor_a].present[k] == 0.0 || a.sensors[sensor_b].present[k] == 0.0) continue;
    const Polar qa = enu_to_polar(corrected_point_about(problem, sensor_a, k, biases[sensor_a], o));
    const Polar qb = enu_to_polar(corrected_point_about(problem, sensor_b, k, biases[sensor_b], o));
    const double dr = qa.range_m - qb.range_m;
    const double da = wrap_deg_180(qa.azimuth_deg - qb.azimuth_deg);
    sr += dr;
    srr += dr * dr;
    sa += da;
    saa += da * da;
    ++f.epochs;
  }
  if (f.epochs == 0) return f;
  const double m = f.epochs;
  f.range_mean_m = sr / m;
  f.range_rms_m = std::sqrt(srr / m);
  f.azimuth_mean_deg = sa / m;
  f.azimuth_rms_deg = std::sqrt(saa / m);
  return f;
}

}  // namespace regbench
