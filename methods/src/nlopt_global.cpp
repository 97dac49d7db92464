// NLopt global search (Johnson, The NLopt nonlinear-optimization package; docs/methods.md §7): one adapter
// for five derivative-free global algorithms on the same objective, bounds and evaluation budget as
// the paper's GA:
//   nlopt-direct-l  GN_DIRECT_L  locally biased DIRECT (Gablonsky & Kelley 2001), deterministic;
//   nlopt-crs2-lm   GN_CRS2_LM   controlled random search with local mutation (Kaelo & Ali 2006);
//   nlopt-isres     GN_ISRES     improved stochastic ranking evolution strategy (Runarsson & Yao 2005);
//   nlopt-esch      GN_ESCH      evolutionary strategy (da Silva Santos et al. 2010);
//   nlopt-mlsl-lds  G_MLSL_LDS   multi-level single-linkage on a Sobol sequence (Kan & Timmer 1987)
//                               with a local optimiser (LN_BOBYQA by default).
//
// Objective (option `objective`): "paper" = the paper's mean distance D̄ of Eq. 13–15
// (PaperObjective::mean_distance, minimised; the GA maximises 1/D̄, the same optimum), "ls" = the
// pairwise least squares Σ‖p_i − p_j‖² (PairwiseResiduals::sum_of_squares), "ml" = the profile
// likelihood (MlResiduals::profile_sum_of_squares), through the black-box adapter the pagmo methods
// share (regbench/methods/black_box_objective.hpp: counting, refusal beyond the budget, bounds,
// penalty, best so far, trace). A call beyond Budget::max_evaluations is refused and stops NLopt
// with forced_stop, so the budget holds whatever NLopt's own counting does (MLSL's local runs
// included). The answer is the best point evaluated.
//
// Optional `polish`: a local LN_BOBYQA run from the global answer on a smooth objective (the pairwise
// least squares when the objective is "paper", whose minimum is a cone at zero noise; else the
// objective itself), on `polish_share` of the budget reserved before the global search; with
// objective "paper" one more evaluation gives D̄ at the polished point.
//
// Randomness: NLopt's generator is seeded with nlopt::srand from the Rng passed to solve. That
// generator is global to NLopt but thread-local in this build (the shared library keeps it in TLS,
// checked by tests/test_nlopt_methods.cpp running two solves concurrently), and it is seeded in the
// solving thread right before optimize, so parallel solves do not interfere.
//
// Resolution on a noise-free problem: CRS2-LM and MLSL refine locally and promise the exact
// solvers' default; DIRECT-L, ISRES and ESCH stop at the budget with no convergence test and
// promise nothing finer than the bounds (regbench/methods/search_resolution.hpp); with polish the
// default.
//
// Parallel evaluation: none. NLopt calls the objective one point at a time from inside its
// algorithms and has no batch interface (its only parallel-friendly form, a vector objective, is
// for constraints), so Budget::threads cannot be used.
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/black_box_objective.hpp"
#include "regbench/methods/search_resolution.hpp"
#include "regbench/methods/stopwatch.hpp"
#include "regbench/methods/work_limit.hpp"

namespace regbench {
namespace {

using ObjectiveKind = BlackBoxObjective::Kind;

struct AlgorithmSpec {
  const char* name;
  nlopt::algorithm algorithm;
  const char* description;
  // True for the algorithms that refine locally to the optimum (CRS2-LM's local mutation, MLSL's
  // local runs): they promise the exact solvers' default resolution. The others stop at the
  // budget with no convergence test, and on a noise-free 6-parameter 3-D problem their error
  // exceeds the CRLB scale: they promise nothing finer than the bounds (search_resolution.hpp).
  bool refines_locally;
};

// NLopt's objective: a call beyond the budget is refused and stops the search.
double objective_callback(unsigned n, const double* x, double* grad, void* data) {
  auto* e = static_cast<BlackBoxObjective*>(data);
  if (grad) std::fill(grad, grad + n, 0.0);  // derivative-free algorithms never ask
  if (e->exhausted()) {
    e->refuse();
    throw nlopt::forced_stop();
  }
  return e->evaluate(x);
}

std::string result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    default: return "code " + std::to_string(static_cast<int>(r));
  }
}

// NLopt's return code in regbench's vocabulary: its tolerances → converged; its evaluation or
// time limit → budget.
Termination termination_of(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED: return Termination::kConverged;
    case nlopt::MAXEVAL_REACHED:
    case nlopt::MAXTIME_REACHED: return Termination::kBudget;
    default: return Termination::kStalled;
  }
}

