// regbench run / merge / plot.
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/ioh.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

namespace {

// Runs scripts/plot_run.py ARGS; returns 0, the script's exit status (2: bad input, its message on
// standard error), or 1 when the script or matplotlib is missing (said unless `quiet`).
int plot_run(const std::vector<std::string>& args, bool quiet) {
  const std::string script = script_directory() + "/plot_run.py";
  if (!std::filesystem::exists(script)) {
    if (!quiet) std::cerr << "regbench: no plots: " << script << " not found\n";
    return 1;
  }
  if (!have_matplotlib()) {
    if (!quiet) std::cerr << "regbench: no plots: /usr/bin/python3 with matplotlib not found\n";
    return 1;
  }
  const int status = run_python(script, args);
  if (status != 0 && status != 2) std::cerr << "regbench: the plot script failed (" << script << ")\n";
  return status < 0 ? 1 : status;
}

// The run in a few lines on standard error, from summary.json: per method at one grid point (the
// only one, else the middle one, said so) the median normalised error on the observable subspace
// (bound σ units: 1 = efficient), the failed share, the most frequent termination, median time.
void print_run_table(const std::string& dir) {
  const std::string path = dir + "/summary.json";
  if (!std::filesystem::exists(path)) return;
  const nlohmann::json s = read_json_file(path);
  const auto& grid = s.at("grid_points");
  if (grid.empty()) return;
  const auto& g = grid[grid.size() / 2];
  if (grid.size() > 1)
    std::cerr << "grid point " << g.at("index") << " of " << grid.size() << " (" << g.value("label", std::string())
              << "); every point in " << dir << "/summary.md\n";
  std::vector<std::vector<std::string>> rows = {
      {"method", "median error (bound σ)", "failed", "termination (most frequent)", "median time (s)"}};
  for (const auto& m : g.at("methods")) {
    std::string term = "–";
    long most = 0;
    for (const auto& [name, count] : m.at("termination").items())
      if (count.get<long>() > most) {
        most = count.get<long>();
        term = name + " " + std::to_string(most) + "/" + std::to_string(m.at("trials").get<long>());
      }
    const nlohmann::json& f = m.at("failure_rate");
    rows.push_back({m.at("method").get<std::string>(), short_number(m.at("obs_norm_error_median")),
                    f.is_number() ? short_number(100 * f.get<double>()) + " %" : "–", term,
                    short_number(m.at("runtime_s").at("median"))});
  }
  std::cerr << text_table(rows);
}

void report_ioh_left_out(const IohSummary& ioh) {
  for (const auto& [method, why] : ioh.left_out)
    std::cerr << "regbench: IOHprofiler files: " << method << " left out: " << why << "\n";
}

}  // namespace

int cmd_run(int argc, char** argv) { return cmd_run_with(argc, argv, nullptr); }

