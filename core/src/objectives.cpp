#include "regbench/core/objectives.hpp"

#include "regbench/core/point_jacobian.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>

namespace regbench {
namespace {

constexpr int kBlock = 256;  // epochs per partial sum: fixes the summation order

// Per-sensor quantities of one evaluation: the bias enters through these only.
struct SensorCoefficients {
  double bias[kNumBiasComponents];
  double inv_gain;      // 1 / (1 + g)
  double cos_az, sin_az;  // of b_θ
  double cos_el, sin_el;  // of b_φ
  bool shifted;         // b_t ≠ 0: take the direct path
  bool height;          // a range–azimuth–height sensor in 3-D: corrected_height_block
};

SensorCoefficients coefficients(const Problem& p, int sensor, const double* x) {
  const BiasLayout& layout = p.layout();
  SensorCoefficients c{};
  for (BiasComponent comp : kAllBiasComponents) {
    const int k = layout.index_of(sensor, comp);
    c.bias[static_cast<int>(comp)] = k < 0 ? 0.0 : x[k];
  }
  c.inv_gain = 1.0 / (1.0 + c.bias[3]);
  c.cos_az = std::cos(deg_to_rad(c.bias[1]));
  c.sin_az = std::sin(deg_to_rad(c.bias[1]));
  c.cos_el = std::cos(deg_to_rad(c.bias[2]));
  c.sin_el = std::sin(deg_to_rad(c.bias[2]));
  c.shifted = c.bias[4] != 0.0;
  c.height = p.dimension() == 3 && p.sensors()[sensor].measures_height();
  return c;
}

// Corrected common-frame points of one sensor for epochs [k0, k0 + len): the trig-free kernel.
template <int Dim, bool Rotate>
void corrected_block(const SensorSamples& s, const SensorPlacement& pl, const SensorCoefficients& c,
                     int k0, int len, double* __restrict X, double* __restrict Y, double* __restrict Z) {
  const double* __restrict r = s.range_m.data() + k0;
  const double* __restrict saz = s.sin_az.data() + k0;
  const double* __restrict caz = s.cos_az.data() + k0;
  const double* __restrict sel = s.sin_el.data() + k0;
  const double* __restrict cel = s.cos_el.data() + k0;
  const double br = c.bias[0], ig = c.inv_gain, cb = c.cos_az, sb = c.sin_az;
  const double ceb = c.cos_el, seb = c.sin_el;
  const double ox = pl.origin[0], oy = pl.origin[1], oz = pl.origin[2];
  const Mat3& R = pl.rotation;
  const double r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1),
               r12 = R(1, 2), r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
#pragma omp simd
  for (int k = 0; k < len; ++k) {
    const double rho = (r[k] - br) * ig;
    const double sa = saz[k] * cb - caz[k] * sb;  // sin(θ − b_θ)
    const double ca = caz[k] * cb + saz[k] * sb;  // cos(θ − b_θ)
    double lx, ly, lz = 0.0;
    if constexpr (Dim == 3) {
      const double se = sel[k] * ceb - cel[k] * seb;  // sin(φ − b_φ)
      const double ce = cel[k] * ceb + sel[k] * seb;  // cos(φ − b_φ)
      const double h = rho * ce;
      lx = h * sa;
      ly = h * ca;
      lz = rho * se;
    } else {
      lx = rho * sa;
      ly = rho * ca;
    }
    if constexpr (Rotate) {
      X[k] = r00 * lx + r01 * ly + r02 * lz + ox;
      Y[k] = r10 * lx + r11 * ly + r12 * lz + oy;
      Z[k] = r20 * lx + r21 * ly + r22 * lz + oz;
    } else {
      X[k] = lx + ox;
      Y[k] = ly + oy;
      Z[k] = lz + oz;
    }
  }
}

// The same for a range–azimuth–height sensor (measurement_model.hpp), still trig-free: the
// azimuth's sine and cosine by angle addition give Euler's radius R(θ − b_θ) = 1/(cos²/M + sin²/N),
// then sin φ = ((h − h_s)(2R + h + h_s) − ρ²)/(2ρ(R + h_s)) (flat: (h − h_s)/ρ), clamped as there.
template <bool Flat, bool Rotate>
void corrected_height_block(const SensorSamples& s, const SensorPlacement& pl, const SensorCoefficients& c,
                            int k0, int len, double* __restrict X, double* __restrict Y, double* __restrict Z) {
  const double* __restrict r = s.range_m.data() + k0;
  const double* __restrict saz = s.sin_az.data() + k0;
  const double* __restrict caz = s.cos_az.data() + k0;
  const double* __restrict hgt = s.height_m.data() + k0;
  const double br = c.bias[0], ig = c.inv_gain, cb = c.cos_az, sb = c.sin_az;
  const double hs = pl.site_height_m;
  const double inv_m = Flat ? 0.0 : 1.0 / pl.meridian_radius_m, inv_n = Flat ? 0.0 : 1.0 / pl.normal_radius_m;
  constexpr double kMax = 1.0 - 1e-12;
  const double ox = pl.origin[0], oy = pl.origin[1], oz = pl.origin[2];
  const Mat3& R = pl.rotation;
  const double r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1),
               r12 = R(1, 2), r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
#pragma omp simd
  for (int k = 0; k < len; ++k) {
    const double rho = (r[k] - br) * ig;
    const double sa = saz[k] * cb - caz[k] * sb;  // sin(θ − b_θ)
    const double ca = caz[k] * cb + saz[k] * sb;  // cos(θ − b_θ)
    const double dh = hgt[k] - hs;
    double se;
    if constexpr (Flat) {
      se = dh / rho;
    } else {
      const double radius = 1.0 / (ca * ca * inv_m + sa * sa * inv_n);
      se = (dh * (2.0 * radius + hgt[k] + hs) - rho * rho) / (2.0 * rho * (radius + hs));
    }
    se = std::min(kMax, std::max(-kMax, se));
    const double hz = rho * std::sqrt(1.0 - se * se);
    const double lx = hz * sa, ly = hz * ca, lz = rho * se;
    if constexpr (Rotate) {
      X[k] = r00 * lx + r01 * ly + r02 * lz + ox;
      Y[k] = r10 * lx + r11 * ly + r12 * lz + oy;
      Z[k] = r20 * lx + r21 * ly + r22 * lz + oz;
    } else {
      X[k] = lx + ox;
      Y[k] = ly + oy;
      Z[k] = lz + oz;
    }
  }
}

