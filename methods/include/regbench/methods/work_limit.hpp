#pragma once
// Size limits of the methods whose cost is not linear in the data with a small constant: the
// whole-objective searches (paper-ga and its variants, nlopt-*, pagmo-*, paper-objective-exact),
// whose every evaluation walks all aligned epochs, so that a search of E evaluations costs E × epochs
// point-pair sums; and the augmented-state filter (askf), whose every plot updates a covariance of
// the state size squared. Such a method refuses a problem beyond its limit before any heavy work,
// with an InputError that names the method, the option that sets the limit and what to do instead,
// so that every interface (CLI, Python, MPI, scenario runs) gets the same refusal.
#include <sstream>
#include <string>

#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"

namespace regbench::work_limit {

// Default of option `max_epoch_evaluations`: evaluations × aligned epochs. A search at this size takes
// tens of seconds on one core; the conformance and toy problems stay two orders below.
inline constexpr double kDefaultEpochEvaluations = 2e8;
// The help line of option `max_epoch_evaluations`, its default the method's own.
inline std::string epoch_evaluations_help(double default_limit) {
  return option_line("max_epoch_evaluations", default_limit,
                     "refuse (InputError, before any evaluation) when the evaluation budget times the aligned "
                     "epochs exceeds this: every evaluation walks every epoch, so the search would take "
                     "minutes; use gls, ceres-ml or ml-track on such data, a time window of it, a smaller "
                     "--max-evaluations, or raise this limit");
}

// Throws when evaluations × epochs > limit.
inline void require_epoch_evaluations(const std::string& method, long evaluations, long epochs, double limit) {
  const double work = static_cast<double>(evaluations) * static_cast<double>(epochs);
  if (!(work > limit)) return;
  std::ostringstream os;
  os << method << ": option 'max_epoch_evaluations': " << evaluations << " evaluations x " << epochs
     << " aligned epochs = " << work << " > " << limit
     << " (each evaluation walks every epoch: minutes of search); use gls, ceres-ml or ml-track for "
        "data of this size, a time window of the data, a smaller --max-evaluations, or raise "
        "max_epoch_evaluations";
  throw InputError(os.str());
}

}  // namespace regbench::work_limit
