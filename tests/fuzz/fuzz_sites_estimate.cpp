// libFuzzer target: the two files an import reads beside its recording, on their values.
//  - SITES.json (read_sites_json: `import asterix --sites`, `solve --asterix --sites`, MPI, Python):
//    accepted or an InputError; what it accepts is written back by sites_to_json and read again
//    to the same sites, and a fixed recording imported with those sites gives either an
//    InputError or recorded data that its own readers accept (SENSORS.json and PLOTS.csv read
//    back through `regbench solve`'s parsers and checks).
//  - ESTIMATE.json (apply_estimate_file: `--estimate-file`) and the --estimate SENSOR=COMPONENT,...
//    option, on the same bytes, applied to the sensors of that recording's import: accepted or an
//    InputError; what they accept is a SENSORS.json its reader accepts, and estimate_template of
//    it, applied to the import's sensors again, estimates the same components within the same
//    bounds (the template `simulate --asterix` writes is the file's own round trip).
// The recording is ssr-3d (four Mode S radars, WGS-84) cut to two minutes, simulated once and
// exported as ASTERIX (export_simulation), so that the fuzzer varies the sites, not the reports.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "regbench/scenarios/experiment/asterix_export.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/io/estimated_components.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace {

using namespace regbench;
using namespace regbench::scenarios;

using fuzz::finding;

struct Recording {
  asterix::FileContents file;
  std::vector<asterix::RadarSite> sites;
  Dataset imported;  // the import with the export's own sites
};

const Recording& recording() {
  static const Recording r = [] {
    ScenarioSpec spec = load_preset("ssr-3d");
    spec.duration_s = 120.0;
    const Simulation sim = simulate(spec, 1);
    const asterix::ExportResult exported = asterix::export_simulation(sim, spec, {});
    asterix::Bytes bytes;
    for (const asterix::Bytes& b : exported.blocks) bytes.insert(bytes.end(), b.begin(), b.end());
    asterix::ReadOptions read;
    read.container = asterix::Container::kRaw;
    Recording out{asterix::decode_bytes(bytes, "ssr-3d.ast", read), exported.sites, {}};
    asterix::ImportOptions options;
    options.threads = 1;
    out.imported = asterix::import_reports({out.file}, out.sites, options).dataset;
    if (out.imported.sensors.size() < 2 || out.imported.plots.empty()) finding("the fixed recording imports nothing");
    return out;
  }();
  return r;
}

bool same_site(const asterix::RadarSite& a, const asterix::RadarSite& b) {
  return a.id == b.id && a.sac == b.sac && a.sic == b.sic && a.lat_deg == b.lat_deg && a.lon_deg == b.lon_deg &&
         a.ground_height_m == b.ground_height_m && a.antenna_height_m == b.antenna_height_m &&
         a.rotation_period_s == b.rotation_period_s && a.type == b.type;
}

void check_sites(const std::string& path) {
  const std::vector<asterix::RadarSite> sites = asterix::read_sites_json(path);
  std::vector<asterix::RadarSite> again;
  try {
    again = asterix::parse_sites_json(asterix::sites_to_json(sites, "fuzz"), "written back");
  } catch (const InputError& e) {
    finding(std::string("sites written back are refused: ") + e.what());
  }
  if (again.size() != sites.size()) finding("sites written back read as another number of sites");
  for (std::size_t k = 0; k < sites.size(); ++k)
    if (!same_site(sites[k], again[k])) finding("site " + sites[k].id + " reads back different");
  asterix::ImportOptions options;
  options.threads = 1;
  const asterix::ImportResult imported = asterix::import_reports({recording().file}, sites, options);
  if (imported.dataset.plots.empty()) return;  // `regbench import` refuses to write that
  try {
    (void)asterix::import_as_recorded(imported, "SENSORS.json", "PLOTS.csv");
  } catch (const InputError& e) {
    finding(std::string("the import with these sites kept what its own reader refuses: ") + e.what());
  }
}

// What `sensors` estimate, within which bounds, must read back from SENSORS.json and from the
// ESTIMATE.json template of them.
void check_estimated(const std::vector<Sensor>& sensors) {
  Dataset d = recording().imported;
  d.sensors = sensors;
  try {
    (void)parse_sensors_json(sensors_to_json(d), "SENSORS.json");
  } catch (const InputError& e) {
    finding(std::string("estimated components its own SENSORS.json reader refuses: ") + e.what());
  }
  std::vector<Sensor> again = recording().imported.sensors;
  const std::string path = fuzz::write_scratch("TEMPLATE.json", estimate_template(sensors, "fuzz").dump());
  try {
    apply_estimate_file(path, again, d.dimension);
  } catch (const InputError& e) {
    finding(std::string("the ESTIMATE.json template of accepted components is refused: ") + e.what());
  }
  for (std::size_t s = 0; s < sensors.size(); ++s)
    for (BiasComponent c : kAllBiasComponents) {
      if (sensors[s].is_free(c) != again[s].is_free(c))
        finding("the template of sensor " + sensors[s].id + " estimates other components");
      if (sensors[s].is_free(c) && (sensors[s].bound(c).lower != again[s].bound(c).lower ||
                                    sensors[s].bound(c).upper != again[s].bound(c).upper))
        finding("the template of sensor " + sensors[s].id + " has other bounds");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_scratch("INPUT.json", data, size);
  (void)recording();
  fuzz::expect_success_or_input_error([&] { check_sites(path); });
  fuzz::expect_success_or_input_error([&] {
    std::vector<Sensor> sensors = recording().imported.sensors;
    apply_estimate_file(path, sensors, recording().imported.dimension);
    check_estimated(sensors);
  });
  fuzz::expect_success_or_input_error([&] {
    std::vector<Sensor> sensors = recording().imported.sensors;
    apply_estimate_option(std::string(reinterpret_cast<const char*>(data), size), sensors,
                          recording().imported.dimension);
    check_estimated(sensors);
  });
  return 0;
}
