// pagmo2 (ESA's parallel global multiobjective optimiser, Debian's libpagmo-dev) as a peer of the
// paper's GA: methods `pagmo-sga`, `pagmo-de`, `pagmo-cmaes` and `pagmo-pso`.
//
// Same problem as `paper-ga`: the same objective (PaperObjective::mean_distance D̄, minimised; or the
// pairwise least-squares sum with objective "ls"), the same bounds (the layout's lower/upper) and
// the same budget in objective evaluations, counted on the Problem by the objective itself, through
// the black-box adapter the NLopt methods share (regbench/methods/black_box_objective.hpp: counting,
// refusal beyond the budget, bounds, penalty, best so far, trace).
//
// Budget: every one of these algorithms evaluates the initial population once (pagmo::population's
// constructor) and then `population` new individuals per generation, so a run costs at most
// population × (generations + 1) evaluations. The population defaults per algorithm (below); the
// generations default to the most the budget allows, floor(budget / population) − 1. DE and CMA-ES
// stop earlier on their own ftol/xtol criteria. A fitness call that would exceed the budget is
// refused (the adapter's penalty without evaluating), which none of the chosen sizes ever triggers.
//
// Determinism: pagmo's own engines (std::mt19937 in pagmo) are seeded with two 32-bit draws from
// the caller's Rng (population, then algorithm). Parallel evaluation: sga, de, cmaes and pso
// evaluate inside libpagmo's evolve(), one individual at a time (pagmo 2.19 offers a batch
// evaluator only to gaco, maco, nsga2, nspso and pso_gen), so they do not use Budget::threads;
// `pagmo-pso-gen` (pso_gen) evaluates each generation as one batch on Budget::threads threads
// (ParallelBfe), bit-identical to one thread.
//
// pagmo::cmaes keeps Eigen members that libpagmo's evolve() allocates and this file's inline
// destructor frees: both must use one allocator, which the project's Eigen settings guarantee
// (core/include/regbench/core/eigen_abi.hpp); tests/test_pagmo_methods.cpp runs CMA-ES under the
// sanitizer build (scripts/test_sanitized.sh) to catch a mismatch.
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/pso_gen.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/types.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/evaluation_pool.hpp"
#include "regbench/methods/black_box_objective.hpp"
#include "regbench/methods/search_resolution.hpp"
#include "regbench/methods/stopwatch.hpp"
#include "regbench/methods/work_limit.hpp"

