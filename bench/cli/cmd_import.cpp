// regbench import asterix: ASTERIX recordings (raw blocks, pcap, GPS recorder) → SENSORS.json,
// PLOTS.csv and IMPORT.json (what was read, kept and why not). Nothing is written when a file
// does not decode (exit 2), unless --skip-bad-blocks.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/experiment/asterix_export.hpp"
#include "regbench/scenarios/io/estimated_components.hpp"
#include "regbench/scenarios/io/input_files.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/output_paths.hpp"

namespace regbench::cli {

using namespace regbench::scenarios::asterix;

namespace {

// A number option inside its plausible range (core/plausible.hpp): for a σ or a site's height the
// range of the SENSORS.json field it becomes.
double number_option_in(const Args& a, const std::string& name, double fallback, const plausible::Range& range) {
  const double v = a.number(name, fallback);
  plausible::require(v, range, name);
  return v;
}

void print_help() {
  std::cout <<
      "usage: regbench import asterix FILE... --sites SITES.json --out DIR [--force]\n"
      "         [--container auto|raw|pcap|gps] [--skip-bad-blocks] [--progress]\n"
      "         [--sigma-range-m 50] [--sigma-azimuth-deg 0.05] [--sigma-elevation-deg 0.1]\n"
      "         [--gate-speed-mps 400] [--gate-distance-m 3000] [--gate-window-s 60]\n"
      "         [--height-window-s 30] [--geoid-m 0] [--qnh-hpa 1013.25] [--isa-deviation-k 0]\n"
      "         [--sigma-height-m 25] [--derive-elevation] [--threads N]\n"
      "         [--estimate-file ESTIMATE.json] [--estimate SENSOR=COMPONENT,...]...\n\n"
      "Decodes ASTERIX CAT048 (+ CAT034 north markers, CAT021 ADS-B; CAT001/002 are decoded and\n"
      "counted) and writes DIR/SENSORS.json and DIR/PLOTS.csv in the formats `regbench solve`\n"
      "reads (WGS-84, 3-D), and DIR/IMPORT.json: what was read, kept and why not. DIR must be new\n"
      "or empty unless --force (which replaces those three files).\n"
      "Sensor id = the site's id (SAC/SIC looked up in SITES.json); radars without a site are left\n"
      "out with a warning. Target = Mode S address (6 hex digits), else A<Mode 3/A>/T<track>@<site>.\n"
      "Radars measure range, azimuth and height (range_azimuth_height): the height is the flight\n"
      "level (its ISA pressure, as a height in the ISA with sea-level pressure qnh-hpa and\n"
      "temperatures offset by isa-deviation-k, + geoid-m) with sigma-height-m; --derive-elevation instead derives an elevation\n"
      "from it (not estimated, sigma-elevation-deg). ADS-B becomes a reference sensor. A plot inconsistent with most of its aircraft's other plots within the\n"
      "gate window (distance > speed * dt + distance allowance) is rejected and counted.\n"
      "A truncated or corrupt block is an error naming the file and byte offset; --skip-bad-blocks\n"
      "skips such blocks and counts them. See scenarios/FORMAT.md.\n"
      "Each radar estimates range and azimuth unless told otherwise: --estimate-file FILE takes the\n"
      "estimated components (and bounds) per sensor id from an ESTIMATE.json (`regbench simulate\n"
      "--asterix` writes one), then each --estimate B=range,azimuth,range_gain replaces one sensor's\n"
      "list (components: range, azimuth, range_gain, time; elevation only with --derive-elevation).\n"
      "The files are read in chunks, decoded block by block; on a terminal (or with --progress) the\n"
      "bytes read and the rate are shown on standard error while a file takes longer than a second.\n"
      "With two or more threads (default: every core) the plots' geometry is computed on a second\n"
      "thread while the reports are read, decoded and imported on the first, and the later passes\n"
      "and the writing run on two; the files written are the same for any --threads.\n"
      "`regbench solve --asterix FILE --sites SITES.json` takes the same options and solves the\n"
      "import without writing it.\n";
}

// Bytes read of each file, of its length, and the rate, once a second on standard error: on a
// terminal one line rewritten and erased at the end, else (--progress into a file) a line each time.
class Progress {
 public:
  explicit Progress(bool on) : on_(on), tty_(::isatty(2) != 0) {}
  ~Progress() {
    if (shown_ && tty_) std::cerr << "\r\033[K" << std::flush;
  }
  void operator()(const std::string& file, long done, long total) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    if (file != file_) {  // a new file: its own second before the first line, its own rate
      file_ = file;
      start_ = last_ = now;
    }
    if (now - last_ < std::chrono::seconds(1)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double mb = static_cast<double>(done) / 1e6, total_mb = static_cast<double>(total) / 1e6;
    char line[256];
    std::snprintf(line, sizeof line, "regbench: %s: %.1f of %.1f MB (%.0f%%), %.1f MB/s", file_.c_str(), mb, total_mb,
                  total > 0 ? 100.0 * mb / total_mb : 100.0, s > 0 ? mb / s : 0.0);
    std::cerr << (tty_ ? "\r" : "") << line << (tty_ ? "\033[K" : "\n") << std::flush;
    shown_ = true;
  }

