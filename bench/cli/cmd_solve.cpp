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
  return {{"epochs", f.epochs}, {"range_mean_m", num(f.range_mean_m)}, {"range_rms_m", num(f.range_rms_m)},
          {"azimuth_mean_deg", num(f.azimuth_mean_deg)}, {"azimuth_rms_deg", num(f.azimuth_rms_deg)}};
}

struct SolveOptions {
  std::string sensors_path, plots_path, out;
  std::vector<MethodSpec> methods;
  std::uint64_t seed = 1;
  long budget = 10000;
  int threads = 1;
  PlotsReadOptions plots;
};

const char* kSolveHelp =
    "usage: regbench solve --sensors SENSORS.json --plots PLOTS.csv [--method NAME]...\n"
    "                      [--options NAME=JSON]... [--out RESULT.json|-] [--seed S]\n"
    "                      [--max-evaluations E] [--threads T] [--gate-implausible] [--verbose]\n\n"
    "Registers recorded plots (formats: scenarios/FORMAT.md). Every --method runs on the same\n"
    "time-aligned problem (default: paper-ga; a method named twice is an error); --options gives a\n"
    "method JSON options, e.g. --options 'paper-ga={\"generations\": 400}'. Without --out, or with\n"
    "--out -, the result goes to standard output. --out through a symbolic link writes its target;\n"
    "onto a device or FIFO it streams; a directory is refused.\n\n"
    "Values outside their plausible range (scenarios/FORMAT.md) are errors. Plot rows no radar\n"
    "produces (range beyond 1,000 km, elevation below -10 deg, a plot more than a day from the rest of\n"
    "its track) are warned about; --gate-implausible drops them, and the rows outside the plausible\n"
    "ranges too, and RESULT.json counts them (implausible_rows).\n\n"
    "RESULT.json: per method the biases per sensor (range_m, azimuth_deg, elevation_deg,\n"
    "range_gain, time_s; convention measured = true + bias, so corrected = measured - bias), their\n"
    "standard deviations where the method gives a covariance, evaluations, seconds, termination,\n"
    "the residual RMS after; once: the residual RMS before, the observability (rank, condition,\n"
    "unobservable and weak directions in words) and the CRLB sigma per sensor and component (null\n"
    "for a component the data cannot determine), evaluated at the first successful method's estimate\n"
    "(at zero biases when every method failed). `ok: true` only with finite numbers.\n"
    "On bad input: 'regbench: file:line: field: what', exit status 2, no RESULT.json written.\n";

std::vector<MethodSpec> solve_methods(const Args& a) {
  std::vector<MethodSpec> methods;
  for (const auto& n : a.all("--method"))
    for (const auto& m : parse_method_list(n)) {
      for (const auto& seen : methods)
        if (seen.name == m.name)
          throw InputError("", 0, "--method", "method '" + excerpt(m.name) + "' given twice");
      methods.push_back(m);
    }
  if (methods.empty()) methods.push_back({"paper-ga", nlohmann::json::object(), ""});
  for (const auto& o : a.all("--options")) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw InputError("", 0, "--options", "expected NAME=JSON, got '" + excerpt(o) + "'");
    const std::string name = o.substr(0, eq);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(o.substr(eq + 1));
    } catch (const nlohmann::json::exception& e) {
      throw InputError("", 0, "--options", excerpt(name) + ": not JSON: " + excerpt(e.what(), 200));
    }
    if (!j.is_object()) throw InputError("", 0, "--options", excerpt(name) + ": must be a JSON object");
    bool found = false;
    for (auto& m : methods)
      if (m.name == name) {
        m.options = j;
        found = true;
      }
    if (!found) throw InputError("", 0, "--options", "no --method named '" + excerpt(name) + "'");
  }
  for (const auto& m : methods) MethodRegistry::instance().create(m.name, m.options);  // option errors
  return methods;
}

SolveOptions solve_options(const Args& a) {
  if (!a.has("--sensors")) throw InputError("", 0, "--sensors", "missing (see --help)");
  if (!a.has("--plots")) throw InputError("", 0, "--plots", "missing (see --help)");
  if (!a.positional.empty()) throw InputError("", 0, excerpt(a.positional[0]), "unexpected argument");
  SolveOptions o;
  o.methods = solve_methods(a);
  o.seed = a.unsigned_integer("--seed", 1);
  o.budget = a.integer("--max-evaluations", 10000, 1, 1L << 40);
  o.threads = static_cast<int>(a.integer("--threads", 1, 1, 4096));
  o.sensors_path = a.get("--sensors");
  o.plots_path = a.get("--plots");
  o.out = a.get("--out", "-");
  o.plots.gate_implausible = a.has("--gate-implausible");
  return o;
}

// Warns about the plot rows no radar produces (the first few, then a count) and describes them
// for RESULT.json.
nlohmann::json report_implausible(const std::vector<ImplausibleRow>& rows, const std::string& file, bool gate) {
  constexpr std::size_t kShown = 10;
  long gated = 0;
  nlohmann::json first = nlohmann::json::array();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ImplausibleRow& r = rows[i];
    gated += r.gated ? 1 : 0;
    if (i < kShown) {
      std::cerr << "regbench: warning: " << file << ":" << r.line << ": field '" << r.field << "': value "
                << r.value << " " << r.reason << (r.gated ? " (row dropped)" : "") << "\n";
      first.push_back({{"line", r.line}, {"field", r.field}, {"value", r.value}, {"reason", r.reason},
                       {"gated", r.gated}});
    }
  }
  if (rows.size() > kShown)
    std::cerr << "regbench: warning: … and " << rows.size() - kShown << " more implausible values\n";
  if (!rows.empty() && !gate)
    std::cerr << "regbench: warning: no radar produces such rows; --gate-implausible drops them\n";
  return {{"count", rows.size()}, {"gated", gated}, {"first", first}};
}

