#pragma once
// Whether the residuals after registration show that the model lacks a component: a sensor whose
// whitened raw-plot residuals are far larger than their noise allows (a range gain or a clock offset
// not estimated, a wrong σ, a site off), reported in RESULT.json's "model_check" and as a warning.
//
// At the biases b̂ and the trajectories θ̂ fitted to them, sensor s's statistic is
//     S_s = Σ_{plots j of s} ‖e_j(b̂, θ̂)‖²       (e the whitened residual of raw_plots.hpp),
// over R_s residual rows (2 or 3 a plot). When the model is right and the noise Gaussian, the fitted
// residuals are (I − H) e with H the hat matrix of the fit (linearised at the answer), so
// S_s = Σ_i λ_i z_i² with z_i independent N(0, 1) and λ_i ∈ [0, 1] the eigenvalues of I − H_ss:
// S_s is stochastically below χ²_{R_s}. The test flags s when S_s > χ²_{R_s}(1 − α/m), m the sensors
// tested (Bonferroni): the chance of any warning on a right model is at most α (exactly so for a
// linear model; the fit's nonlinearity is small at the answer). Its expected value under the model,
// R_s − Σ_{j∈s} h_jj, is about R_s − (s's free biases) − (s's share of its targets' trajectory
// parameters): that figure is reported as `expected` beside S_s, for a reader to judge by how much a
// sensor exceeds it, and S_s is split by residual row (range, azimuth, elevation or height).
//
// What the test cannot tell apart: a lack in the sensor's model from a lack in the trajectories of
// the targets it sees. The trajectories are the raw-plot bound's selected models (raw_plot_bound.hpp);
// where they cannot follow the targets' motion (network-hour's simulated flights), most sensors
// exceed, whatever the biases.
#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "regbench/core/problem.hpp"
#include "regbench/core/raw_plot_bound.hpp"

namespace regbench::scenarios {

inline constexpr double kModelCheckFalseAlarm = 0.01;

struct ModelCheck {
  struct SensorFigures {
    std::string id;
    double chi_square = 0.0;  // S_s
    std::array<double, 3> by_row = {0.0, 0.0, 0.0};  // S_s of the range, azimuth, elevation/height rows
    long rows = 0;            // R_s
    double expected = 0.0;    // R_s minus the sensor's share of the fitted parameters
    double threshold = 0.0;   // χ²_{R_s}(1 − α/m)
    double p_value = 1.0;     // P(χ²_{R_s} > S_s): an upper bound of the true p-value
    bool exceeds = false;
    bool estimates_nothing = false;  // not a reference, none of its components free: its warning names them
  };
  double false_alarm = kModelCheckFalseAlarm;
  std::vector<SensorFigures> sensors;  // those with plots of a fitted trajectory
  std::vector<std::string> warnings;   // one per sensor that exceeds, in words
};

// `threads`: targets in parallel; the sums are taken in target order, the same for any count.
ModelCheck check_model(const Problem& problem, const Biases& at, const std::vector<TargetTrajectory>& trajectories,
                       int threads = 1, double false_alarm = kModelCheckFalseAlarm);
// RESULT.json's "model_check": the test in words, `at` (where the residuals were taken) and the figures.
nlohmann::json model_check_json(const ModelCheck& check, const std::string& at);

}  // namespace regbench::scenarios