 private:
  bool on_, tty_;
  std::string file_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

ImportOptions import_options(const Args& a) {
  ImportOptions io;
  io.sigma_range_m = number_option_in(a, "--sigma-range-m", io.sigma_range_m, plausible::kSigmaRange);
  io.sigma_azimuth_deg = number_option_in(a, "--sigma-azimuth-deg", io.sigma_azimuth_deg, plausible::kSigmaAngle);
  io.sigma_elevation_deg = number_option_in(a, "--sigma-elevation-deg", io.sigma_elevation_deg, plausible::kSigmaAngle);
  io.gate_speed_mps = number_option_in(a, "--gate-speed-mps", io.gate_speed_mps, plausible::kGroundSpeed);
  io.gate_distance_m = number_option_in(a, "--gate-distance-m", io.gate_distance_m, plausible::kGateDistance);
  io.gate_window_s = number_option_in(a, "--gate-window-s", io.gate_window_s, plausible::kImportWindow);
  io.height_window_s = number_option_in(a, "--height-window-s", io.height_window_s, plausible::kImportWindow);
  io.geoid_m = number_option_in(a, "--geoid-m", io.geoid_m, plausible::kGeoidHeight);
  io.sigma_height_m = number_option_in(a, "--sigma-height-m", io.sigma_height_m, plausible::kSigmaHeight);
  io.qnh_hpa = number_option_in(a, "--qnh-hpa", io.qnh_hpa, plausible::kSeaLevelPressure);
  io.isa_deviation_k = number_option_in(a, "--isa-deviation-k", io.isa_deviation_k, plausible::kIsaDeviation);
  io.derive_elevation = a.has("--derive-elevation");
  // solve's --threads, or import's own: the import's threads (the result does not depend on them).
  if (a.has("--threads")) io.threads = static_cast<unsigned>(a.integer("--threads", 1, 1, 4096));
  return io;
}

void print_import_summary(const ImportResult& r) {
  for (const std::string& w : r.warnings) std::cerr << "regbench: warning: " << w << "\n";
  for (const auto& f : r.summary["files"]) {
    const long bad = f["bad_blocks_skipped"].get<long>();
    std::cerr << "regbench: " << f["file"].get<std::string>() << ": " << f["container"].get<std::string>() << ", "
              << f["blocks"] << " blocks"
              << (bad ? ", " + std::to_string(bad) + " bad blocks skipped (" + f["bytes_skipped"].dump() + " bytes)"
                      : std::string())
              << "\n";
  }
  const auto& s = r.summary;
  std::cerr << "regbench: " << s["reports"]["cat048"] << " CAT048, " << s["reports"]["cat021"] << " CAT021, "
            << s["reports"]["cat034"] << " CAT034 reports; kept " << s["kept_plots"] << " plots of "
            << s["targets"] << " targets on " << r.dataset.sensors.size() << " sensors ("
            << s["mode_s_addresses_seen_by_two_or_more_radars"] << " addresses seen by two or more radars); gate rejected "
            << s["gate"]["rejected"] << "\n";
  for (const auto& [why, n] : s["left_out"].items()) std::cerr << "regbench:   left out " << n << ": " << why << "\n";
}

// What the import's sensors estimate, on one line: "A, C, D: range, azimuth; B: range, azimuth,
// range_gain" (reference sensors estimate nothing). Without --estimate-file or --estimate it also
// says that this is the import's default, so that a range gain or clock offset the recording's
// radars have is not left out unnoticed (the model check of `solve` would then warn).
void print_estimated_components(const std::vector<Sensor>& sensors, bool defaulted) {
  std::vector<std::pair<std::string, std::string>> groups;  // (components, sensor ids) in first-seen order
  for (const Sensor& s : sensors) {
    if (s.reference) continue;
    std::string components;
    for (BiasComponent c : kAllBiasComponents)
      if (s.is_free(c)) components += (components.empty() ? "" : ", ") + std::string(component_name(c));
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == components; });
    if (it == groups.end())
      groups.push_back({components, s.id});
    else
      it->second += ", " + s.id;
  }
  std::string line;
  for (const auto& [components, ids] : groups)
    line += (line.empty() ? "" : "; ") + ids + ": " + (components.empty() ? "nothing" : components);
  std::cerr << "regbench: estimated per sensor: " << line
            << (defaulted ? " (the import's default; a range gain or clock offset needs --estimate-file or "
                            "--estimate SENSOR=COMPONENT,...)"
                          : "")
            << "\n";
}

}  // namespace

