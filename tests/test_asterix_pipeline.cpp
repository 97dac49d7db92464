// The import's fast paths: the height radars' positions (HeightLocator) against the exact
// inversion; the pipelined import (reading and decoding on one thread, importing the reports on
// another) against the blocks imported one after the other, whatever the threads, with the errors
// of a truncated or corrupt file at their byte offsets; the progress callback; the command.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/geometry.hpp"
#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/experiment/asterix_export.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "support/cli_process.hpp"
#include "support/scratch.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using namespace regbench::scenarios::asterix;
namespace fs = std::filesystem;

namespace {

// The point's exact WGS-84 height, and its elevation seen from the site.
double exact_height(const Vec3& ecef) { return ecef_to_geodetic(ecef).height_m; }

}  // namespace

// Sites from the equator to high latitudes, ranges up to 250 NM, heights from below the site to
// FL 600: the position is at the height asked for (exact inversion) and on the line of the
// elevation given, which is elevation_for_height's to the accuracy of its own stopping rule.
TEST(AsterixPipeline, HeightLocatorMatchesTheExactInversion) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int located = 0;
  for (double lat : {0.0, 28.3, 40.5, -37.0, 63.9, 78.2}) {
    const Geodetic site{lat, -3.5 + 10.0 * u(rng), 50.0 + 1500.0 * u(rng)};
    const HeightLocator locator(site);
    const Vec3 o = geodetic_to_ecef(site);
    const Mat3 R = enu_to_ecef_rotation(site);
    for (int k = 0; k < 400; ++k) {
      const double range = 500.0 + 463000.0 * u(rng), az = 360.0 * u(rng), h = -200.0 + 18500.0 * u(rng);
      double e_fast = 0.0, e_exact = 0.0;
      Vec3 ecef;
      const bool fast = locator.locate(range, az, h, e_fast, ecef);
      const bool exact = elevation_for_height(site, range, az, h, e_exact);
      ASSERT_EQ(fast, exact) << lat << ' ' << range << ' ' << az << ' ' << h;
      if (!fast) continue;
      ++located;
      EXPECT_NEAR(exact_height(ecef), h, 1e-6);
      EXPECT_LT((ecef - (o + R * polar_to_enu(range, az, e_fast))).norm(), 1e-6);
      // elevation_for_height stops within 0.1 mm of the height, which moves by r cos φ per radian.
      EXPECT_NEAR((e_fast - e_exact) * M_PI / 180.0 * range * std::cos(e_fast * M_PI / 180.0), 0.0, 2e-4);
    }
  }
  EXPECT_GT(located, 2000);
}

// No elevation reaches a height beyond the site's ± range: refused as by the exact form.
TEST(AsterixPipeline, HeightLocatorRefusesUnreachableHeights) {
  const Geodetic site{40.5, -3.2, 700.0};
  const HeightLocator locator(site);
  double e = 0.0;
  Vec3 ecef;
  EXPECT_FALSE(locator.locate(1000.0, 10.0, 700.0 + 1500.0, e, ecef));
  EXPECT_FALSE(locator.locate(1000.0, 10.0, 700.0 - 1500.0, e, ecef));
  EXPECT_TRUE(locator.locate(1000.0, 10.0, 700.0 + 999.0, e, ecef));
  EXPECT_NEAR(e, 90.0, 3.0);
}

namespace {

using Bytes = std::vector<std::uint8_t>;

using TempDir = regbench::test_support::ScratchDir;

// A recording of several MB (many chunks read, many runs of plots for the second thread):
// ssr-3d with more targets over an hour, as the benchmark's, GPS or raw.
struct Recording {
  std::vector<Bytes> blocks;
  std::vector<RadarSite> sites;
};
const Recording& recording() {
  static const Recording r = [] {
    ScenarioSpec spec = load_preset("ssr-3d");
    spec.duration_s = 1800.0;
    spec.targets.at(0).count = 10;
    spec.targets.at(1).count = 90;
    validate_scenario(spec);
    const ExportResult ex = export_simulation(simulate(spec, 5), spec, {});
    return Recording{ex.blocks, ex.sites};
  }();
  return r;
}

Bytes raw_of(const std::vector<Bytes>& blocks) {
  Bytes raw;
  for (const Bytes& b : blocks) raw.insert(raw.end(), b.begin(), b.end());
  return raw;
}

// What an import gave: PLOTS.csv, SENSORS.json's dataset and IMPORT.json; or the error.
std::string outcome(const std::function<ImportResult()>& import) {
  try {
    const ImportResult r = import();
    std::ostringstream o;
    write_import_plots_csv(r, o);
    return o.str() + r.summary.dump() + "\n" + std::to_string(r.dataset.sensors.size());
  } catch (const InputError& e) {
    return std::string("error: ") + e.what();
  }
}

ImportOptions with_threads(unsigned n) {
  ImportOptions o;
  o.threads = n;
  return o;
}

}  // namespace

