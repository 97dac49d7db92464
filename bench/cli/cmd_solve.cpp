// regbench solve: register recorded data (SENSORS.json + PLOTS.csv, or an ASTERIX recording) with
// one or more methods.
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>
#include <algorithm>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/metrics.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/solve/solve.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

namespace {

struct SolveOptions {
  std::string sensors_path, plots_path, out;
  std::string asterix;  // the recording, when it is read directly
  std::vector<MethodSpec> methods;
  std::uint64_t seed = 1;
  long budget = 10000;
  int threads = 1;
  PlotsReadOptions plots;
  AlignmentMode alignment = AlignmentMode::kAuto;
  std::optional<WindowOptions> windows;  // --window, --overlap, --false-alarm
  std::optional<WindowShard> window_shard;  // --window-shard K/N
  std::vector<std::string> window_parts;    // --window-part FILE…
};

const char* kSolveHelp =
    "usage: regbench solve --sensors SENSORS.json --plots PLOTS.csv [--method NAME]...\n"
    "                      [--options NAME=JSON]... [--out RESULT.json|-] [--seed S]\n"
    "                      [--max-evaluations E] [--threads T] [--gate-implausible]\n"
    "                      [--alignment auto|spline|short-track] [--verbose]\n"
    "                      [--window SECONDS [--overlap SECONDS] [--false-alarm A]\n"
    "                       [--window-shard K/N | --window-part PART.json...]]\n"
    "       regbench solve --asterix FILE --sites SITES.json [import options] [the options above]\n\n"
    "Registers recorded plots (formats: scenarios/FORMAT.md). --asterix reads an ASTERIX recording\n"
    "directly, as `regbench import asterix FILE --sites SITES.json` with the same options\n"
    "(--container, --skip-bad-blocks, --progress, the sigma, gate and height options; see\n"
    "`regbench import --help`) would import it, and solves the import without writing it: the same\n"
    "result as import + solve (the lines named in messages are those of the PLOTS.csv import would\n"
    "write). --asterix cannot be combined with --sensors or --plots. Every --method runs on the same\n"
    "time-aligned problem (default: paper-ga; a method named twice is an error); --options gives a\n"
    "method JSON options, e.g. --options 'paper-ga={\"generations\": 400}'. Without --out, or with\n"
    "--out -, the result goes to standard output. --out through a symbolic link writes its target;\n"
    "onto a device or FIFO it streams; a directory, and one of the input files (by identity, not\n"
    "name), are refused.\n\n"
    "--threads T: threads for reading PLOTS.csv, the methods and the bounds (default: every core\n"
    "of the machine); the answer is the same for every count.\n\n"
    "--alignment: the time alignment (default auto: per target splines where two sensors have\n"
    "three or more plots sharing a window, else short-track: plots carried to common times by the\n"
    "reported velocity (ground_speed_mps, heading_deg) and a constant-velocity fit, the propagation\n"
    "error in the epoch weights). RESULT.json's alignment and alignment_notes say which was used.\n\n"
    "Values outside their plausible range (scenarios/FORMAT.md) are errors. Plot rows no radar\n"
    "produces (range beyond 1,000 km, elevation below -10 deg, a plot more than a day from the rest of\n"
    "its track) are warned about; --gate-implausible drops them, and the rows outside the plausible\n"
    "ranges too, and RESULT.json counts them (implausible_rows).\n\n"
    "RESULT.json: per method the biases per sensor (range_m, azimuth_deg, elevation_deg,\n"
    "range_gain, time_s; convention measured = true + bias, so corrected = measured - bias), their\n"
    "standard deviations where the method gives a covariance (null for a sensor it knows nothing\n"
    "about, e.g. one without plots), evaluations, seconds, termination,\n"
    "the residual RMS after; once: the residual RMS before, the observability (rank, condition,\n"
    "unobservable and weak directions in words) and the CRLB sigma per sensor and component (null\n"
    "for a component the data cannot determine; crlb: raw plots, trajectories as nuisance;\n"
    "crlb_knot_rule_spline; epoch_crlb: the epoch model), evaluated at the first successful method's estimate\n"
    "(at zero biases when every method failed). `ok: true` only with finite numbers.\n"
    "model_check: per sensor the chi-square of its whitened residuals at that estimate against the\n"
    "chi-square quantile of its rows (false-alarm rate 0.01 over all sensors): a sensor above it is\n"
    "warned about, since the model lacks something for it (a range gain or clock offset not\n"
    "estimated, a sigma too small).\n"
    "--window W: also registers the plots window by window ([t, t + W) of measured time, windows\n"
    "stepping by W - overlap, --overlap 0 <= O < W, default 0) with every --method; RESULT.json's\n"
    "\"windowed\" holds per window the biases with sigma (or why the window is unobservable), per\n"
    "method their information fusion over non-overlapping windows, a chi-square consistency test of\n"
    "the windows and a change-point test locating a step, both at false-alarm rate A (default 0.05).\n"
    "The model and the tests: docs/models.md, windowed registration.\n"
    "--window-shard K/N: solve only block K of N of the windows (contiguous) and write that part\n"
    "(the windows' records and what they depend on) to --out instead of RESULT.json, e.g. one task\n"
    "of a Slurm job array (scripts/slurm/windows.sbatch). --window-part PART.json (repeated, every\n"
    "block 1..N of one N): take the windows from the parts instead of solving them; with the same\n"
    "data, methods and window options the RESULT.json is the one a single solve writes (timing\n"
    "aside); a part of other data or options is refused, naming the field. regbench-mpi solve\n"
    "spreads the windows over MPI ranks, with the same result.\n\n"
    "One sensor is not an error: RESULT.json says nothing can be estimated (every free component\n"
    "unobservable, no method run). Nothing estimated (every estimate list empty) is not one either:\n"
    "RESULT.json says so (nothing_estimated), no method runs, model_check tests the fixed biases.\n\n"
    "Exit status 0 when some method has an answer, 1 when none has (RESULT.json written, each\n"
    "method's message saying why). On bad input: 'regbench: file:line: field: what', exit status\n"
    "2, no RESULT.json written.\n";

std::vector<MethodSpec> solve_methods(const Args& a) {
  std::vector<MethodSpec> methods;
  for (const auto& n : a.all("--method"))
    for (const auto& m : parse_method_list(n, "--method")) methods.push_back(m);
  require_distinct_methods(methods, "--method");
  if (methods.empty()) methods.push_back({"paper-ga", nlohmann::json::object(), ""});
  std::set<std::string> given;  // methods whose --options came already
  for (const auto& o : a.all("--options")) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw InputError("", 0, "--options", "expected NAME=JSON, got '" + excerpt(o) + "'");
    const std::string name = o.substr(0, eq);
    // Strict, as every JSON reader: a key given twice is an error naming it (not "last wins").
    nlohmann::json j;
    try {
      j = parse_json_document(o.substr(eq + 1), "").value;
    } catch (const InputError& e) {
      const std::string where = e.field().empty() ? "" : " key '" + excerpt(e.field()) + "'";
      throw InputError("", 0, "--options", excerpt(name) + where + ": " + excerpt(e.message(), 200));
    }
    if (!j.is_object()) throw InputError("", 0, "--options", excerpt(name) + ": must be a JSON object");
    bool found = false;
    for (auto& m : methods)
      if (m.name == name) {
        if (!given.insert(name).second)
          throw InputError("", 0, "--options", "options for '" + excerpt(name) + "' given twice");
        m.options = j;
        found = true;
      }
    if (!found) throw InputError("", 0, "--options", "no --method named '" + excerpt(name) + "'");
  }
  for (const auto& m : methods) MethodRegistry::instance().create(m.name, m.options);  // option errors
  return methods;
}

