// ASTERIX read in chunks: whatever the chunk size (down to one octet, so that every block, pcap
// record and GPS trailer straddles a chunk boundary), the blocks, the statistics, the import's
// PLOTS.csv and the errors of truncated or corrupt files are those of the file decoded whole; and
// `regbench solve --asterix` gives the RESULT.json of import + solve.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <sys/wait.h>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/asterix/encoder.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/experiment/asterix_export.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "support/cli_process.hpp"
#include "support/scratch.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using namespace regbench::scenarios::asterix;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(REGBENCH_SOURCE_DIR) + "/scenarios/data/realdata/";

using TempDir = regbench::test_support::ScratchDir;

// What a reading gave: a line per block, and the statistics; or the error.
std::string reading(const std::function<FileContents(const BlockSink&)>& read) {
  std::ostringstream o;
  try {
    const FileContents fc = read([&](const DecodedBlock& b) {
      o << b.offset << ' ' << b.category << ' ' << b.length << ' ' << b.records << ' ' << b.cat048.size() << ' '
        << b.cat021.size() << ' ' << b.service.size();
      for (const Cat048Report& r : b.cat048) o << ' ' << r.time_of_day_s.value_or(-1) << ' ' << r.address.value_or(0);
      o << '\n';
    });
    o << container_name(fc.container) << ' ' << fc.stats.bytes << ' ' << fc.stats.blocks << ' '
      << fc.stats.bad_blocks_skipped << ' ' << fc.stats.bytes_skipped << ' ' << fc.stats.packets << ' '
      << fc.stats.packets_skipped << '\n';
    for (const auto& s : fc.stats.skipped_reasons) o << s << '\n';
  } catch (const InputError& e) {
    o << "error: " << e.what() << '\n';
  }
  return o.str();
}

// The file read whole from memory, then streamed from disk with every chunk size given: the same.
void expect_same_in_chunks(const TempDir& dir, const Bytes& bytes, ReadOptions options,
                           const std::vector<std::size_t>& chunks) {
  const std::string path = dir.file("f.bin", bytes);
  const std::string whole = reading([&](const BlockSink& sink) {
    return stream_bytes(bytes.data(), bytes.size(), path, options, sink);
  });
  for (std::size_t chunk : chunks) {
    options.chunk_bytes = chunk;
    const std::string streamed = reading([&](const BlockSink& sink) { return stream_asterix_file(path, options, sink); });
    EXPECT_EQ(streamed, whole) << "chunk " << chunk;
  }
}

Bytes cut(const Bytes& b, std::size_t n) { return Bytes(b.begin(), b.begin() + static_cast<long>(n)); }

std::vector<Bytes> simulated_blocks(std::vector<RadarSite>* sites = nullptr) {
  const ScenarioSpec spec = load_preset("ssr-3d");
  const ExportResult ex = export_simulation(simulate(spec, 3), spec, {});
  if (sites) *sites = ex.sites;
  return ex.blocks;
}

Bytes raw_of(const std::vector<Bytes>& blocks) {
  Bytes raw;
  for (const Bytes& b : blocks) raw.insert(raw.end(), b.begin(), b.end());
  return raw;
}

const std::vector<std::size_t> kChunks = {1, 2, 3, 7, 64, 1000, 4096, std::size_t{1} << 20};

}  // namespace

// Every container, every chunk size, detection included: the blocks of the whole file.
TEST(AsterixStream, ChunkSizeChangesNothing) {
  const TempDir dir("regbench_asterix_chunks");
  const std::vector<Bytes> blocks = simulated_blocks();
  for (const Bytes& file : {raw_of(blocks), make_gps(blocks), make_pcap(blocks, 8600), make_pcap(blocks, 8600, true)})
    for (Container c : {Container::kAuto, Container::kRaw, Container::kGps, Container::kPcap}) {
      ReadOptions o;
      o.container = c;
      o.skip_bad_blocks = c != Container::kAuto;  // a wrong container decodes to skipped garbage
      expect_same_in_chunks(dir, file, o, {1, 7, 1000, std::size_t{1} << 20});
    }
  expect_same_in_chunks(dir, read_file_bytes(kData + "068test_rrd3.gps"), {}, kChunks);
}

// A block that straddles the first chunk boundary, the boundary in its header, in its records,
// in the recorder's trailer: read as when whole.
TEST(AsterixStream, BlockStraddlingTheChunk) {
  const TempDir dir("regbench_asterix_straddle");
  const Bytes gps = read_file_bytes(kData + "068test_bds30.gps");
  const FileContents all = decode_bytes(gps, "bds30", {});
  const DecodedBlock& b = all.blocks.at(20);
  ReadOptions o;
  o.container = Container::kGps;  // no detection: its read of the file's start would hide the boundary
  std::vector<std::size_t> chunks;
  for (std::size_t at : {std::size_t{1}, std::size_t{2}, std::size_t{3}, b.length / 2, b.length - 1, b.length,
                         b.length + 5})
    chunks.push_back(b.offset + at);
  expect_same_in_chunks(dir, gps, o, chunks);
}

