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
#include "regbench/scenarios/solve.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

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
  const SolveOutcome solved = solve_recorded(std::move(rec.dataset),
                                             {methods, budget, seed, threads, sensors_path, plots_path});
  const nlohmann::json& out = solved.result;
  const bool any_ok = solved.any_ok;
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
