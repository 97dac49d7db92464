#include "regbench/core/observability.hpp"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "regbench/core/objectives.hpp"
#include "regbench/core/raw_plots.hpp"
#include "regbench/core/row_reduce.hpp"

namespace regbench {
namespace {

std::string component_phrase(BiasComponent c) {
  switch (c) {
    case BiasComponent::kRange: return "range offset";
    case BiasComponent::kAzimuth: return "azimuth offset (a common rotation)";
    case BiasComponent::kElevation: return "elevation offset";
    case BiasComponent::kRangeGain: return "range gain";
    case BiasComponent::kTime: return "clock offset";
  }
  return "?";
}

std::string join_ids(const std::vector<std::string>& ids) {
  std::string s;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i > 0) s += i + 1 == ids.size() ? " and " : ", ";
    s += ids[i];
  }
  return s;
}

}  // namespace

std::string describe_direction(const BiasLayout& layout, const std::vector<Sensor>& sensors,
                               const Eigen::VectorXd& v_in) {
  const double peak = v_in.cwiseAbs().maxCoeff();
  if (!(peak > 0.0)) return "(zero direction)";
  const Eigen::VectorXd v = v_in / peak;
  std::vector<int> sig;
  for (int k = 0; k < v.size(); ++k)
    if (std::abs(v[k]) > 0.05) sig.push_back(k);
  bool one_component = true;
  for (int k : sig) one_component &= layout.parameter(k).component == layout.parameter(sig[0]).component;
  if (one_component) {
    const BiasComponent c = layout.parameter(sig[0]).component;
    std::vector<std::string> ids;
    for (int k : sig) ids.push_back(sensors[layout.parameter(k).sensor].id);
    if (sig.size() == 1) return "the " + component_phrase(c) + " of " + ids[0];
    bool equal = true;
    for (int k : sig) equal &= std::abs(v[k] - v[sig[0]]) < 0.1;
    if (equal) return "the common " + component_phrase(c) + " of " + join_ids(ids);
    if (sig.size() == 2 && std::abs(v[sig[0]] + v[sig[1]]) < 0.1)
      return "the " + component_phrase(c) + " difference " + ids[0] + " − " + ids[1];
  }
  // Anything else: a weighted sum, largest terms first.
  std::vector<int> order = sig;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(v[a]) > std::abs(v[b]); });
  std::ostringstream os;
  os.precision(2);
  for (std::size_t i = 0; i < order.size(); ++i) {
    const double c = v[order[i]];
    if (i > 0) os << (c < 0 ? " − " : " + ");
    else if (c < 0) os << "−";
    os << std::abs(c) << "·" << layout.parameter(order[i]).name;
  }
  return os.str();
}

