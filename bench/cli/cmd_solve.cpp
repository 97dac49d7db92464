// regbench solve: register recorded data (SENSORS.json + PLOTS.csv) with one or more methods.
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/metrics.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/json_fields.hpp"
#include "regbench/scenarios/montecarlo.hpp"
#include "regbench/scenarios/recorded.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

namespace {

nlohmann::json num(double v) {
  if (std::isnan(v)) return nullptr;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

// Per sensor id, per free component field: values from a parameter vector (null where NaN).
nlohmann::json per_sensor(const Problem& problem, const std::vector<double>& values) {
  nlohmann::json j = nlohmann::json::object();
  const auto& layout = problem.layout();
  for (int i = 0; i < problem.num_sensors(); ++i) {
    nlohmann::json s = nlohmann::json::object();
    for (BiasComponent c : kAllBiasComponents) {
      const int k = layout.index_of(i, c);
      if (k >= 0) s[std::string(component_field(c))] = num(values[static_cast<std::size_t>(k)]);
    }
    j[problem.sensors()[i].id] = s;
  }
  return j;
}

nlohmann::json figures_json(const PairFigures& f) {
  return {{"epochs", f.epochs}, {"range_mean_m", f.range_mean_m}, {"range_rms_m", f.range_rms_m},
          {"azimuth_mean_deg", f.azimuth_mean_deg}, {"azimuth_rms_deg", f.azimuth_rms_deg}};
}

// One bound as RESULT.json reports it: σ per sensor and component, the model in words, and the
// components whose σ exceeds their search half-width (an efficiency against it would mean nothing).
nlohmann::json bound_json(const Problem& problem, const Observability& obs, const std::string& at,
                          const std::string& model) {
  nlohmann::json j = {{"at", at}, {"model", model}, {"rank", obs.rank}, {"full_rank", obs.full_rank},
                      {"note", obs.full_rank ? "sigma = sqrt(diag J_b^-1), the Cramer-Rao bound of each free component"
                                             : "J_b is rank-deficient: no per-component bound (null); see observability"},
                      {"sigma", per_sensor(problem, obs.crlb_sigma)}};
  nlohmann::json wide = nlohmann::json::array();
  for (int k = 0; k < problem.num_parameters(); ++k) {
    const auto& p = problem.layout().parameter(k);
    const double half = 0.5 * (p.bounds.upper - p.bounds.lower);
    if (k < static_cast<int>(obs.crlb_sigma.size()) && obs.crlb_sigma[static_cast<std::size_t>(k)] > half)
      wide.push_back(p.name + ": bound " + std::to_string(obs.crlb_sigma[static_cast<std::size_t>(k)]) +
                     " exceeds the search half-width " + std::to_string(half) +
                     "; the data cannot place it inside the interval, no efficiency figure");
  }
  if (!wide.empty()) j["exceeds_search_interval"] = wide;
  return j;
}

}  // namespace

int cmd_solve(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2,
                            {{"--sensors", true}, {"--plots", true}, {"--method", true, true},
                             {"--options", true, true}, {"--out", true}, {"--seed", true},
                             {"--max-evaluations", true}, {"--threads", true}});
  if (a.help) {
    std::cout <<
        "usage: regbench solve --sensors SENSORS.json --plots PLOTS.csv [--method NAME]...\n"
        "                      [--options NAME=JSON]... [--out RESULT.json] [--seed S]\n"
        "                      [--max-evaluations E] [--threads T]\n\n"
        "Registers recorded plots (formats: scenarios/FORMAT.md). Every --method runs on the same\n"
        "time-aligned problem (default: paper-ga); --options gives a method JSON options, e.g.\n"
        "--options 'paper-ga={\"generations\": 400}'. Without --out the result is printed.\n\n"
        "RESULT.json: per method the biases per sensor (range_m, azimuth_deg, elevation_deg,\n"
        "range_gain, time_s; convention measured = true + bias, so corrected = measured - bias), their\n"
        "standard deviations where the method gives a covariance, evaluations, seconds, termination,\n"
        "the residual RMS after; once: the residual RMS before, the observability (rank, condition,\n"
        "unobservable and weak directions in words) and the CRLB sigma per sensor and component\n"
        "(crlb: raw plots, trajectories as nuisance; crlb_knot_rule_spline; epoch_crlb: the epoch model),\n"
        "evaluated at the first successful method's estimate (at zero biases when every method failed).\n"
        "On bad input: 'regbench: file:line: field: what', exit status 2, no RESULT.json written.\n";
    return 0;
  }
  if (!a.has("--sensors")) throw InputError("", 0, "--sensors", "missing (see --help)");
  if (!a.has("--plots")) throw InputError("", 0, "--plots", "missing (see --help)");
  if (!a.positional.empty()) throw InputError("", 0, a.positional[0], "unexpected argument");
  std::vector<MethodSpec> methods;
  for (const auto& n : a.all("--method")) {
    for (const auto& m : parse_method_list(n)) methods.push_back(m);
  }
  if (methods.empty()) methods.push_back({"paper-ga", nlohmann::json::object(), ""});
  for (const auto& o : a.all("--options")) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw InputError("", 0, "--options", "expected NAME=JSON, got '" + o + "'");
    const std::string name = o.substr(0, eq);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(o.substr(eq + 1));
    } catch (const nlohmann::json::exception& e) {
      throw InputError("", 0, "--options", name + ": not JSON: " + e.what());
    }
    if (!j.is_object()) throw InputError("", 0, "--options", name + ": must be a JSON object");
    bool found = false;
    for (auto& m : methods)
      if (m.name == name) {
        m.options = j;
        found = true;
      }
    if (!found) throw InputError("", 0, "--options", "no --method named '" + name + "'");
  }
  for (const auto& m : methods) MethodRegistry::instance().create(m.name, m.options);  // option errors
  const std::uint64_t seed = a.unsigned_integer("--seed", 1);
  const long budget = a.integer("--max-evaluations", 10000, 1, 1L << 40);
  const int threads = static_cast<int>(a.integer("--threads", 1, 1, 4096));
  const std::string sensors_path = a.get("--sensors"), plots_path = a.get("--plots");

  RecordedData rec = read_recorded(sensors_path, plots_path);
  const std::size_t num_plots = rec.dataset.plots.size();
  std::optional<Problem> problem;
  try {
    problem.emplace(std::move(rec.dataset));
  } catch (const InputError& e) {
    throw InputError(plots_path, e.line(), e.field(), e.what());
  }
  const Problem& P = *problem;
  const Biases zero(static_cast<std::size_t>(P.num_sensors()));

  nlohmann::json out;
  out["sensors_file"] = sensors_path;
  out["plots_file"] = plots_path;
  out["convention"] = "bias: measured = true + bias; corrected = measured - bias (the paper's Delta = -bias)";
  out["dimension"] = P.dimension();
  out["plots"] = num_plots;
  out["aligned_epochs"] = P.num_epochs();
  out["alignment_notes"] = P.aligned().notes;
  nlohmann::json names = nlohmann::json::array();
  for (const auto& p : P.layout().parameters()) names.push_back(p.name);
  out["parameters"] = names;
  out["residual_rms_before_m"] = residual_rms(P, zero);
  if (P.num_sensors() >= 2) out["pair_figures_before"] = figures_json(pair_figures(P, zero, 0, 1));

  nlohmann::json mj = nlohmann::json::array();
  std::optional<Biases> first_estimate;
  std::string crlb_at = "zero biases (every method failed)";
  bool any_ok = false;
  for (const auto& m : methods) {
    nlohmann::json r;
    r["method"] = m.id();
    if (!m.options.empty()) r["options"] = m.options;
    // threads > 1 lets a method evaluate in parallel; methods promise the same result.
    const MethodRun run = run_method(P, m, budget, seed, threads);
    const Result& res = run.result;
    r["ok"] = run.ok;
    r["message"] = res.message;
    if (run.ok) {
      any_ok = true;
      r["biases"] = biases_to_json(P.sensors(), res.biases);
      std::vector<double> sd(static_cast<std::size_t>(P.num_parameters()), std::nan(""));
      if (res.covariance && res.covariance->rows() == P.num_parameters())
        for (int k = 0; k < P.num_parameters(); ++k) sd[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, (*res.covariance)(k, k)));
      r["sigma"] = per_sensor(P, sd);
      r["evaluations"] = res.evaluations;
      r["seconds"] = res.seconds > 0 ? res.seconds : run.wall_s;
      r["termination"] = termination_name(res.termination);
      r["objective"] = num(res.objective);
      r["residual_rms_after_m"] = residual_rms(P, res.biases);
      if (P.num_sensors() >= 2) r["pair_figures_after"] = figures_json(pair_figures(P, res.biases, 0, 1));
      if (!first_estimate) {
        first_estimate = res.biases;
        crlb_at = "the estimate of " + m.id() + " (the first method that succeeded)";
      }
    }
    mj.push_back(r);
  }
  const Biases& at = first_estimate ? *first_estimate : zero;
  // The bound of the raw plots with each target's trajectory as nuisance (raw_plot_bound.hpp), under
  // the sparsest model the plots do not reject; beside it the knot rule's spline and the epoch model.
  const RawPlotBound raw = selected_raw_plot_bound(P, at);
  const RawPlotBound spline = spline_raw_plot_bound(P, at);
  const Observability epoch = analyse_observability(P, at);
  const Observability& obs = raw.information;
  // On a rank-deficient problem an answer holds on the observable subspace only: say so per method.
  if (!obs.full_rank)
    for (auto& r : mj)
      if (r.at("ok").get<bool>()) r["termination"] = termination_name(Termination::kRankDeficient);
  out["methods"] = mj;
  nlohmann::json oj;
  oj["rank"] = obs.rank;
  oj["parameters"] = obs.num_parameters;
  oj["full_rank"] = obs.full_rank;
  oj["condition"] = num(obs.condition);
  nlohmann::json un = nlohmann::json::array(), weak = nlohmann::json::array();
  for (const auto& d : obs.unobservable) un.push_back(d.words);
  for (const auto& d : obs.weak) weak.push_back({{"direction", d.words}, {"crlb_sigma", num(d.sigma)}});
  oj["unobservable"] = un;
  oj["weak"] = weak;
  oj["summary"] = obs.summary();
  out["observability"] = oj;
  out["crlb"] = bound_json(P, obs, crlb_at, "raw plots, every plot once, trajectories as nuisance: " + raw.model);
  out["crlb_knot_rule_spline"] =
      bound_json(P, spline.information, crlb_at,
                 "raw plots under the knot rule's cubic B-spline (never below crlb when the motion is "
                 "CV): " + spline.model);
  out["epoch_crlb"] = bound_json(P, epoch, crlb_at,
                                 "the epoch model (aligned epochs, a free target position per epoch, "
                                 "1/n_present weights): a pseudo-likelihood's figure, below the "
                                 "raw-plot bound on asynchronous scans; for comparison only");
  const std::string text = out.dump(2) + "\n";
  if (a.has("--out")) {
    write_file_atomically(a.get("--out"), text);
    std::cerr << "regbench: wrote " << a.get("--out") << "\n";
  } else {
    std::cout << text;
  }
  return any_ok ? 0 : 1;
}

}  // namespace regbench::cli
