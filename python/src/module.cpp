// The C++ half of the `regbench` Python package (python/regbench/__init__.py is the other): thin
// bindings over the same library functions the CLI calls, exchanging JSON and CSV text, so that a
// result from Python is the CLI's byte for byte. Bad input raises regbench.InputError (a
// ValueError) carrying the CLI's "file:line: field: what" message and its parts; the GIL is
// released while methods run.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <chrono>
#include <functional>
#include <future>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/version.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/solve/solve.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"
#include "regbench/scenarios/experiment/tracking_run.hpp"

namespace py = pybind11;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

// An integer argument as Python gave it: an int (or anything with __index__, e.g. numpy's), or a
// float with an integral value, that fits the C++ type; else InputError naming `field`, where
// pybind11's own conversion would raise a TypeError naming no field. The value's range is the
// shared check's (require_thread_count, require_evaluation_budget, ...), as on every interface.
long integer_argument(const py::handle& v, const std::string& field) {
  const std::string shown = excerpt(py::repr(v).cast<std::string>());
  if (PyBool_Check(v.ptr())) throw InputError("", 0, field, "must be an integer, not " + shown);
  if (PyFloat_Check(v.ptr())) {
    const double d = PyFloat_AsDouble(v.ptr());
    if (!(std::isfinite(d) && d == std::floor(d))) throw InputError("", 0, field, "must be an integer, not " + shown);
    if (!(std::fabs(d) < 9.2e18)) throw InputError("", 0, field, "must be an integer within 64 bits, not " + shown);
    return static_cast<long>(d);
  }
  PyObject* index = PyNumber_Index(v.ptr());
  if (!index) {
    PyErr_Clear();
    throw InputError("", 0, field, "must be an integer, not " + shown);
  }
  int overflow = 0;
  const long value = PyLong_AsLongAndOverflow(index, &overflow);
  Py_DECREF(index);
  if (overflow != 0) throw InputError("", 0, field, "must be an integer within 64 bits, not " + shown);
  return value;
}
std::optional<long> optional_integer(const py::object& v, const std::string& field) {
  if (v.is_none()) return std::nullopt;
  return integer_argument(v, field);
}
// A seed: an integer in [0, 2^64).
std::uint64_t seed_argument(const py::handle& v, const std::string& field) {
  if (PyFloat_Check(v.ptr()) || PyBool_Check(v.ptr()))  // a float seed is a mistake: 2**64 - 1 has no float
    throw InputError("", 0, field, "must be a non-negative integer, not " + excerpt(py::repr(v).cast<std::string>()));
  PyObject* index = PyNumber_Index(v.ptr());
  const unsigned long long value = index ? PyLong_AsUnsignedLongLong(index) : 0;
  Py_XDECREF(index);
  if (!index || PyErr_Occurred()) {
    PyErr_Clear();
    throw InputError("", 0, field,
                     "must be an integer in [0, 2^64), not " + excerpt(py::repr(v).cast<std::string>()));
  }
  return value;
}
std::optional<std::uint64_t> optional_seed(const py::object& v, const std::string& field) {
  if (v.is_none()) return std::nullopt;
  return seed_argument(v, field);
}

// Text as given: a path to read, or the content itself under a name for messages.
struct Source {
  bool is_path = false;
  std::string value;  // the path, or the content
  std::string name;   // what results and errors call it
};

// Strict, as the CLI's readers: syntax errors and a key given twice are InputErrors naming them.
nlohmann::json parse_json_text(const std::string& text, const std::string& name) {
  return parse_json_document(text, name).value;
}