// Runs opt from x; returns a one-line account and sets *t. Never throws NLopt's exceptions.
std::string run(nlopt::opt& opt, std::vector<double> x, const BlackBoxObjective& e, Termination* t) {
  double f = 0.0;
  try {
    const nlopt::result r = opt.optimize(x, f);
    *t = termination_of(r);
    return result_name(r);
  } catch (const nlopt::forced_stop&) {
    const bool budget_hit = e.refused() > 0;
    *t = budget_hit ? Termination::kBudget : Termination::kStalled;
    return budget_hit ? "stopped at the evaluation budget" : "forced stop";
  } catch (const nlopt::roundoff_limited&) {
    *t = Termination::kStalled;
    return "roundoff-limited (best point so far kept)";
  } catch (const std::exception& ex) {
    *t = Termination::kFailed;  // kStalled when it evaluated a point first (global_search)
    return std::string("NLopt error: ") + ex.what() + " (best point so far kept)";
  }
}

struct NloptOptions {
  ObjectiveKind objective = ObjectiveKind::kPaper;
  std::string objective_name = "paper";
  int population = 0;  // 0: NLopt's default
  nlopt::algorithm local = nlopt::LN_BOBYQA;
  std::string local_name = "bobyqa";
  double local_xtol_rel = 1e-10;
  bool polish = false;
  double polish_share = 0.2;
  double max_epoch_evaluations = work_limit::kDefaultEpochEvaluations;
};

class NloptGlobal : public Method {
 public:
  NloptGlobal(const AlgorithmSpec& spec, NloptOptions o) : spec_(spec), o_(std::move(o)) {}
  std::string name() const override { return spec_.name; }

  std::vector<double> stated_resolution(const Problem& problem) const override {
    // With polish, BOBYQA finishes the job.
    if (o_.polish || spec_.refines_locally) return Method::stated_resolution(problem);
    return bounds_width_resolution(problem);
  }

  // CRS2 draws its first simplex from the population: with fewer than n + 1 points NLopt refuses
  // to start, and the bounds' centre would be all there is.
  void check(const Problem& problem, const Budget& /*budget*/) const override {
    const int n = problem.num_parameters();
    if (spec_.algorithm != nlopt::GN_CRS2_LM || o_.population == 0 || o_.population > n) return;
    throw InputError("", 0, spec_.name + std::string(".population"),
                     "must be 0 (the default) or at least the free parameters + 1 = " + std::to_string(n + 1) +
                         " on this problem; not " + std::to_string(o_.population));
  }

  Result solve(const Problem& problem, const Budget& budget, Rng& rng) override {
    const Stopwatch clock;
    const long start = problem.evaluations();
    const long limit = std::max<long>(1, budget.max_evaluations);
    work_limit::require_epoch_evaluations(name(), limit, problem.num_epochs(), o_.max_epoch_evaluations);
    Result result;
    TraceRecorder trace;
    std::ostringstream msg;
    const ObjectiveKind polish_kind =
        o_.objective == ObjectiveKind::kPaper ? ObjectiveKind::kLs : o_.objective;
    const bool final_eval = o_.polish && polish_kind != o_.objective;
    const long reserve = polish_reserve(problem, limit, final_eval);
    BlackBoxObjective global(problem, o_.objective, start, limit - reserve, &trace);
    global_search(problem, global, rng, result, msg);

    if (o_.polish && reserve == 0) {
      msg << "; polish skipped (budget too small)";
    } else if (o_.polish && global.has_best()) {
      const std::vector<double> from = global.best_x();
      if (final_eval) {  // on the smooth least squares, then D̄ at the polished point
        BlackBoxObjective smooth(problem, polish_kind, start, limit - 1, nullptr);
        polish(problem, from, smooth, result, msg);
        if (smooth.has_best()) {
          result.params = smooth.best_x();
          result.objective = global.value(result.params);
        }
      } else {  // the same objective: the rest of the budget, from the global best
        global.set_limit(limit);
        polish(problem, from, global, result, msg);
        result.params = global.best_x();
        result.objective = global.best();
      }
    }
    msg << "; " << problem.evaluations() - start << " evaluations in all";
    problem.layout().clamp(result.params);
    if (global.has_best()) trace.finish(problem.evaluations() - start, result.objective, result.params);
    result.trace = trace.take();
    result.message = msg.str();
    finalise_result(problem, result, start, clock.seconds());
    return result;
  }