// Two files read in chunks, the plots located on a second thread while the reports are imported
// (in runs, as they come): the files written are those of every block imported in file order on
// one thread, for one thread or several, whatever the chunk size.
TEST(AsterixPipeline, PipelinedImportEqualsBlocksInFileOrder) {
  const TempDir dir("regbench_asterix_pipeline");
  const Recording& rec = recording();
  const std::size_t half = rec.blocks.size() / 2;
  const std::vector<Bytes> first(rec.blocks.begin(), rec.blocks.begin() + static_cast<long>(half)),
      second(rec.blocks.begin() + static_cast<long>(half), rec.blocks.end());
  const std::vector<std::string> paths = {dir.file("a.gps", make_gps(first)), dir.file("b.raw", raw_of(second))};
  // Many runs of plots for the second thread (the store's block boundaries: test_asterix.cpp's ScatteredFeed test).
  ASSERT_GT(fs::file_size(paths[0]) + fs::file_size(paths[1]), std::uintmax_t{2} << 20);
  for (bool derive : {false, true}) {  // the height radars' fast location, and the exact one
    ImportOptions io;
    io.derive_elevation = derive;
    io.threads = 1;
    const std::string expected = outcome([&] {
      return import_reports({read_asterix_file(paths[0], {}), read_asterix_file(paths[1], {})}, rec.sites, io);
    });
    ASSERT_EQ(expected.rfind("sensor,", 0), 0u) << expected.substr(0, 200);
    for (unsigned threads : {1u, 2u, 3u})
      for (std::size_t chunk : {std::size_t{4093}, std::size_t{1} << 20}) {
        ReadOptions ro;
        ro.chunk_bytes = chunk;
        io.threads = threads;
        EXPECT_EQ(outcome([&] { return import_asterix_files(paths, rec.sites, ro, io); }), expected)
            << threads << " threads, chunk " << chunk << ", derive " << derive;
      }
  }
}

// Errors through the pipelined path: a file cut inside a block far into it (after many batches),
// a corrupt block, each as the first or the second file: the error of the file decoded whole
// (its name, the byte offset), for any number of threads; with --skip-bad-blocks the same import.
TEST(AsterixPipeline, ErrorsAtTheirByteOffsetThroughThePipeline) {
  const TempDir dir("regbench_asterix_pipeline_errors");
  const Recording& rec = recording();
  const Bytes gps = make_gps(rec.blocks);
  const FileContents all = decode_bytes(gps, "whole", {});
  const DecodedBlock& late = all.blocks.at(all.blocks.size() - 3);
  const Bytes cut(gps.begin(), gps.begin() + static_cast<long>(late.offset + late.length / 2));
  std::size_t i = all.blocks.size() / 2;
  while (all.blocks.at(i).category != 48) ++i;
  const std::size_t at = all.blocks.at(i).offset;
  Bytes corrupt = gps;
  for (std::size_t k = 3; k < 7; ++k) corrupt[at + k] = 0x01;
  corrupt[at + 6] = 0x03;
  corrupt[at + 7] = 0x80;
  const std::string good = dir.file("good.gps", gps);
  for (const Bytes* file : {&cut, static_cast<const Bytes*>(&corrupt)}) {
    const Bytes& bytes = *file;
    const std::string path = dir.file("bad.gps", bytes);
    std::string whole_error;  // the file decoded whole: the first problem in file order
    try {
      decode_bytes(bytes, path, {});
    } catch (const InputError& e) {
      whole_error = e.what();
    }
    const std::size_t offset = file == &cut ? late.offset : at;  // the cut block's, the corrupt record's block
    ASSERT_NE(whole_error.find("byte offset"), std::string::npos) << whole_error;
    EXPECT_GE(std::stoul(whole_error.substr(whole_error.find("byte offset") + 12)), offset) << whole_error;
    EXPECT_LT(std::stoul(whole_error.substr(whole_error.find("byte offset") + 12)), offset + 65536) << whole_error;
    for (const std::vector<std::string>& paths : {std::vector<std::string>{path, good}, std::vector<std::string>{good, path}})
      for (bool skip : {false, true}) {
        ReadOptions ro;
        ro.skip_bad_blocks = skip;
        const std::string expected = outcome([&] { return import_asterix_files(paths, rec.sites, ro, with_threads(1)); });
        if (skip) EXPECT_EQ(expected.rfind("sensor,", 0), 0u) << expected.substr(0, 300);
        else EXPECT_EQ(expected, "error: " + whole_error);
        for (unsigned threads : {2u, 4u})
          EXPECT_EQ(outcome([&] { return import_asterix_files(paths, rec.sites, ro, with_threads(threads)); }), expected)
              << threads << " threads, skip " << skip;
      }
  }
  EXPECT_NE(late.offset, at);
}