// {method name: {option: value}} onto `methods`, as the CLI's --options: a name not among them, or
// an option its method refuses, is an InputError before anything runs.
void apply_method_options(std::vector<MethodSpec>& methods, const std::string& options_json) {
  const nlohmann::json options = parse_json_text(options_json, "options");
  if (!options.is_object()) throw InputError("", 0, "options", "must be a dict of method name → options");
  for (const auto& [name, j] : options.items()) {
    if (!j.is_object()) throw InputError("", 0, "options", name + ": must be a JSON object");
    bool found = false;
    for (auto& m : methods)
      if (m.name == name) {
        m.options = j;
        found = true;
      }
    if (!found) throw InputError("", 0, "options", "no method named '" + name + "'");
  }
  for (const auto& m : methods) MethodRegistry::instance().create(m.name, m.options);  // option errors
}

// The CLI's --method / --options handling (regbench solve): no names (None) is paper-ga; an empty
// list names no method, as `run(methods=[])` and `--methods ''`.
std::vector<MethodSpec> solve_methods(const std::optional<std::vector<std::string>>& names,
                                      const std::string& options_json) {
  if (names && names->empty()) throw InputError("", 0, "methods", "no method named (None runs paper-ga)");
  std::vector<MethodSpec> methods;
  for (const auto& n : names.value_or(std::vector<std::string>{}))
    for (const auto& m : parse_method_list(n, "methods")) methods.push_back(m);
  require_distinct_methods(methods, "methods");
  if (methods.empty()) methods.push_back({"paper-ga", nlohmann::json::object(), ""});
  apply_method_options(methods, options_json);
  return methods;
}

std::string solve(const Source& sensors, const Source& plots, const std::optional<std::vector<std::string>>& method_names,
                  const std::string& options_json, long max_evaluations, std::uint64_t seed, long threads,
                  const std::optional<WindowOptions>& windows, const std::optional<std::string>& window_shard,
                  const std::vector<std::string>& window_parts) {
  require_evaluation_budget(max_evaluations, "max_evaluations");
  require_thread_count(threads, "threads");
  SolveRequest checked;  // the window fields, checked before the plots are read, as by the CLI
  checked.windows = windows;
  if (window_shard) checked.window_shard = parse_window_shard(*window_shard, "window_shard");
  for (const std::string& part : window_parts) checked.window_parts.push_back(read_window_part(part));
  check_window_request(checked);
  const std::vector<MethodSpec> methods = solve_methods(method_names, options_json);
  const auto start = std::chrono::steady_clock::now();
  SensorsFile sf = sensors.is_path ? read_sensors_json(sensors.value)
                                   : parse_sensors_json(parse_json_text(sensors.value, sensors.name), sensors.name);
  PlotsFile pf;
  PlotsReadOptions read;
  read.threads = static_cast<int>(threads);  // as the CLI: the file read in parallel pieces, the same rows
  if (plots.is_path) {
    pf = read_plots_csv(plots.value, sf.sensors, sf.dimension, read);
  } else {
    std::istringstream in(plots.value);
    pf = parse_plots_csv(in, plots.name, sf.sensors, sf.dimension, read);
  }
  RecordedData rec = assemble_recorded(std::move(sf), std::move(pf), sensors.name, plots.name);
  SolveOutcome solved;
  {
    py::gil_scoped_release release;
    SolveRequest request = std::move(checked);  // its window fields
    request.methods = methods, request.max_evaluations = max_evaluations, request.seed = seed;
    request.threads = static_cast<int>(threads), request.implausible = rec.implausible;
    request.sensors_file = sensors.name, request.plots_file = plots.name;
    request.alignment.short_track.reported = reported_velocities(rec.kinematics);
    request.read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    solved = solve_recorded(std::move(rec.dataset), request);
  }
  return solved.result.dump(2) + "\n";
}

ScenarioSpec scenario_from(bool is_json, const std::string& value) {
  return is_json ? parse_scenario(parse_json_text(value, "<spec>"), "<spec>") : resolve_scenario(value);
}