void corrected_block_dispatch(const Problem& p, int sensor, const SensorCoefficients& c, int k0,
                              int len, double* X, double* Y, double* Z) {
  const SensorSamples& s = p.aligned().sensors[sensor];
  const SensorPlacement& pl = p.placements()[sensor];
  if (c.shifted) {  // off the node (clock offset) or a height sensor: samples + trig per point
    for (int k = 0; k < len; ++k) {
      if (s.present[k0 + k] == 0.0) {
        X[k] = Y[k] = Z[k] = 0.0;
        continue;
      }
      double z[3];
      measurement_at(p, sensor, k0 + k, c.bias[4], z);
      const Vec3 q = corrected_point_direct(pl, p.dimension(), z[0], z[1], z[2], c.bias);
      X[k] = q[0];
      Y[k] = q[1];
      Z[k] = q[2];
    }
    return;
  }
  const bool rot = !pl.identity_rotation;
  if (c.height) {
    if (pl.flat_earth)
      rot ? corrected_height_block<true, true>(s, pl, c, k0, len, X, Y, Z)
          : corrected_height_block<true, false>(s, pl, c, k0, len, X, Y, Z);
    else
      rot ? corrected_height_block<false, true>(s, pl, c, k0, len, X, Y, Z)
          : corrected_height_block<false, false>(s, pl, c, k0, len, X, Y, Z);
    return;
  }
  if (p.dimension() == 3) {
    rot ? corrected_block<3, true>(s, pl, c, k0, len, X, Y, Z)
        : corrected_block<3, false>(s, pl, c, k0, len, X, Y, Z);
  } else {
    corrected_block<2, false>(s, pl, c, k0, len, X, Y, Z);
  }
}

template <int Dim>
double pair_distance_sum(const double* __restrict Xi, const double* __restrict Yi,
                         const double* __restrict Zi, const double* __restrict Xj,
                         const double* __restrict Yj, const double* __restrict Zj,
                         const double* __restrict wi, const double* __restrict wj, int len) {
  double acc = 0.0;
#pragma omp simd reduction(+ : acc)
  for (int k = 0; k < len; ++k) {
    const double dx = Xi[k] - Xj[k];
    const double dy = Yi[k] - Yj[k];
    double d2 = dx * dx + dy * dy;
    if constexpr (Dim == 3) {
      const double dz = Zi[k] - Zj[k];
      d2 += dz * dz;
    }
    acc += wi[k] * wj[k] * std::sqrt(d2);
  }
  return acc;
}