// The input: SENSORS.json + PLOTS.csv, or a recording with the import's options (which need it).
void check_input_options(const Args& a) {
  if (a.has("--asterix")) {
    for (const char* name : {"--sensors", "--plots"})
      if (a.has(name))
        throw InputError("", 0, "--asterix",
                         std::string("cannot be combined with ") + name +
                             ": give the recording (--asterix FILE --sites SITES.json) or the imported "
                             "--sensors SENSORS.json --plots PLOTS.csv");
    if (a.get("--asterix").empty()) throw InputError("", 0, "--asterix", "empty file name");
    if (!a.has("--sites")) throw InputError("", 0, "--sites", "missing (--asterix needs it; see --help)");
    return;
  }
  for (const OptionDef& d : asterix_import_options())
    if (a.has(d.name)) throw InputError("", 0, d.name, "only with --asterix FILE (see --help)");
  if (!a.has("--sensors")) throw InputError("", 0, "--sensors", "missing (see --help)");
  if (!a.has("--plots")) throw InputError("", 0, "--plots", "missing (see --help)");
}

SolveOptions solve_options(const Args& a) {
  check_input_options(a);
  if (!a.positional.empty()) throw InputError("", 0, excerpt(a.positional[0]), "unexpected argument");
  SolveOptions o;
  o.methods = solve_methods(a);
  o.seed = a.unsigned_integer("--seed", 1);
  o.budget = a.integer("--max-evaluations", 10000, 1, kMaxEvaluations);
  // Default: every core; methods promise the same answer for every thread count.
  o.threads = static_cast<int>(a.integer("--threads", default_threads(), 1, kMaxThreads));
  o.asterix = a.get("--asterix");
  o.sensors_path = o.asterix.empty() ? a.get("--sensors") : a.get("--sites");
  o.plots_path = o.asterix.empty() ? a.get("--plots") : o.asterix;
  o.out = a.get("--out", "-");
  o.plots.gate_implausible = a.has("--gate-implausible");
  o.plots.threads = o.threads;
  if (a.has("--alignment")) o.alignment = parse_alignment_mode(a.get("--alignment"), "--alignment");
  o.windows = window_options(a, "--method", "--window-shard");
  if (a.has("--window-shard")) o.window_shard = parse_window_shard(a.get("--window-shard"), "--window-shard");
  o.window_parts = a.all("--window-part");
  if (o.window_shard && !o.window_parts.empty())
    throw InputError("", 0, "--window-part", "not with --window-shard: a block is solved, parts are merged");
  std::vector<std::string> inputs = {o.sensors_path, o.plots_path};
  inputs.insert(inputs.end(), o.window_parts.begin(), o.window_parts.end());
  if (a.has("--estimate-file")) inputs.push_back(a.get("--estimate-file"));
  check_output({o.out, "--out", OutputTarget::Kind::kFile, false, inputs, {}});
  return o;
}