// One trial as `regbench simulate` writes it: SENSORS.json, PLOTS.csv and TRUTH.json contents.
py::tuple simulate_trial(bool is_json, const std::string& value, std::optional<std::uint64_t> base_seed, long trial,
                         long grid_point) {
  const ScenarioSpec spec = scenario_from(is_json, value);
  const std::uint64_t base = base_seed ? *base_seed : run_seed(spec);
  const std::vector<GridPoint> grid = expand_sweep(spec);
  if (grid_point < 0 || grid_point >= static_cast<long>(grid.size()))
    throw InputError("", 0, "grid_point", "must lie in [0, " + std::to_string(grid.size() - 1) + "]");
  if (trial < 0) throw InputError("", 0, "trial", "must be at least 0");
  const GridPoint& point = grid[static_cast<std::size_t>(grid_point)];
  const std::uint64_t seed = derive_seed(base, static_cast<std::uint64_t>(grid_point), static_cast<std::uint64_t>(trial));
  const Simulation sim = simulate(point.spec, seed);
  std::ostringstream csv;
  write_plots_csv(sim.dataset, csv);
  const nlohmann::json truth = truth_json(sim, {spec.name, grid_point, point.label, trial, base}, point.spec.duration_s);
  return py::make_tuple(sensors_to_json(sim.dataset).dump(), csv.str(), truth.dump());
}

// The scenario, its run section and the arguments run() and track() share, as the CLI's
// run_config_from reads them: methods (None: the run section's, else all), options, trials, seed,
// budget.
RunConfig experiment_config(bool is_json, const std::string& value, std::optional<long> trials,
                            std::optional<std::vector<std::string>> methods, std::optional<std::uint64_t> seed,
                            std::optional<long> max_evaluations, const std::string& options_json) {
  RunConfig c;
  c.scenario_source = is_json ? "<spec>" : value;
  c.spec = scenario_from(is_json, value);
  apply_run_section(c);
  if (c.methods.empty()) c.methods = all_methods();
  if (methods) {
    if (methods->empty()) throw InputError("", 0, "methods", "no method named (None runs the default methods)");
    c.methods.clear();
    for (const auto& n : *methods)
      for (const auto& m : parse_method_list(n, "methods")) c.methods.push_back(m);
    require_distinct_methods(c.methods, "methods");
  }
  if (trials) {
    require_trial_count(*trials, "trials");  // before the narrowing: 2**32 + 1 is not 1
    c.trials = static_cast<int>(*trials);
  }
  apply_method_options(c.methods, options_json);
  if (seed) c.seed = *seed;
  if (max_evaluations) c.max_evaluations = *max_evaluations;
  return c;
}

// As `regbench run --out DIR` or `track --out DIR`: an existing directory that is not empty, or
// anything else that exists there, is never replaced without force; nor is the scenario file.
void check_out_directory(bool is_json, const std::string& value, const std::string& out_dir, bool force,
                         const std::vector<std::string>& files) {
  check_output({out_dir, "out", OutputTarget::Kind::kDirectory, force,
                is_json ? std::vector<std::string>{} : std::vector<std::string>{value}, files});
}

// `work` (a run, a tracking run) goes on a thread of its own while this one, holding the GIL only to
// look, checks for a signal (Ctrl-C) every 50 ms: then `cancel` is set, so that no further trial
// starts, and the signal's exception (KeyboardInterrupt) is raised once the trials running have
// finished (work throws RunCancelled when it stops early).
void interruptibly(const std::function<void()>& work, std::atomic<bool>& cancel) {
  std::optional<py::error_already_set> interrupt;
  std::exception_ptr failure;
  {
    py::gil_scoped_release release;
    auto running = std::async(std::launch::async, work);
    while (running.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      if (cancel.load()) continue;
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        interrupt.emplace();  // takes the pending exception
        cancel = true;
      }
    }
    try {
      running.get();
    } catch (const RunCancelled&) {
    } catch (...) {
      failure = std::current_exception();
    }
  }
  if (interrupt) throw *interrupt;
  if (failure) std::rethrow_exception(failure);
}