int cmd_run_with(int argc, char** argv, JobExecutor* executor) {
  const Args a = parse_run_args(argc, argv);
  if (a.help) {
    std::cout <<
        "usage: regbench run SCENARIO [--methods a,b,...] [--trials N] [--seed S] [--threads T]\n"
        "                    [--shard K/N] [--resume] [--force] [--out DIR] [--max-evaluations E]\n"
        "                    [--progress|--no-progress] [--no-plots] [--max-plots P] [--ioh DIR]\n"
        "                    [--window W [--overlap O] [--false-alarm A]] [--verbose]\n\n"
        "SCENARIO is a scenario JSON file or the name of a preset (scenarios/presets/*.json).\n"
        "Runs trials x methods x grid points (the scenario's sweep). Trial t of grid point g has the seed\n"
        "derive_seed(S, g, t): results do not depend on --threads or --shard.\n\n"
        "  --methods LIST       comma-separated method names, or 'all' (default: the scenario's\n"
        "                       run.methods, else all registered methods)\n"
        "  --trials N           trials per grid point (default: run.trials, else 20)\n"
        "  --seed S             base seed (default: run.seed, else 1)\n"
        "  --max-evaluations E  objective evaluations per method and trial (default: run.max_evaluations,\n"
        "                       else 10000 = the paper's 50 x 200)\n"
        "  --threads T          worker threads over trials (default: the number of cores)\n"
        "  --shard K/N          run only the jobs j with j % N == K-1 (j = grid point x trials + trial);\n"
        "                       join the shards' directories with regbench merge\n"
        "  --out DIR            output directory (default runs/<scenario name>)\n"
        "  --resume             continue an interrupted run in DIR (or add trials to a finished one)\n"
        "  --force              replace a run already in DIR\n"
        "  --no-plots           do not call scripts/plot_run.py at the end\n"
        "  --ioh DIR            also write the run as IOHprofiler files for IOHanalyzer (one algorithm\n"
        "                       per method, one function per grid point, raw_y = the anytime error in\n"
        "                       CRLB sigma units); with --shard, export the merged run instead\n"
        "  --max-plots P        refuse a scenario whose trials would hold more than P plots or scans\n"
        "                       (default 1e7; the size is estimated before anything is allocated)\n"
        "  --window W           also register every trial window by window with each method (as solve\n"
        "                       --window; --overlap O, --false-alarm A), trials.csv gaining the window\n"
        "                       tests' columns (window_varying, window_change_detected, ...), so that\n"
        "                       their rates can be swept (default: the scenario's run.window)\n\n"
        "Interrupted (Ctrl-C), a run keeps the trials finished so far and says how to resume.\n"
        "--resume with fewer --trials than the directory holds is refused (the summary would mix them).\n\n"
        "Files: run.json; trials.partial.csv + trace.partial.csv (the journal, appended and flushed as\n"
        "each trial finishes; kept when interrupted, read by --resume); at the end trials.csv, trace.csv,\n"
        "summary.json, summary.md (each written atomically) and plots.\n";
    return 0;
  }
  RunConfig c = run_config_from(a);
  c.executor = executor;
  static std::atomic<long> jobs_done{0};
  c.jobs_done = &jobs_done;
  std::string again = "regbench run " + shell_quote(c.scenario_source) + " --out " + shell_quote(c.out_dir) + " --resume";
  for (const char* opt : {"--methods", "--trials", "--seed", "--max-evaluations", "--shard", "--max-plots", "--window",
                          "--overlap", "--false-alarm"})
    if (a.has(opt)) again += std::string(" ") + opt + " " + shell_quote(a.get(opt));
  set_interrupt_note("regbench: interrupted: ", &jobs_done,
                     " trials of this shard are kept in " + c.out_dir +
                         "/trials.partial.csv (the journal); continue with:\n  " + again);
  if (a.has("--ioh") && c.shard_count == 1) check_ioh_destination(a.get("--ioh"), c.overwrite, {c.out_dir});
  const RunStats s = run_monte_carlo(c);
  std::cerr << "regbench: " << s.jobs_run << " trials run";
  if (s.jobs_skipped) std::cerr << ", " << s.jobs_skipped << " already done";
  std::cerr << " (shard " << c.shard_index << "/" << c.shard_count << ", " << c.methods.size()
            << " methods, " << s.failures << " failed method runs) in " << s.seconds << " s -> "
            << c.out_dir << "\n";
  if (c.shard_count == 1) print_run_table(c.out_dir);
  if (a.has("--ioh") && c.shard_count == 1) {
    const IohSummary ioh = write_ioh(c.out_dir, a.get("--ioh"), c.overwrite);
    std::cerr << "regbench: IOHprofiler files of " << ioh.algorithms << " methods x " << ioh.functions
              << " grid points (" << ioh.runs << " runs";
    if (ioh.skipped_runs) std::cerr << ", " << ioh.skipped_runs << " failed runs left out";
    std::cerr << ") -> " << a.get("--ioh") << "\n";
    report_ioh_left_out(ioh);
  }
  if (!a.has("--no-plots") && c.shard_count == 1) plot_run({c.out_dir}, false);
  return 0;
}

RunConfig run_config_from(const Args& a) {
  if (a.positional.size() != 1)
    throw InputError("", 0, "SCENARIO", "give exactly one scenario file or preset name (see --help)");
  RunConfig c;
  c.scenario_source = a.positional[0];
  c.spec = resolve_scenario(a.positional[0]);
  apply_run_section(c);
  if (c.methods.empty()) c.methods = all_methods();
  if (a.has("--methods")) {
    c.methods = parse_method_list(a.get("--methods"), "--methods");
    require_distinct_methods(c.methods, "--methods");
  }
  c.trials = static_cast<int>(a.integer("--trials", c.trials, 1, kMaxTrials));
  require_job_count(grid_size(c.spec), c.trials, "--trials");  // run.trials is checked with its file
  c.seed = a.unsigned_integer("--seed", c.seed);
  c.max_evaluations = a.integer("--max-evaluations", c.max_evaluations, 1, kMaxEvaluations);
  c.threads = static_cast<int>(a.integer("--threads", default_threads(), 1, kMaxThreads));
  if (a.has("--shard")) parse_shard(a.get("--shard"), c.shard_index, c.shard_count);
  c.resume = a.has("--resume");
  c.overwrite = a.has("--force");
  c.out_dir = a.get("--out", "runs/" + (c.spec.name.empty() ? std::string("run") : c.spec.name));
  c.progress = a.has("--progress") ? 1 : a.has("--no-progress") ? 0 : -1;
  c.max_plots = max_plots_option(a);
  if (auto w = window_options(a, "--methods", "")) c.window = w;  // else the scenario's run.window, if any
  return c;
}