std::vector<OptionDef> asterix_import_options() {
  return {{"--sites", true}, {"--container", true}, {"--skip-bad-blocks", false}, {"--progress", false},
          {"--sigma-range-m", true}, {"--sigma-azimuth-deg", true}, {"--sigma-elevation-deg", true},
          {"--gate-speed-mps", true}, {"--gate-distance-m", true}, {"--gate-window-s", true},
          {"--height-window-s", true}, {"--geoid-m", true}, {"--sigma-height-m", true},
          {"--qnh-hpa", true}, {"--isa-deviation-k", true}, {"--derive-elevation", false},
          {"--estimate-file", true}, {"--estimate", true, true}};
}

ImportResult import_asterix(const Args& a, const std::vector<std::string>& files, bool report) {
  if (!a.has("--sites")) throw InputError("", 0, "--sites", "missing");
  ReadOptions ro;
  ro.container = parse_container(a.get("--container", "auto"), "--container");
  ro.skip_bad_blocks = a.has("--skip-bad-blocks");
  const ImportOptions io = import_options(a);
  for (const std::string& f : files) scenarios::require_input_file(f);
  if (a.has("--estimate-file")) scenarios::require_input_file(a.get("--estimate-file"));
  const std::vector<RadarSite> sites = read_sites_json(a.get("--sites"));
  Progress progress(report && (a.has("--progress") || ::isatty(2)));
  ro.progress = [&](const std::string& file, long done, long total) { progress(file, done, total); };
  ImportResult r = import_asterix_files(files, sites, ro, io);
  if (r.dataset.plots.empty()) throw InputError(files.at(0), 0, "", "no plot could be imported (see the reasons above)");
  std::vector<scenarios::GivenBound> bounds_given;
  if (a.has("--estimate-file"))
    bounds_given = scenarios::apply_estimate_file(a.get("--estimate-file"), r.dataset.sensors, r.dataset.dimension);
  scenarios::apply_estimate_options(a.all("--estimate"), r.dataset.sensors, r.dataset.dimension, bounds_given);
  if (report) {
    print_import_summary(r);
    print_estimated_components(r.dataset.sensors, !a.has("--estimate-file") && a.all("--estimate").empty());
  }
  return r;
}

