#include "regbench/scenarios/solve/method_run.hpp"

#include <chrono>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/solve/fnv1a.hpp"

namespace regbench::scenarios {

// ---- seeds ---------------------------------------------------------------------------------------

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t fnv1a(const std::string& name) {
  Fnv1a h;
  h.add(name);
  return h.value();
}

std::uint64_t derive_seed(std::uint64_t base_seed, std::uint64_t grid_point, std::uint64_t trial) {
  std::uint64_t h = splitmix64(base_seed);
  h = splitmix64(h ^ splitmix64(grid_point + 0x632BE59BD9B4E019ULL));
  h = splitmix64(h ^ splitmix64(trial + 0x85157AF5ULL));
  return h;
}

std::uint64_t method_seed(std::uint64_t trial_seed, const std::string& label) {
  return derive_seed(trial_seed, fnv1a(label), 0x6d6574686f64ULL);
}

// ---- which methods -------------------------------------------------------------------------------

std::vector<MethodSpec> parse_method_list(const std::string& list, const std::string& field) {
  std::vector<MethodSpec> out;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const auto b = name.find_first_not_of(' '), e = name.find_last_not_of(' ');
    if (b == std::string::npos) continue;
    name = name.substr(b, e - b + 1);
    if (name == "all") {
      for (auto& m : all_methods()) out.push_back(m);
      continue;
    }
    if (!MethodRegistry::instance().find(name)) try {
        MethodRegistry::instance().create(name);  // throws
      } catch (const InputError& unknown) {
        throw unknown.in_field(field);
      }
    out.push_back({name, nlohmann::json::object(), ""});
  }
  if (out.empty()) throw InputError("", 0, field, "no method named");
  return out;
}

void require_distinct_methods(const std::vector<MethodSpec>& methods, const std::string& field) {
  std::set<std::string> ids;
  for (const auto& m : methods)
    if (!ids.insert(m.id()).second)
      throw InputError("", 0, field, "method '" + excerpt(m.id()) + "' given twice (give one a label)");
}

std::vector<MethodSpec> parse_method_json(const nlohmann::json& j, const std::string& file,
                                          const std::string& field) {
  if (!j.is_array()) throw InputError(file, 0, field, "must be an array of method names or objects");
  std::vector<MethodSpec> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    MethodSpec m;
    if (j[i].is_string()) {
      m.name = j[i].get<std::string>();
    } else if (j[i].is_object()) {
      for (auto it = j[i].begin(); it != j[i].end(); ++it)
        if (it.key() != "name" && it.key() != "options" && it.key() != "label")
          throw InputError(file, 0, f + "." + it.key(), "unknown key (name, options, label)");
      if (!j[i].contains("name")) throw InputError(file, 0, f + ".name", "missing method name");
      if (!j[i]["name"].is_string()) throw InputError(file, 0, f + ".name", "must be a string (a method's name)");
      m.name = j[i]["name"].get<std::string>();
      if (j[i].contains("options")) {
        if (!j[i]["options"].is_object()) throw InputError(file, 0, f + ".options", "must be an object");
        m.options = j[i]["options"];
      }
      if (j[i].contains("label")) {
        if (!j[i]["label"].is_string()) throw InputError(file, 0, f + ".label", "must be a string");
        m.label = j[i]["label"].get<std::string>();
        require_path_component(m.label, file, f + ".label");
      }
    } else {
      throw InputError(file, 0, f, "must be a method name or an object");
    }
    if (!MethodRegistry::instance().find(m.name)) {
      try {
        MethodRegistry::instance().create(m.name);
      } catch (const InputError& e) {
        throw e.at(file).in_field(f);
      }
    }
    try {  // the options here, so that an error names this file's key ("ml-track.x" → f.options.x)
      MethodRegistry::instance().create(m.name, m.options);
    } catch (const InputError& e) {
      const std::string prefix = m.name + ".";
      const bool own = e.field().rfind(prefix, 0) == 0;
      throw e.at(file).in_field(f + ".options" + (own ? "." + e.field().substr(prefix.size()) : ""));
    }
    out.push_back(m);
  }
  if (out.empty()) throw InputError(file, 0, field, "no method named (leave the key out for every method)");
  try {
    require_distinct_methods(out, field);
  } catch (const InputError& e) {
    throw e.at(file);
  }
  return out;
}

