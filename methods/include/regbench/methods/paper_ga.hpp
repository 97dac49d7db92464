#pragma once
// The paper's genetic algorithm (Tang & Ling 2021, §2.3; docs/paper.md §3), exposed for tests.
//
// Encoding (Eq. 9–12): every gene is a decimal digit 0–9. A parameter p with L digits d_1 … d_L
// (most significant first) decodes as
//     p = (Σ_k d_k 10^(L−k)) / (10^L − 1) · 2v − v            (symmetric bounds ±v, the paper)
// and, for bounds [lo, hi] that are not symmetric about 0, about the centre c = (lo + hi)/2 with
// half-range v = (hi − lo)/2, i.e. p = c + (int/(10^L − 1) · 2v − v) = lo + int/(10^L − 1)·(hi − lo).
// For symmetric bounds this is bit-for-bit the paper's formula. All 0s decode to lo, all 9s to hi;
// the encoding step is (hi − lo)/(10^L − 1). The genes of all free parameters are concatenated in
// BiasLayout order, which is sensor-major (r_1, θ_1, φ_1, r_2, …): the paper's Eq. 9 order.
//
// Genetic operators (Eq. 16 and §2.3 4)):
//  - selection: the individual of fitness rank R (1 = best) is eliminated with probability
//    (R − 1)/N_pop, independently for every rank (so the best is never eliminated);
//  - single-point crossover at a cut c ∈ [1, L−1]: genes [c, L) are swapped;
//  - mutation: n distinct gene positions, each replaced by a *different* random digit (the paper:
//    "随机用其他编码值代替", replaced by another code value), so exactly n genes change.
//
// Random draws use only the engine's raw 64-bit output (no std:: distributions, whose algorithms
// differ between standard libraries), so a seed gives the same run on every platform.
#include <cstdint>
#include <string>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/methods/work_limit.hpp"

namespace regbench::paper_ga {

using Digit = std::uint8_t;
using Genome = std::vector<Digit>;

// Uniform integer in [0, n), n ≥ 1, by rejection on the raw 64-bit stream (unbiased, portable).
std::uint64_t uniform_below(Rng& rng, std::uint64_t n);
// Uniform double in [0, 1) with 53 random bits.
double uniform01(Rng& rng);

// One parameter's genes.
struct GeneSpan {
  int offset = 0;  // first gene
  int digits = 0;  // L_p, 1 … 15
  double lower = 0.0, upper = 0.0;
  double centre() const { return 0.5 * (lower + upper); }
  double half_range() const { return 0.5 * (upper - lower); }
  double step() const;  // (upper − lower) / (10^L − 1)
};

// Digits per bias component; defaults are the paper's (range 5, azimuth 3, elevation 3) and ours
// for the components the paper does not have (range gain 4: 2e-7 on ±1e-3; time 4: 0.4 ms on ±2 s).
struct DigitsPerComponent {
  int range = 5, azimuth = 3, elevation = 3, range_gain = 4, time = 4;
  int of(BiasComponent c) const;
};

class Encoding {
 public:
  Encoding() = default;
  // Parameters with the given bounds and digits, genes concatenated in the given order.
  Encoding(const std::vector<double>& lower, const std::vector<double>& upper,
           const std::vector<int>& digits);
  // The paper's encoding of a problem's free parameters (layout order, layout bounds).
  static Encoding from_layout(const BiasLayout& layout, const DigitsPerComponent& digits);

  int num_genes() const { return num_genes_; }
  int num_parameters() const { return static_cast<int>(spans_.size()); }
  const std::vector<GeneSpan>& spans() const { return spans_; }
  const GeneSpan& span(int p) const { return spans_[p]; }

  // Eq. 10–12: genes (num_genes()) → parameters (num_parameters()).
  void decode(const Digit* genes, double* x) const;
  std::vector<double> decode(const Genome& genes) const;
  // The integer value of parameter p's digits.
  std::uint64_t integer(const Digit* genes, int p) const;
  // The nearest code of x (each parameter clamped into its bounds and rounded to the grid).
  Genome encode(const std::vector<double>& x) const;
  // A uniformly random genome.
  Genome random(Rng& rng) const;
  // Encoding step per parameter.
  std::vector<double> steps() const;