namespace regbench {
namespace {

enum class Algo { kSga, kDe, kCmaes, kPso, kPsoGen };

// What the fitness shares with the method across pagmo's copies of the problem.
struct FitnessState {
  FitnessState(const Problem& problem, BlackBoxObjective::Kind kind, long limit)
      : objective(problem, kind, problem.evaluations(), limit, &trace) {}
  TraceRecorder trace;
  BlackBoxObjective objective;
};

// The pagmo user-defined problem: a thin view on FitnessState (pagmo copies UDPs freely).
struct RegistrationUdp {
  std::shared_ptr<FitnessState> state;
  pagmo::vector_double lower, upper;

  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    BlackBoxObjective& f = state->objective;
    return {f.exhausted() ? f.refuse() : f.evaluate(x.data())};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const { return {lower, upper}; }
  std::string get_name() const { return "regbench registration"; }
};

// A batch evaluator for pagmo's algorithms that accept one (pso_gen here): the batch is evaluated
// on Budget::threads threads, each value into its own slot, then recorded in batch order, so the
// best-so-far, the trace and the refusals beyond the budget are those of a serial run.
struct ParallelBfe {
  std::shared_ptr<EvaluationPool> pool;
  pagmo::vector_double operator()(const pagmo::problem& p, const pagmo::vector_double& dvs) const {
    BlackBoxObjective& objective = p.extract<RegistrationUdp>()->state->objective;
    const std::size_t dim = p.get_nx(), n = dim > 0 ? dvs.size() / dim : 0;
    const long used = objective.used();
    const auto allowed = static_cast<std::size_t>(std::min<long>(objective.remaining(), static_cast<long>(n)));
    std::vector<std::vector<double>> points(allowed);
    pagmo::vector_double f(n, BlackBoxObjective::kPenalty);
    pool->run(static_cast<int>(allowed), [&](int i) {
      const auto k = static_cast<std::size_t>(i);
      points[k] = objective.in_bounds(dvs.data() + k * dim);
      f[k] = objective.value(points[k]);
    });
    for (std::size_t i = 0; i < allowed; ++i) f[i] = objective.record(points[i], f[i], used + static_cast<long>(i) + 1);
    for (std::size_t i = allowed; i < n; ++i) objective.refuse();
    return f;
  }
  std::string get_name() const { return "regbench parallel batch evaluator"; }
};

struct PagmoOptions {
  std::string objective = "paper";  // paper | ls
  long population = 0;              // 0: the algorithm's default
  long generations = 0;             // 0: as many as the budget allows
  double max_epoch_evaluations = work_limit::kDefaultEpochEvaluations;
  // sga
  double cr = 0.9, eta_c = 1.0, m = 0.0, param_m = 20.0;  // m 0: 1 / parameters
  long param_s = 2;
  std::string crossover = "exponential", mutation = "polynomial", selection = "tournament";
  // de
  double F = 0.8, CR = 0.9;
  long variant = 2;
  // de, cmaes
  double ftol = 1e-6, xtol = 1e-6;
  // cmaes
  double sigma0 = 0.5;
  // pso
  double omega = 0.7298, eta1 = 2.05, eta2 = 2.05, max_vel = 0.5;
  long pso_variant = 5, neighb_type = 2, neighb_param = 4;
};

const char* algo_name(Algo a) {
  switch (a) {
    case Algo::kSga: return "pagmo-sga";
    case Algo::kDe: return "pagmo-de";
    case Algo::kCmaes: return "pagmo-cmaes";
    case Algo::kPso: return "pagmo-pso";
    case Algo::kPsoGen: return "pagmo-pso-gen";
  }
  return "pagmo";
}

// Smallest population each algorithm accepts (pagmo throws below it).
long minimum_population(Algo a) {
  switch (a) {
    case Algo::kSga: return 2;
    case Algo::kDe: return 7;  // variants 4, 5, 9, 10 draw five distinct others
    case Algo::kCmaes: return 5;
    case Algo::kPso:
    case Algo::kPsoGen: return 2;
  }
  return 2;
}

// Default population for d free parameters.
long default_population(Algo a, int d) {
  switch (a) {
    case Algo::kSga: return 50;  // the paper's GA population
    case Algo::kDe: return std::clamp(10L * d, 20L, 60L);  // Storn & Price: 10·D
    case Algo::kCmaes:  // Hansen's λ = 4 + ⌊3 ln D⌋, at least 8 on a box-bounded cone
      return std::max(8L, 4L + static_cast<long>(std::floor(3.0 * std::log(std::max(d, 1)))));
    case Algo::kPso:
    case Algo::kPsoGen: return 20;
  }
  return 20;
}

class PagmoMethod : public Method {
 public:
  PagmoMethod(Algo algo, PagmoOptions options) : algo_(algo), o_(std::move(options)) {}
  std::string name() const override { return algo_name(algo_); }

