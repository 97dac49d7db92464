// Throughput of the ASTERIX import (bytes of recording per second, SetBytesProcessed): the ssr-3d
// preset with more targets (one in ten straight, the others turning, so that they stay in
// coverage) over an hour, simulated and encoded in memory as a GPS recording (no file).
//
//   BM_Decode   the streaming reader and decoder alone (the blocks go to a sink that drops them);
//   BM_Import   reader, decoder, import (heights, elevations, gate, duplicates) and PLOTS.csv
//               formatted (into a stream that only counts), one thread, from memory;
//   BM_ImportFile  what `regbench import asterix --threads T` does but the writing: the recording
//               read from a file (in the page cache) by import_asterix_files (with T >= 2 the
//               plots located on a second thread while the reports are imported), and PLOTS.csv
//               formatted.
// Counters: file_MB (the recording), plots (kept), MB (the recording's MB per second of real time),
// bytes_per_second.
//
//   build/bin/bench_asterix --benchmark_min_time=2 --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <streambuf>

#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/experiment/asterix_export.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::bench {
namespace {

using namespace regbench::scenarios;
using namespace regbench::scenarios::asterix;

struct Recording {
  std::vector<std::uint8_t> bytes;
  std::vector<RadarSite> sites;
};

const Recording& recording(int targets) {
  static std::map<int, Recording> cache;
  auto it = cache.find(targets);
  if (it != cache.end()) return it->second;
  ScenarioSpec spec = load_preset("ssr-3d");
  spec.duration_s = 3600.0;
  spec.targets.at(0).count = std::max(1, targets / 10);
  spec.targets.at(1).count = std::max(1, targets - targets / 10);
  validate_scenario(spec);
  const Simulation sim = simulate(spec, 1);
  const ExportResult ex = export_simulation(sim, spec, {});
  Recording r{make_gps(ex.blocks), ex.sites};
  return cache.emplace(targets, std::move(r)).first->second;
}

// Counts what is written and keeps nothing: the CSV's formatting without a file system.
class CountingBuf : public std::streambuf {
 public:
  std::streamsize written = 0;

 protected:
  std::streamsize xsputn(const char*, std::streamsize n) override {
    written += n;
    return n;
  }
  int_type overflow(int_type c) override {
    ++written;
    return c;
  }
};

void counters(benchmark::State& state, const Recording& r, std::size_t plots) {
  const double mb = static_cast<double>(r.bytes.size()) / 1e6;
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(r.bytes.size()));
  state.counters["file_MB"] = mb;
  state.counters["plots"] = static_cast<double>(plots);
  state.counters["MB"] = benchmark::Counter(mb, benchmark::Counter::kIsIterationInvariantRate);  // per second
}

// The recording as a file in the temporary directory (one per size, removed at exit).
const std::string& recording_file(int targets) {
  struct Files {
    std::map<int, std::string> paths;
    ~Files() {
      for (const auto& [t, p] : paths) std::filesystem::remove(p);
    }
  };
  static Files files;
  auto it = files.paths.find(targets);
  if (it != files.paths.end()) return it->second;
  const Recording& r = recording(targets);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("bench_asterix_" + std::to_string(::getpid()) + "_" + std::to_string(targets) + ".gps"))
                               .string();
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(r.bytes.data()),
                                             static_cast<std::streamsize>(r.bytes.size()));
  return files.paths.emplace(targets, path).first->second;
}

void BM_Decode(benchmark::State& state) {
  const Recording& r = recording(static_cast<int>(state.range(0)));
  long records = 0;
  for (auto _ : state) {
    records = 0;
    const FileContents fc = stream_bytes(r.bytes.data(), r.bytes.size(), "bench.gps", {},
                                         [&](const DecodedBlock& b) { records += b.records; });
    benchmark::DoNotOptimize(fc.stats.blocks);
  }
  counters(state, r, static_cast<std::size_t>(records));
}

void BM_Import(benchmark::State& state) {
  const Recording& r = recording(static_cast<int>(state.range(0)));
  std::size_t plots = 0;
  for (auto _ : state) {
    ReportImporter importer(r.sites, {});
    const FileContents fc = stream_bytes(r.bytes.data(), r.bytes.size(), "bench.gps", {},
                                         [&](const DecodedBlock& b) { importer.add(b); });
    const ImportResult result = importer.finish({fc});
    CountingBuf buf;
    std::ostream csv(&buf);
    write_import_plots_csv(result, csv);
    plots = result.dataset.plots.size();
    benchmark::DoNotOptimize(buf.written);
  }
  counters(state, r, plots);
}

void BM_ImportFile(benchmark::State& state) {
  const int targets = static_cast<int>(state.range(0));
  const Recording& r = recording(targets);
  const std::string& path = recording_file(targets);
  ImportOptions options;
  options.threads = static_cast<unsigned>(state.range(1));
  std::size_t plots = 0;
  for (auto _ : state) {
    const ImportResult result = import_asterix_files({path}, r.sites, {}, options);
    CountingBuf buf;
    std::ostream csv(&buf);
    write_import_plots_csv(result, csv);
    plots = result.dataset.plots.size();
    benchmark::DoNotOptimize(buf.written);
  }
  counters(state, r, plots);
}

BENCHMARK(BM_Decode)->ArgName("targets")->Arg(40)->Arg(400)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Import)->ArgName("targets")->Arg(40)->Arg(400)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ImportFile)
    ->ArgNames({"targets", "threads"})
    ->ArgsProduct({{40, 400}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace regbench::bench

BENCHMARK_MAIN();