// A tracking run's trials in order on this thread, none started once `cancel` is set.
class InOrderUntilCancelled : public WindowExecutor {
 public:
  explicit InOrderUntilCancelled(const std::atomic<bool>& cancel) : cancel_(cancel) {}
  void execute(const std::vector<long>& jobs, const std::function<std::string(long)>& solve,
               const std::function<void(const std::string&)>& sink) override {
    for (long j : jobs) {
      if (cancel_.load()) throw RunCancelled();
      sink(solve(j));
    }
  }

 private:
  const std::atomic<bool>& cancel_;
};

// overlap and false_alarm are window options: given without a window they would be ignored, so
// they are refused, as the CLI refuses --overlap and --false-alarm without --window.
std::optional<WindowOptions> window_options(std::optional<double> window, double overlap, double false_alarm) {
  if (window) return WindowOptions{*window, overlap, false_alarm};
  if (overlap != 0.0) throw InputError("", 0, "overlap", "only with a window");
  if (false_alarm != 0.05) throw InputError("", 0, "false_alarm", "only with a window");
  return std::nullopt;
}

// `regbench run` into out_dir (the Python side reads trials.csv and summary.json back).
void run(bool is_json, const std::string& value, std::optional<long> trials, std::optional<long> threads,
         std::optional<std::vector<std::string>> methods, std::optional<std::uint64_t> seed,
         std::optional<long> max_evaluations, const std::string& options_json, const std::string& out_dir,
         bool force, std::optional<double> window, double overlap, double false_alarm) {
  check_out_directory(is_json, value, out_dir, force, {});  // run_monte_carlo checks its files itself
  RunConfig c = experiment_config(is_json, value, trials, methods, seed, max_evaluations, options_json);
  c.window = window_options(window, overlap, false_alarm);
  if (c.window) c.window->names.shard = "";  // a run has no window shards
  if (c.window) check_window_options(*c.window);
  const unsigned hw = std::thread::hardware_concurrency();
  const long t = threads ? *threads : std::clamp<long>(hw, 1, kMaxThreads);
  require_thread_count(t, "threads");
  c.threads = static_cast<int>(t);
  require_trial_count(c.trials, "trials");
  require_job_count(grid_size(c.spec), c.trials, "trials");
  require_evaluation_budget(c.max_evaluations, "max_evaluations");
  c.overwrite = force;
  c.out_dir = out_dir;
  c.progress = 0;
  std::atomic<bool> cancel{false};
  c.cancel = &cancel;
  interruptibly([&] { run_monte_carlo(c); }, cancel);
}

// `regbench track` into out_dir (the Python side reads tracking.csv and run.json back); the run
// checked as on every interface (check_tracking_run).
void track(bool is_json, const std::string& value, double window, std::optional<long> trials,
           std::optional<std::vector<std::string>> methods, std::optional<std::uint64_t> seed,
           std::optional<long> max_evaluations, std::optional<double> max_plots, const std::string& options_json,
           const std::string& out_dir, bool force) {
  RunConfig c = experiment_config(is_json, value, trials, methods, seed, max_evaluations, options_json);
  if (max_plots) c.max_plots = *max_plots;
  WindowOptions windows;  // named as Python's arguments (WindowOptions::Names' defaults)
  windows.window_s = window;
  const TrackingJobs jobs(tracking_run_of(c, windows));
  check_out_directory(is_json, value, out_dir, force, {"tracking.csv", "run.json"});
  std::atomic<bool> cancel{false};
  InOrderUntilCancelled executor(cancel);
  interruptibly([&] { write_tracking_run(jobs, out_dir, &executor); }, cancel);
}

std::string method_help(const std::string& name) {
  const MethodInfo* m = MethodRegistry::instance().find(name);
  if (!m) MethodRegistry::instance().create(name);  // throws "unknown method ...; known: ..."
  return m->description + "\n\noptions (JSON keys, default in brackets):\n" +
         (m->options_help.empty() ? "(none)\n" : m->options_help + "\n");
}

}  // namespace

