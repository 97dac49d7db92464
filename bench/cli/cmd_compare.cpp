// regbench compare: methods against a reference on the same trials, or (--reproduce) two runs
// cell by cell.
#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/method_comparison.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

namespace {

int reproduce(const Args& a) {
  if (a.positional.size() != 2)
    throw InputError("", 0, "--reproduce", "give exactly two run directories");
  const Comparison c = compare_runs(a.positional[0], a.positional[1]);
  for (const auto& n : c.notes) std::cerr << "regbench: " << n << "\n";
  if (c.identical) {
    std::cout << "identical (timing columns excepted)\n";
    return 0;
  }
  for (const auto& d : c.differences) std::cout << d << "\n";
  return 1;
}

}  // namespace

int cmd_compare(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2, {{"--reference", true}, {"--reproduce", false}, {"--json", false}});
  if (a.help || a.positional.empty()) {
    std::cout <<
        "usage: regbench compare RUN_DIR... [--reference METHOD] [--json]\n"
        "       regbench compare --reproduce RUN_DIR_A RUN_DIR_B\n\n"
        "Compares the methods of one or more finished runs with a reference method, paired per trial\n"
        "(trials of several directories pair by their seed; their true biases must agree). Per grid\n"
        "point, method and bias component: the error ratio RMS(method) / RMS(reference) with a 95 %\n"
        "bootstrap interval of the pairs, the Wilcoxon signed-rank test of |e| - |e_ref| (Holm-adjusted\n"
        "over the components), and a verdict in words; also for the total normalised error on the\n"
        "observable subspace. Needs trials.csv and run.json only (committed results are enough).\n\n"
        "  --reference METHOD  the method compared against (default: the most efficient, the smallest\n"
        "                      RMS of the normalised observable error among the methods that never failed)\n"
        "  --json              print the comparison as JSON instead of Markdown\n"
        "  --reproduce         instead: check that two runs hold the same results, cell by cell, timing\n"
        "                      columns excepted (trials.csv, and trace.csv where both have it); exit\n"
        "                      status 0 when identical, 1 when not\n";
    return a.help ? 0 : 2;
  }
  if (a.has("--reproduce")) return reproduce(a);
  MethodComparisonOptions o;
  o.reference = a.get("--reference");
  if (a.has("--reference") && o.reference.empty())
    throw InputError("", 0, "--reference", "empty: name a method of the runs (or leave the option out)");
  const MethodComparisonReport r = compare_methods(a.positional, o);
  if (a.has("--json"))
    std::cout << to_json(r).dump(1) << "\n";
  else
    std::cout << comparison_markdown(r);
  return 0;
}

}  // namespace regbench::cli