Observability analyse_observability(const Problem& problem, const Biases& at,
                                    const ObservabilityOptions& options) {
  const int P = problem.num_parameters();
  const int n = problem.num_sensors();
  const int dim = problem.dimension();
  const AlignedData& a = problem.aligned();
  const BiasLayout& layout = problem.layout();
  Observability obs;
  obs.num_parameters = P;
  obs.fisher = Eigen::MatrixXd::Zero(P, P);
  if (P == 0) {
    obs.full_rank = true;
    obs.crlb = Eigen::MatrixXd::Zero(0, 0);
    obs.observable_basis = Eigen::MatrixXd::Zero(0, 0);
    return obs;
  }
  for (int k = 0; k < problem.num_epochs(); ++k) {
    const Vec3 x = problem.fused_point(k, at);
    std::vector<int> present;
    for (int i = 0; i < n; ++i)
      if (a.sensors[i].present[k] != 0.0) present.push_back(i);
    const int rows = dim * static_cast<int>(present.size());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(rows, dim);
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(rows, P);
    Eigen::VectorXd W(rows);
    for (std::size_t s = 0; s < present.size(); ++s) {
      const int i = present[s];
      const Sensor& sensor = problem.sensors()[i];
      const int r0 = dim * static_cast<int>(s);
      double rho = 0.0;
      const Eigen::Matrix3d Hi = measurement_jacobian(problem.placements()[i], dim, x, at[i].range_gain(), &rho);
      H.block(r0, 0, dim, dim) = Hi.topLeftCorner(dim, dim);
      W[r0] = 1.0 / (sensor.sigma.range_m * sensor.sigma.range_m);
      W[r0 + 1] = 1.0 / (sensor.sigma.azimuth_deg * sensor.sigma.azimuth_deg);
      if (dim == 3) W[r0 + 2] = 1.0 / (sensor.third_sigma() * sensor.third_sigma());
      auto col = [&](BiasComponent c) { return layout.index_of(i, c); };
      if (int c = col(BiasComponent::kRange); c >= 0) E(r0, c) = 1.0;
      if (int c = col(BiasComponent::kAzimuth); c >= 0) E(r0 + 1, c) = 1.0;
      if (int c = col(BiasComponent::kElevation); c >= 0 && dim == 3 && !sensor.measures_height())
        E(r0 + 2, c) = 1.0;
      if (int c = col(BiasComponent::kRangeGain); c >= 0) E(r0, c) = rho;
      if (int c = col(BiasComponent::kTime); c >= 0) {
        // t_meas = t_true + b_t: the stamped value at τ + b_t is the truth at τ, so
        // ∂z_pred/∂b_t = −ż, the measured rate.
        const TrackSplines& sp = a.splines[a.window[k]][i];
        const double t = a.time_s[k] + at[i].time_s();
        E(r0, c) = -sp.range_m.derivative(t);
        E(r0 + 1, c) = -sp.azimuth_deg.derivative(t);
        if (dim == 3) E(r0 + 2, c) = -sp.third().derivative(t);
      }
    }
    const Eigen::MatrixXd WH = W.asDiagonal() * H;
    const Eigen::MatrixXd WE = W.asDiagonal() * E;
    const Eigen::MatrixXd HtWH = H.transpose() * WH;
    const Eigen::MatrixXd HtWE = H.transpose() * WE;
    obs.fisher += a.info_weight[k] *
                  (E.transpose() * WE - HtWE.transpose() * HtWH.ldlt().solve(HtWE));
  }
  return analyse_information(std::move(obs.fisher), problem, options);
}

namespace {

// Per sensor, G of known_target_information by component (BiasComponent order).
using ComponentSums = std::array<double, kNumBiasComponents>;

void add_plot(const Sensor& sensor, int dim, const Plot& p, const Plot* previous, ComponentSums& g) {
  const double wr = 1.0 / (sensor.sigma.range_m * sensor.sigma.range_m);
  const double wa = 1.0 / (sensor.sigma.azimuth_deg * sensor.sigma.azimuth_deg);
  const double w3 = dim == 3 ? 1.0 / (sensor.third_sigma() * sensor.third_sigma()) : 0.0;
  g[0] += wr;
  g[1] += wa;
  if (dim == 3 && !sensor.measures_height()) g[2] += w3;
  g[3] += p.range_m * p.range_m * wr;
  if (!previous) return;
  const double dt = p.time_s - previous->time_s;
  if (!(dt != 0.0)) return;
  const double r = (p.range_m - previous->range_m) / dt;
  const double a = azimuth_difference(p.azimuth_deg, previous->azimuth_deg) / dt;
  double third = 0.0;
  if (dim == 3)
    third = (third_coordinate(p, sensor.measurement) - third_coordinate(*previous, sensor.measurement)) / dt;
  const double rate2 = r * r * wr + a * a * wa + third * third * w3;
  if (std::isfinite(rate2)) g[4] += rate2;
}

}  // namespace

Eigen::VectorXd known_target_information(const Dataset& data, const PlotsByTarget& by_target,
                                         const BiasLayout& layout) {
  const std::size_t n = data.sensors.size();
  std::vector<ComponentSums> g(n, ComponentSums{});
  std::vector<int> last(n, -1);
  for (const auto& [target, plots] : by_target.plots) {
    for (const int j : plots) {
      const Plot& p = data.plots[static_cast<std::size_t>(j)];
      const auto s = static_cast<std::size_t>(p.sensor);
      add_plot(data.sensors[s], data.dimension, p,
               last[s] >= 0 ? &data.plots[static_cast<std::size_t>(last[s])] : nullptr, g[s]);
      last[s] = j;
    }
    for (const int j : plots) last[static_cast<std::size_t>(data.plots[static_cast<std::size_t>(j)].sensor)] = -1;
  }
  Eigen::VectorXd out(layout.size());
  for (int k = 0; k < layout.size(); ++k) {
    const auto& par = layout.parameter(k);
    out[k] = g[static_cast<std::size_t>(par.sensor)][static_cast<std::size_t>(par.component)];
  }
  return out;
}