int cmd_import(int argc, char** argv) {
  std::vector<OptionDef> defs = asterix_import_options();
  defs.push_back({"--out", true});
  defs.push_back({"--force", false});
  defs.push_back({"--threads", true});
  const Args a = parse_args(argc, argv, 2, defs);
  if (a.help) {
    print_help();
    return 0;
  }
  if (a.positional.empty() || a.positional[0] != "asterix")
    throw InputError("", 0, "FORMAT", "the only import format is 'asterix' (regbench import asterix FILE...)");
  if (a.positional.size() < 2) throw InputError("", 0, "FILE", "give at least one ASTERIX file");
  if (!a.has("--sites")) throw InputError("", 0, "--sites", "missing");
  if (!a.has("--out")) throw InputError("", 0, "--out", "missing");
  const std::string dir = a.get("--out");
  const std::vector<std::string> files(a.positional.begin() + 1, a.positional.end());
  std::vector<std::string> inputs = files;
  inputs.push_back(a.get("--sites"));
  if (a.has("--estimate-file")) inputs.push_back(a.get("--estimate-file"));
  // DIR new or empty unless --force, and none of its three files an input or a directory.
  const std::vector<std::string> written = {"SENSORS.json", "PLOTS.csv", "IMPORT.json"};
  scenarios::check_output({dir, "--out", scenarios::OutputTarget::Kind::kDirectory, a.has("--force"), inputs, written});
  for (const std::string& name : written)
    scenarios::check_output({dir + "/" + name, "--out", scenarios::OutputTarget::Kind::kFile, false, inputs, {}});
  const ImportResult r = import_asterix(a, files);
  write_import(r, dir, import_options(a).threads);
  std::cerr << "regbench: wrote " << dir << "/SENSORS.json, PLOTS.csv, IMPORT.json\n";
  return 0;
}

void write_simulation_asterix(const Args& a, const scenarios::Simulation& sim, const scenarios::ScenarioSpec& spec,
                              const std::string& dir) {
  ExportOptions eo;
  eo.base_time_of_day_s = a.number("--time-of-day", 0.0);
  if (!(eo.base_time_of_day_s >= 0.0 && eo.base_time_of_day_s < 86400.0))
    throw InputError("", 0, "--time-of-day", "must lie in [0, 86400) s, not " + plausible::number_text(eo.base_time_of_day_s));
  const Container c = parse_container(a.get("--asterix-container", "raw"), "--asterix-container");
  if (c == Container::kAuto)  // a reader's choice: a recording is written in one container
    throw InputError("", 0, "--asterix-container", "must be raw, pcap or gps (got 'auto')");
  const ExportResult ex = export_simulation(sim, spec, eo);
  std::vector<std::uint8_t> bytes;
  if (c == Container::kPcap) {
    bytes = make_pcap(ex.blocks, 8600);
  } else if (c == Container::kGps) {
    bytes = make_gps(ex.blocks);
  } else {
    for (const auto& b : ex.blocks) bytes.insert(bytes.end(), b.begin(), b.end());
  }
  const std::string path = a.get("--asterix");
  scenarios::write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
  scenarios::write_file_atomically(
      dir + "/SITES.json",
      sites_to_json(ex.sites, "sites of simulated scenario '" + spec.name + "' (regbench simulate --asterix)").dump(1) + "\n");
  scenarios::write_file_atomically(
      dir + "/ESTIMATE.json",
      scenarios::estimate_template(sim.dataset.sensors,
                                   "what scenario '" + spec.name + "' estimates, for `regbench import asterix " + path +
                                       " --sites " + dir + "/SITES.json --estimate-file " + dir + "/ESTIMATE.json`")
              .dump(1) + "\n");
  std::cerr << "regbench: wrote " << path << " (" << container_name(c) << ": " << ex.cat048 << " CAT048, "
            << ex.cat034 << " CAT034, " << ex.cat021 << " CAT021 records; " << ex.not_encodable
            << " plots beyond the items' ranges not encoded), " << dir << "/SITES.json and " << dir
            << "/ESTIMATE.json\n";
}

}  // namespace regbench::cli
