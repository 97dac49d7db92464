#pragma once
// Shared pieces of the regbench command-line front end: option parsing, errors, helpers.
#include <atomic>
#include <nlohmann/json.hpp>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/tracking_run.hpp"
#include "regbench/scenarios/solve/solve.hpp"

namespace regbench::cli {

struct OptionDef {
  std::string name;       // "--trials"
  bool takes_value = false;
  bool repeatable = false;
};

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::vector<std::string>> values;  // option → its values ("" for flags)
  bool help = false;

  bool has(const std::string& name) const { return values.count(name) != 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  std::vector<std::string> all(const std::string& name) const;
  long integer(const std::string& name, long fallback, long lo, long hi) const;
  // A finite number (std::stod's syntax, the whole value), or `fallback` when absent.
  double number(const std::string& name, double fallback) const;
  unsigned long long unsigned_integer(const std::string& name, unsigned long long fallback) const;
};

// Parses argv[first…]; "--name value" and "--name=value"; "-h"/"--help" set help. An unknown
// option or a missing value is an InputError naming the option.
Args parse_args(int argc, char** argv, int first, const std::vector<OptionDef>& defs);

// The directory of the plotting scripts: $REGBENCH_SCRIPT_DIR, else <data dir>/scripts.
std::string script_directory();
// Whether /usr/bin/python3 can import matplotlib (checked once).
bool have_matplotlib();
// Runs /usr/bin/python3 SCRIPT ARGS...; returns its exit status (−1 when it could not run).
int run_python(const std::string& script, const std::vector<std::string>& args);
std::string shell_quote(const std::string& s);
// Rows as a plain-text table, columns padded to their widest cell, the first row the header.
std::string text_table(const std::vector<std::vector<std::string>>& rows);
// A number in at most `digits` significant digits ("–" for a JSON null or a non-number).
std::string short_number(const nlohmann::json& v, int digits = 3);
int default_threads();

// Keeps freed memory in the process for reuse, for a command line that allocates and frees
// arrays of the data's size pass after pass: under a hypervisor every page the system hands out
// afresh costs a fault of several microseconds, more than writing it. Blocks of 64 MiB and more
// are still mapped on their own (and given back when freed); the heap is given back beyond 512
// MiB free at its top. For the executables' main() only (not a library's: it sets the process's
// allocator).
void keep_freed_memory_for_reuse();
// SIGINT and SIGTERM: remove the temporary files of outputs not yet complete, print what was kept
// and how to go on (the note a command set), exit with 130. Until a command sets a note, the note
// says that nothing was written.
void install_interrupt_handler();
// The note printed on an interrupt: `before`, then (when `counter` is set) its value and `after`.
// Call before the work starts; the strings are copied.
void set_interrupt_note(const std::string& before, std::atomic<long>* counter = nullptr,
                        const std::string& after = "");

// --max-plots P (a positive number, e.g. 2e7), else the default of simulate.hpp.
double max_plots_option(const Args& a);
// --window W [--overlap O] [--false-alarm A] of solve and run (nullopt without --window; --overlap,
// --false-alarm, --window-shard or --window-part without it is an error), checked as every
// interface checks them (check_window_options), named as on the command line: the command's own
// option for the methods, and for window shards ("" for a command without them).
std::optional<scenarios::WindowOptions> window_options(const Args& a, const std::string& methods_option,
                                                       const std::string& shard_option);

// Subcommands: each returns the exit status.
int cmd_methods(int argc, char** argv);
int cmd_help(int argc, char** argv);
int cmd_run(int argc, char** argv);
int cmd_merge(int argc, char** argv);
int cmd_compare(int argc, char** argv);
int cmd_plot(int argc, char** argv);
int cmd_paper(int argc, char** argv);
int cmd_solve(int argc, char** argv);
int cmd_simulate(int argc, char** argv);
int cmd_import(int argc, char** argv);
int cmd_track(int argc, char** argv);
}  // namespace regbench::cli

namespace regbench::scenarios {
struct Simulation;
struct ScenarioSpec;
namespace asterix {
struct ImportResult;
}
}  // namespace regbench::scenarios

namespace regbench::cli {
// `regbench simulate … --asterix FILE`: writes FILE and DIR/SITES.json (cmd_import.cpp).
void write_simulation_asterix(const Args& a, const scenarios::Simulation& sim, const scenarios::ScenarioSpec& spec,
                              const std::string& dir);
// The options of `regbench import asterix` that `regbench solve --asterix` takes too (all but --out).
std::vector<OptionDef> asterix_import_options();
// The recordings read and imported with a's options, the warnings and the summary on standard
// error (cmd_import.cpp): one path for import and solve --asterix. `report` false: no progress and
// no summary (the other ranks of regbench-mpi, whose rank 0 has said it once).
scenarios::asterix::ImportResult import_asterix(const Args& a, const std::vector<std::string>& files,
                                                bool report = true);

// `regbench run` with its jobs executed by `executor` (null: threads in this process); the
// configuration every process of an MPI run builds alike from the same arguments.
int cmd_run_with(int argc, char** argv, scenarios::JobExecutor* executor);
Args parse_run_args(int argc, char** argv);
scenarios::RunConfig run_config_from(const Args& args);

// `regbench solve` with its windows solved by `executor` (null: in order in this process).
int cmd_solve_with(int argc, char** argv, scenarios::WindowExecutor* executor);
// The data and the request of `regbench solve`'s arguments, as every process of a spread windowed
// solve builds them alike (the inputs read and checked as the solve reads them). `report` as for
// import_asterix: false on the ranks that only solve windows.
struct SolveInput {
  Dataset dataset;
  scenarios::SolveRequest request;
};
SolveInput solve_input(int argc, char** argv, bool report = true);

// `regbench track` with its trials computed by `executor` (null: in order in this process), and
// the run every process of a spread track builds alike from the same arguments (tracking_run.hpp).
int cmd_track_with(int argc, char** argv, scenarios::WindowExecutor* executor);
Args parse_track_args(int argc, char** argv);
scenarios::TrackingRun tracking_run_from(const Args& args);

}  // namespace regbench::cli