Observability analyse_information(Eigen::MatrixXd fisher, const Problem& problem,
                                  const ObservabilityOptions& options) {
  return analyse_information(std::move(fisher), problem.layout(), problem.sensors(), options,
                             known_target_information(problem.dataset(), problem.plots_by_target(), problem.layout()));
}

namespace {

// The Fisher information's spectrum after Jacobi scaling S = D F D, D = diag(1/√F_kk): eigenvalues
// at or below rank_tolerance × the largest span the null space.
struct ScaledSpectrum {
  Eigen::VectorXd scale;  // D's diagonal
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig;
  Eigen::VectorXd lambda;  // ascending
  double lmax = 0.0;
  std::vector<int> null_idx;
};

ScaledSpectrum scaled_spectrum(const Eigen::MatrixXd& fisher, double rank_tolerance) {
  const int P = static_cast<int>(fisher.rows());
  ScaledSpectrum sp;
  sp.scale.resize(P);
  for (int k = 0; k < P; ++k) sp.scale[k] = fisher(k, k) > 0.0 ? 1.0 / std::sqrt(fisher(k, k)) : 1.0;
  const Eigen::MatrixXd S = sp.scale.asDiagonal() * fisher * sp.scale.asDiagonal();
  sp.eig.compute(S);
  sp.lambda = sp.eig.eigenvalues();
  sp.lmax = std::max(sp.lambda.maxCoeff(), 0.0);
  for (int k = 0; k < P; ++k)
    if (!(sp.lambda[k] > rank_tolerance * sp.lmax)) sp.null_idx.push_back(k);
  return sp;
}

// Rank deficient: the bound J⁺ = D (Σ over observable eigenpairs of u uᵀ/λ) D, and the σ of each
// parameter that stays estimable.
void pseudo_inverse_bound(Observability& obs, const ScaledSpectrum& sp, double rank_tolerance) {
  const int P = obs.num_parameters;
  Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(P, P);
  for (int k = 0; k < P; ++k)
    if (sp.lambda[k] > rank_tolerance * sp.lmax)
      pinv += sp.eig.eigenvectors().col(k) * sp.eig.eigenvectors().col(k).transpose() / sp.lambda[k];
  obs.crlb = sp.scale.asDiagonal() * pinv * sp.scale.asDiagonal();
  // A single parameter keeps its bound where it is estimable, i.e. its unit vector is orthogonal
  // to the null space (a sensor without plots leaves only its own parameters unknown); then
  // e_kᵀ J⁺ e_k is its bound. The null space of J is D·null(S), so e_k ⊥ it iff u_k = 0 for every
  // null eigenvector u of S.
  obs.crlb_sigma.assign(P, std::numeric_limits<double>::quiet_NaN());
  for (int k = 0; k < P; ++k) {
    double leak = 0.0;
    for (int idx : sp.null_idx) leak = std::max(leak, std::abs(sp.eig.eigenvectors()(k, idx)));
    if (leak < 1e-6) obs.crlb_sigma[k] = std::sqrt(std::max(0.0, obs.crlb(k, k)));
  }
}

// The null directions in parameter space, v = D u (a sparse basis by row reduction, each described),
// and the observable subspace: their orthogonal complement.
void null_space(Observability& obs, const ScaledSpectrum& sp, const BiasLayout& layout,
                const std::vector<Sensor>& sensors) {
  const int P = obs.num_parameters;
  Eigen::MatrixXd N(sp.null_idx.size(), P);
  for (std::size_t r = 0; r < sp.null_idx.size(); ++r)
    N.row(static_cast<int>(r)) = (sp.scale.asDiagonal() * sp.eig.eigenvectors().col(sp.null_idx[r])).transpose();
  row_reduce(N);
  for (int r = 0; r < N.rows(); ++r) {
    Direction d;
    d.vector = N.row(r).transpose().normalized();
    d.eigenvalue = 0.0;
    d.sigma = std::numeric_limits<double>::infinity();
    d.words = describe_direction(layout, sensors, d.vector);
    obs.unobservable.push_back(d);
  }
  Eigen::MatrixXd Nt = N.transpose();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(Nt);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(P, P);
  obs.observable_basis = Q.rightCols(P - static_cast<int>(N.rows()));
}

// The weakest observable directions: the smallest eigenvalue always, and any below weak_ratio.
void weak_directions(Observability& obs, const ScaledSpectrum& sp, const ObservabilityOptions& options,
                     const BiasLayout& layout, const std::vector<Sensor>& sensors) {
  for (int k = 0; k < obs.num_parameters; ++k) {
    if (!(sp.lambda[k] > options.rank_tolerance * sp.lmax)) continue;
    const bool weakest = k == static_cast<int>(sp.null_idx.size());
    if (!weakest && sp.lambda[k] >= options.weak_ratio * sp.lmax) continue;
    Direction d;
    d.vector = (sp.scale.asDiagonal() * sp.eig.eigenvectors().col(k)).normalized();
    d.eigenvalue = sp.lambda[k];
    d.sigma = std::sqrt(d.vector.dot(obs.crlb * d.vector));
    d.words = describe_direction(layout, sensors, d.vector);
    obs.weak.push_back(d);
  }
}

// Zeroes the row and column of each parameter the targets' elimination leaves at rounding level
// against what its plots would give with the targets known (the header comment).
void zero_starved_parameters(Eigen::MatrixXd& fisher, const Eigen::VectorXd& known_target, double tolerance) {
  if (known_target.size() != fisher.rows()) return;
  for (int k = 0; k < fisher.rows(); ++k) {
    const double g = known_target[k];
    // (NaN or infinite information is not starved: left for the callers' checks to see)
    if (!(g > 0.0 && std::isfinite(g) && fisher(k, k) <= tolerance * g)) continue;
    fisher.row(k).setZero();
    fisher.col(k).setZero();
  }
}

}  // namespace