std::array<double, kNumBiasComponents> full_bias(const BiasLayout& layout, int sensor, const double* x) {
  std::array<double, kNumBiasComponents> b{};
  for (BiasComponent c : kAllBiasComponents) {
    const int k = layout.index_of(sensor, c);
    if (k >= 0) b[static_cast<int>(c)] = x[k];
  }
  return b;
}

// Two sensors, no clock offset: every epoch has both present (an epoch needs two), so the distance
// is computed in one fused loop straight from the samples, with no block buffer and no presence
// weights. Summed in the same fixed blocks as the general path.
template <int Dim, bool Rotate0, bool Rotate1>
double two_sensor_distance_sum(const Problem& p, const SensorCoefficients& c0,
                               const SensorCoefficients& c1) {
  const SensorSamples& s0 = p.aligned().sensors[0];
  const SensorSamples& s1 = p.aligned().sensors[1];
  const SensorPlacement& p0 = p.placements()[0];
  const SensorPlacement& p1 = p.placements()[1];
  const Mat3& R0 = p0.rotation;
  const Mat3& R1 = p1.rotation;
  const double a00 = R0(0, 0), a01 = R0(0, 1), a02 = R0(0, 2), a10 = R0(1, 0), a11 = R0(1, 1),
               a12 = R0(1, 2), a20 = R0(2, 0), a21 = R0(2, 1), a22 = R0(2, 2);
  const double b00 = R1(0, 0), b01 = R1(0, 1), b02 = R1(0, 2), b10 = R1(1, 0), b11 = R1(1, 1),
               b12 = R1(1, 2), b20 = R1(2, 0), b21 = R1(2, 1), b22 = R1(2, 2);
  const Vec3 d0 = p0.origin - p1.origin;  // the sites' offset, folded into one constant
  const double ox = d0[0], oy = d0[1], oz = d0[2];
  const double br0 = c0.bias[0], ig0 = c0.inv_gain, cb0 = c0.cos_az, sb0 = c0.sin_az,
               ce0 = c0.cos_el, se0 = c0.sin_el;
  const double br1 = c1.bias[0], ig1 = c1.inv_gain, cb1 = c1.cos_az, sb1 = c1.sin_az,
               ce1 = c1.cos_el, se1 = c1.sin_el;
  const int m = p.num_epochs();
  double total = 0.0;
  for (int k0 = 0; k0 < m; k0 += kBlock) {
    const int len = std::min(kBlock, m - k0);
    const double* __restrict r0 = s0.range_m.data() + k0;
    const double* __restrict sa0 = s0.sin_az.data() + k0;
    const double* __restrict ca0 = s0.cos_az.data() + k0;
    const double* __restrict sl0 = s0.sin_el.data() + k0;
    const double* __restrict cl0 = s0.cos_el.data() + k0;
    const double* __restrict r1 = s1.range_m.data() + k0;
    const double* __restrict sa1 = s1.sin_az.data() + k0;
    const double* __restrict ca1 = s1.cos_az.data() + k0;
    const double* __restrict sl1 = s1.sin_el.data() + k0;
    const double* __restrict cl1 = s1.cos_el.data() + k0;
    double acc = 0.0;
#pragma omp simd reduction(+ : acc)
    for (int k = 0; k < len; ++k) {
      const double rho0 = (r0[k] - br0) * ig0;
      const double rho1 = (r1[k] - br1) * ig1;
      const double s0a = sa0[k] * cb0 - ca0[k] * sb0, c0a = ca0[k] * cb0 + sa0[k] * sb0;
      const double s1a = sa1[k] * cb1 - ca1[k] * sb1, c1a = ca1[k] * cb1 + sa1[k] * sb1;
      double x0, y0, z0 = 0.0, x1, y1, z1 = 0.0;
      if constexpr (Dim == 3) {
        const double s0e = sl0[k] * ce0 - cl0[k] * se0, c0e = cl0[k] * ce0 + sl0[k] * se0;
        const double s1e = sl1[k] * ce1 - cl1[k] * se1, c1e = cl1[k] * ce1 + sl1[k] * se1;
        const double h0 = rho0 * c0e, h1 = rho1 * c1e;
        x0 = h0 * s0a;
        y0 = h0 * c0a;
        z0 = rho0 * s0e;
        x1 = h1 * s1a;
        y1 = h1 * c1a;
        z1 = rho1 * s1e;
      } else {
        x0 = rho0 * s0a;
        y0 = rho0 * c0a;
        x1 = rho1 * s1a;
        y1 = rho1 * c1a;
      }
      if constexpr (Rotate0) {
        const double u = a00 * x0 + a01 * y0 + a02 * z0, v = a10 * x0 + a11 * y0 + a12 * z0,
                     w = a20 * x0 + a21 * y0 + a22 * z0;
        x0 = u;
        y0 = v;
        z0 = w;
      }
      if constexpr (Rotate1) {
        const double u = b00 * x1 + b01 * y1 + b02 * z1, v = b10 * x1 + b11 * y1 + b12 * z1,
                     w = b20 * x1 + b21 * y1 + b22 * z1;
        x1 = u;
        y1 = v;
        z1 = w;
      }
      const double dx = x0 - x1 + ox, dy = y0 - y1 + oy;
      double d2 = dx * dx + dy * dy;
      if constexpr (Dim == 3) {
        const double dz = z0 - z1 + oz;
        d2 += dz * dz;
      }
      acc += std::sqrt(d2);
    }
    total += acc;
  }
  return total;
}