  Result solve(const Problem& problem, const Budget& budget, Rng& rng) override {
    const Stopwatch clock;
    const long at_start = problem.evaluations();
    const int d = problem.num_parameters();
    work_limit::require_epoch_evaluations(name(), std::max(0L, budget.max_evaluations), problem.num_epochs(),
                                          o_.max_epoch_evaluations);
    const std::shared_ptr<FitnessState> state = make_state(problem, budget);
    // Both seeds are drawn whatever happens next, so the caller's stream advances the same way.
    const auto pop_seed = static_cast<unsigned>(rng() >> 32);
    const auto algo_seed = static_cast<unsigned>(rng() >> 32);
    const BlackBoxObjective& objective = state->objective;
    const long pop = usable_population(std::min(o_.population > 0 ? o_.population : default_population(algo_, d),
                                                objective.limit()));
    if (d == 0 || pop < smallest_population()) return centre_answer(problem, objective, at_start, clock);
    const long max_gens = objective.limit() / pop - 1;
    const long gens = o_.generations > 0 ? std::min(o_.generations, max_gens) : max_gens;

    evolve(problem, state, pop, static_cast<unsigned>(gens), pop_seed, algo_seed, budget.threads);

    Result result;
    result.params = objective.best_x();
    problem.layout().clamp(result.params);
    result.objective = objective.best();
    // DE and CMA-ES stop early when their ftol/xtol tests hold (fewer evaluations than the plan);
    // otherwise the evolution ran its generations (SGA and PSO have no convergence test).
    const long planned = pop * (gens + 1);
    const long used = problem.evaluations() - at_start;
    const bool tolerance_met = (algo_ == Algo::kDe || algo_ == Algo::kCmaes) && used < planned &&
                               objective.refused() == 0;
    result.termination = tolerance_met ? Termination::kConverged : Termination::kBudget;
    result.message = std::string(algo_name(algo_)) + ": population " + std::to_string(pop) +
                     ", generations " + std::to_string(gens) + ", objective " + o_.objective +
                     (objective.refused() > 0 ? ", " + std::to_string(objective.refused()) + " calls refused"
                                         : "");
    finalise_result(problem, result, at_start, clock.seconds());
    state->trace.finish(result.evaluations, result.objective, result.params);
    result.trace = state->trace.take();
    return result;
  }

  // CMA-ES stops on its own ftol/xtol tests and promises the exact solvers' default; DE, PSO and
  // SGA stop at the budget (DE's tolerances rarely hold first) and promise the CRLB scale
  // (regbench/methods/search_resolution.hpp).
  std::vector<double> stated_resolution(const Problem& problem) const override {
    if (algo_ == Algo::kCmaes) return Method::stated_resolution(problem);
    return crlb_fraction_resolution(*this, problem, 1.0);
  }

 private:
  std::shared_ptr<FitnessState> make_state(const Problem& problem, const Budget& budget) const {
    const auto kind = o_.objective == "ls" ? BlackBoxObjective::Kind::kLs : BlackBoxObjective::Kind::kPaper;
    return std::make_shared<FitnessState>(problem, kind, std::max(0L, budget.max_evaluations));
  }

  // The smallest population these options evolve: pagmo's SGA also draws param_s individuals per
  // selection and pairs them for sbx (an even size).
  long smallest_population() const {
    if (algo_ != Algo::kSga) return minimum_population(algo_);
    const long least = std::max(minimum_population(algo_), o_.param_s);
    return o_.crossover == "sbx" ? least + least % 2 : least;
  }
  // A budget-capped population made one these options evolve (sbx: even).
  long usable_population(long pop) const {
    return algo_ == Algo::kSga && o_.crossover == "sbx" ? pop - pop % 2 : pop;
  }

  // No free parameters, or a budget below the smallest population: the bounds' centre.
  Result centre_answer(const Problem& problem, const BlackBoxObjective& objective, long start,
                       const Stopwatch& clock) const {
    Result result;
    const int d = problem.num_parameters();
    result.params = problem.layout().centre();
    if (d > 0 && objective.limit() > 0) result.objective = objective.value(result.params);
    result.message = d == 0 ? "no free parameters"
                            : "budget below the minimum population of " +
                                  std::to_string(smallest_population()) + ": bounds' centre";
    result.termination = d == 0 ? Termination::kConverged : Termination::kBudget;
    finalise_result(problem, result, start, clock.seconds());
    return result;
  }