// A file cut inside its last block, the cut at a chunk boundary or not: the error of the whole
// file (byte offset, category), and with --skip-bad-blocks the same counts.
TEST(AsterixStream, TruncatedLastBlockAtAChunkBoundary) {
  const TempDir dir("regbench_asterix_truncated");
  const Bytes gps = read_file_bytes(kData + "068test_rrd3.gps");
  const FileContents all = decode_bytes(gps, "rrd3", {});
  const std::vector<Bytes> blocks = simulated_blocks();
  const Bytes raw = raw_of(blocks), pcap = make_pcap(blocks, 8600);
  for (std::size_t k : {std::size_t{100}, std::size_t{101}}) {
    const DecodedBlock& b = all.blocks.at(k);
    for (std::size_t n : {b.offset + 1, b.offset + 3, b.offset + b.length / 2, b.offset + b.length,
                          b.offset + b.length + 4}) {
      const Bytes c = cut(gps, n);
      const std::string error = reading([&](const BlockSink& sink) { return stream_bytes(c.data(), c.size(), "x", {}, sink); });
      EXPECT_NE(error.find("byte offset " + std::to_string(b.offset)), std::string::npos) << error;
      for (bool skip : {false, true}) {
        ReadOptions o;
        o.skip_bad_blocks = skip;
        expect_same_in_chunks(dir, c, o, {1, 7, n, n / 2, n - 1, n / 3});
      }
    }
  }
  for (const Bytes* f : {&raw, &pcap})
    for (std::size_t n : {f->size() - 1, f->size() - 3, f->size() - 20}) {
      const Bytes c = cut(*f, n);
      for (bool skip : {false, true}) {
        ReadOptions o;
        o.skip_bad_blocks = skip;
        expect_same_in_chunks(dir, c, o, {1, 5, n, n - 1, n / 2, 4096});
      }
    }
}

// A corrupt record inside a block (an FSPEC naming an undefined FRN) in a file read in chunks:
// the same error, or with --skip-bad-blocks the same skipped block.
TEST(AsterixStream, CorruptBlockInChunks) {
  const TempDir dir("regbench_asterix_corrupt");
  Bytes gps = read_file_bytes(kData + "068test_rrd3.gps");
  const FileContents all = decode_bytes(gps, "rrd3", {});
  std::size_t i = 50;
  while (all.blocks.at(i).category != 48) ++i;
  const std::size_t at = all.blocks.at(i).offset;
  for (std::size_t k = 3; k < 7; ++k) gps[at + k] = 0x01;
  gps[at + 6] = 0x03;
  gps[at + 7] = 0x80;
  for (bool skip : {false, true}) {
    ReadOptions o;
    o.skip_bad_blocks = skip;
    expect_same_in_chunks(dir, gps, o, {1, 13, at + 5, 4096});
  }
}

// The import of a file streamed in tiny chunks writes the PLOTS.csv and IMPORT.json of the blocks
// decoded whole.
TEST(AsterixStream, ImportInChunksWritesTheSameFiles) {
  const TempDir dir("regbench_asterix_import_chunks");
  std::vector<RadarSite> sites;
  const std::vector<Bytes> blocks = simulated_blocks(&sites);
  const std::string path = dir.file("sim.gps", make_gps(blocks));
  const ImportResult whole = import_reports({read_asterix_file(path, {})}, sites, {});
  std::ostringstream expected;
  write_import_plots_csv(whole, expected);
  EXPECT_GT(whole.dataset.plots.size(), 1000u);
  for (std::size_t chunk : {std::size_t{5}, std::size_t{333}, std::size_t{1} << 16}) {
    ReadOptions o;
    o.chunk_bytes = chunk;
    long calls = 0;
    o.progress = [&](const std::string& file, long done, long total) {
      EXPECT_EQ(file, path);
      EXPECT_LE(done, total);
      ++calls;
    };
    const ImportResult r = import_asterix_files({path}, sites, o, {});
    std::ostringstream csv;
    write_import_plots_csv(r, csv);
    EXPECT_EQ(csv.str(), expected.str()) << "chunk " << chunk;
    EXPECT_EQ(r.summary.dump(), whole.summary.dump());
    EXPECT_GT(calls, 0);
    // The in-memory PLOTS.csv that solve --asterix parses is the text written.
    const std::unique_ptr<std::istream> in = import_plots_csv_stream(r);
    std::ostringstream streamed;
    streamed << in->rdbuf();
    EXPECT_EQ(streamed.str(), expected.str());
  }
}