Observability analyse_information(Eigen::MatrixXd fisher, const BiasLayout& layout,
                                  const std::vector<Sensor>& sensors,
                                  const ObservabilityOptions& options, const Eigen::VectorXd& known_target) {
  const int P = static_cast<int>(fisher.rows());
  Observability obs;
  obs.num_parameters = P;
  obs.fisher = 0.5 * (fisher + fisher.transpose());
  if (P == 0) {
    obs.full_rank = true;
    obs.crlb = Eigen::MatrixXd::Zero(0, 0);
    obs.observable_basis = Eigen::MatrixXd::Zero(0, 0);
    return obs;
  }
  zero_starved_parameters(obs.fisher, known_target, options.rank_tolerance);
  const ScaledSpectrum sp = scaled_spectrum(obs.fisher, options.rank_tolerance);
  obs.rank = P - static_cast<int>(sp.null_idx.size());
  obs.full_rank = obs.rank == P;
  obs.condition = obs.full_rank ? sp.lmax / sp.lambda[0] : std::numeric_limits<double>::infinity();
  if (obs.full_rank) {
    obs.crlb = obs.fisher.inverse();
    for (int k = 0; k < P; ++k) obs.crlb_sigma.push_back(std::sqrt(obs.crlb(k, k)));
    obs.observable_basis = Eigen::MatrixXd::Identity(P, P);
  } else {
    pseudo_inverse_bound(obs, sp, options.rank_tolerance);
    null_space(obs, sp, layout, sensors);
  }
  weak_directions(obs, sp, options, layout, sensors);
  return obs;
}

std::vector<std::string> Observability::summary() const {
  std::vector<std::string> out;
  std::ostringstream os;
  os << "rank " << rank << " of " << num_parameters << ", condition number ";
  if (std::isfinite(condition)) os << condition; else os << "inf";
  out.push_back(os.str());
  for (const auto& d : unobservable) out.push_back("unobservable: " + d.words);
  for (const auto& d : weak) {
    std::ostringstream w;
    w.precision(3);
    w << "weakest observable direction: " << d.words << " (CRLB sigma " << d.sigma << " along it)";
    out.push_back(w.str());
  }
  return out;
}

}  // namespace regbench
