// libFuzzer target: every registered method's options on their values, and the method run with
// them. fuzz_options mutates JSON text, so most of its inputs are refused for their structure; here
// the input chooses a method, an evaluation budget and values for that method's own options, read
// from its options help ("name (default): meaning", the lines `regbench help NAME` prints): numbers
// (special ones, any finite double, integers, the default scaled), booleans and the words its
// meaning names, now and then a value of the wrong type. The options go to the factory, the
// method's check against a fixed problem and budget, and its solve, as `regbench solve --options`
// does. The properties:
//  - every stage accepts or refuses with an InputError; a method that fails says so with a
//    std::runtime_error (run_method records it as failed); any other exception is a finding (an
//    accepted option the method cannot honour should have been refused);
//  - a key the method does not have is refused;
//  - a run that succeeds gives the same parameters, termination and evaluations on 1 and 2 threads
//    (Budget::threads may not change results).
// The problem: fuzz_fixtures.hpp's crossing, so that a run costs little; the fuzzer varies the
// options, not the data.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_fixtures.hpp"
#include "fuzz_input.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/solve/method_run.hpp"

namespace {

using namespace regbench;

using fuzz::finding;

// The input consumed a byte at a time; zeros once it is spent.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool more() const { return pos_ < size_; }
  std::uint64_t take(int n) {  // n bytes, big-endian
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v = (v << 8) | (pos_ < size_ ? data_[pos_++] : 0);
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
};

enum class Kind { kNumber, kBoolean, kWord };
struct Option {
  std::string key;
  Kind kind = Kind::kNumber;
  double number = 0.0;             // the default, kNumber
  std::vector<std::string> words;  // kWord: the default and the words of its meaning
};
struct MethodOptions {
  std::string name;
  std::vector<Option> options;
};

// The words of a meaning that could be an option's value: runs of [a-z0-9_-] starting with a letter.
std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (char c : text + " ") {
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-') {
      w += c;
    } else {
      if (!w.empty() && w[0] >= 'a' && w[0] <= 'z' && out.size() < 48) out.push_back(w);
      w.clear();
    }
  }
  return out;
}

// One help line "a, b (default): meaning" → options a and b.
void parse_help_line(const std::string& line, std::vector<Option>& out) {
  const std::size_t open = line.find(" ("), close = line.find("): ");
  if (open == std::string::npos || close == std::string::npos || close < open) return;
  const std::string def = line.substr(open + 2, close - open - 2);
  Option o;
  char* end = nullptr;
  const double v = std::strtod(def.c_str(), &end);
  if (def == "true" || def == "false") {
    o.kind = Kind::kBoolean;
  } else if (!def.empty() && end == def.c_str() + def.size()) {
    o.number = v;
  } else {
    o.kind = Kind::kWord;
    o.words = words_of(line.substr(close + 3));
    o.words.insert(o.words.begin(), def);
    for (const char* extra : {"", "A", "B", "A,B", "Z"}) o.words.push_back(extra);
  }
  std::size_t start = 0;
  const std::string names = line.substr(0, open);
  while (start <= names.size()) {
    const std::size_t comma = std::min(names.find(", ", start), names.size());
    o.key = names.substr(start, comma - start);
    while (!o.key.empty() && o.key.front() == ' ') o.key.erase(0, 1);
    if (!o.key.empty()) out.push_back(o);
    start = comma + 2;
  }
}

// Every method that can be made here (a module that cannot be loaded is left out, said once).
const std::vector<MethodOptions>& methods() {
  static const std::vector<MethodOptions> all = [] {
    std::vector<MethodOptions> out;
    for (const MethodInfo* info : MethodRegistry::instance().list()) {
      try {
        (void)MethodRegistry::instance().create(info->name);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: %s left out: %s\n", info->name.c_str(), e.what());
        continue;
      }
      MethodOptions m{info->name, {}};
      std::size_t start = 0;
      const std::string& help = info->options_help;
      while (start < help.size()) {
        const std::size_t nl = std::min(help.find('\n', start), help.size());
        parse_help_line(help.substr(start, nl - start), m.options);
        start = nl + 1;
      }
      out.push_back(m);
    }
    if (out.empty()) finding("no method can be made");
    return out;
  }();
  return all;
}

const Problem& problem() {
  static const Problem p(fuzz::crossing_dataset());
  return p;
}

