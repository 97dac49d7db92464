// The paper's genetic algorithm (Tang & Ling 2021, §2.3), methods `paper-ga` and `paper-ga+polish`.
// See regbench/methods/paper_ga.hpp for the encoding and the operators, and docs/paper.md §3.
//
// One generation:
//   1. evaluate the individuals whose genes changed (fitness = PaperObjective::fitness = 1/D̄);
//   2. rank by fitness (ties: lower population index first), eliminate by Eq. 16;
//   3. refill the eliminated places (Options::replacement), crossing with crossover_probability;
//   4. mutate each individual with mutation_probability (n genes, each to a different digit).
// The best `elitism` individuals are exempt from 2–4. An individual whose genes did not change
// keeps its fitness (no new evaluation). Evaluations may run on several threads; all random draws
// happen on the calling thread, and results are consumed in population order, so a run depends on
// the seed only. Result::objective is the answer's D̄ in metres (the GA maximises 1/D̄); the trace
// holds the best D̄ so far.
//
// paper-ga+polish: the same GA, then a Ceres trust-region (Levenberg–Marquardt) polish of the
// least-squares pairwise objective (PairwiseResiduals) from the GA's answer, within the layout's
// bounds. The polish has a reserve of the budget; the GA runs on the rest and whatever it leaves
// unused goes to the polish too; one evaluation is kept to report the polished answer's D̄, which
// is the trace's last point (on noisy data it can lie above the GA's best D̄: the polish
// minimises squared distances, not mean distances).
#include "regbench/methods/paper_ga.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/geometry.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/units.hpp"
#include "regbench/core/evaluation_pool.hpp"
#include "regbench/methods/search_resolution.hpp"
#include "regbench/methods/stopwatch.hpp"
#include "regbench/methods/work_limit.hpp"

