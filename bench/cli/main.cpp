// regbench — the command-line front end: the paper's table, Monte Carlo runs, shards and merging,
// recorded-data registration, the method list. Bad input is an InputError: printed as
// "regbench: <file:line: field 'x': what>" on stderr, exit status 2, nothing half-written.
// Ceres logs through glog; its messages are silenced unless --verbose is given (anywhere).
#include <glog/logging.h>

#include <csignal>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/version.hpp"

namespace {
void print_usage(std::ostream& out) {
  out << "usage: regbench <command> [options]   (regbench <command> --help for its options)\n\n"
         "commands:\n"
         "  paper      reproduce the paper's Table 1 (preset paper-table1, the paper's GA settings)\n"
         "             and write results/paper/ (tables, CSV, figures)\n"
         "  run        Monte Carlo run of a scenario (trials x methods x grid points)\n"
         "  merge      join the directories of shards (--shard K/N) into one run\n"
         "  compare    compare methods on the same trials (paired: error ratio, signed-rank test);\n"
         "             --reproduce: two run directories cell by cell, timing columns excepted\n"
         "  plot       draw the figures of a run directory (PNG and PDF)\n"
         "  solve      register recorded data: SENSORS.json + PLOTS.csv -> RESULT.json\n"
         "  simulate   write one simulated trial as recorded data (SENSORS.json, PLOTS.csv, TRUTH.json)\n"
         "  import     ASTERIX recordings (raw, pcap, GPS recorder) -> SENSORS.json + PLOTS.csv\n"
         "  track      drifting biases tracked window by window against the posterior bound\n"
         "  methods    list the registered registration methods\n"
         "  help       regbench help METHOD: a method's description and options\n\n"
         "--verbose (with any command) lets the libraries' own log messages (Ceres, glog) through.\n"
         "--version prints the version and the git commit of the build.\n";
}

// Removes every "--verbose" from argv; true when there was one.
bool take_verbose(int& argc, char** argv) {
  bool verbose = false;
  int out = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--verbose") == 0) {
      verbose = true;
      continue;
    }
    argv[out++] = argv[i];
  }
  argc = out;
  argv[argc] = nullptr;
  return verbose;
}

void quiet_libraries(bool verbose) {
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = verbose ? google::GLOG_INFO : google::GLOG_FATAL;
  google::InitGoogleLogging("regbench");
}
}  // namespace

int main(int argc, char** argv) {
  using namespace regbench::cli;
  quiet_libraries(take_verbose(argc, argv));
  keep_freed_memory_for_reuse();
  install_interrupt_handler();
  if (argc < 2) {
    print_usage(std::cerr);
    return 2;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "--help" || cmd == "-h") {
      print_usage(std::cout);
      return 0;
    }
    if (cmd == "--version") {
      std::cout << "regbench " << regbench::version() << " (commit " << regbench::git_commit() << ")\n";
      return 0;
    }
    if (cmd == "methods") return cmd_methods(argc, argv);
    if (cmd == "help") return cmd_help(argc, argv);
    if (cmd == "run") return cmd_run(argc, argv);
    if (cmd == "merge") return cmd_merge(argc, argv);
    if (cmd == "compare") return cmd_compare(argc, argv);
    if (cmd == "plot") return cmd_plot(argc, argv);
    if (cmd == "paper") return cmd_paper(argc, argv);
    if (cmd == "solve") return cmd_solve(argc, argv);
    if (cmd == "simulate") return cmd_simulate(argc, argv);
    if (cmd == "import") return cmd_import(argc, argv);
    if (cmd == "track") return cmd_track(argc, argv);
    std::cerr << "regbench: unknown command '" << cmd << "' (see regbench --help)\n";
    return 2;
  } catch (const regbench::InputError& e) {
    std::cerr << "regbench: " << regbench::excerpt(e.what(), 4000) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "regbench: " << regbench::excerpt(e.what(), 4000) << "\n";
    return 1;
  }
}
