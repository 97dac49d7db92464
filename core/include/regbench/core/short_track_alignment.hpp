#pragma once
// Short-track alignment: time registration for aircraft that every sensor sees only once or twice
// (a recording of a few seconds, scans of 4–5 s), where the spline alignment has no track to
// interpolate. It produces the same AlignedData as align_splines(), so every epoch method runs on
// it unchanged.
//
// Per aircraft the plots of all sensors, sorted by time, are cut into windows (options: a gap
// longer than max_gap_s or a window longer than max_window_s starts a new one). In a window:
//
//  1. Every plot is placed in the common frame with zero bias, p_j = g_s(z_j) (its sensor's site
//     and rotation; in 3-D the slant geometry of the measured elevation).
//  2. One velocity v̂ for the window (VelocitySource):
//       fit: v_f = Σ_s Σ_j (t_j − t̄_s)(p_j − p̄_s) / S_tt, S_tt = Σ_s Σ_j (t_j − t̄_s)², over the
//            sensors with two or more plots — each sensor keeps its own intercept p̄_s at its mean
//            time t̄_s, so a constant bias cancels from the slope. Cov v_f = Σ (t_j − t̄_s)² C_j / S_tt²
//            with C_j the plot's position covariance from its sensor's σ (exact for this estimator).
//       reported: the mean over the window's plots of the reported ground velocity (speed, heading
//            in the aircraft's local horizontal, rotated into the common frame), σ per horizontal
//            axis reported_velocity_sigma_mps; its vertical rate from the fit, else 0 ± σ_vz.
//       auto: the information-weighted combination of both.
//  3. Each sensor s present in the window gets one constant-velocity model of its own plots,
//     p_s(t) = p̄_s + v̂ (t − t̄_s) (with one plot: the plot itself carried by v̂).
//  4. Epochs are the window's plot times (each sensor keeps its own nodes, M = Σ M_i as in the
//     spline alignment); the sample of sensor s at epoch τ is h_s(p_s(τ)), its measurement of the
//     model position (range, azimuth, elevation from its site). Sensor s is present at τ when one of
//     its plots lies within carry_s of τ; an epoch needs two sensors present.
//
// Propagation error. The carried sample misses the true position by
//     δ = δv̂ (τ − t̄_s) + mean_j ½ a (τ − t_j)²,
// so per sample its position covariance is P = Cov(v̂)·(τ − t̄_s)² + (½ σ_a max_j (τ − t_j)²)² I,
// σ_a the larger of acceleration_sigma_mps2 and the acceleration the reports show (the largest
// change of one sensor's reported velocity between its reports in the window, over their time
// difference: a turning aircraft).
// Projected on the sensor's measurement directions it is a variance per coordinate
// (range: u_rᵀ P u_r; azimuth: u_θᵀ P u_θ / ρ²; elevation: u_φᵀ P u_φ / r², ρ the ground range).
// The methods whiten by one σ per sensor and weight each epoch by info_weight, so the propagation
// error enters as a per-epoch factor of the weight:
//     info_weight_k = f_k / num_present_k,   f_k = mean over present sensors and coordinates of
//                                             σ_c² / (σ_c² + var_c),
// the scalar that keeps the trace of the epoch's whitened information (Σ 1/(σ_c² + var_c) in σ_c²
// units) — exact when the samples' inflations are equal, between the best and the worst sample's
// otherwise. It counts each sample's propagation error as independent; the part common to all
// sensors of an epoch (one v̂ carries them all, in the same direction) is absorbed by the epoch's
// free target position, so the stated σ of a method errs on the large side.
// AlignedData::propagation_sigma_m keeps the largest per-axis propagation σ of each epoch.
//
// Clock offsets. t_meas = t_true + b_t: a sensor's plot stamped t_j was taken at true time t_j − b_t,
// so its value at true time τ is its model at its own-clock time τ + b_t, exactly as for splines.
// TrackSplines holds, per window and sensor, a cubic spline of h_s(p_s(t)) on a grid of at most
// 0.5 s spacing over the window widened by the sensor's clock-offset bounds, so measurement_at's
// evaluation at τ + b_t is the model carried by b_t and its derivative is the model's rate H·v̂.
// The fitted v̂ does not depend on b_t (within-sensor differences), so b_t is seen, as with
// splines, only through the along-track displacement v̂·b_t against the other sensors.
#include "regbench/core/alignment.hpp"

namespace regbench {

// The short-track alignment of the targets in `targets` (all targets when null). Windows without
// two sensors, or without any velocity (no sensor with two plots and none reported), are left out
// and named in notes. Throws InputError when no epoch remains; options.short_track.reported must
// be empty or parallel to data.plots.
AlignedData align_short_tracks(const Dataset& data, const AlignmentOptions& options,
                               const std::vector<int>* targets = nullptr);

}  // namespace regbench