namespace regbench::paper_ga {

// ---------------------------------------------------------------------------------------------
// Random draws (portable: raw engine output only).

std::uint64_t uniform_below(Rng& rng, std::uint64_t n) {
  if (n <= 1) return 0;
  // Largest multiple of n that fits: accept draws below it (unbiased).
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                              (std::numeric_limits<std::uint64_t>::max() % n);
  for (;;) {
    const std::uint64_t v = rng();
    if (v < limit) return v % n;
  }
}

double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// ---------------------------------------------------------------------------------------------
// Encoding.

namespace {

constexpr int kMaxDigits = 15;  // 10^15 − 1 < 2^53: the integer of the digits is exact in a double

std::uint64_t pow10(int n) {
  std::uint64_t p = 1;
  for (int i = 0; i < n; ++i) p *= 10;
  return p;
}

}  // namespace

double GeneSpan::step() const {
  return (upper - lower) / static_cast<double>(pow10(digits) - 1);
}

int DigitsPerComponent::of(BiasComponent c) const {
  switch (c) {
    case BiasComponent::kRange: return range;
    case BiasComponent::kAzimuth: return azimuth;
    case BiasComponent::kElevation: return elevation;
    case BiasComponent::kRangeGain: return range_gain;
    case BiasComponent::kTime: return time;
  }
  return range;
}

Encoding::Encoding(const std::vector<double>& lower, const std::vector<double>& upper,
                   const std::vector<int>& digits) {
  if (lower.size() != upper.size() || lower.size() != digits.size()) {
    throw std::invalid_argument("paper_ga::Encoding: lower, upper and digits differ in size");
  }
  int offset = 0;
  for (std::size_t p = 0; p < lower.size(); ++p) {
    if (digits[p] < 1 || digits[p] > kMaxDigits) {
      throw std::invalid_argument("paper_ga::Encoding: digits must lie in [1, 15]");
    }
    if (!(lower[p] <= upper[p]) || !std::isfinite(lower[p]) || !std::isfinite(upper[p])) {
      throw std::invalid_argument("paper_ga::Encoding: bounds must be finite with lower <= upper");
    }
    GeneSpan s;
    s.offset = offset;
    s.digits = digits[p];
    s.lower = lower[p];
    s.upper = upper[p];
    spans_.push_back(s);
    denominator_.push_back(static_cast<double>(pow10(digits[p]) - 1));
    offset += digits[p];
  }
  num_genes_ = offset;
}

Encoding Encoding::from_layout(const BiasLayout& layout, const DigitsPerComponent& digits) {
  std::vector<double> lo, hi;
  std::vector<int> d;
  for (const auto& p : layout.parameters()) {
    lo.push_back(p.bounds.lower);
    hi.push_back(p.bounds.upper);
    d.push_back(digits.of(p.component));
  }
  return Encoding(lo, hi, d);
}

std::uint64_t Encoding::integer(const Digit* genes, int p) const {
  const GeneSpan& s = spans_[p];
  std::uint64_t v = 0;
  for (int k = 0; k < s.digits; ++k) v = v * 10 + genes[s.offset + k];
  return v;
}

void Encoding::decode(const Digit* genes, double* x) const {
  for (int p = 0; p < num_parameters(); ++p) {
    const GeneSpan& s = spans_[p];
    // int ÷ (10^L − 1) as in Eq. 10 (a division, so that all 9s give exactly 1).
    const double frac = static_cast<double>(integer(genes, p)) / denominator_[p];
    // Eq. 10–12 about the centre: frac·2v − v + c. With c = 0 and v = hi this is the paper's
    // formula to the bit (frac·2 is exact, and lo + a = a − v).
    const double v = s.half_range();
    const double value = s.centre() == 0.0 ? frac * 2.0 * v - v : s.lower + frac * (s.upper - s.lower);
    x[p] = std::clamp(value, s.lower, s.upper);
  }
}

std::vector<double> Encoding::decode(const Genome& genes) const {
  if (static_cast<int>(genes.size()) != num_genes_) {
    throw std::invalid_argument("paper_ga::Encoding::decode: wrong number of genes");
  }
  std::vector<double> x(spans_.size());
  decode(genes.data(), x.data());
  return x;
}

Genome Encoding::encode(const std::vector<double>& x) const {
  if (static_cast<int>(x.size()) != num_parameters()) {
    throw std::invalid_argument("paper_ga::Encoding::encode: wrong number of parameters");
  }
  Genome g(static_cast<std::size_t>(num_genes_), 0);
  for (int p = 0; p < num_parameters(); ++p) {
    const GeneSpan& s = spans_[p];
    const double max_int = static_cast<double>(pow10(s.digits) - 1);
    const double width = s.upper - s.lower;
    double frac = width > 0.0 ? (std::clamp(x[p], s.lower, s.upper) - s.lower) / width : 0.0;
    auto v = static_cast<std::uint64_t>(std::llround(std::clamp(frac, 0.0, 1.0) * max_int));
    for (int k = s.digits - 1; k >= 0; --k) {
      g[static_cast<std::size_t>(s.offset + k)] = static_cast<Digit>(v % 10);
      v /= 10;
    }
  }
  return g;
}

Genome Encoding::random(Rng& rng) const {
  Genome g(static_cast<std::size_t>(num_genes_));
  for (auto& d : g) d = static_cast<Digit>(uniform_below(rng, 10));
  return g;
}

std::vector<double> Encoding::steps() const {
  std::vector<double> s;
  for (const auto& span : spans_) s.push_back(span.step());
  return s;
}

// ---------------------------------------------------------------------------------------------
// Operators.

std::vector<bool> eliminate_by_rank(int population, Rng& rng) {
  std::vector<bool> out(static_cast<std::size_t>(std::max(population, 0)), false);
  const double n = static_cast<double>(population);
  for (int r = 1; r <= population; ++r) {
    // P(eliminated) = (R − 1)/N: u·N < R − 1 with u uniform in [0, 1).
    out[static_cast<std::size_t>(r - 1)] = uniform01(rng) * n < static_cast<double>(r - 1);
  }
  return out;
}

void crossover_at(Digit* a, Digit* b, int num_genes, int cut) {
  if (cut < 1 || cut >= num_genes) {
    throw std::invalid_argument("paper_ga::crossover_at: cut must lie in [1, L-1]");
  }
  std::swap_ranges(a + cut, a + num_genes, b + cut);
}

void crossover_at(Genome& a, Genome& b, int cut) {
  if (a.size() != b.size()) throw std::invalid_argument("paper_ga::crossover_at: lengths differ");
  crossover_at(a.data(), b.data(), static_cast<int>(a.size()), cut);
}

int crossover(Digit* a, Digit* b, int num_genes, Rng& rng) {
  if (num_genes < 2) return 0;
  const int cut = 1 + static_cast<int>(uniform_below(rng, static_cast<std::uint64_t>(num_genes - 1)));
  crossover_at(a, b, num_genes, cut);
  return cut;
}

int crossover(Genome& a, Genome& b, Rng& rng) {
  if (a.size() != b.size()) throw std::invalid_argument("paper_ga::crossover: lengths differ");
  return crossover(a.data(), b.data(), static_cast<int>(a.size()), rng);
}

namespace {

// Mutation without allocation: `scratch` holds the positions (size ≥ L); the first `count`
// entries are the positions changed, in the order drawn.
int mutate_into(Digit* genes, int num_genes, int n, Rng& rng, std::vector<int>& scratch) {
  const int count = std::clamp(n, 0, num_genes);
  if (static_cast<int>(scratch.size()) < num_genes) scratch.resize(static_cast<std::size_t>(num_genes));
  // Partial Fisher–Yates over the positions: `count` distinct positions, uniformly.
  std::iota(scratch.begin(), scratch.begin() + num_genes, 0);
  for (int i = 0; i < count; ++i) {
    const int j = i + static_cast<int>(uniform_below(rng, static_cast<std::uint64_t>(num_genes - i)));
    std::swap(scratch[static_cast<std::size_t>(i)], scratch[static_cast<std::size_t>(j)]);
    const int pos = scratch[static_cast<std::size_t>(i)];
    // A different digit, uniformly among the other nine.
    genes[pos] = static_cast<Digit>((genes[pos] + 1 + uniform_below(rng, 9)) % 10);
  }
  return count;
}

}  // namespace

std::vector<int> mutate(Digit* genes, int num_genes, int n, Rng& rng) {
  std::vector<int> scratch;
  const int count = mutate_into(genes, num_genes, n, rng, scratch);
  scratch.resize(static_cast<std::size_t>(count));
  return scratch;
}

std::vector<int> mutate(Genome& genes, int n, Rng& rng) {
  return mutate(genes.data(), static_cast<int>(genes.size()), n, rng);
}

// ---------------------------------------------------------------------------------------------
// Helpers of the run.

namespace {

// Fitness order: higher fitness first, NaN (not evaluated / failed) last, ties by index.
bool better(double fa, int ia, double fb, int ib) {
  const bool na = std::isnan(fa), nb = std::isnan(fb);
  if (na != nb) return nb;
  if (!na && fa != fb) return fa > fb;
  return ia < ib;
}

double to_mean_distance(double fitness) {
  return std::isnan(fitness) ? std::numeric_limits<double>::quiet_NaN() : 1.0 / fitness;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The GA.

long planned_evaluations(const Options& options) {
  const long n = options.population;
  return n + static_cast<long>(options.generations) * (n - kept_per_generation(options));
}

int kept_per_generation(const Options& options) {
  const int elite = std::clamp(options.elitism, 0, options.population);
  // With survivors passed on unchanged, the best (never eliminated by Eq. 16) keeps its fitness;
  // "clone" crosses survivors too, so only the elite are sure to.
  if (options.replacement == "offspring" && options.mutation_scope == "offspring") return std::max(elite, 1);
  return elite;
}

namespace {

constexpr double kNotEvaluated = std::numeric_limits<double>::quiet_NaN();

// One run of the GA: the population, its fitness and the steps of a generation.
class GaRun {
 public:
  GaRun(const Problem& problem, const Options& options, long max_evaluations, int threads,
        TraceRecorder* trace, long evaluations_at_start)
      : problem_(problem), options_(options), enc_(Encoding::from_layout(problem.layout(), options.digits)),
        objective_(problem), npop_(options.population), L_(enc_.num_genes()), P_(enc_.num_parameters()),
        elite_(std::clamp(options.elitism, 0, options.population)), start_(problem.evaluations()),
        max_evaluations_(max_evaluations), trace_(trace), evaluations_at_start_(evaluations_at_start),
        pool_(std::max(threads, 1)) {
    const auto n = static_cast<std::size_t>(npop_);
    genes_.resize(n * static_cast<std::size_t>(L_));
    next_genes_.resize(genes_.size());
    fitness_.assign(n, kNotEvaluated);
    next_fitness_.assign(n, kNotEvaluated);
    evaluated_.assign(n, 0);
    next_evaluated_.assign(n, 0);
    decoded_.resize(n * static_cast<std::size_t>(P_));
    order_.resize(n);
    scratch_.resize(static_cast<std::size_t>(L_));
    spare_.resize(static_cast<std::size_t>(L_));
    best_ever_.assign(static_cast<std::size_t>(P_), 0.0);
  }

  RunOutput run(Rng& rng) {
    for (auto& d : genes_) d = static_cast<Digit>(uniform_below(rng, 10));
    // The initial population, then `generations` iterations, each ending in an evaluation.
    for (int generation = 0;; ++generation) {
      evaluate_changed();
      out_.generations = generation + 1;
      if (out_.budget_exhausted || generation >= options_.generations) break;
      const int survivors = select(rng);
      if (options_.replacement == "clone") {
        refill_by_clones(rng);
      } else {
        refill_by_offspring(rng);
      }
      mutate(survivors, rng);
      genes_.swap(next_genes_);
      fitness_.swap(next_fitness_);
      evaluated_.swap(next_evaluated_);
    }
    return answer();
  }

 private:
  Digit* individual(std::vector<Digit>& pop, int i) const {
    return pop.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(L_);
  }
  double* decoded(int i) { return decoded_.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(P_); }

  // Evaluates the individuals whose genes changed, in parallel, within the budget; the results
  // are taken in population order, so neither the best-so-far nor the trace depends on threads.
  void evaluate_changed() {
    pending_.clear();
    for (int i = 0; i < npop_; ++i)
      if (!evaluated_[static_cast<std::size_t>(i)]) pending_.push_back(i);
    const long used = problem_.evaluations() - start_;
    const long remaining = std::max(0L, max_evaluations_ - used);
    if (static_cast<long>(pending_.size()) > remaining) {
      // Not enough budget for the whole population (only through the library call: the methods
      // refuse such options up front): evaluate what fits and stop.
      pending_.resize(static_cast<std::size_t>(remaining));
      out_.budget_exhausted = true;
    }
    for (int i : pending_) enc_.decode(individual(genes_, i), decoded(i));
    pending_fitness_.assign(pending_.size(), 0.0);
    pool_.run(static_cast<int>(pending_.size()), [&](int j) {
      pending_fitness_[static_cast<std::size_t>(j)] = objective_.fitness(decoded(pending_[static_cast<std::size_t>(j)]));
    });
    long counted = used;
    for (std::size_t j = 0; j < pending_.size(); ++j) {
      const auto i = static_cast<std::size_t>(pending_[j]);
      double f = pending_fitness_[j];
      if (std::isnan(f) || f < 0.0) f = kNotEvaluated;
      fitness_[i] = f;
      evaluated_[i] = 1;
      ++counted;
      if (!std::isnan(f) && (std::isnan(best_ever_fitness_) || f > best_ever_fitness_)) {
        best_ever_fitness_ = f;
        std::copy_n(decoded(pending_[j]), P_, best_ever_.begin());
      }
      if (trace_ != nullptr && !std::isnan(best_ever_fitness_))
        trace_->offer(start_ - evaluations_at_start_ + counted, 1.0 / best_ever_fitness_, best_ever_);
    }
  }

  // Ranks by fitness and eliminates by Eq. 16 (the elite always survive); the survivors are copied
  // into the next population first, in rank order, so that the elite are places 0 … e−1.
  // Returns the number of survivors.
  int select(Rng& rng) {
    std::iota(order_.begin(), order_.end(), 0);
    std::sort(order_.begin(), order_.end(), [&](int a, int b) {
      return better(fitness_[static_cast<std::size_t>(a)], a, fitness_[static_cast<std::size_t>(b)], b);
    });
    const std::vector<bool> eliminated = eliminate_by_rank(npop_, rng);
    survivors_.clear();
    for (int r = 0; r < npop_; ++r)
      if (r < elite_ || !eliminated[static_cast<std::size_t>(r)]) survivors_.push_back(order_[static_cast<std::size_t>(r)]);
    size_ = 0;
    for (int s : survivors_) copy_in(s);
    return size_;
  }

  void copy_in(int from) {
    std::copy_n(individual(genes_, from), L_, individual(next_genes_, size_));
    next_fitness_[static_cast<std::size_t>(size_)] = fitness_[static_cast<std::size_t>(from)];
    next_evaluated_[static_cast<std::size_t>(size_)] = evaluated_[static_cast<std::size_t>(from)];
    ++size_;
  }

  // "offspring": the eliminated places are filled by children of two distinct random survivors,
  // crossed with crossover_probability; a child equal to its parent keeps the parent's fitness.
  void refill_by_offspring(Rng& rng) {
    const auto ns = static_cast<std::uint64_t>(survivors_.size());
    while (size_ < npop_) {
      const auto ia = static_cast<std::size_t>(uniform_below(rng, ns));
      std::size_t ib = ia;
      if (ns > 1) {
        ib = static_cast<std::size_t>(uniform_below(rng, ns - 1));
        if (ib >= ia) ++ib;
      }
      const int pa = survivors_[ia], pb = survivors_[ib];
      // Children are made in place; a second child with no place left goes to a scratch buffer.
      Digit* ca = individual(next_genes_, size_);
      Digit* cb = size_ + 1 < npop_ ? individual(next_genes_, size_ + 1) : spare_.data();
      std::copy_n(individual(genes_, pa), L_, ca);
      std::copy_n(individual(genes_, pb), L_, cb);
      if (uniform01(rng) < options_.crossover_probability) crossover(ca, cb, L_, rng);
      for (int c = 0; c < 2 && size_ < npop_; ++c) {
        const Digit* child = c == 0 ? ca : cb;
        const int parent = c == 0 ? pa : pb;
        const bool same = std::equal(child, child + L_, individual(genes_, parent));
        next_fitness_[static_cast<std::size_t>(size_)] = same ? fitness_[static_cast<std::size_t>(parent)] : kNotEvaluated;
        next_evaluated_[static_cast<std::size_t>(size_)] = same ? evaluated_[static_cast<std::size_t>(parent)] : 0;
        ++size_;
      }
    }
  }

  // "clone": the eliminated places are filled by copies of random survivors, then the non-elite
  // places are paired at random and each pair is crossed with crossover_probability.
  void refill_by_clones(Rng& rng) {
    const auto ns = static_cast<std::uint64_t>(survivors_.size());
    while (size_ < npop_) copy_in(survivors_[static_cast<std::size_t>(uniform_below(rng, ns))]);
    places_.resize(static_cast<std::size_t>(npop_ - elite_));
    std::iota(places_.begin(), places_.end(), elite_);
    for (std::size_t i = places_.size(); i > 1; --i)
      std::swap(places_[i - 1], places_[static_cast<std::size_t>(uniform_below(rng, i))]);
    for (std::size_t k = 0; k + 1 < places_.size(); k += 2) {
      if (uniform01(rng) >= options_.crossover_probability) continue;
      Digit* a = individual(next_genes_, places_[k]);
      Digit* b = individual(next_genes_, places_[k + 1]);
      const int cut = crossover(a, b, L_, rng);
      // A child equal to what was in its place (equal tails) keeps that fitness.
      if (cut > 0 && !std::equal(a + cut, a + L_, b + cut)) {
        next_evaluated_[static_cast<std::size_t>(places_[k])] = 0;
        next_evaluated_[static_cast<std::size_t>(places_[k + 1])] = 0;
      }
    }
  }

  // Mutation with mutation_probability, of every non-elite individual ("all") or of the new ones
  // only ("offspring": the survivors pass on unchanged).
  void mutate(int num_survivors, Rng& rng) {
    const int first = options_.mutation_scope == "offspring" ? num_survivors : elite_;
    for (int i = first; i < npop_; ++i) {
      if (uniform01(rng) < options_.mutation_probability) {
        mutate_into(individual(next_genes_, i), L_, options_.mutation_genes, rng, scratch_);
        if (options_.mutation_genes > 0 && L_ > 0) next_evaluated_[static_cast<std::size_t>(i)] = 0;
      }
    }
    for (int i = 0; i < npop_; ++i)
      if (!next_evaluated_[static_cast<std::size_t>(i)]) next_fitness_[static_cast<std::size_t>(i)] = kNotEvaluated;
  }

  // Options::answer: the best of the final population (the paper), or the best ever evaluated.
  RunOutput answer() {
    out_.evaluations = problem_.evaluations() - start_;
    out_.best_ever_params = best_ever_;
    out_.best_ever_mean_distance = to_mean_distance(best_ever_fitness_);
    int best = -1;
    for (int i = 0; i < npop_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (!evaluated_[ui] || std::isnan(fitness_[ui])) continue;
      if (best < 0 || better(fitness_[ui], i, fitness_[static_cast<std::size_t>(best)], best)) best = i;
    }
    if (options_.answer == "best_ever" && !std::isnan(best_ever_fitness_)) {
      out_.params = best_ever_;
      out_.mean_distance = out_.best_ever_mean_distance;
    } else if (best >= 0) {
      out_.params = enc_.decode(Genome(individual(genes_, best), individual(genes_, best) + L_));
      out_.mean_distance = to_mean_distance(fitness_[static_cast<std::size_t>(best)]);
    } else {
      // Nothing could be evaluated (zero budget): the centre of the bounds, unevaluated.
      out_.params = problem_.layout().centre();
      problem_.layout().clamp(out_.params);
    }
    return out_;
  }

  const Problem& problem_;
  const Options& options_;
  const Encoding enc_;
  const PaperObjective objective_;
  const int npop_, L_, P_, elite_;
  const long start_, max_evaluations_;
  TraceRecorder* trace_;
  const long evaluations_at_start_;
  EvaluationPool pool_;

  // Populations: genes flat (population × L), fitness per individual (NaN = not evaluated).
  std::vector<Digit> genes_, next_genes_;
  std::vector<double> fitness_, next_fitness_;
  std::vector<char> evaluated_, next_evaluated_;
  std::vector<double> decoded_;
  std::vector<int> order_, survivors_, places_, pending_, scratch_;
  std::vector<double> pending_fitness_;
  std::vector<Digit> spare_;
  int size_ = 0;  // places of the next population filled so far

  RunOutput out_{{}, kNotEvaluated, {}, kNotEvaluated, 0, 0, false};
  double best_ever_fitness_ = kNotEvaluated;
  std::vector<double> best_ever_;
};

}  // namespace

RunOutput run(const Problem& problem, const Options& options, long max_evaluations, int threads,
              Rng& rng, TraceRecorder* trace, long evaluations_at_start) {
  GaRun ga(problem, options, max_evaluations, threads, trace, evaluations_at_start);
  return ga.run(rng);
}

// ---------------------------------------------------------------------------------------------
// Encoding quantum (the basis of stated_resolution).

std::vector<double> encoding_quantum(const Problem& problem, const Encoding& encoding) {
  const AlignedData& a = problem.aligned();
  double sum_r = 0.0, sum_h = 0.0;
  long n = 0;
  for (int s = 0; s < a.num_sensors; ++s) {
    const SensorSamples& ss = a.sensors[static_cast<std::size_t>(s)];
    for (int k = 0; k < a.num_epochs(); ++k) {
      if (ss.present[static_cast<std::size_t>(k)] == 0.0) continue;
      const double r = ss.range_m[static_cast<std::size_t>(k)];
      sum_r += r;
      sum_h += problem.dimension() == 3 ? r * ss.cos_el[static_cast<std::size_t>(k)] : r;
      ++n;
    }
  }
  const double mean_r = n > 0 ? sum_r / static_cast<double>(n) : 1.0;
  const double mean_h = n > 0 ? sum_h / static_cast<double>(n) : 1.0;
  // Mean target speed, for a clock offset: consecutive epochs of one window, both present.
  double sum_v = 0.0;
  long nv = 0;
  if (problem.layout().any_free(BiasComponent::kTime)) {
    for (int s = 0; s < a.num_sensors; ++s) {
      const SensorSamples& ss = a.sensors[static_cast<std::size_t>(s)];
      for (int k = 0; k + 1 < a.num_epochs(); ++k) {
        const auto uk = static_cast<std::size_t>(k);
        if (a.window[uk] != a.window[uk + 1] || ss.present[uk] == 0.0 || ss.present[uk + 1] == 0.0) continue;
        const double dt = a.time_s[uk + 1] - a.time_s[uk];
        if (!(dt > 0.0)) continue;
        const Vec3 p0 = polar_to_enu(ss.range_m[uk], ss.azimuth_deg[uk], ss.elevation_deg[uk]);
        const Vec3 p1 = polar_to_enu(ss.range_m[uk + 1], ss.azimuth_deg[uk + 1], ss.elevation_deg[uk + 1]);
        sum_v += (p1 - p0).norm() / dt;
        ++nv;
      }
    }
  }
  const double mean_v = nv > 0 ? sum_v / static_cast<double>(nv) : 0.0;

  const auto& params = problem.layout().parameters();
  std::vector<double> sensitivity(params.size(), 1.0);
  for (std::size_t p = 0; p < params.size(); ++p) {
    switch (params[p].component) {
      case BiasComponent::kRange: sensitivity[p] = 1.0; break;
      case BiasComponent::kAzimuth: sensitivity[p] = mean_h * kRadPerDeg; break;
      case BiasComponent::kElevation: sensitivity[p] = mean_r * kRadPerDeg; break;
      case BiasComponent::kRangeGain: sensitivity[p] = mean_r; break;
      case BiasComponent::kTime: sensitivity[p] = mean_v; break;
    }
  }
  const std::vector<double> step = encoding.steps();
  double q = 0.0;  // the coarsest step in metres
  for (std::size_t p = 0; p < step.size(); ++p) q = std::max(q, step[p] * sensitivity[p]);
  std::vector<double> out(step.size());
  for (std::size_t p = 0; p < step.size(); ++p) {
    out[p] = sensitivity[p] > 0.0 ? std::max(step[p], q / sensitivity[p]) : step[p];
    // A parameter with no measurable effect (a clock offset on a target at rest) is bounded only
    // by its bounds.
    if (!(sensitivity[p] > 0.0)) out[p] = std::max(step[p], encoding.span(static_cast<int>(p)).upper - encoding.span(static_cast<int>(p)).lower);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The methods.

namespace {

struct PolishOptions {
  long evaluations = 100;  // the polish's reserve of the budget (at most half of it)
  int iterations = 50;     // Ceres max_num_iterations
};

// All pairwise residuals as one Ceres cost block; refuses to evaluate beyond the budget.
class PairwiseCost final : public ceres::CostFunction {
 public:
  PairwiseCost(const PairwiseResiduals& residuals, long limit)
      : residuals_(residuals), limit_(limit) {
    set_num_residuals(residuals.num_residuals());
    mutable_parameter_block_sizes()->push_back(residuals.num_parameters());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (residuals_.problem().evaluations() >= limit_) return false;  // budget spent
    residuals_.evaluate(parameters[0], residuals, jacobians != nullptr ? jacobians[0] : nullptr);
    return true;
  }

 private:
  const PairwiseResiduals& residuals_;
  long limit_;  // absolute value of the problem's counter not to reach
};

class BudgetCallback final : public ceres::IterationCallback {
 public:
  BudgetCallback(const Problem& problem, long limit) : problem_(problem), limit_(limit) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    // An iteration costs one evaluation with and at most one without the Jacobian.
    return problem_.evaluations() + 2 > limit_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
                                               : ceres::SOLVER_CONTINUE;
  }

 private:
  const Problem& problem_;
  long limit_;
};

// The three registered forms of the GA.
enum class Variant { kLiteral, kTuned, kPolish };

const char* variant_name(Variant v) {
  switch (v) {
    case Variant::kLiteral: return "paper-ga";
    case Variant::kTuned: return "paper-ga-tuned";
    case Variant::kPolish: return "paper-ga+polish";
  }
  return "paper-ga";
}

class PaperGa final : public Method {
 public:
  PaperGa(Variant variant, Options options, PolishOptions polish_options)
      : variant_(variant), options_(std::move(options)), polish_options_(polish_options) {}

  std::string name() const override { return variant_name(variant_); }

  std::vector<double> stated_resolution(const Problem& problem) const override {
    // The polished answer is the least-squares optimum: exact on noise-free data.
    if (polishes()) return Method::stated_resolution(problem);
    std::vector<double> q = encoding_quantum(problem, Encoding::from_layout(problem.layout(), options_.digits));
    // factor × the encoding quantum, in 2-D only: in 3-D the search stops at decimal cliffs of
    // the elevation genes, above the quantum and the CRLB scale alike, so nothing finer than the
    // bounds is promised there (nor with resolution_factor 0).
    if (options_.resolution_factor <= 0.0 || problem.dimension() == 3) return bounds_width_resolution(problem);
    for (double& v : q) v *= options_.resolution_factor;
    return q;
  }

  Result solve(const Problem& problem, const Budget& budget, Rng& rng) override {
    const Stopwatch clock;
    const long start = problem.evaluations();
    const long max_evals = std::max(0L, budget.max_evaluations);
    const long reserve = polishes() ? std::min(polish_options_.evaluations, max_evals / 2) : 0;
    require_budget(max_evals - reserve, reserve);
    work_limit::require_epoch_evaluations(name(), std::min(max_evals, planned_evaluations(options_) + reserve),
                                          problem.num_epochs(), options_.max_epoch_evaluations);
    TraceRecorder trace;
    const RunOutput ga = run(problem, options_, max_evals - reserve, budget.threads, rng, &trace, start);

    Result result;
    result.params = ga.params;
    result.objective = ga.mean_distance;
    // A fixed-length search with no convergence test: it ends at its generations.
    result.termination = Termination::kBudget;
    std::ostringstream msg;
    msg << name() << ": " << ga.generations << " populations (" << options_.generations
        << " iterations after the initial one), " << ga.evaluations << " evaluations, answer "
        << options_.answer << " D=" << ga.mean_distance << " m (best ever " << ga.best_ever_mean_distance << " m)";
    if (ga.budget_exhausted) msg << "; stopped by the evaluation budget";
    if (polishes() && problem.num_parameters() > 0) polish(problem, start + max_evals, result, msg);

    const long total = problem.evaluations() - start;
    if (!result.params.empty() && !std::isnan(result.objective)) {
      // The last trace point: the answer (with `answer: final` it may lie above the best ever D̄;
      // the polished answer minimises the squared distances, not D̄).
      trace.offer(total, ga.best_ever_mean_distance, ga.best_ever_params);
      if (polishes()) {
        trace.finish(total, result.objective, result.params);
      } else {
        trace.finish(total, ga.best_ever_mean_distance, ga.best_ever_params);
      }
    }
    result.trace = trace.take();
    result.message = msg.str();
    finalise_result(problem, result, start, clock.seconds());
    return result;
  }

 private:
  bool polishes() const { return variant_ == Variant::kPolish; }

  // Options that ask for more evaluations than the budget are an error, not a silent cut: the
  // generations are part of the method's definition (the paper's 200), so a run that could not
  // finish them would not be the method it names.
  void require_budget(long ga_budget, long reserve) const {
    const long planned = planned_evaluations(options_);
    if (planned <= ga_budget) return;
    std::ostringstream m;
    m << name() << ": population " << options_.population << " and generations " << options_.generations
      << " need up to " << planned << " evaluations, more than the budget of " << ga_budget + reserve;
    if (reserve > 0) m << " less the polish's " << reserve;
    m << "; raise max_evaluations or lower generations or population";
    throw InputError(m.str());
  }

  // A Ceres trust-region polish of pairwise least squares from the GA's answer, within the bounds
  // and the absolute evaluation count `end`; one evaluation is kept to report the answer's D̄.
  void polish(const Problem& problem, long end, Result& result, std::ostringstream& msg) const {
    const long limit = end - 1;
    std::vector<double> x = result.params;
    const PairwiseResiduals residuals(problem);
    ceres::Problem cp;
    cp.AddResidualBlock(new PairwiseCost(residuals, limit), nullptr, x.data());
    const std::vector<double> lo = problem.layout().lower(), hi = problem.layout().upper();
    for (int p = 0; p < problem.num_parameters(); ++p) {
      const auto up = static_cast<std::size_t>(p);
      if (lo[up] < hi[up]) {
        cp.SetParameterLowerBound(x.data(), p, lo[up]);
        cp.SetParameterUpperBound(x.data(), p, hi[up]);
      }
    }
    BudgetCallback callback(problem, limit);
    ceres::Solver::Options so;
    so.minimizer_type = ceres::TRUST_REGION;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = polish_options_.iterations;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    so.callbacks.push_back(&callback);
    ceres::Solver::Summary summary;
    if (problem.evaluations() < limit) ceres::Solve(so, &cp, &summary);
    problem.layout().clamp(x);
    if (!summary.IsSolutionUsable()) {
      result.termination = Termination::kStalled;
      msg << "; Ceres polish not usable (" << (summary.message.empty() ? "no budget" : summary.message)
          << "), GA answer kept";
      return;
    }
    result.params = x;
    result.termination = summary.termination_type == ceres::CONVERGENCE ? Termination::kConverged
                                                                        : Termination::kBudget;
    result.objective = problem.evaluations() < end ? PaperObjective(problem).mean_distance(x)
                                                   : std::numeric_limits<double>::quiet_NaN();
    msg << "; Ceres polish: " << summary.iterations.size() << " iterations, "
        << ceres::TerminationTypeToString(summary.termination_type) << ", D=" << result.objective << " m";
  }

  Variant variant_;
  Options options_;
  PolishOptions polish_options_;
};

std::string options_help(Variant variant) {
  const Options o = variant == Variant::kTuned ? tuned_options() : Options{};
  std::ostringstream s;
  s << "population (" << o.population << "): individuals per generation\n"
    << "generations (" << o.generations << "): iterations after the random initial population ("
    << o.generations + 1 << " populations; at most population + generations x (population - kept) "
       "evaluations, " << planned_evaluations(o) << " here: unchanged individuals are not "
       "re-evaluated). Options that need more than the budget are an error\n"
    << "crossover_probability (" << o.crossover_probability << "): probability that a pair of "
       "parents is crossed at one random cut\n"
    << "mutation_probability (" << o.mutation_probability << "): probability that an individual in "
       "the mutation scope is mutated, per generation\n"
    << "mutation_genes (" << o.mutation_genes << "): n, the genes a mutation replaces, each by a "
       "different random digit\n"
    << "mutation_scope (" << o.mutation_scope << "): 'offspring' = only the individuals made to fill "
       "the eliminated places (survivors pass on unchanged); 'all' = every non-elite individual\n"
    << "replacement (" << o.replacement << "): 'offspring' = eliminated places are filled with "
       "children of two random survivors; 'clone' = filled with copies of random survivors, then "
       "the whole population is paired and crossed\n"
    << "elitism (" << o.elitism << "): the best k individuals are exempt from elimination, crossover "
       "and mutation (at most population-1; the paper names none)\n"
    << "answer (" << o.answer << "): 'final' = best individual of the final population (the paper); "
       "'best_ever' = best individual evaluated\n"
    << "digits_range (" << o.digits.range << "): decimal digits of a range offset (1-15; the paper's 5 on +-500 m: "
       "0.01 m)\n"
    << "digits_azimuth (" << o.digits.azimuth << "): decimal digits of an azimuth offset (the paper's 3 on +-2 deg: "
       "0.004 deg)\n"
    << "digits_elevation (" << o.digits.elevation << "): decimal digits of an elevation offset (the paper's 3 on "
       "+-2 deg: 0.004 deg)\n"
    << "digits_range_gain (" << o.digits.range_gain << "): decimal digits of a range gain (4 on +-1e-3: "
       "2e-7)\n"
    << "digits_time (" << o.digits.time << "): decimal digits of a clock offset (4 on +-2 s: 0.4 ms); "
       "every component spans its bounds from the problem, asymmetric bounds about their centre\n"
    << "resolution_factor (" << o.resolution_factor << "): stated resolution = factor x encoding "
       "quantum, on 2-D problems; 0, and 3-D problems: the bounds' width (no promise)\n"
    << work_limit::epoch_evaluations_help(o.max_epoch_evaluations);
  if (variant == Variant::kPolish) {
    const PolishOptions p;
    s << "\npolish_evaluations (" << p.evaluations << "): evaluations reserved for the Ceres polish (at most half the "
         "budget; the GA runs on the rest and leaves the polish what it does not use)\n"
         "polish_iterations (" << p.iterations << "): Ceres trust-region (Levenberg-Marquardt) iterations at most";
  }
  return s.str();
}

std::unique_ptr<Method> make(const nlohmann::json& json, Variant variant) {
  const std::string name = variant_name(variant);
  OptionReader r(name, json);
  Options o = variant == Variant::kTuned ? tuned_options() : Options{};
  auto integer = [&](const std::string& key, long fallback, long lo, long hi) {
    return static_cast<int>(r.integer(key, fallback, static_cast<double>(lo), static_cast<double>(hi)));
  };
  o.population = integer("population", o.population, 2, 1000000);
  o.generations = integer("generations", o.generations, 0, 100000000);
  o.crossover_probability = r.number("crossover_probability", o.crossover_probability, 0.0, 1.0);
  o.mutation_probability = r.number("mutation_probability", o.mutation_probability, 0.0, 1.0);
  o.mutation_genes = integer("mutation_genes", o.mutation_genes, 0, 100000);
  o.elitism = integer("elitism", std::min(o.elitism, o.population - 1), 0, o.population - 1);
  o.replacement = r.word("replacement", o.replacement, {"offspring", "clone"});
  o.mutation_scope = r.word("mutation_scope", o.mutation_scope, {"all", "offspring"});
  o.answer = r.word("answer", o.answer, {"final", "best_ever"});
  o.digits.range = integer("digits_range", o.digits.range, 1, 15);
  o.digits.azimuth = integer("digits_azimuth", o.digits.azimuth, 1, 15);
  o.digits.elevation = integer("digits_elevation", o.digits.elevation, 1, 15);
  o.digits.range_gain = integer("digits_range_gain", o.digits.range_gain, 1, 15);
  o.digits.time = integer("digits_time", o.digits.time, 1, 15);
  o.resolution_factor = r.number("resolution_factor", o.resolution_factor, 0.0, 1e6);
  o.max_epoch_evaluations = r.number("max_epoch_evaluations", o.max_epoch_evaluations, 0.0, 1e300);
  PolishOptions p;
  if (variant == Variant::kPolish) {
    p.evaluations = integer("polish_evaluations", p.evaluations, 1, 100000000);
    p.iterations = integer("polish_iterations", p.iterations, 1, 100000);
  }
  r.finish();
  return std::make_unique<PaperGa>(variant, std::move(o), p);
}

}  // namespace

Options tuned_options() {
  Options o;
  o.elitism = 5;
  o.mutation_probability = 1.0;
  o.mutation_scope = "all";
  o.crossover_probability = 0.9;
  o.resolution_factor = 4.0;
  return o;
}

REGBENCH_REGISTER_METHOD(MethodInfo{
    "paper-ga",
    "The paper's genetic algorithm read literally (Tang & Ling 2021, Sec. 2.3): decimal encoding "
    "Eq. 9-12, fitness 1/mean distance Eq. 13-15, rank elimination Eq. 16, survivors passed on "
    "unchanged, single-point crossover of survivors, n-gene mutation by a mutation probability; "
    "population 50, 200 iterations after the initial population",
    options_help(Variant::kLiteral), [](const nlohmann::json& o) { return make(o, Variant::kLiteral); }});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "paper-ga-tuned",
    "paper-ga with the operator settings tuned on noise-free problems (elitism 5, every non-elite "
    "individual mutated, crossover 0.9): the same encoding, fitness, selection, population and "
    "generations",
    options_help(Variant::kTuned), [](const nlohmann::json& o) { return make(o, Variant::kTuned); }});

REGBENCH_REGISTER_METHOD(MethodInfo{
    "paper-ga+polish",
    "paper-ga followed by a Ceres trust-region polish of the pairwise least-squares objective "
    "from the GA's answer, within the bounds (it switches objective: it shows what the GA leaves "
    "to least squares, not the GA's search error on its own objective)",
    options_help(Variant::kPolish), [](const nlohmann::json& o) { return make(o, Variant::kPolish); }});

}  // namespace regbench::paper_ga