// PLOTS.csv's numbers: append_shortest writes format_number's text, on the 2^-16 grid of the
// ASTERIX items (its own path) and off it, at every magnitude.
TEST(AsterixStream, ShortestNumbersAsFormatNumber) {
  std::mt19937_64 rng(7);
  std::vector<double> values = {0.0, -0.0, 1.0, -1.0, 0.5, 1.5, 1e15, 1e16, 123456789012.5, 300000.0,
                                1.0 / 65536, 1 + 1.0 / 65536, 99999999999.9990234375, 1e300, -2.5e-300,
                                std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max()};
  for (int k = 0; k < 400000; ++k) {
    const int bits = static_cast<int>(rng() % 60);
    const auto n = static_cast<double>(rng() >> (64 - std::max(bits, 1)));
    const double v = std::ldexp(n, -static_cast<int>(rng() % 24)) * ((rng() & 1) ? -1.0 : 1.0);
    values.push_back(v);
    values.push_back(std::nextafter(v, 1e308));
    std::uint64_t u = rng();
    double r;
    std::memcpy(&r, &u, sizeof r);
    values.push_back(r);
  }
  for (double v : values) {
    std::string s;
    append_shortest(s, v);
    ASSERT_EQ(s, format_number(v)) << std::hexfloat << v;
  }
}

namespace {

using regbench::test_support::text_of;
int run(const std::string& args, const fs::path& err) { return regbench::test_support::run_regbench(args, err); }

// RESULT.json without what differs from run to run or names the inputs.
nlohmann::json comparable(nlohmann::json j) {
  if (j.is_object()) {
    for (const char* k : {"seconds", "sensors_file", "plots_file"}) j.erase(k);
    for (auto& [k, v] : j.items()) v = comparable(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = comparable(v);
  }
  return j;
}

}  // namespace

// solve --asterix: the RESULT.json of import + solve (the file names apart), with the import's
// options and warnings; --asterix with --sensors or --plots is an error naming the options.
TEST(AsterixStream, SolveAsterixEqualsImportThenSolve) {
  const TempDir dir("regbench_asterix_solve");
  const std::string d = dir.path.string();
  const fs::path err = dir.path / "err";
  ASSERT_EQ(run("simulate ssr-3d --out " + d + "/sim --asterix " + d + "/sim.gps --asterix-container gps", err), 0);
  const std::string opts = " --sites " + d + "/sim/SITES.json --gate-window-s 50 --sigma-range-m 40";
  ASSERT_EQ(run("import asterix " + d + "/sim.gps" + opts + " --out " + d + "/imp", err), 0);
  const std::string import_err = text_of(err);
  const std::string methods = " --method ls-linear,ml-track --seed 3";
  ASSERT_EQ(run("solve --sensors " + d + "/imp/SENSORS.json --plots " + d + "/imp/PLOTS.csv" + methods + " --out " + d +
                    "/a.json", err), 0);
  ASSERT_EQ(run("solve --asterix " + d + "/sim.gps" + opts + " --progress" + methods + " --out " + d + "/b.json", err), 0);
  const std::string solve_err = text_of(err);
  // The import's report on standard error, then solve's.
  EXPECT_EQ(solve_err.rfind(import_err.substr(0, import_err.find("regbench: wrote")), 0), 0u) << solve_err;
  const nlohmann::json a = read_json_file(d + "/a.json"), b = read_json_file(d + "/b.json");
  EXPECT_EQ(comparable(a).dump(1), comparable(b).dump(1));
  EXPECT_EQ(b["plots_file"], d + "/sim.gps");
  EXPECT_EQ(b["sensors_file"], d + "/sim/SITES.json");

  for (const std::string& extra : {" --sensors " + d + "/imp/SENSORS.json", " --plots " + d + "/imp/PLOTS.csv"}) {
    EXPECT_EQ(run("solve --asterix " + d + "/sim.gps" + opts + extra + " --out " + d + "/c.json", err), 2);
    const std::string e = text_of(err);
    EXPECT_NE(e.find("--asterix"), std::string::npos) << e;
    EXPECT_NE(e.find(extra.substr(1, extra.find(' ', 1) - 1)), std::string::npos) << e;
  }
  EXPECT_EQ(run("solve --sensors " + d + "/imp/SENSORS.json --plots " + d + "/imp/PLOTS.csv --gate-window-s 5 --out " +
                    d + "/c.json", err), 2);
  EXPECT_NE(text_of(err).find("--gate-window-s"), std::string::npos);
  EXPECT_EQ(run("solve --asterix " + d + "/sim.gps --out " + d + "/c.json", err), 2);
  EXPECT_NE(text_of(err).find("--sites"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir.path / "c.json"));
}

// solve --asterix on a truncated recording: the import's error (byte offset), exit 2, no result.
TEST(AsterixStream, SolveAsterixTruncatedWritesNothing) {
  const TempDir dir("regbench_asterix_solve_cut");
  const Bytes full = read_file_bytes(kData + "068test_rrd3.gps");
  const std::string path = dir.file("cut.gps", cut(full, 50000));
  const fs::path err = dir.path / "err";
  EXPECT_EQ(run("solve --asterix " + path + " --sites " + kData + "sites.json --out " + (dir.path / "r.json").string(),
                err), 2);
  const std::string e = text_of(err);
  EXPECT_NE(e.find("cut.gps"), std::string::npos) << e;
  EXPECT_NE(e.find("byte offset"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir.path / "r.json"));
}