 private:
  std::vector<GeneSpan> spans_;
  std::vector<double> denominator_;  // 10^L − 1 per parameter
  int num_genes_ = 0;
};

// Eq. 16 for one generation: element R − 1 tells whether the individual of rank R (1 = best) of a
// population of `population` is eliminated; each with probability (R − 1)/population. One uniform
// draw per rank, in rank order.
std::vector<bool> eliminate_by_rank(int population, Rng& rng);

// Single-point crossover: swaps genes [cut, L) of a and b. Requires equal lengths, 1 ≤ cut < L.
void crossover_at(Genome& a, Genome& b, int cut);
void crossover_at(Digit* a, Digit* b, int num_genes, int cut);
// Draws a cut uniformly in [1, L − 1] and crosses a and b; returns the cut (0 and no change when
// L < 2).
int crossover(Genome& a, Genome& b, Rng& rng);
int crossover(Digit* a, Digit* b, int num_genes, Rng& rng);

// Mutates min(n, L) distinct, uniformly chosen genes, each to a uniformly chosen different digit.
// Returns the positions changed (in the order drawn).
std::vector<int> mutate(Genome& genes, int n, Rng& rng);
std::vector<int> mutate(Digit* genes, int num_genes, int n, Rng& rng);

// Everything the paper leaves open, with the defaults of `paper-ga`: the paper's literal reading.
// §2.3 4) says: selection passes the fit individuals *directly* to the next generation
// ("直接遗传到下一代"); crossover of two parents makes two new individuals; mutation changes n genes
// of individuals chosen *by a mutation probability* ("按变异概率选中种群中的某些个体"); the answer is
// the best individual of the final population; population 50, "最大迭代次数 200". Read literally:
//  - survivors pass on unchanged: mutation_scope "offspring" (only the individuals made to fill the
//    eliminated places may mutate), replacement "offspring" (eliminated places are filled by
//    children of surviving parents);
//  - crossover_probability 1: the paper gives a probability for mutation and none for crossover,
//    and it makes new individuals by crossing; every pair of parents is crossed;
//  - mutation_probability 0.1: the paper names a mutation probability without a value; 0.1 is the
//    top of the textbook range (0.001–0.1), n = 1 gene (the smallest n);
//  - elitism 0: the paper names none. Eq. 16 never eliminates the best (P = 0 at rank 1) and
//    survivors are not mutated, so the best is kept anyway — that is all the elitism there is;
//  - generations 200: iterations after the random initial population, so 201 populations are
//    evaluated; answer "final".
// `paper-ga-tuned` (tuned_options()) is the set chosen by a sweep on noise-free problems before the
// literal reading became the default: elitism 5, every non-elite individual mutated (probability
// 1, scope "all"), crossover 0.9.
struct Options {
  DigitsPerComponent digits;
  int population = 50;
  // Iterations after the random initial population: generations + 1 populations are evaluated.
  // An individual whose genes did not change keeps its fitness and is not evaluated again (the
  // fitness is deterministic), so a run costs at most planned_evaluations(options).
  int generations = 200;
  // replacement "offspring": eliminated individuals are replaced by children of two distinct
  // survivors drawn uniformly; with crossover_probability the pair is crossed at a random cut,
  // otherwise the children are copies of the parents. Survivors are kept as they are.
  // replacement "clone": eliminated individuals are replaced by copies of uniformly drawn
  // survivors; then the whole population is paired at random and each pair is crossed with
  // crossover_probability (the textbook generational GA).
  std::string replacement = "offspring";
  double crossover_probability = 1.0;
  // Each individual in the mutation scope is mutated with this probability.
  double mutation_probability = 0.1;
  int mutation_genes = 1;  // n
  // mutation_scope "offspring": only the individuals made this generation to fill the eliminated
  // places, so that survivors pass to the next generation unchanged; "all": every non-elite
  // individual of the new population may mutate.
  std::string mutation_scope = "offspring";
  // The best `elitism` individuals of the previous generation are exempt from elimination,
  // crossover and mutation (at most population − 1).
  int elitism = 0;
  // "final": the best individual of the final population (the paper); "best_ever": the best
  // individual evaluated during the run (the same whenever the best cannot be lost: elitism ≥ 1,
  // or survivors unchanged).
  std::string answer = "final";
  // stated_resolution = resolution_factor × encoding_quantum() per parameter on 2-D problems: a
  // promise for noise-free, well-posed problems. The decimal code has "Hamming cliffs" (699 → 704
  // changes three digits): a run whose best sits next to one can leave it only by a multi-digit
  // jump. The tuned set (an elite kept, every other individual mutated) keeps the promise in 2-D;
  // the literal reading does not (resolution_factor 0: nothing finer than the bounds' width); in
  // 3-D the elevation genes stall at such cliffs for both, so 3-D problems get the bounds' width.
  double resolution_factor = 0.0;
  // Refuse a problem where budget × aligned epochs exceeds this (work_limit.hpp).
  double max_epoch_evaluations = work_limit::kDefaultEpochEvaluations;
};

// The tuned set (`paper-ga-tuned`): elitism 5, mutation_probability 1, mutation_scope "all",
// crossover_probability 0.9, resolution_factor 4; the rest as Options.
Options tuned_options();

// The most evaluations a run can make: the initial population, then per iteration every
// individual but those sure to keep their genes (kept_per_generation).
long planned_evaluations(const Options& options);
// Individuals sure to pass unchanged each generation: the elite, and with survivors unchanged at
// least the best (Eq. 16 never eliminates it).
int kept_per_generation(const Options& options);

// The GA's outcome before it becomes a Result (used by both methods and by tests).
struct RunOutput {
  std::vector<double> params;  // the answer (per Options::answer)
  double mean_distance = 0.0;  // its D̄ (m)
  std::vector<double> best_ever_params;
  double best_ever_mean_distance = 0.0;
  int generations = 0;         // populations evaluated (the initial one included)
  long evaluations = 0;        // made by this run
  bool budget_exhausted = false;
};

// Runs the GA on the problem's PaperObjective within `max_evaluations` (counted on the problem)
// with `threads` evaluation threads. Offers every evaluation to `trace` (may be null) with the
// evaluation count relative to `evaluations_at_start`.
RunOutput run(const Problem& problem, const Options& options, long max_evaluations, int threads,
              Rng& rng, TraceRecorder* trace, long evaluations_at_start);

// The encoding quantum of the problem in parameter units: per parameter,
// max(step_p, q / s_p), where s_p is the common-frame displacement (m) per unit of parameter p at
// the problem's mean range (and mean target speed for a clock offset) and q = max_p step_p · s_p
// is the coarsest step in metres. Off the grid, the best code is off the truth by about half the
// coarsest step in metres, shared among the parameters; a range step of 0.01 m cannot be met when
// the azimuth step is 7 m at 100 km.
std::vector<double> encoding_quantum(const Problem& problem, const Encoding& encoding);

}  // namespace regbench::paper_ga