 private:
  // The polish's share of the budget: BOBYQA needs 2n + 1 points for its first model; below that,
  // or without polish, none.
  long polish_reserve(const Problem& problem, long limit, bool final_eval) const {
    if (!o_.polish) return 0;
    const long n = static_cast<long>(problem.layout().size());
    const long reserve = std::max<long>(static_cast<long>(std::llround(o_.polish_share * static_cast<double>(limit))),
                                        2 * n + 2 + (final_eval ? 1 : 0));
    return reserve > limit / 2 ? 0 : reserve;
  }

  // The global algorithm from the bounds' centre; its best point (or the centre) into result.
  void global_search(const Problem& problem, BlackBoxObjective& ev, Rng& rng, Result& result,
                     std::ostringstream& msg) const {
    const BiasLayout& layout = problem.layout();
    const auto n = static_cast<unsigned>(layout.size());
    // NLopt's generator: seeded here, in the solving thread (thread-local in NLopt).
    nlopt::srand(static_cast<unsigned long>(rng()));
    const std::vector<double> x0 = layout.centre();
    try {
      nlopt::opt opt(spec_.algorithm, n);
      opt.set_lower_bounds(layout.lower());
      opt.set_upper_bounds(layout.upper());
      opt.set_min_objective(objective_callback, &ev);
      opt.set_maxeval(static_cast<int>(std::min<long>(ev.limit(), std::numeric_limits<int>::max())));
      if (o_.population > 0) opt.set_population(static_cast<unsigned>(o_.population));
      if (spec_.algorithm == nlopt::G_MLSL_LDS) {
        nlopt::opt local(o_.local, n);
        local.set_xtol_rel(o_.local_xtol_rel);
        local.set_ftol_abs(0.0);
        opt.set_local_optimizer(local);
      }
      msg << spec_.name << " (" << opt.get_algorithm_name() << ") on objective '" << o_.objective_name
          << "': " << run(opt, x0, ev, &result.termination) << ", " << ev.used() << " evaluations";
    } catch (const std::exception& ex) {  // set-up errors (e.g. invalid arguments)
      msg << spec_.name << ": NLopt set-up failed: " << ex.what();
    }
    if (!ev.has_best()) {
      // Nothing evaluated: no budget leaves the centre of the bounds; an NLopt error, no answer.
      result.params = x0;
      if (result.termination != Termination::kFailed) result.termination = Termination::kBudget;
      msg << "; no evaluation, centre of the bounds returned";
    } else {
      result.params = ev.best_x();
      result.objective = ev.best();
      if (result.termination == Termination::kFailed) result.termination = Termination::kStalled;
    }
  }

  // A local BOBYQA run from x on pe's objective; sets result.termination.
  void polish(const Problem& problem, const std::vector<double>& x, BlackBoxObjective& pe, Result& result,
              std::ostringstream& msg) const {
    const BiasLayout& layout = problem.layout();
    const auto n = static_cast<unsigned>(layout.size());
    std::string account;
    try {
      nlopt::opt local(nlopt::LN_BOBYQA, n);
      local.set_lower_bounds(layout.lower());
      local.set_upper_bounds(layout.upper());
      local.set_min_objective(objective_callback, &pe);
      local.set_maxeval(static_cast<int>(std::min<long>(pe.remaining(), std::numeric_limits<int>::max())));
      local.set_xtol_rel(1e-12);
      std::vector<double> step(n);
      const auto lo = layout.lower(), hi = layout.upper();
      for (unsigned p = 0; p < n; ++p) step[p] = 1e-3 * (hi[p] - lo[p]);
      local.set_initial_step(step);
      account = run(local, x, pe, &result.termination);
      // The global search's best point stands when the polish fails.
      if (result.termination == Termination::kFailed) result.termination = Termination::kStalled;
    } catch (const std::exception& ex) {
      account = std::string("set-up failed: ") + ex.what();
    }
    msg << "; BOBYQA polish on '" << (pe.kind() == ObjectiveKind::kLs ? "ls" : o_.objective_name)
        << "': " << account;
  }

 private:
  AlgorithmSpec spec_;
  NloptOptions o_;
};

