#pragma once
// The methods of a run and how one is run: the one place where a trial's seed, a method's seed and
// the call of a method on a Problem are written, for the recorded-data solve (solve.hpp, windowed.hpp)
// and the Monte Carlo driver (experiment/montecarlo.hpp) alike.
//
// Seeds. A trial's seed is derive_seed(base seed, grid point, trial), a SplitMix64 mix that depends
// on nothing else (not on thread count, shard or order of execution). A method's seed within a
// trial is method_seed(trial seed, label): by label rather than position, so that `--methods a`
// reproduces a's rows of `--methods a,b`, and `regbench solve --seed S` gives method a the seed it
// would have in a trial whose seed is S.
#include <cstdint>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"

namespace regbench::scenarios {

// ---- seeds ----------------------------------------------------------------------------------
std::uint64_t splitmix64(std::uint64_t x);
// The seed of one trial: a SplitMix64 mix of (base seed, grid point, trial). Depends on nothing
// else (not on thread count, shard or order of execution).
std::uint64_t derive_seed(std::uint64_t base_seed, std::uint64_t grid_point, std::uint64_t trial);
// The 64-bit FNV-1a hash of a name (a method, a label): the part of a derived seed that a name gives.
std::uint64_t fnv1a(const std::string& name);
// The seed of method `label` in the trial with seed `trial_seed`.
std::uint64_t method_seed(std::uint64_t trial_seed, const std::string& label);

// ---- which methods --------------------------------------------------------------------------
struct MethodSpec {
  std::string name;                                   // registry name
  nlohmann::json options = nlohmann::json::object();  // the method's options
  std::string label;                                  // column value; default: name
  const std::string& id() const { return label.empty() ? name : label; }
};

// "a,b,c" → methods with default options. Every name must be registered, and some name given
// (InputError naming `field`, the interface's name of the list, otherwise).
std::vector<MethodSpec> parse_method_list(const std::string& list, const std::string& field);
// JSON: ["a", {"name": "b", "options": {...}, "label": "b-fast"}]. `field` names it in errors; an
// empty array names no method (an InputError, as `--methods ''`), nor may two have one id
// (require_distinct_methods).
std::vector<MethodSpec> parse_method_json(const nlohmann::json& j, const std::string& file,
                                          const std::string& field);
// Every registered method with default options, sorted by name.
std::vector<MethodSpec> all_methods();
// InputError naming `field` when two methods have the same id (name, or label when given): their
// rows, seeds and IOH folders would be one. Every interface checks it (solve, run, Python, MPI).
void require_distinct_methods(const std::vector<MethodSpec>& methods, const std::string& field);

// The evaluation budget per method (and trial), checked on every interface before anything runs.
inline constexpr long kMaxEvaluations = 1L << 40;
// InputError naming `field` unless 1 <= evaluations <= kMaxEvaluations.
void require_evaluation_budget(long evaluations, const std::string& field);

// ---- shards -------------------------------------------------------------------------------
// Parses "K/N" (1 ≤ K ≤ N): shard K of N of the work (`run --shard`, `solve --window-shard`).
// InputError otherwise.
void parse_shard(const std::string& text, int& k, int& n, const std::string& field = "--shard");

// ---- running one ----------------------------------------------------------------------------
struct MethodRun {
  std::string label;
  bool ok = false;  // false: the method threw or its termination is `failed` (message says why)
  Result result;
  double wall_s = 0.0;
  // Set when the method refused its input (an InputError: a size limit, an option it cannot
  // honour): `regbench solve` turns it into exit status 2; the Monte Carlo driver records the
  // trial as failed with the message.
  std::exception_ptr refused;
};
// Creates and runs one method on a problem (problem.reset_evaluations() first, Budget::threads =
// threads, its Rng seeded by method_seed(trial_seed, label)), catching what it throws; a result
// with the wrong number of parameters, or with non-finite parameters, an infinite objective or a
// non-finite covariance, is `failed` (an ok result's numbers are finite; a NaN objective means it
// was not evaluated at the answer). Where `observability` says the problem is rank deficient, an
// ok result's termination becomes `rank_deficient` (its numbers hold on the observable subspace).
MethodRun run_method(const Problem& problem, const MethodSpec& method, long max_evaluations,
                     std::uint64_t trial_seed, int threads = 1,
                     const Observability* observability = nullptr);

}  // namespace regbench::scenarios