// Warns about the plot rows no radar produces (the first few, then a count); RESULT.json counts
// them (implausible_rows).
void warn_implausible(const std::vector<ImplausibleRow>& rows, const std::string& file, bool gate) {
  constexpr std::size_t kShown = 10;
  for (std::size_t i = 0; i < rows.size() && i < kShown; ++i) {
    const ImplausibleRow& r = rows[i];
    std::cerr << "regbench: warning: " << file << ":" << r.line << ": field '" << r.field << "': value "
              << r.value << " " << r.reason << (r.gated ? " (row dropped)" : "") << "\n";
  }
  if (rows.size() > kShown)
    std::cerr << "regbench: warning: … and " << rows.size() - kShown << " more implausible values\n";
  if (!rows.empty() && !gate)
    std::cerr << "regbench: warning: no radar produces such rows; --gate-implausible drops them\n";
}

// The recorded data: read from SENSORS.json + PLOTS.csv, or imported from the recording in memory
// (sensors named by the sites file, plots by the recording).
RecordedData recorded_input(const Args& a, const SolveOptions& o, bool report) {
  if (o.asterix.empty()) return read_recorded(o.sensors_path, o.plots_path, o.plots);
  const asterix::ImportResult imported = import_asterix(a, {o.asterix}, report);
  return asterix::import_as_recorded(imported, o.sensors_path, o.plots_path, o.plots);
}

// The model check's fit per sensor in one line: χ² of its whitened raw-plot residuals over the value
// expected under the model, "(exceeds)" where above its threshold (RESULT.json model_check).
std::string model_check_line(const nlohmann::json& check) {
  std::string line = "fit at " + check.value("at", std::string("the estimate")) + ", chi-square / expected per sensor:";
  for (const auto& [id, s] : check.at("sensors").items()) {
    const double expected = s.value("expected", 0.0);
    line += " " + id + " " + short_number(expected > 0 ? nlohmann::json(s.value("chi_square", 0.0) / expected)
                                                       : nlohmann::json()) +
            (s.value("exceeds", false) ? " (exceeds)" : "");
  }
  return line;
}