// paper-objective-exact: the exact minimiser of the paper's own objective D̄, the reference that
// splits a method's error into objective error (this minimiser against the truth) and search error
// (the method against this minimiser). Multistart local minimisation: from each start, BOBYQA and
// Nelder–Mead in turn (BOBYQA's quadratic model is fast on the smooth bowl; Nelder–Mead does not
// rely on smoothness where distances vanish), each from the other's answer, until a round no
// longer lowers D̄; the best point over all starts is the answer. Starts, in order: the answer of
// `gls` (a consistent estimator, so the start lies in the basin of the minimiser nearest the
// truth), the bounds' centre, then `random_starts` points drawn uniformly in the bounds. Every
// evaluation, gls's included, is charged to the budget.
struct ExactOptions {
  int random_starts = 4;
  int rounds = 6;           // BOBYQA + Nelder–Mead rounds per start at most
  double xtol_rel = 1e-12;  // of each local run
  std::string start_method = "gls";
  double max_epoch_evaluations = work_limit::kDefaultEpochEvaluations;
};

class PaperObjectiveExact : public Method {
 public:
  explicit PaperObjectiveExact(ExactOptions o) : o_(std::move(o)) {}
  std::string name() const override { return "paper-objective-exact"; }

  Result solve(const Problem& problem, const Budget& budget, Rng& rng) override {
    const Stopwatch clock;
    const long start = problem.evaluations();
    const long limit = std::max<long>(1, budget.max_evaluations);
    work_limit::require_epoch_evaluations(name(), limit, problem.num_epochs(), o_.max_epoch_evaluations);
    const BiasLayout& layout = problem.layout();
    TraceRecorder trace;
    BlackBoxObjective ev(problem, ObjectiveKind::kPaper, start, limit, &trace);

    std::ostringstream msg;
    std::vector<std::vector<double>> starts = start_points(problem, budget, rng, msg);
    Termination best_end = Termination::kBudget;
    double best_before = std::numeric_limits<double>::infinity();
    int runs = 0;
    for (const auto& x0 : starts) {
      if (ev.exhausted()) break;
      const Termination t = descend(problem, x0, ev);
      ++runs;
      if (ev.best() < best_before) best_end = t;  // this start found the best point so far
      best_before = ev.best();
    }
    Result result;
    if (!ev.has_best()) {
      result.params = layout.centre();
      result.termination = Termination::kBudget;
      msg << "; no evaluation, centre of the bounds returned";
    } else {
      result.params = ev.best_x();
      result.objective = ev.best();
      result.termination = ev.refused() > 0 ? Termination::kBudget : best_end;
    }
    layout.clamp(result.params);
    msg << "; " << runs << " of " << starts.size() << " starts descended, best D=" << result.objective
        << " m, " << problem.evaluations() - start << " evaluations";
    if (ev.has_best()) trace.finish(problem.evaluations() - start, result.objective, result.params);
    result.trace = trace.take();
    result.message = "paper-objective-exact: " + msg.str();
    finalise_result(problem, result, start, clock.seconds());
    return result;
  }

 private:
  std::vector<std::vector<double>> start_points(const Problem& problem, const Budget& budget, Rng& rng,
                                                std::ostringstream& msg) const {
    const BiasLayout& layout = problem.layout();
    std::vector<std::vector<double>> starts;
    const auto lo = layout.lower(), hi = layout.upper();
    if (!o_.start_method.empty()) {
      try {
        auto m = MethodRegistry::instance().create(o_.start_method);
        Budget b = budget;
        b.max_evaluations = std::max<long>(1, budget.max_evaluations / 10);
        Rng start_rng(rng());
        const Result r = m->solve(problem, b, start_rng);
        if (is_ok(r.termination)) {
          starts.push_back(r.params);
          msg << "start from " << o_.start_method << " (" << termination_name(r.termination) << ")";
        }
      } catch (const std::exception& e) {
        msg << o_.start_method << " start failed (" << e.what() << ")";
      }
    }
    starts.push_back(layout.centre());
    for (int k = 0; k < o_.random_starts; ++k) {
      std::vector<double> x(lo.size());
      for (std::size_t p = 0; p < x.size(); ++p)
        x[p] = lo[p] + static_cast<double>(rng() >> 11) * 0x1.0p-53 * (hi[p] - lo[p]);
      starts.push_back(x);
    }
    for (auto& x : starts) layout.clamp(x);
    return starts;
  }