// The progress callback: every file by its path, in order, the bytes read growing to its length.
TEST(AsterixPipeline, ProgressNamesEachFile) {
  const TempDir dir("regbench_asterix_pipeline_progress");
  const Recording& rec = recording();
  const std::vector<std::string> paths = {dir.file("a.gps", make_gps(rec.blocks)), dir.file("b.raw", raw_of(rec.blocks))};
  for (unsigned threads : {1u, 2u}) {
    ReadOptions ro;
    ro.chunk_bytes = 1 << 16;
    std::vector<std::string> seen;
    long last = 0, last_total = 0;
    ro.progress = [&](const std::string& file, long done, long total) {
      if (seen.empty() || seen.back() != file) {
        if (!seen.empty()) {
          EXPECT_EQ(last, last_total);
        }
        seen.push_back(file);
        last = 0;
      }
      EXPECT_GE(done, last);
      EXPECT_LE(done, total);
      last = done;
      last_total = total;
    };
    import_asterix_files(paths, rec.sites, ro, with_threads(threads));
    EXPECT_EQ(seen, paths);
    EXPECT_EQ(last, last_total);
    EXPECT_EQ(last_total, static_cast<long>(fs::file_size(paths[1])));
  }
}

namespace {

using regbench::test_support::text_of;
int run(const std::string& args, const fs::path& err) { return regbench::test_support::run_regbench(args, err); }

}  // namespace

// `regbench import asterix --threads N`: the same three files for one thread, two and four; a
// truncated recording is the same error (exit 2) whatever the threads, and nothing is written.
TEST(AsterixPipeline, ImportCommandWritesTheSameBytesForAnyThreads) {
  const TempDir dir("regbench_asterix_pipeline_cli");
  const Recording& rec = recording();
  const std::string path = dir.file("rec.gps", make_gps(rec.blocks));
  const std::string sites = (dir.path / "SITES.json").string();
  std::ofstream(sites) << sites_to_json(rec.sites, "test").dump(1);
  const fs::path err = dir.path / "err";
  std::string first;
  for (int threads : {1, 2, 4}) {
    const fs::path out = dir.path / ("out" + std::to_string(threads));
    ASSERT_EQ(run("import asterix " + path + " --sites " + sites + " --threads " + std::to_string(threads) +
                      " --progress --out " + out.string(), err), 0) << text_of(err);
    const std::string files = text_of(out / "SENSORS.json") + text_of(out / "PLOTS.csv") + text_of(out / "IMPORT.json");
    if (first.empty()) first = files;
    EXPECT_EQ(files, first) << threads << " threads";
  }
  const Bytes gps = make_gps(rec.blocks);
  const std::string cut = dir.file("cut.gps", Bytes(gps.begin(), gps.end() - 7));
  std::string error;
  for (int threads : {1, 2}) {
    const fs::path out = dir.path / ("cut" + std::to_string(threads));
    fs::create_directories(out);
    EXPECT_EQ(run("import asterix " + cut + " --sites " + sites + " --threads " + std::to_string(threads) + " --out " +
                      out.string(), err), 2);
    const std::string e = text_of(err);
    EXPECT_NE(e.find("cut.gps"), std::string::npos) << e;
    EXPECT_NE(e.find("byte offset"), std::string::npos) << e;
    if (error.empty()) error = e;
    EXPECT_EQ(e, error);
    EXPECT_TRUE(fs::is_empty(out));
  }
}