double two_sensor_dispatch(const Problem& p, const SensorCoefficients& c0,
                           const SensorCoefficients& c1) {
  if (p.dimension() == 2) return two_sensor_distance_sum<2, false, false>(p, c0, c1);
  const bool r0 = !p.placements()[0].identity_rotation, r1 = !p.placements()[1].identity_rotation;
  if (r0 && r1) return two_sensor_distance_sum<3, true, true>(p, c0, c1);
  if (r0) return two_sensor_distance_sum<3, true, false>(p, c0, c1);
  if (r1) return two_sensor_distance_sum<3, false, true>(p, c0, c1);
  return two_sensor_distance_sum<3, false, false>(p, c0, c1);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
PaperObjective::PaperObjective(const Problem& problem) : problem_(problem) {
  for (int n : problem.aligned().num_present) total_pairs_ += 0.5 * n * (n - 1);
}

double PaperObjective::mean_distance(const double* x) const {
  problem_.count_evaluations(1);
  const int n = problem_.num_sensors();
  const int m = problem_.num_epochs();
  const AlignedData& a = problem_.aligned();
  std::vector<SensorCoefficients> c(n);
  for (int i = 0; i < n; ++i) c[i] = coefficients(problem_, i, x);
  if (n == 2 && !c[0].shifted && !c[1].shifted && !c[0].height && !c[1].height)
    return problem_.checked(two_sensor_dispatch(problem_, c[0], c[1]) / total_pairs_);
  thread_local std::vector<double> buffer;
  buffer.resize(static_cast<std::size_t>(3 * n * kBlock));
  double total = 0.0;
  for (int k0 = 0; k0 < m; k0 += kBlock) {
    const int len = std::min(kBlock, m - k0);
    for (int i = 0; i < n; ++i) {
      double* base = buffer.data() + 3 * i * kBlock;
      corrected_block_dispatch(problem_, i, c[i], k0, len, base, base + kBlock, base + 2 * kBlock);
    }
    double block = 0.0;
    for (int i = 0; i < n; ++i) {
      const double* bi = buffer.data() + 3 * i * kBlock;
      for (int j = i + 1; j < n; ++j) {
        const double* bj = buffer.data() + 3 * j * kBlock;
        const double* wi = a.sensors[i].present.data() + k0;
        const double* wj = a.sensors[j].present.data() + k0;
        block += problem_.dimension() == 3
                     ? pair_distance_sum<3>(bi, bi + kBlock, bi + 2 * kBlock, bj, bj + kBlock,
                                            bj + 2 * kBlock, wi, wj, len)
                     : pair_distance_sum<2>(bi, bi + kBlock, bi + 2 * kBlock, bj, bj + kBlock,
                                            bj + 2 * kBlock, wi, wj, len);
      }
    }
    total += block;
  }
  return problem_.checked(total / total_pairs_);
}

double PaperObjective::mean_distance_direct(const double* x) const {
  problem_.count_evaluations(1);
  const int n = problem_.num_sensors();
  const AlignedData& a = problem_.aligned();
  std::vector<SensorBias> b = problem_.layout().to_biases(x);
  double total = 0.0;
  std::vector<Vec3> p(n);
  for (int k = 0; k < problem_.num_epochs(); ++k) {
    for (int i = 0; i < n; ++i)
      if (a.sensors[i].present[k] != 0.0) p[i] = problem_.corrected_point(i, k, b[i]);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (a.sensors[i].present[k] != 0.0 && a.sensors[j].present[k] != 0.0)
          total += (p[i] - p[j]).norm();
  }
  return problem_.checked(total / total_pairs_);
}

// ---------------------------------------------------------------------------------------------
PairwiseResiduals::PairwiseResiduals(const Problem& problem, Options options)
    : problem_(problem), options_(options) {
  const AlignedData& a = problem.aligned();
  const int m = problem.num_epochs();
  const int n = problem.num_sensors();
  const int dim = problem.dimension();
  offsets_.resize(m + 1);
  if (options_.whiten) whitening_.resize(m);
  std::vector<double> zero(problem.num_parameters(), 0.0);
  for (int k = 0; k < m; ++k) {
    offsets_[k] = num_residuals_;
    const int np = a.num_present[k];
    if (!options_.whiten) {
      num_residuals_ += dim * np;
      continue;
    }
    // The np − 1 contrasts against the first sensor present, d_t = p_t − p_0, have the joint
    // covariance Cov(d_t, d_u) = C_0 + δ_tu C_t: one Cholesky factor per epoch.
    num_residuals_ += dim * (np - 1);
    std::vector<Eigen::Matrix3d> cov;
    for (int i = 0; i < n; ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      const Sensor& s = problem.sensors()[i];
      const auto b = full_bias(problem.layout(), i, zero.data());
      const PointJacobian J = point_jacobian(problem, i, k, b.data());
      const Eigen::Vector3d var = s.measurement_variance(dim);
      cov.push_back(J.d_meas * var.asDiagonal() * J.d_meas.transpose());
    }
    const int rows = dim * (np - 1);
    Eigen::MatrixXd C(rows, rows);
    for (int t = 1; t < np; ++t)
      for (int u = 1; u < np; ++u) {
        Eigen::Matrix3d block = cov[0];
        if (t == u) block += cov[static_cast<std::size_t>(t)];
        C.block(dim * (t - 1), dim * (u - 1), dim, dim) = block.topLeftCorner(dim, dim);
      }
    Eigen::LLT<Eigen::MatrixXd> llt(C);
    whitening_[k] = llt.matrixL().solve(Eigen::MatrixXd::Identity(rows, rows));
  }
  offsets_[m] = num_residuals_;
}

void PairwiseResiduals::evaluate_epoch(int k, const double* x, double* r, double* jac) const {
  const AlignedData& a = problem_.aligned();
  const int n = problem_.num_sensors();
  const int dim = problem_.dimension();
  const int np_params = problem_.num_parameters();
  const BiasLayout& layout = problem_.layout();
  thread_local std::vector<PointJacobian> J;
  thread_local std::vector<int> present;
  J.resize(n);
  present.clear();
  for (int i = 0; i < n; ++i) {
    if (a.sensors[i].present[k] == 0.0) continue;
    present.push_back(i);
    const auto b = full_bias(layout, i, x);
    J[i] = point_jacobian(problem_, i, k, b.data());
  }
  const int rows = epoch_size(k);
  if (jac) std::fill(jac, jac + static_cast<std::size_t>(rows) * np_params, 0.0);
  // Adds coef · ∂p_i/∂x into the rows [row, row + dim) of the Jacobian, through the matrix W.
  auto add_jacobian = [&](int row, int i, double coef, const Eigen::Matrix3d& W) {
    if (!jac) return;
    for (BiasComponent c : kAllBiasComponents) {
      const int col = layout.index_of(i, c);
      if (col < 0) continue;
      const Vec3 d = W * J[i].d_bias.col(static_cast<int>(c)) * coef;
      for (int q = 0; q < dim; ++q) jac[static_cast<std::size_t>(row + q) * np_params + col] += d[q];
    }
  };
  const double npres = static_cast<double>(present.size());
  if (!options_.whiten) {
    Vec3 mean = Vec3::Zero();
    for (int i : present) mean += J[i].p;
    mean /= npres;
    const double s = std::sqrt(npres);
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    int row = 0;
    for (int i : present) {
      const Vec3 d = s * (J[i].p - mean);
      for (int q = 0; q < dim; ++q) r[row + q] = d[q];
      add_jacobian(row, i, s, I);
      for (int j : present) add_jacobian(row, j, -s / npres, I);
      row += dim;
    }
    return;
  }
  // Whitened: r = L_k⁻¹ d with d the contrasts against the first sensor present (constructor).
  const Eigen::MatrixXd& W = whitening_[k];
  thread_local Eigen::VectorXd d;
  thread_local Eigen::MatrixXd D;
  d.resize(rows);
  for (int t = 1; t < static_cast<int>(present.size()); ++t)
    d.segment(dim * (t - 1), dim) = (J[present[t]].p - J[present[0]].p).head(dim);
  Eigen::Map<Eigen::VectorXd>(r, rows) = W * d;
  if (!jac) return;
  D.setZero(rows, np_params);
  for (int t = 1; t < static_cast<int>(present.size()); ++t)
    for (const auto& [i, sign] : {std::pair{present[t], 1.0}, std::pair{present[0], -1.0}})
      for (BiasComponent c : kAllBiasComponents) {
        const int col = layout.index_of(i, c);
        if (col >= 0) D.block(dim * (t - 1), col, dim, 1) += sign * J[i].d_bias.col(static_cast<int>(c)).head(dim);
      }
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jac, rows, np_params) = W * D;
}

