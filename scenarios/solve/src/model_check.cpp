#include "regbench/scenarios/solve/model_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/evaluation_pool.hpp"
#include "regbench/core/raw_plots.hpp"

namespace regbench::scenarios {

namespace {

// One target's share of each sensor's statistic: Σ‖e‖², its rows, and its trajectory parameters
// apportioned to the sensors by their rows.
struct TargetShare {
  std::vector<std::array<double, 3>> chi_square;  // per sensor, per residual row
  std::vector<double> parameters;
  std::vector<long> rows;
};

TargetShare target_share(const Problem& problem, const Biases& at, const TargetTrajectory& tr,
                         const std::vector<int>& plots) {
  const Dataset& data = problem.dataset();
  const std::size_t n = data.sensors.size();
  TargetShare share{std::vector<std::array<double, 3>>(n, {0.0, 0.0, 0.0}), std::vector<double>(n, 0.0),
                    std::vector<long>(n, 0)};
  const int dim = data.dimension;
  double e[3] = {0.0, 0.0, 0.0};
  for (const int j : plots) {
    const Plot& plot = data.plots[static_cast<std::size_t>(j)];
    const auto s = static_cast<std::size_t>(plot.sensor);
    raw_plot_residual(problem.placements()[s], dim, plot, data.sensors[s].sigma, tr.model, tr.params.data(),
                      at[s].value.data(), e);
    for (int k = 0; k < dim; ++k) share.chi_square[s][static_cast<std::size_t>(k)] += e[k] * e[k];
    share.rows[s] += dim;
  }
  long total = 0;
  for (long r : share.rows) total += r;
  for (std::size_t s = 0; s < n && total > 0; ++s)
    share.parameters[s] = tr.model.num_parameters() * static_cast<double>(share.rows[s]) / static_cast<double>(total);
  return share;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

ModelCheck check_model(const Problem& problem, const Biases& at, const std::vector<TargetTrajectory>& trajectories,
                       int threads, double false_alarm) {
  const Dataset& data = problem.dataset();
  const std::size_t n = data.sensors.size();
  const PlotsByTarget& by_target = problem.plots_by_target();
  std::vector<TargetShare> shares(trajectories.size());
  EvaluationPool pool(std::max(1, threads));
  pool.run(static_cast<int>(trajectories.size()), [&](int i) {
    const TargetTrajectory& tr = trajectories[static_cast<std::size_t>(i)];
    shares[static_cast<std::size_t>(i)] = target_share(problem, at, tr, by_target.of(tr.target));
  });
  ModelCheck check;
  check.false_alarm = false_alarm;
  std::vector<ModelCheck::SensorFigures> all(n);
  for (std::size_t s = 0; s < n; ++s) {
    all[s].id = data.sensors[s].id;
    double fitted = 0.0;  // the sensor's free biases and its share of the trajectories
    for (BiasComponent c : kAllBiasComponents) fitted += data.sensors[s].is_free(c) ? 1.0 : 0.0;
    all[s].estimates_nothing = fitted == 0.0 && !data.sensors[s].reference;  // a reference is unbiased
    for (const TargetShare& t : shares) {  // in target order: the same sums for any thread count
      for (std::size_t k = 0; k < 3; ++k) all[s].by_row[k] += t.chi_square[s][k];
      all[s].rows += t.rows[s];
      fitted += t.parameters[s];
    }
    all[s].chi_square = all[s].by_row[0] + all[s].by_row[1] + all[s].by_row[2];
    all[s].expected = std::max(0.0, static_cast<double>(all[s].rows) - fitted);
    if (all[s].rows > 0) check.sensors.push_back(all[s]);
  }
  const double per_sensor = false_alarm / static_cast<double>(std::max<std::size_t>(1, check.sensors.size()));
  for (ModelCheck::SensorFigures& f : check.sensors) {
    const auto k = static_cast<double>(f.rows);
    f.threshold = chi_square_quantile(1.0 - per_sensor, k);
    f.p_value = chi_square_survival(f.chi_square, k);
    f.exceeds = f.chi_square > f.threshold;
  }
  // Most sensors over their thresholds point at what they share, the targets' trajectory model, not
  // at each sensor: one warning says so; a few point at those sensors' own models.
  // Where nothing is estimated, the biases held fixed are as likely a cause as the trajectories or σ.
  const auto exceeding = std::count_if(check.sensors.begin(), check.sensors.end(),
                                       [](const ModelCheck::SensorFigures& f) { return f.exceeds; });
  const bool nothing_free = problem.num_parameters() == 0;
  if (exceeding >= 2 && 2 * static_cast<std::size_t>(exceeding) > check.sensors.size()) {
    double worst = 0.0;
    for (const ModelCheck::SensorFigures& f : check.sensors)
      if (f.expected > 0.0) worst = std::max(worst, f.chi_square / f.expected);
    check.warnings.push_back(
        std::to_string(exceeding) + " of " + std::to_string(check.sensors.size()) +
        " sensors' residual chi-squares exceed their thresholds (up to " + fixed(worst, 2) +
        (nothing_free ? " times the value expected): no bias is estimated, so the sensors' biases, held at zero, "
                        "may be the cause (estimate them); else the trajectory model does not follow the targets' "
                        "motion everywhere, or every sigma is too small"
                      : " times the value expected): the trajectory model does not follow the targets' motion "
                        "everywhere (manoeuvre onsets between knots), or every sigma is too small; the biases may "
                        "still be right (compare a denser model: ml-track max_knot_spacing_s)") +
        "; sensors.*.chi_square_by_row says which rows");
    return check;
  }
  for (const ModelCheck::SensorFigures& f : check.sensors)
    if (f.exceeds)
      check.warnings.push_back(
          "sensor " + f.id + ": the residuals' chi-square " + fixed(f.chi_square, 1) + " exceeds its threshold " +
          fixed(f.threshold, 1) + " (" + std::to_string(f.rows) + " rows, about " + fixed(f.expected, 0) +
          " expected): the model lacks something for this sensor (" +
          (f.estimates_nothing ? "its biases, none of which is estimated (held at zero); "
                               : "a component not estimated, such as a range gain or a clock offset; ") +
          "a sigma too small; a wrong site); chi_square_by_row says which rows");
  return check;
}

nlohmann::json model_check_json(const ModelCheck& check, const std::string& at) {
  nlohmann::json sensors = nlohmann::json::object();
  for (const ModelCheck::SensorFigures& f : check.sensors)
    sensors[f.id] = {{"chi_square", f.chi_square},
                     {"chi_square_by_row", {{"range", f.by_row[0]}, {"azimuth", f.by_row[1]}, {"elevation_or_height", f.by_row[2]}}},
                     {"rows", f.rows},
                     {"expected", f.expected},
                     {"threshold", f.threshold},
                     {"p_value", f.p_value},
                     {"exceeds", f.exceeds}};
  return {{"test", "per sensor: chi_square = the sum of its squared whitened raw-plot residuals at the biases and "
                   "fitted trajectories; exceeds when above the chi-square quantile of its rows at 1 - "
                   "false_alarm / sensors (Bonferroni): on a right model, a warning with probability at most "
                   "false_alarm"},
          {"at", at},
          {"false_alarm", check.false_alarm},
          {"sensors", sensors},
          {"warnings", check.warnings}};
}

}  // namespace regbench::scenarios