  // BOBYQA and Nelder–Mead in turn from x0 until a round does not lower the best D̄; returns how
  // the last local run ended.
  Termination descend(const Problem& problem, std::vector<double> x, BlackBoxObjective& ev) const {
    const BiasLayout& layout = problem.layout();
    const unsigned n = static_cast<unsigned>(layout.size());
    const auto lo = layout.lower(), hi = layout.upper();
    Termination t = Termination::kStalled;
    double level = std::numeric_limits<double>::infinity();  // this start's best D̄
    double here = level;
    for (int round = 0; round < o_.rounds && ev.refused() == 0; ++round) {
      for (const nlopt::algorithm a : {nlopt::LN_BOBYQA, nlopt::LN_NELDERMEAD}) {
        if (ev.exhausted()) break;
        nlopt::opt local(a, n);
        local.set_lower_bounds(lo);
        local.set_upper_bounds(hi);
        local.set_min_objective(objective_callback, &ev);
        local.set_maxeval(static_cast<int>(std::min<long>(ev.remaining(), std::numeric_limits<int>::max())));
        local.set_xtol_rel(o_.xtol_rel);
        std::vector<double> step(n);
        const double scale = round == 0 ? 1e-2 : 1e-4;  // a fresh simplex / trust region each run
        for (unsigned p = 0; p < n; ++p) step[p] = std::max(scale * (hi[p] - lo[p]), 1e-12);
        local.set_initial_step(step);
        double f = std::numeric_limits<double>::infinity();
        try {
          t = termination_of(local.optimize(x, f));
          here = std::min(here, f);
        } catch (const nlopt::forced_stop&) {
          t = Termination::kBudget;
        } catch (const std::exception&) {
          t = Termination::kStalled;
        }
        layout.clamp(x);
      }
      if (!(here < level)) break;  // a whole round without a lower D̄: the minimum is found
      level = here;
    }
    return t;
  }

  ExactOptions o_;
};

std::unique_ptr<Method> make_exact(const nlohmann::json& json) {
  const std::string name = "paper-objective-exact";
  OptionReader r(name, json);
  ExactOptions o;
  const long starts = r.integer("random_starts", o.random_starts, 0, 1000);
  o.random_starts = static_cast<int>(starts);
  const long rounds = r.integer("rounds", o.rounds, 1, 1000);
  o.rounds = static_cast<int>(rounds);
  o.xtol_rel = r.number("xtol_rel", o.xtol_rel, 0.0, 1.0);
  o.start_method = r.text("start_method", o.start_method);
  if (o.start_method == "none") o.start_method.clear();
  o.max_epoch_evaluations = r.number("max_epoch_evaluations", o.max_epoch_evaluations, 0.0, 1e300);
  r.finish();
  return std::make_unique<PaperObjectiveExact>(std::move(o));
}

std::unique_ptr<Method> make(const AlgorithmSpec& spec, const nlohmann::json& json) {
  const std::string name = spec.name;
  OptionReader r(name, json);
  NloptOptions o;
  const std::vector<std::pair<std::string, ObjectiveKind>> objectives = {
      {"paper", ObjectiveKind::kPaper}, {"ls", ObjectiveKind::kLs}, {"ml", ObjectiveKind::kMl}};
  const std::size_t objective = r.choice("objective", o.objective_name, {"paper", "ls", "ml"});
  o.objective_name = objectives[objective].first;
  o.objective = objectives[objective].second;
  const long pop = r.integer("population", o.population, 0, 1e7);
  o.population = static_cast<int>(pop);
  o.polish = r.boolean("polish", o.polish);
  o.polish_share = r.number("polish_share", o.polish_share, 0.0, 0.5);
  if (spec.algorithm == nlopt::G_MLSL_LDS) {
    const std::vector<std::pair<std::string, nlopt::algorithm>> locals = {
        {"bobyqa", nlopt::LN_BOBYQA}, {"neldermead", nlopt::LN_NELDERMEAD}, {"sbplx", nlopt::LN_SBPLX}};
    const std::size_t local = r.choice("local", o.local_name, {"bobyqa", "neldermead", "sbplx"});
    o.local_name = locals[local].first;
    o.local = locals[local].second;
    o.local_xtol_rel = r.number("local_xtol_rel", o.local_xtol_rel, 0.0, 1.0);
  }
  o.max_epoch_evaluations = r.number("max_epoch_evaluations", o.max_epoch_evaluations, 0.0, 1e300);
  r.finish();
  return std::make_unique<NloptGlobal>(spec, std::move(o));
}