void PairwiseResiduals::evaluate(const double* x, double* residuals, double* jacobian) const {
  problem_.count_evaluations(1);
  const int np = problem_.num_parameters();
  for (int k = 0; k < problem_.num_epochs(); ++k)
    evaluate_epoch(k, x, residuals + offsets_[k],
                   jacobian ? jacobian + static_cast<std::size_t>(offsets_[k]) * np : nullptr);
  double squares = 0.0;  // only to count the evaluation failed when a residual is not finite
  for (int i = 0; i < num_residuals_; ++i) squares += residuals[i] * residuals[i];
  problem_.checked(squares);
}

double PairwiseResiduals::sum_of_squares(const double* x) const {
  problem_.count_evaluations(1);
  if (options_.whiten) {
    std::vector<double> r(12 * static_cast<std::size_t>(problem_.num_sensors() * problem_.num_sensors()));
    double total = 0.0;
    for (int k0 = 0; k0 < problem_.num_epochs(); k0 += kBlock) {
      double block = 0.0;
      for (int k = k0; k < std::min(problem_.num_epochs(), k0 + kBlock); ++k) {
        evaluate_epoch(k, x, r.data(), nullptr);
        for (int q = 0; q < epoch_size(k); ++q) block += r[q] * r[q];
      }
      total += block;
    }
    return problem_.checked(total);
  }
  // Unwhitened: the trig-free kernel of the paper objective, then per epoch
  // Σ_{i<j} ‖p_i − p_j‖² = n Σ_i ‖p_i − p̄‖², O(N) per epoch.
  const int n = problem_.num_sensors();
  const int m = problem_.num_epochs();
  const AlignedData& a = problem_.aligned();
  std::vector<SensorCoefficients> c(n);
  for (int i = 0; i < n; ++i) c[i] = coefficients(problem_, i, x);
  thread_local std::vector<double> buffer;
  buffer.resize(static_cast<std::size_t>(3 * n * kBlock + 4 * kBlock));
  double* sx = buffer.data() + 3 * n * kBlock;
  double* sy = sx + kBlock;
  double* sz = sy + kBlock;
  double* cnt = sz + kBlock;
  double total = 0.0;
  for (int k0 = 0; k0 < m; k0 += kBlock) {
    const int len = std::min(kBlock, m - k0);
    std::fill(sx, sx + 4 * kBlock, 0.0);
    for (int i = 0; i < n; ++i) {
      double* X = buffer.data() + 3 * i * kBlock;
      double* Y = X + kBlock;
      double* Z = Y + kBlock;
      corrected_block_dispatch(problem_, i, c[i], k0, len, X, Y, Z);
      const double* w = a.sensors[i].present.data() + k0;
#pragma omp simd
      for (int k = 0; k < len; ++k) {
        sx[k] += w[k] * X[k];
        sy[k] += w[k] * Y[k];
        sz[k] += w[k] * Z[k];
        cnt[k] += w[k];
      }
    }
#pragma omp simd
    for (int k = 0; k < len; ++k) {
      const double inv = 1.0 / cnt[k];
      sx[k] *= inv;
      sy[k] *= inv;
      sz[k] *= inv;
    }
    double block = 0.0;
    for (int i = 0; i < n; ++i) {
      const double* X = buffer.data() + 3 * i * kBlock;
      const double* Y = X + kBlock;
      const double* Z = Y + kBlock;
      const double* w = a.sensors[i].present.data() + k0;
      double acc = 0.0;
#pragma omp simd reduction(+ : acc)
      for (int k = 0; k < len; ++k) {
        const double dx = X[k] - sx[k], dy = Y[k] - sy[k], dz = Z[k] - sz[k];
        acc += w[k] * cnt[k] * (dx * dx + dy * dy + dz * dz);
      }
      block += acc;
    }
    total += block;
  }
  return problem_.checked(total);
}

