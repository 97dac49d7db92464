#pragma once
// The paper's genetic algorithm (Tang & Ling 2021, §2.3; DESIGN.md §1), exposed for tests.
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

// Everything the paper leaves open, with the defaults used by `paper-ga`.
struct Options {
  DigitsPerComponent digits;
  int population = 50;
  // Number of populations whose fitness is evaluated, the random initial one included: the
  // default 200 × 50 costs at most 10,000 evaluations. An individual whose genes did not change
  // keeps its fitness and is not evaluated again (the fitness is deterministic), so a run costs
  // fewer evaluations than population × generations.
  int generations = 200;
  // replacement "offspring": eliminated individuals are replaced by children of two distinct
  // survivors drawn uniformly; with crossover_probability the pair is crossed at a random cut,
  // otherwise the children are copies of the parents. Survivors are kept as they are.
  // replacement "clone": eliminated individuals are replaced by copies of uniformly drawn
  // survivors; then the whole population is paired at random and each pair is crossed with
  // crossover_probability (the textbook generational GA).
  std::string replacement = "offspring";
  double crossover_probability = 0.9;
  // Each individual of the new population (elite excepted) is mutated with this probability.
  double mutation_probability = 1.0;
  int mutation_genes = 1;  // n
  // mutation_scope "all": every non-elite individual of the new population may mutate;
  // "offspring": only the individuals made this generation to fill the eliminated places, so that
  // survivors pass to the next generation unchanged ("直接遗传到下一代", §2.3 4)).
  std::string mutation_scope = "all";
  // The best `elitism` individuals of the previous generation are exempt from elimination,
  // crossover and mutation. The paper names no elitism (Eq. 16 alone never eliminates the best,
  // but mutation may change it); 0 and mutation_probability 0.2 is the most literal reading.
  // The defaults (elitism 5, mutation_probability 1.0, n = 1, crossover 0.9, offspring) were
  // chosen by a sweep over four well-posed noise-free problems (2-D and 3-D with a reference, the
  // conformance and the crossing geometries of tests/support) × 30 seeds: all 120 runs landed
  // within 0.6 encoding quanta, while elitism 0 with mutation_probability 0.2 missed by more than
  // 4 quanta in 32 of 120 (premature convergence at a "Hamming cliff" of the decimal code: 699 →
  // 704 needs three digits at once).
  int elitism = 5;  // at most population − 1 (a smaller population lowers the default)
  // "final": the best individual of the final population (the paper); "best_ever": the best
  // individual evaluated during the run (the same whenever elitism ≥ 1).
  std::string answer = "final";
  // stated_resolution = resolution_factor × encoding_quantum() per parameter. It is a promise for
  // noise-free, well-posed problems; in an ill-conditioned valley (e.g. two radars with both
  // biased and a target far off the baseline, condition ~1e3) the GA alone stops on the valley's
  // side tens of metres of D̄ above the floor, and paper-ga+polish reaches the floor.
  double resolution_factor = 4.0;
};

// The GA's outcome before it becomes a Result (used by both methods and by tests).
struct RunOutput {
  std::vector<double> params;  // the answer (per Options::answer)
  double mean_distance = 0.0;  // its D̄ (m)
  std::vector<double> best_ever_params;
  double best_ever_mean_distance = 0.0;
  int generations = 0;         // populations evaluated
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
