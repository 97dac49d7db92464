#pragma once
// IOHprofiler files of a finished run, for IOHanalyzer (the tool of the optimisation-benchmarking
// community): each method is an algorithm, each grid point of the scenario a function, the number
// of bias parameters its dimension, each trial a run (instance = trial + 1).
//
// raw_y is the anytime error in units of the bound: the normalised error of the best-so-far point
// on the observable subspace (trace.csv's obs_norm_error, the RMS over parameters of error / CRLB σ),
// so methods with different objectives compare on one scale; lower is better (maximization false).
//
// Layout (IOHexperimenter's "analyzer" logger), one folder per algorithm:
//   DIR/<method>/IOHprofiler_f<id>_<function>.json            meta data: suite, function, algorithm,
//                                                             attributes, and per dimension the data
//                                                             file and every run's evals and best y
//   DIR/<method>/data_f<id>_<function>/IOHprofiler_f<id>_DIM<d>.dat
//                                                             the runs one after another, each
//                                                             starting with the header line
//                                                             "evaluations raw_y"
// Trace points are the run's log-spaced checkpoints (1, 2, 5, 10, … evaluations). A run without a
// finite point (the method failed) is left out and counted in the algorithm's info.
#include <string>

namespace regbench::scenarios {

struct IohSummary {
  long functions = 0;   // grid points
  long algorithms = 0;  // methods
  long runs = 0;        // written
  long skipped_runs = 0;
};

// Writes the IOHprofiler files of the finished run in run_dir into ioh_dir. ioh_dir must not exist
// or be an empty directory, unless `replace` (then an earlier export there is replaced). The files
// are written into a temporary sibling directory and renamed into place when complete.
IohSummary write_ioh(const std::string& run_dir, const std::string& ioh_dir, bool replace);
// The destination rule of write_ioh alone (InputError naming --ioh), for a front end to check
// before the run that will be exported starts.
void check_ioh_destination(const std::string& ioh_dir, bool replace);

}  // namespace regbench::scenarios