// ---------------------------------------------------------------------------------------------
MlResiduals::MlResiduals(const Problem& problem) : problem_(problem) {}
int MlResiduals::measurement_size() const { return problem_.dimension(); }
int MlResiduals::target_size() const { return problem_.dimension(); }

double MlResiduals::sum_of_squares(const double* params, const std::vector<double>& targets) const {
  problem_.count_evaluations(1);
  const int n = problem_.num_sensors();
  const int d = target_size();
  std::vector<std::array<double, kNumBiasComponents>> bias(n);
  for (int i = 0; i < n; ++i) bias[i] = full_bias(problem_.layout(), i, params);
  double total = 0.0;
  for (int k = 0; k < problem_.num_epochs(); ++k)
    for (int i = 0; i < n; ++i) {
      if (problem_.aligned().sensors[i].present[k] == 0.0) continue;
      double r[3] = {0, 0, 0};
      residual(i, k, targets.data() + static_cast<std::size_t>(k) * d, bias[i].data(), r);
      total += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    }
  return problem_.checked(total);
}

double MlResiduals::profile_sum_of_squares(const double* params) const {
  problem_.count_evaluations(1);
  const int n = problem_.num_sensors();
  const int d = target_size();
  const Biases b = problem_.layout().to_biases(params);
  std::vector<std::array<double, kNumBiasComponents>> bias(n);
  for (int i = 0; i < n; ++i) bias[i] = full_bias(problem_.layout(), i, params);
  double total = 0.0;
  const double h = 1e-3;  // metres: central differences of the whitened residual in x
  for (int k = 0; k < problem_.num_epochs(); ++k) {
    Vec3 x = problem_.fused_point(k, b);
    double cost = 0.0;
    for (int iter = 0; iter < 4; ++iter) {
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(d, d);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(d);
      cost = 0.0;
      for (int i = 0; i < n; ++i) {
        if (problem_.aligned().sensors[i].present[k] == 0.0) continue;
        double r0[3] = {0, 0, 0};
        residual(i, k, x.data(), bias[i].data(), r0);
        cost += r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
        Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
        for (int c = 0; c < d; ++c) {
          Vec3 xp = x, xm = x;
          xp[c] += h;
          xm[c] -= h;
          double rp[3] = {0, 0, 0}, rm[3] = {0, 0, 0};
          residual(i, k, xp.data(), bias[i].data(), rp);
          residual(i, k, xm.data(), bias[i].data(), rm);
          for (int q = 0; q < 3; ++q) H(q, c) = (rp[q] - rm[q]) / (2 * h);
        }
        const Eigen::Map<const Eigen::Vector3d> rv(r0);
        A += H.topLeftCorner(3, d).transpose() * H.topLeftCorner(3, d);
        g += H.topLeftCorner(3, d).transpose() * rv;
      }
      const Eigen::VectorXd step = A.ldlt().solve(-g);
      if (!step.allFinite()) break;
      for (int c = 0; c < d; ++c) x[c] += step[c];
      if (step.norm() < 1e-6) break;
    }
    double fin = 0.0;
    for (int i = 0; i < n; ++i) {
      if (problem_.aligned().sensors[i].present[k] == 0.0) continue;
      double r0[3] = {0, 0, 0};
      residual(i, k, x.data(), bias[i].data(), r0);
      fin += r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2];
    }
    total += std::min(fin, cost);
  }
  return problem_.checked(total);
}

}  // namespace regbench
