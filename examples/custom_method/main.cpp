// The Monte Carlo harness of an installed regbench with a method of this project beside the
// library's: `compass-search` (compass_search.cpp, registered when this program starts) and
// `ls-linear` on the same trials of a preset, into a run directory that every regbench tool reads
// (`regbench compare DIR`, `regbench plot DIR`, Python `regbench.load(DIR)`).
//   custom_method PRESET OUT_DIR TRIALS
// Exit status 1 when a trial of either method failed, 2 on bad input.
#include <cstdlib>
#include <iostream>
#include <string>

#include "regbench/core/error.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"

int main(int argc, char** argv) {
  using namespace regbench;
  if (argc != 4) {
    std::cerr << "usage: custom_method PRESET OUT_DIR TRIALS\n";
    return 2;
  }
  try {
    scenarios::RunConfig config;
    config.scenario_source = argv[1];
    config.spec = scenarios::load_preset(argv[1]);
    scenarios::apply_run_section(config);
    config.methods = scenarios::parse_method_list("compass-search,ls-linear", "methods");
    config.trials = std::atoi(argv[3]);
    scenarios::require_trial_count(config.trials, "TRIALS");
    config.out_dir = argv[2];
    config.threads = 2;
    config.progress = 0;
    const scenarios::RunStats stats = scenarios::run_monte_carlo(config);
    std::cout << "custom_method: " << stats.jobs_run << " trials of " << config.methods.size() << " methods in "
              << config.out_dir << ", " << stats.failures << " failed\n";
    return stats.failures == 0 ? 0 : 1;
  } catch (const InputError& e) {
    std::cerr << "custom_method: " << e.what() << "\n";
    return 2;
  }
}