  // One evolution; the fitness records the best point and the trace in `state`.
  void evolve(const Problem& problem, const std::shared_ptr<FitnessState>& state, long pop, unsigned gens,
              unsigned pop_seed, unsigned algo_seed, int threads) const {
    const int d = problem.num_parameters();
    RegistrationUdp udp;
    udp.state = state;
    udp.lower = problem.layout().lower();
    udp.upper = problem.layout().upper();
    // pagmo refuses equal bounds; a parameter with lower == upper is held by a hair's width.
    for (int k = 0; k < d; ++k)
      if (!(udp.upper[k] > udp.lower[k])) udp.upper[k] = std::nextafter(udp.lower[k], 1e300);
    const auto size = static_cast<pagmo::population::size_type>(pop);
    if (algo_ == Algo::kPsoGen) {
      // Batch evaluation on Budget::threads threads: the initial population and every generation.
      const pagmo::bfe bfe(ParallelBfe{std::make_shared<EvaluationPool>(std::max(1, threads))});
      pagmo::pso_gen pso(gens, o_.omega, o_.eta1, o_.eta2, o_.max_vel, static_cast<unsigned>(o_.pso_variant),
                         static_cast<unsigned>(o_.neighb_type), static_cast<unsigned>(o_.neighb_param), false,
                         algo_seed);
      pso.set_bfe(bfe);
      pagmo::population population(pagmo::problem(udp), bfe, size, pop_seed);
      population = pagmo::algorithm(pso).evolve(population);
    } else {
      pagmo::population population(pagmo::problem(udp), size, pop_seed);
      population = make_algorithm(gens, algo_seed, d).evolve(population);
    }
  }

  pagmo::algorithm make_algorithm(unsigned gens, unsigned seed, int d) const {
    switch (algo_) {
      case Algo::kSga:
        return pagmo::algorithm(pagmo::sga(gens, o_.cr, o_.eta_c,
                                           o_.m > 0.0 ? o_.m : 1.0 / std::max(1, d), o_.param_m,
                                           static_cast<unsigned>(o_.param_s), o_.crossover,
                                           o_.mutation, o_.selection, seed));
      case Algo::kDe:
        return pagmo::algorithm(pagmo::de(gens, o_.F, o_.CR, static_cast<unsigned>(o_.variant),
                                          o_.ftol, o_.xtol, seed));
      case Algo::kCmaes:
        // force_bounds: the fitness is never called outside the layout's bounds.
        return pagmo::algorithm(pagmo::cmaes(gens, -1, -1, -1, -1, o_.sigma0, o_.ftol, o_.xtol,
                                             false, true, seed));
      case Algo::kPso:
      case Algo::kPsoGen:  // built in solve, with its batch evaluator
        return pagmo::algorithm(pagmo::pso(gens, o_.omega, o_.eta1, o_.eta2, o_.max_vel,
                                           static_cast<unsigned>(o_.pso_variant),
                                           static_cast<unsigned>(o_.neighb_type),
                                           static_cast<unsigned>(o_.neighb_param), false, seed));
    }
    return pagmo::algorithm{};
  }