// The options' help, each default taken from NloptOptions.
std::string options_help(bool mlsl) {
  const NloptOptions d;
  std::ostringstream s;
  s << "objective (" << d.objective_name << "): 'paper' = mean distance D of Eq. 13-15 (the GA's objective), "
       "'ls' = pairwise least squares, 'ml' = profile likelihood\n"
    << "population (" << d.population << "): population / initial points of CRS2, ISRES, ESCH, MLSL (0 = "
       "NLopt's default)\n"
    << "polish (" << std::boolalpha << d.polish << "): local BOBYQA from the global answer (on 'ls' when the "
       "objective is 'paper')\n"
    << "polish_share (" << d.polish_share << "): share of the budget reserved for the polish (at most 0.5)\n"
    << work_limit::epoch_evaluations_help(d.max_epoch_evaluations);
  if (mlsl) {
    s << "\nlocal (" << d.local_name << "): MLSL's local optimiser, 'bobyqa', 'neldermead' or 'sbplx'\n"
      << "local_xtol_rel (" << d.local_xtol_rel << "): relative x tolerance of each local run";
  }
  return s.str();
}

// The same for paper-objective-exact, from ExactOptions.
std::string exact_options_help() {
  const ExactOptions d;
  std::ostringstream s;
  s << "random_starts (" << d.random_starts << "): uniformly drawn starts after the gls answer and the "
       "bounds' centre\n"
    << "rounds (" << d.rounds << "): BOBYQA + Nelder-Mead rounds per start at most (stops when a round "
       "does not lower D)\n"
    << "xtol_rel (" << d.xtol_rel << "): relative x tolerance of each local run\n"
    << "start_method (" << d.start_method << "): the consistent estimator whose answer is the first start "
       "(gets a tenth of the budget), or 'none'\n"
    << work_limit::epoch_evaluations_help(d.max_epoch_evaluations);
  return s.str();
}

const AlgorithmSpec kDirectL{"nlopt-direct-l", nlopt::GN_DIRECT_L,
                             "NLopt DIRECT-L (Gablonsky & Kelley 2001), deterministic global search "
                             "over the bounds on the GA's objective and budget (polish for the exact "
                             "optimum)",
                             false};
const AlgorithmSpec kCrs2{"nlopt-crs2-lm", nlopt::GN_CRS2_LM,
                          "NLopt CRS2-LM, controlled random search with local mutation (Kaelo & Ali "
                          "2006), on the GA's objective and budget; reaches the exact solution",
                          true};
const AlgorithmSpec kIsres{"nlopt-isres", nlopt::GN_ISRES,
                           "NLopt ISRES, stochastic ranking evolution strategy (Runarsson & Yao "
                           "2005), on the GA's objective and budget",
                           false};
const AlgorithmSpec kEsch{"nlopt-esch", nlopt::GN_ESCH,
                          "NLopt ESCH evolutionary strategy (da Silva Santos et al. 2010), on the "
                          "GA's objective and budget",
                          false};
const AlgorithmSpec kMlsl{"nlopt-mlsl-lds", nlopt::G_MLSL_LDS,
                          "NLopt MLSL on a Sobol sequence (Kan & Timmer 1987) with local BOBYQA runs, "
                          "on the GA's objective and budget; reaches the exact solution",
                          true};

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "paper-objective-exact",
    "The exact minimiser of the paper's objective D (Eq. 13-15): multistart BOBYQA / Nelder-Mead "
    "from a consistent estimator's answer (gls), the bounds' centre and random points; the best "
    "point kept. The reference that splits a method's error into objective error and search error",
    exact_options_help(), make_exact});

REGBENCH_REGISTER_METHOD(MethodInfo{kDirectL.name, kDirectL.description, options_help(false),
                                    [](const nlohmann::json& o) { return make(kDirectL, o); }});
REGBENCH_REGISTER_METHOD(MethodInfo{kCrs2.name, kCrs2.description, options_help(false),
                                    [](const nlohmann::json& o) { return make(kCrs2, o); }});
REGBENCH_REGISTER_METHOD(MethodInfo{kIsres.name, kIsres.description, options_help(false),
                                    [](const nlohmann::json& o) { return make(kIsres, o); }});
REGBENCH_REGISTER_METHOD(MethodInfo{kEsch.name, kEsch.description, options_help(false),
                                    [](const nlohmann::json& o) { return make(kEsch, o); }});
REGBENCH_REGISTER_METHOD(MethodInfo{kMlsl.name, kMlsl.description, options_help(true),
                                    [](const nlohmann::json& o) { return make(kMlsl, o); }});

}  // namespace regbench