double special_number(Bytes& in, double fallback) {
  static const double table[] = {0.0,   -0.0,  1.0,    -1.0,   0.5,    2.0,    1e-300, -1e-300, 1e300, -1e300,
                                 1e-9,  1e9,   1e12,   1e18,   2147483647.0, 2147483648.0, 9007199254740993.0,
                                 4e18,  1e-6,  0.9999, 1.0000001, 3.0,    100.0,  1e6};
  const std::uint64_t pick = in.take(1);
  if (pick < sizeof table / sizeof table[0]) return table[pick];
  if (pick < 160) return fallback * static_cast<double>(static_cast<std::int8_t>(in.take(1))) / 16.0;
  if (pick < 200) return static_cast<double>(static_cast<std::int32_t>(in.take(4)));
  std::uint64_t raw = in.take(8);
  double d;
  std::memcpy(&d, &raw, sizeof d);
  return std::isfinite(d) ? d : fallback;
}

nlohmann::json value_for(const Option& o, Bytes& in) {
  if (in.take(1) < 8) {  // one in 32: a value of another type
    switch (in.take(1) % 4) {
      case 0: return "1";
      case 1: return nullptr;
      case 2: return nlohmann::json::array({1});
      default: return true;
    }
  }
  switch (o.kind) {
    case Kind::kBoolean: return in.take(1) % 2 == 1;
    case Kind::kWord: return o.words[in.take(1) % o.words.size()];
    case Kind::kNumber: break;
  }
  const double v = special_number(in, o.number);
  // An integral value within a long is written as a JSON integer (as a user would write it).
  if (std::nearbyint(v) == v && std::abs(v) < 9.2e18 && in.take(1) % 4 != 0)
    return static_cast<std::int64_t>(v);
  return v;
}

// Runs `body`: an InputError or a method's stated failure (std::runtime_error) is an answer; any
// other exception is a finding. True when it ran through.
template <class F>
bool stage(const char* what, const std::string& method, F&& body) {
  try {
    body();
    return true;
  } catch (const InputError&) {
  } catch (const std::runtime_error&) {
  } catch (const std::exception& e) {
    finding(method + " " + what + ": exception other than InputError or a stated failure: " + e.what());
  }
  return false;
}

struct Run {
  Result result;
  bool ran = false;
};

Run run(const std::string& name, const nlohmann::json& options, const Budget& budget) {
  Run r;
  std::unique_ptr<Method> m;
  if (!stage("create", name, [&] { m = MethodRegistry::instance().create(name, options); })) return r;
  if (!stage("check", name, [&] { m->check(problem(), budget); })) return r;
  problem().reset_evaluations();
  Rng rng(scenarios::method_seed(7, name));
  r.ran = stage("solve", name, [&] { r.result = m->solve(problem(), budget, rng); });
  return r;
}

bool same(const Result& a, const Result& b) {
  if (a.termination != b.termination || a.evaluations != b.evaluations || a.params.size() != b.params.size())
    return false;
  for (std::size_t k = 0; k < a.params.size(); ++k)
    if (std::memcmp(&a.params[k], &b.params[k], sizeof(double)) != 0) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)problem();
  Bytes in(data, size);
  const MethodOptions& m = methods()[in.take(1) % methods().size()];
  Budget budget;
  // At most 200 evaluations: the dearest objectives (the "ml" profile likelihood of the global
  // searchers) cost milliseconds each under the sanitizers, and two runs must end within the
  // fuzzer's timeout (the size of a run is a work limit checked elsewhere, not what this tests).
  budget.max_evaluations = 1 + static_cast<long>(in.take(2) % 200);
  nlohmann::json options = nlohmann::json::object();
  bool unknown = false;
  for (int n = 0; in.more() && n < 12; ++n) {
    const std::uint64_t pick = in.take(1);
    if (pick == 255 || m.options.empty()) {
      options["no_such_option"] = 1;
      unknown = true;
    } else {
      const Option& o = m.options[pick % m.options.size()];
      options[o.key] = value_for(o, in);
    }
  }
  if (std::getenv("REGBENCH_FUZZ_VERBOSE") != nullptr)
    std::fprintf(stderr, "fuzz: %s %s budget %ld\n", m.name.c_str(), options.dump().c_str(), budget.max_evaluations);
  const Run one = run(m.name, options, budget);
  if (unknown && one.ran) finding(m.name + " accepted an option it does not have");
  if (!one.ran) return 0;
  budget.threads = 2;
  const Run two = run(m.name, options, budget);
  if (!two.ran || !same(one.result, two.result))
    finding(m.name + " with " + options.dump() + " gives another result on 2 threads than on 1");
  return 0;
}
