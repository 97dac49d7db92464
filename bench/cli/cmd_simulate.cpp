// regbench simulate: one simulated trial written as recorded data (SENSORS.json, PLOTS.csv) plus
// its truth, so that `regbench solve` can be tried on data whose answer is known.
#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

int cmd_simulate(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2,
                            {{"--trial", true}, {"--seed", true}, {"--grid-point", true}, {"--out", true},
                             {"--asterix", true}, {"--asterix-container", true}, {"--time-of-day", true},
                             {"--force", false}, {"--max-plots", true}});
  if (a.help) {
    std::cout <<
        "usage: regbench simulate SCENARIO [--seed S] [--trial T] [--grid-point G] --out DIR\n"
        "                         [--force] [--max-plots P]\n\n"
        "Writes trial T of grid point G (defaults 0, 0; base seed S, default the scenario's run.seed,\n"
        "else 1, as for `regbench run`: the same trial as `regbench run SCENARIO --seed S`) as\n"
        "recorded data: DIR/SENSORS.json, DIR/PLOTS.csv and\n"
        "DIR/TRUTH.json (the true biases per sensor, convention measured = true + bias, and the seed;\n"
        "where a bias varies in time, its b(t): parameters and a sampled series).\n"
        "DIR must be new or empty, and --asterix FILE new, unless --force. A trial of more than P plots (default 1e7) is refused\n"
        "before anything is allocated.\n"
        "Then: regbench solve --sensors DIR/SENSORS.json --plots DIR/PLOTS.csv\n\n"
        "--asterix FILE also writes the trial as an ASTERIX recording (CAT048 plots, CAT034 north\n"
        "markers, CAT021 for reference sensors; 3-D WGS-84 scenarios) and its sites as\n"
        "DIR/SITES.json, and what the scenario estimates as DIR/ESTIMATE.json, for\n"
        "`regbench import asterix FILE --sites DIR/SITES.json --estimate-file DIR/ESTIMATE.json`.\n"
        "--asterix-container raw|pcap|gps (default raw); --time-of-day S: the time of day of t = 0\n"
        "(default 0).\n";
    return 0;
  }
  if (a.positional.size() != 1) throw InputError("", 0, "SCENARIO", "give one scenario file or preset name");
  if (!a.has("--out")) throw InputError("", 0, "--out", "missing");
  const bool force = a.has("--force");
  const std::vector<std::string> files = {"SENSORS.json", "PLOTS.csv", "TRUTH.json", "SITES.json", "ESTIMATE.json"};
  check_output({a.get("--out"), "--out", OutputTarget::Kind::kDirectory, force, {a.positional[0]}, files});
  if (a.has("--asterix")) {
    std::vector<std::string> written = {a.get("--out")};
    for (const auto& f : files) written.push_back(a.get("--out") + "/" + f);
    check_output({a.get("--asterix"), "--asterix", OutputTarget::Kind::kNewFile, force, {a.positional[0]}, {}});
    check_distinct_outputs(a.get("--asterix"), "--asterix", written);
  } else {
    for (const char* name : {"--asterix-container", "--time-of-day"})
      if (a.has(name)) throw InputError("", 0, name, "only with --asterix FILE (see --help)");
  }
  const double max_plots = max_plots_option(a);
  const ScenarioSpec spec = resolve_scenario(a.positional[0]);
  const std::vector<GridPoint> grid = expand_sweep(spec);
  const long g = a.integer("--grid-point", 0, 0, static_cast<long>(grid.size()) - 1);
  const long t = a.integer("--trial", 0, 0, 1L << 40);
  const std::uint64_t base = a.unsigned_integer("--seed", run_seed(spec));
  const std::uint64_t seed = derive_seed(base, static_cast<std::uint64_t>(g), static_cast<std::uint64_t>(t));
  const Simulation sim = simulate(grid[static_cast<std::size_t>(g)].spec, seed, max_plots);
  const std::string dir = a.get("--out");
  if (a.has("--asterix")) write_simulation_asterix(a, sim, grid[static_cast<std::size_t>(g)].spec, dir);
  write_sensors_json(sim.dataset, dir + "/SENSORS.json");
  write_plots_csv(sim.dataset, dir + "/PLOTS.csv");
  const GridPoint& point = grid[static_cast<std::size_t>(g)];
  const nlohmann::json truth = truth_json(sim, {spec.name, g, point.label, t, base}, point.spec.duration_s);
  write_file_atomically(dir + "/TRUTH.json", truth.dump(2) + "\n");
  std::cerr << "regbench: wrote " << dir << "/SENSORS.json, PLOTS.csv (" << sim.dataset.plots.size()
            << " plots), TRUTH.json\n";
  return 0;
}

}  // namespace regbench::cli