Args parse_run_args(int argc, char** argv) {
  return parse_args(argc, argv, 2,
                    {{"--methods", true}, {"--trials", true}, {"--seed", true},
                     {"--threads", true}, {"--shard", true}, {"--resume", false},
                     {"--force", false}, {"--out", true}, {"--max-evaluations", true},
                     {"--progress", false}, {"--no-progress", false}, {"--no-plots", false},
                     {"--max-plots", true}, {"--ioh", true}, {"--window", true}, {"--overlap", true},
                     {"--false-alarm", true}});
}

int cmd_merge(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2, {{"--no-plots", false}, {"--ioh", true}, {"--force", false}});
  if (a.help) {
    std::cout << "usage: regbench merge OUT_DIR RUN_DIR... [--force] [--no-plots] [--ioh DIR]\n\n"
                 "Joins finished run directories of one experiment (the shards of a --shard K/N run, or\n"
                 "runs of disjoint trials) into OUT_DIR: rows are unioned, sorted, and the summary is\n"
                 "recomputed. Refuses directories of different experiments, a trial two directories hold\n"
                 "with other results (timing columns aside), an OUT_DIR that already holds a run (unless\n"
                 "--force) and an OUT_DIR that is one of the RUN_DIRs.\n";
    return 0;
  }
  if (a.positional.size() < 2) throw InputError("", 0, "merge", "give OUT_DIR and at least one RUN_DIR");
  const std::vector<std::string> dirs(a.positional.begin() + 1, a.positional.end());
  set_interrupt_note("regbench: interrupted; " + a.positional[0] +
                     " may hold some of the merged files: run the merge again with --force");
  if (a.has("--ioh")) {
    std::vector<std::string> keep = dirs;
    keep.push_back(a.positional[0]);
    check_ioh_destination(a.get("--ioh"), a.has("--force"), keep);
  }
  const long missing = merge_runs(a.positional[0], dirs, a.has("--force"));
  if (missing > 0)
    std::cerr << "regbench: warning: " << missing << " trials are in none of the directories\n";
  std::cerr << "regbench: merged " << dirs.size() << " directories -> " << a.positional[0] << "\n";
  if (a.has("--ioh")) {
    const IohSummary ioh = write_ioh(a.positional[0], a.get("--ioh"), a.has("--force"));
    std::cerr << "regbench: IOHprofiler files (" << ioh.runs << " runs) -> " << a.get("--ioh") << "\n";
    report_ioh_left_out(ioh);
  }
  if (!a.has("--no-plots")) plot_run({a.positional[0]}, true);
  return 0;
}

int cmd_plot(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2, {{"--grid-point", true}, {"--format", true}});
  if (a.help || a.positional.size() != 1) {
    std::cout << "usage: regbench plot RUN_DIR [--grid-point G] [--format png,pdf]\n\n"
                 "Draws the figures of a finished run (from summary.json; trace.csv for the ERT and ECDF\n"
                 "figures) into RUN_DIR with scripts/plot_run.py (/usr/bin/python3 and matplotlib):\n"
                 "rmse_vs_<component> (a sweep; a panel per value of the other sweep axes) or bias_rmse,\n"
                 "efficiency, runtime, anytime, ert, ecdf; each as PNG and PDF. `run` and `merge` draw\n"
                 "them at the end; this redraws them, e.g. for another grid point.\n\n"
                 "  --grid-point G   the grid point of the one-point figures (runtime, anytime, ERT, ECDF;\n"
                 "                   default the middle one); every such figure names the point it shows\n"
                 "  --format LIST    comma-separated png, pdf, svg (default png,pdf)\n";
    return a.help ? 0 : 2;
  }
  const std::string dir = a.positional[0];
  if (!std::filesystem::is_regular_file(std::filesystem::path(dir) / "summary.json"))
    throw InputError((std::filesystem::path(dir) / "summary.json").string(), 0, "RUN_DIR",
                     "missing: not a finished run directory");
  std::vector<std::string> args = {dir};
  for (const char* opt : {"--grid-point", "--format"})
    if (a.has(opt)) {
      args.push_back(opt);
      args.push_back(a.get(opt));
    }
  const int status = plot_run(args, false);
  if (status == 0) std::cerr << "regbench: figures -> " << dir << "\n";
  return status;
}

}  // namespace regbench::cli
