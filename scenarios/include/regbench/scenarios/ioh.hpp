#pragma once
// IOHprofiler files of a finished run, so that IOHanalyzer (ERT, ECDF, fixed-target and
// fixed-budget views) compares the methods as it compares any optimisers.
//
// Layout (IOHexperimenter's JSON meta format, version 0.3), one folder per method:
//   DIR/<method>/IOHprofiler_f<F>_<function>.json                  meta: function, algorithm, runs
//   DIR/<method>/data_f<F>_<function>/IOHprofiler_f<F>_DIM<D>.dat  one block per run
// one function per scenario grid point (F = grid point + 1, named after the scenario and the
// point's label), dimension D = the number of bias parameters, one run per trial (instance =
// trial + 1), minimised. Each run's block starts with the header line "evaluations raw_y", then
// one line per point of the method's anytime trace: objective evaluations so far and raw_y = the
// bias error of the best-so-far estimate in units of the bound (trace.csv's norm_error: the RMS
// over parameters of error / CRLB σ), so methods with different objectives compare on one scale.
// Trace points whose error is not finite (a failed setup) are left out, and runs left empty.
#include <string>

namespace regbench::scenarios {

// Reads RUN_DIR/run.json and RUN_DIR/trace.csv (a finished run) and writes the files above into
// ioh_dir (created; files replaced). Returns the number of runs written. InputError on bad input.
long write_ioh(const std::string& run_dir, const std::string& ioh_dir);

}  // namespace regbench::scenarios
