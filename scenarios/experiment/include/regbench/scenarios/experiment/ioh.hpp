#pragma once
// IOHprofiler files of a finished run, for IOHanalyzer (the tool of the optimisation-benchmarking
// community): each method is an algorithm, each grid point of the scenario a function, the number
// of bias parameters its dimension, each trial a run (instance = trial + 1).
//
// Best so far means what it means everywhere in regbench: the method's incumbent, the point with the
// lowest value of its own objective among those it has evaluated, i.e. what it returns if stopped.
// raw_y is that objective (trace.csv's objective, non-increasing: a rise within 1e-6 relative, the
// rounding of a re-evaluated answer or an iterated GLS's last reweighting, keeps the earlier value), so IOHanalyzer's running minimum of
// raw_y is the incumbent itself and credits no point the method did not keep. The third column,
// obs_norm_error, is the true error of that incumbent in units of the bound (trace.csv's
// obs_norm_error, the RMS over parameters of error / CRLB σ on the observable subspace): the figure
// that compares methods whose objectives differ; it can rise when the incumbent moves. Lower is
// better (maximization false). A method whose trace objective rises beyond rounding (a Kalman
// filter: its trace is its running state, which no objective selects) has no best-so-far in this
// sense and is left out, with the reason in IohSummary::left_out. The algorithm's info states the
// median wall time of one of its evaluations (summary.json), since that differs between methods.
//
// Layout (IOHexperimenter's "analyzer" logger), one folder per algorithm:
//   DIR/<method>/IOHprofiler_f<id>_<function>.json            meta data: suite, function, algorithm,
//                                                             attributes, and per dimension the data
//                                                             file and every run's evals and best y
//   DIR/<method>/data_f<id>_<function>/IOHprofiler_f<id>_DIM<d>.dat
//                                                             the runs one after another, each
//                                                             starting with the header line
//                                                             "evaluations raw_y obs_norm_error"
// Trace points are the run's log-spaced checkpoints (1, 2, 5, 10, … evaluations). A run without a
// finite point (the method failed) is left out and counted in the algorithm's info.
#include <map>
#include <string>
#include <vector>

namespace regbench::scenarios {

struct IohSummary {
  long functions = 0;   // grid points
  long algorithms = 0;  // methods
  long runs = 0;        // written
  long skipped_runs = 0;
  std::map<std::string, std::string> left_out;  // method → why it has no IOH best-so-far
};

// Writes the IOHprofiler files of the finished run in run_dir into ioh_dir. ioh_dir must not exist
// or be an empty directory, unless `replace` (then an earlier export there is replaced). The files
// are written into a temporary sibling directory and renamed into place when complete.
IohSummary write_ioh(const std::string& run_dir, const std::string& ioh_dir, bool replace);
// The destination rule of write_ioh alone (InputError naming --ioh), for a front end to check
// before the run that will be exported starts. Replacing removes the directory, so a non-empty
// ioh_dir is replaced only when it holds an earlier export and nothing else (IOHprofiler_* files),
// and ioh_dir is never one of `keep` (the run directory, merge's inputs) nor a directory holding
// one: `run --out R --ioh R --force` had replaced the run by its export, and `merge ... --ioh .
// --force` had emptied the working directory.
void check_ioh_destination(const std::string& ioh_dir, bool replace, const std::vector<std::string>& keep = {});

}  // namespace regbench::scenarios