  Algo algo_;
  PagmoOptions o_;
};

PagmoOptions read_common(OptionReader& r, Algo algo) {
  const std::string method = algo_name(algo);
  PagmoOptions o;
  o.objective = r.word("objective", o.objective, {"paper", "ls"});
  o.population = r.integer("population", o.population, 0, 1e6);
  // Below it pagmo cannot evolve at all: the bounds' centre would come back as an answer.
  if (o.population != 0 && o.population < minimum_population(algo))
    throw InputError("", 0, method + ".population",
                     "must be 0 (the default) or at least " + std::to_string(minimum_population(algo)) +
                         ", the smallest population " + method + " evolves; not " + std::to_string(o.population));
  o.generations = r.integer("generations", o.generations, 0, 1e8);
  o.max_epoch_evaluations = r.number("max_epoch_evaluations", o.max_epoch_evaluations, 0.0, 1e300);
  return o;
}

// What pagmo's SGA refuses inside evolve(), refused before the run: a selection of more
// individuals than the population, an odd population for sbx (it pairs them).
void require_sga_population(const std::string& method, const PagmoOptions& o) {
  const long pop = o.population > 0 ? o.population : default_population(Algo::kSga, 1);
  if (o.param_s > pop)
    throw InputError("", 0, method + ".param_s",
                     "must not exceed the population (" + std::to_string(pop) + "): the selection draws " +
                         std::to_string(o.param_s) + " of its individuals");
  if (o.crossover == "sbx" && pop % 2 != 0)
    throw InputError("", 0, method + ".population",
                     "must be even with crossover sbx (it pairs the individuals), not " + std::to_string(pop));
}

std::unique_ptr<Method> make_sga(const nlohmann::json& j) {
  const std::string n = "pagmo-sga";
  OptionReader r(n, j);
  PagmoOptions o = read_common(r, Algo::kSga);
  o.cr = r.number("cr", o.cr, 0, 1);
  o.eta_c = r.number("eta_c", o.eta_c, 1, 100);
  o.m = r.number("m", o.m, 0, 1);
  o.param_m = r.number("param_m", o.param_m);
  o.param_s = r.integer("param_s", o.param_s, 1, 1e6);
  o.crossover = r.word("crossover", o.crossover, {"exponential", "binomial", "single", "sbx"});
  o.mutation = r.word("mutation", o.mutation, {"polynomial", "gaussian", "uniform"});
  if (o.mutation == "polynomial") {
    OptionReader::require_range(n, "param_m", o.param_m, 1, 100);
  } else {
    OptionReader::require_range(n, "param_m", o.param_m, 0, 1);
  }
  o.selection = r.word("selection", o.selection, {"tournament", "truncated"});
  r.finish();
  require_sga_population(n, o);
  return std::make_unique<PagmoMethod>(Algo::kSga, o);
}

std::unique_ptr<Method> make_de(const nlohmann::json& j) {
  const std::string n = "pagmo-de";
  OptionReader r(n, j);
  PagmoOptions o = read_common(r, Algo::kDe);
  o.F = r.number("F", o.F, 0, 1);
  o.CR = r.number("CR", o.CR, 0, 1);
  o.variant = r.integer("variant", o.variant, 1, 10);
  o.ftol = r.number("ftol", o.ftol, 0, 1e300);
  o.xtol = r.number("xtol", o.xtol, 0, 1e300);
  r.finish();
  return std::make_unique<PagmoMethod>(Algo::kDe, o);
}

std::unique_ptr<Method> make_cmaes(const nlohmann::json& j) {
  const std::string n = "pagmo-cmaes";
  OptionReader r(n, j);
  PagmoOptions o = read_common(r, Algo::kCmaes);
  o.sigma0 = r.number("sigma0", o.sigma0, 1e-12, 1);
  o.ftol = r.number("ftol", o.ftol, 0, 1e300);
  o.xtol = r.number("xtol", o.xtol, 0, 1e300);
  r.finish();
  return std::make_unique<PagmoMethod>(Algo::kCmaes, o);
}

std::unique_ptr<Method> make_pso_variant(const nlohmann::json& j, Algo algo) {
  const std::string n = algo_name(algo);
  OptionReader r(n, j);
  PagmoOptions o = read_common(r, algo);
  o.omega = r.number("omega", o.omega, 0, 1);
  o.eta1 = r.number("eta1", o.eta1, 0, 4);
  o.eta2 = r.number("eta2", o.eta2, 0, 4);
  o.max_vel = r.number("max_vel", o.max_vel, 1e-12, 1);
  o.pso_variant = r.integer("variant", o.pso_variant, 1, 6);
  o.neighb_type = r.integer("neighb_type", o.neighb_type, 1, 4);
  o.neighb_param = r.integer("neighb_param", o.neighb_param, 1, 1e6);
  r.finish();
  return std::make_unique<PagmoMethod>(algo, o);
}

std::unique_ptr<Method> make_pso(const nlohmann::json& j) { return make_pso_variant(j, Algo::kPso); }
std::unique_ptr<Method> make_pso_gen(const nlohmann::json& j) { return make_pso_variant(j, Algo::kPsoGen); }

// The options' help, each default taken from PagmoOptions.
std::string common_help(const std::string& default_population) {
  const PagmoOptions d;
  return help_lines({
      option_line("objective", d.objective,
                  "\"paper\" minimises the paper's mean distance D̄ (as paper-ga), \"ls\" the pairwise least-squares sum"),
      option_line("population", d.population, "0 picks the default below"),
      option_line("generations", d.generations,
                  "0 uses the whole budget, floor(budget / population) - 1 (the initial population counts)"),
      work_limit::epoch_evaluations_help(d.max_epoch_evaluations), "  default population " + default_population});
}

std::string sga_help() {
  const PagmoOptions d;
  return help_lines({
      common_help(std::to_string(default_population(Algo::kSga, 1)) + " (the paper's)"), option_line("cr", d.cr, "crossover probability"),
      option_line("eta_c", d.eta_c, "SBX distribution index"),
      option_line("m", d.m,
                  "mutation probability per gene; 0 means 1 / parameters (pagmo's own default 0.02 leaves it "
                  "10-40x coarser on these problems)"),
      option_line("param_m", d.param_m,
                  "polynomial distribution index [1, 100] (Deb's 20; pagmo's default 1 is far coarser), or "
                  "gaussian width / inactive [0, 1]"),
      option_line("param_s", d.param_s, "tournament size, or the number kept by truncated selection"),
      option_line("crossover", d.crossover, "exponential | binomial | single | sbx"),
      option_line("mutation", d.mutation, "polynomial | gaussian | uniform"),
      option_line("selection", d.selection, "tournament | truncated")});
}

std::string de_help() {
  const PagmoOptions d;
  return help_lines({
      common_help("10 x parameters, in [20, 60]"), option_line("F", d.F, "differential weight"),
      option_line("CR", d.CR, "crossover probability"),
      option_line("variant", d.variant, "1 best/1/exp, 2 rand/1/exp, ... 10 rand/2/bin (pagmo's numbering)"),
      option_line("ftol", d.ftol, "stop when the population's objective spread falls below this"),
      option_line("xtol", d.xtol, "stop when the population's parameter spread falls below this")});
}

std::string cmaes_help() {
  const PagmoOptions d;
  return help_lines({
      common_help("max(8, 4 + floor(3 ln parameters))"),
      option_line("sigma0", d.sigma0, "initial step size, as a fraction of the bounds' width"),
      option_line("ftol", d.ftol, "stop when the objective changes less than this"),
      option_line("xtol", d.xtol, "stop when the step falls below this")});
}

std::string pso_help() {
  const PagmoOptions d;
  return help_lines({
      common_help(std::to_string(default_population(Algo::kPso, 1))), option_line("omega", d.omega, "inertia weight or constriction factor"),
      option_line("eta1", d.eta1, "pull towards a particle's own best"),
      option_line("eta2", d.eta2, "pull towards the neighbourhood's best"),
      option_line("max_vel", d.max_vel, "maximum velocity as a fraction of the bounds' width"),
      option_line("variant", d.pso_variant, "pagmo's variant 1 ... 6"),
      option_line("neighb_type", d.neighb_type, "1 gbest, 2 lbest, 3 von Neumann, 4 adaptive random"),
      option_line("neighb_param", d.neighb_param, "neighbourhood size (lbest, adaptive random)")});
}

std::string pso_gen_help() {
  const PagmoOptions d;
  const auto v = [](double x) { return format_default(x); };
  return help_lines({common_help(std::to_string(default_population(Algo::kPsoGen, 1))),
                     "omega (" + v(d.omega) + "), eta1 (" + v(d.eta1) + "), eta2 (" + v(d.eta2) + "), max_vel (" +
                         v(d.max_vel) + "), variant (" + std::to_string(d.pso_variant) + "), neighb_type (" +
                         std::to_string(d.neighb_type) + "), neighb_param (" + std::to_string(d.neighb_param) +
                         "): as pagmo-pso"});
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "pagmo-sga",
    "pagmo2's simple genetic algorithm (real-coded, tournament selection, elitist reinsertion) on "
    "the paper-ga objective, bounds and budget",
    sga_help(), make_sga});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "pagmo-de",
    "pagmo2's differential evolution (Storn & Price 1997) on the paper-ga objective, bounds and "
    "budget",
    de_help(), make_de});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "pagmo-cmaes",
    "pagmo2's covariance matrix adaptation evolution strategy (Hansen) with bounds enforced, on the "
    "paper-ga objective, bounds and budget",
    cmaes_help(), make_cmaes});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "pagmo-pso",
    "pagmo2's particle swarm optimisation (canonical constriction variant, lbest ring) on the "
    "paper-ga objective, bounds and budget",
    pso_help(), make_pso});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "pagmo-pso-gen",
    "pagmo2's generational particle swarm (pso_gen: the whole swarm moves, then is evaluated as one "
    "batch, on Budget::threads threads) on the paper-ga objective, bounds and budget",
    pso_gen_help(), make_pso_gen});

}  // namespace regbench