nlohmann::json problem_json(const SolveOptions& o, const Problem& P, std::size_t num_plots) {
  const Biases zero(static_cast<std::size_t>(P.num_sensors()));
  nlohmann::json out;
  out["sensors_file"] = o.sensors_path;
  out["plots_file"] = o.plots_path;
  out["convention"] = "bias: measured = true + bias; corrected = measured - bias (the paper's Delta = -bias)";
  out["dimension"] = P.dimension();
  out["plots"] = num_plots;
  out["aligned_epochs"] = P.num_epochs();
  out["alignment_notes"] = P.aligned().notes;
  nlohmann::json names = nlohmann::json::array();
  for (const auto& p : P.layout().parameters()) names.push_back(p.name);
  out["parameters"] = names;
  out["residual_rms_before_m"] = num(residual_rms(P, zero));
  if (P.num_sensors() >= 2) out["pair_figures_before"] = figures_json(pair_figures(P, zero, 0, 1));
  return out;
}

// One method's entry of RESULT.json. Only finite numbers go with ok: a method without a
// covariance has no "sigma" (sigma_note says so), one whose objective was not evaluated at the
// answer has no "objective".
nlohmann::json method_json(const Problem& P, const MethodSpec& m, const MethodRun& run) {
  const Result& res = run.result;
  nlohmann::json r;
  r["method"] = m.id();
  if (!m.options.empty()) r["options"] = m.options;
  r["ok"] = run.ok;
  r["message"] = res.message;
  r["termination"] = termination_name(run.ok ? res.termination : Termination::kFailed);
  if (!run.ok) return r;
  r["biases"] = biases_to_json(P.sensors(), res.biases);
  if (res.covariance && res.covariance->rows() == P.num_parameters()) {
    std::vector<double> sd(static_cast<std::size_t>(P.num_parameters()));
    for (int k = 0; k < P.num_parameters(); ++k)
      sd[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, (*res.covariance)(k, k)));
    r["sigma"] = per_sensor(P, sd);
  } else {
    r["sigma_note"] = "the method gives no covariance here (see message)";
  }
  r["evaluations"] = res.evaluations;
  r["seconds"] = res.seconds > 0 ? res.seconds : run.wall_s;
  if (std::isfinite(res.objective))
    r["objective"] = res.objective;
  else
    r["objective_note"] = "not evaluated at the answer (no budget left)";
  r["residual_rms_after_m"] = num(residual_rms(P, res.biases));
  if (P.num_sensors() >= 2) r["pair_figures_after"] = figures_json(pair_figures(P, res.biases, 0, 1));
  return r;
}

nlohmann::json observability_json(const Observability& obs) {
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
  return oj;
}

}  // namespace

int cmd_solve(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2,
                            {{"--sensors", true}, {"--plots", true}, {"--method", true, true},
                             {"--options", true, true}, {"--out", true}, {"--seed", true},
                             {"--max-evaluations", true}, {"--threads", true}, {"--gate-implausible", false}});
  if (a.help) {
    std::cout << kSolveHelp;
    return 0;
  }
  const SolveOptions o = solve_options(a);
  RecordedData rec = read_recorded(o.sensors_path, o.plots_path, o.plots);
  const nlohmann::json implausible = report_implausible(rec.implausible, o.plots_path, o.plots.gate_implausible);
  const std::size_t num_plots = rec.dataset.plots.size();
  std::optional<Problem> problem;
  try {
    problem.emplace(std::move(rec.dataset));
  } catch (const InputError& e) {
    throw e.at(o.plots_path);
  }
  const Problem& P = *problem;

  nlohmann::json out = problem_json(o, P, num_plots);
  out["implausible_rows"] = implausible;
  nlohmann::json mj = nlohmann::json::array();
  std::optional<Biases> first_estimate;
  std::string crlb_at = "zero biases (every method failed)";
  for (const auto& m : o.methods) {
    // threads > 1 lets a method evaluate in parallel; methods promise the same result.
    const MethodRun run = run_method(P, m, o.budget, o.seed, o.threads);
    mj.push_back(method_json(P, m, run));
    if (run.ok && !first_estimate) {
      first_estimate = run.result.biases;
      crlb_at = "the estimate of " + m.id() + " (the first method that succeeded)";
    }
  }
  const Observability obs =
      analyse_observability(P, first_estimate ? *first_estimate : Biases(static_cast<std::size_t>(P.num_sensors())));
  // On a rank-deficient problem an answer holds on the observable subspace only: say so per method.
  if (!obs.full_rank)
    for (auto& r : mj)
      if (r.at("ok").get<bool>()) r["termination"] = termination_name(Termination::kRankDeficient);
  out["methods"] = mj;
  out["observability"] = observability_json(obs);
  out["crlb"] = {{"at", crlb_at},
                 {"note", obs.full_rank ? "sigma = sqrt(diag J_b^-1), the Cramer-Rao bound of each free component"
                                        : "J_b is rank-deficient: a component the data cannot determine has no "
                                          "bound (null); see observability"},
                 {"sigma", per_sensor(P, obs.crlb_sigma)}};
  AtomicFile file(o.out);
  file.stream() << out.dump(2) << "\n";
  file.commit();
  if (o.out != "-") std::cerr << "regbench: wrote " << o.out << "\n";
  return first_estimate ? 0 : 1;
}

}  // namespace regbench::cli