PYBIND11_MODULE(_regbench, m) {
  m.doc() = "regbench's C++ core (use the regbench package)";
  static py::handle input_error =
      PyErr_NewExceptionWithDoc("regbench.InputError",
                                "Bad input: message 'file:line: field: what'; attributes file, line, field, "
                                "message (the CLI's exit status 2).",
                                PyExc_ValueError, nullptr);
  m.attr("InputError") = input_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object err = py::reinterpret_borrow<py::object>(input_error)(e.what());
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      err.attr("field") = e.field();
      err.attr("message") = e.message();
      PyErr_SetObject(input_error.ptr(), err.ptr());
    }
  });
  m.attr("version") = regbench::version();
  m.attr("git_commit") = regbench::git_commit();
  m.def("methods", [] { return MethodRegistry::instance().names(); });
  m.def("method_help", &method_help, py::arg("name"));
  m.def(
      "solve",
      [](bool sensors_is_path, const std::string& sensors, const std::string& sensors_name, bool plots_is_path,
         const std::string& plots, const std::string& plots_name, const std::optional<std::vector<std::string>>& methods,
         const std::string& options_json, const py::object& max_evaluations, const py::object& seed,
         const py::object& threads, std::optional<double> window, double overlap, double false_alarm,
         std::optional<std::string> window_shard, const std::vector<std::string>& window_parts) {
        const std::optional<WindowOptions> windows = window_options(window, overlap, false_alarm);
        return solve({sensors_is_path, sensors, sensors_name}, {plots_is_path, plots, plots_name}, methods,
                     options_json, integer_argument(max_evaluations, "max_evaluations"), seed_argument(seed, "seed"),
                     integer_argument(threads, "threads"), windows, window_shard, window_parts);
      });
  // The integer arguments come as Python objects and are converted here (integer_argument), so
  // that a float such as 1e300 or an int beyond 64 bits is an InputError naming its argument.
  m.def("simulate", [](bool is_json, const std::string& value, const py::object& seed, const py::object& trial,
                       const py::object& grid_point) {
    return simulate_trial(is_json, value, optional_seed(seed, "seed"), integer_argument(trial, "trial"),
                          integer_argument(grid_point, "grid_point"));
  });
  m.def("run", [](bool is_json, const std::string& value, const py::object& trials, const py::object& threads,
                  std::optional<std::vector<std::string>> methods, const py::object& seed,
                  const py::object& max_evaluations, const std::string& options_json, const std::string& out_dir,
                  bool force, std::optional<double> window, double overlap, double false_alarm) {
    run(is_json, value, optional_integer(trials, "trials"), optional_integer(threads, "threads"), std::move(methods),
        optional_seed(seed, "seed"), optional_integer(max_evaluations, "max_evaluations"), options_json, out_dir,
        force, window, overlap, false_alarm);
  });
  m.def("track", [](bool is_json, const std::string& value, double window, const py::object& trials,
                    std::optional<std::vector<std::string>> methods, const py::object& seed,
                    const py::object& max_evaluations, std::optional<double> max_plots,
                    const std::string& options_json, const std::string& out_dir, bool force) {
    track(is_json, value, window, optional_integer(trials, "trials"), std::move(methods), optional_seed(seed, "seed"),
          optional_integer(max_evaluations, "max_evaluations"), max_plots, options_json, out_dir, force);
  });
  m.def("preset_names", &preset_names);
  // run.json through the CLI's one check (a damaged field named, as by merge and compare).
  m.def("read_run_json", [](const std::string& path) { return read_run_json(path).dump(); });
  // trials.csv and trace.csv record by record, as merge reads them (load() checks with it first).
  m.def("check_finished_run", &check_finished_run);
}