// The answer in a few lines on standard error: per method its termination, the residual RMS after
// registration, evaluations and time (RESULT.json has everything). The residual RMS is taken on the
// aligned epochs, which a solve by raw-plot methods alone does not build: then the column is left
// out, and the model check's χ² per sensor says how well the answer fits instead.
void print_solve_table(const nlohmann::json& result) {
  const bool epochs = result.contains("residual_rms_before_m");
  std::vector<std::string> head = {"method", "termination"};
  if (epochs) head.push_back("residual RMS after (m)");
  head.insert(head.end(), {"evaluations", "time (s)"});
  std::vector<std::vector<std::string>> rows = {head};
  for (const auto& m : result.at("methods")) {
    std::vector<std::string> row = {m.value("method", std::string()), m.value("termination", std::string("failed"))};
    if (epochs) row.push_back(short_number(m.value("residual_rms_after_m", nlohmann::json())));
    row.insert(row.end(), {short_number(m.value("evaluations", nlohmann::json()), 6),
                           short_number(m.value("seconds", nlohmann::json()))});
    rows.push_back(row);
  }
  if (epochs)
    std::cerr << "residual RMS before registration: " << short_number(result["residual_rms_before_m"]) << " m\n";
  std::cerr << text_table(rows);
  if (result.contains("model_check") && !result["model_check"].value("sensors", nlohmann::json::object()).empty())
    std::cerr << model_check_line(result["model_check"]) << "\n";
  for (const char* degenerate : {"single_sensor", "nothing_estimated"})
    if (result.contains(degenerate))
      std::cerr << "regbench: " << result[degenerate].get<std::string>() << " (RESULT.json " << degenerate << ")\n";
  if (result.contains("model_check"))
    for (const auto& w : result["model_check"]["warnings"])
      std::cerr << "regbench: warning: " << w.get<std::string>() << " (RESULT.json model_check)\n";
}

Args parse_solve_args(int argc, char** argv) {
  std::vector<OptionDef> defs = {{"--sensors", true}, {"--plots", true}, {"--asterix", true},
                                 {"--method", true, true}, {"--options", true, true}, {"--out", true},
                                 {"--seed", true}, {"--max-evaluations", true}, {"--threads", true},
                                 {"--gate-implausible", false}, {"--alignment", true},
                                 {"--window", true}, {"--overlap", true}, {"--false-alarm", true},
                                 {"--window-shard", true}, {"--window-part", true, true}};
  for (const OptionDef& d : asterix_import_options()) defs.push_back(d);
  return parse_args(argc, argv, 2, defs);
}

// The data and the request of a parsed command line (the reading's warnings on standard error).
SolveInput solve_input(const Args& a, const SolveOptions& o, bool report) {
  std::vector<WindowPart> parts;  // read first: a bad part fails before a large recording is read
  for (const std::string& part : o.window_parts) parts.push_back(read_window_part(part));
  const auto start = std::chrono::steady_clock::now();
  RecordedData rec = recorded_input(a, o, report);
  SolveInput in{std::move(rec.dataset), {}};
  SolveRequest& r = in.request;
  r.methods = o.methods, r.max_evaluations = o.budget, r.seed = o.seed, r.threads = o.threads;
  r.sensors_file = o.sensors_path, r.plots_file = o.plots_path, r.implausible = rec.implausible;
  r.windows = o.windows;
  r.window_shard = o.window_shard;
  r.window_parts = std::move(parts);
  r.alignment.mode = o.alignment;
  r.alignment.short_track.reported = reported_velocities(rec.kinematics);
  r.read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return in;
}

}  // namespace

SolveInput solve_input(int argc, char** argv, bool report) {
  const Args a = parse_solve_args(argc, argv);
  return solve_input(a, solve_options(a), report);
}

int cmd_solve_with(int argc, char** argv, WindowExecutor* executor) {
  const Args a = parse_solve_args(argc, argv);
  if (a.help) {
    std::cout << kSolveHelp;
    return 0;
  }
  const SolveOptions o = solve_options(a);
  SolveInput in = solve_input(a, o, true);
  warn_implausible(in.request.implausible, o.plots_path, o.plots.gate_implausible);
  in.request.window_executor = executor;
  const SolveOutcome solved = solve_recorded(std::move(in.dataset), in.request);
  AtomicFile file(o.out);
  file.stream() << solved.result.dump(2) << "\n";
  file.commit();
  if (o.window_shard) {
    std::cerr << "regbench: wrote block " << o.window_shard->index << "/" << o.window_shard->count
              << " of the windows to " << o.out << "\n";
    return 0;
  }
  print_solve_table(solved.result);
  if (o.out != "-") std::cerr << "regbench: wrote " << o.out << "\n";
  return solved.any_ok ? 0 : 1;
}

int cmd_solve(int argc, char** argv) { return cmd_solve_with(argc, argv, nullptr); }

}  // namespace regbench::cli