std::vector<MethodSpec> all_methods() {
  std::vector<MethodSpec> out;
  for (const auto* m : MethodRegistry::instance().list()) out.push_back({m->name, nlohmann::json::object(), ""});
  return out;
}

void require_evaluation_budget(long evaluations, const std::string& field) {
  if (evaluations < 1 || evaluations > kMaxEvaluations)
    throw InputError("", 0, field, "must be an integer in [1, " + std::to_string(kMaxEvaluations) + "], not " +
                                       std::to_string(evaluations));
}

void parse_shard(const std::string& text, int& k, int& n, const std::string& field) {
  const auto slash = text.find('/');
  auto bad = [&] { return InputError("", 0, field, "must be K/N with 1 <= K <= N, not '" + excerpt(text) + "'"); };
  if (slash == std::string::npos) throw bad();
  try {
    std::size_t p1 = 0, p2 = 0;
    k = std::stoi(text.substr(0, slash), &p1);
    n = std::stoi(text.substr(slash + 1), &p2);
    if (p1 != slash || p2 != text.size() - slash - 1) throw bad();
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (n < 1 || k < 1 || k > n) throw bad();
}

// ---- running one ---------------------------------------------------------------------------------

MethodRun run_method(const Problem& problem, const MethodSpec& method, long max_evaluations,
                     std::uint64_t trial_seed, int threads, const Observability* observability) {
  MethodRun run;
  run.label = method.id();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    auto m = MethodRegistry::instance().create(method.name, method.options);
    Budget budget;
    budget.max_evaluations = max_evaluations;
    budget.threads = threads;
    Rng rng(method_seed(trial_seed, run.label));
    m->check(problem, budget);
    problem.reset_evaluations();
    run.result = m->solve(problem, budget, rng);
    if (static_cast<int>(run.result.params.size()) != problem.num_parameters())
      throw std::runtime_error("returned " + std::to_string(run.result.params.size()) +
                               " parameters, expected " + std::to_string(problem.num_parameters()));
    if (run.result.biases.size() != static_cast<std::size_t>(problem.num_sensors()))
      run.result.biases = problem.layout().to_biases(run.result.params);
    for (double v : run.result.params)
      if (!std::isfinite(v)) run.result.termination = Termination::kFailed;
    // An infinite objective (D = inf) is no answer; NaN means "not evaluated at the answer" (no
    // budget left for it). A covariance must be finite where there is one.
    const bool objective_bad = std::isinf(run.result.objective);
    const bool covariance_bad = run.result.covariance && !covariance_usable(*run.result.covariance);
    // Whatever the search made of them, evaluations that all failed tell nothing about the biases.
    const bool all_failed = problem.evaluations() > 0 && problem.failed_evaluations() >= problem.evaluations();
    if (is_ok(run.result.termination) && (objective_bad || covariance_bad || all_failed)) {
      run.result.termination = Termination::kFailed;
      run.result.message += std::string(run.result.message.empty() ? "" : "; ") +
                            (all_failed       ? "every objective evaluation (" + std::to_string(problem.evaluations()) +
                                                    ") was not finite: the model cannot be evaluated on this input"
                             : objective_bad ? "non-finite objective"
                                             : "non-finite covariance");
    }
    run.ok = is_ok(run.result.termination);
    if (run.ok && observability && !observability->full_rank)
      run.result.termination = Termination::kRankDeficient;
  } catch (const std::exception& e) {
    run.ok = false;
    run.result = Result{};
    run.result.termination = Termination::kFailed;
    run.result.message = e.what();
    if (dynamic_cast<const InputError*>(&e)) run.refused = std::current_exception();
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

}  // namespace regbench::scenarios
