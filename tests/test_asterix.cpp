// ASTERIX: the decoder on hand-made records (every item format, skipping, what cannot be skipped),
// errors naming byte offsets, the containers, midnight rollover, the import (sites, identities,
// height, gate) and the round trip simulate → encode → decode → import within the items' LSBs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <sys/wait.h>
#include <set>
#include <sstream>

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
const std::string kBinary = regbench::test_support::regbench_binary();

Bytes hex(const std::string& s) {
  Bytes out;
  for (std::size_t i = 0; i + 1 < s.size();) {
    if (s[i] == ' ' || s[i] == ':') { ++i; continue; }
    out.push_back(static_cast<std::uint8_t>(std::stoul(s.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

Bytes operator+(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

Bytes block_of(int cat, const Bytes& records) { return make_block(cat, {records}); }

// Decodes and returns the DecodeError it throws ({} when none).
std::optional<DecodeError> decode_error(const Bytes& b) {
  try {
    decode_block(b.data(), b.size(), 100);
  } catch (const DecodeError& e) {
    return e;
  }
  return std::nullopt;
}

// The CLI run in a fresh scratch directory: exit status, standard error kept in DIR/err.
class ScratchCli {
 public:
  explicit ScratchCli(const std::string& name) : dir_(regbench::test_support::scratch_path(name)) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~ScratchCli() { fs::remove_all(dir_); }
  const fs::path& dir() const { return dir_; }
  int operator()(const std::string& args) const {
    return regbench::test_support::run_regbench(args, dir_ / "err");
  }
  std::string err() const {
    std::ifstream e(dir_ / "err");
    return std::string((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
  }

 private:
  fs::path dir_;
};

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// A record of the recording, worked out by hand from the specification's layouts.
TEST(AsterixDecoder, Cat048RecordByHand) {
  const Bytes b = hex("30 00 2d ff b7 02 14 04 3a 9f ce a8 50 90 a6 5f 0a 28 01 1c e0 10 03 c3 34 30 85 01 10 01 06 "
                      "00 26 00 00 10 00 79 03 da d1 8f 46 20 16");
  const DecodedBlock d = decode_block(b.data(), b.size());
  ASSERT_EQ(d.records, 1);
  const Cat048Report& r = d.cat048[0];
  EXPECT_EQ(r.source->sac, 0x14);
  EXPECT_EQ(r.source->sic, 0x04);
  EXPECT_DOUBLE_EQ(*r.time_of_day_s, 0x3a9fce / 128.0);
  EXPECT_EQ(r.typ(), 0xa8 >> 5);
  EXPECT_DOUBLE_EQ(r.position->rho_nm, 0x5090 / 256.0);
  EXPECT_DOUBLE_EQ(r.position->theta_deg, 0xa65f * 360.0 / 65536.0);
  EXPECT_EQ(mode3a_octal(r.mode3a->code), "5050");  // 0x0a28 → octal 5050
  EXPECT_DOUBLE_EQ(r.flight_level->fl, 0x011c / 4.0);
  ASSERT_TRUE(r.plot);  // primary e0: SRL, SRR, SAM
  EXPECT_DOUBLE_EQ(*r.plot->srl_deg, 0x10 * 360.0 / 8192.0);
  EXPECT_EQ(*r.plot->srr, 3);
  EXPECT_EQ(*r.plot->sam_dbm, static_cast<int>(static_cast<std::int8_t>(0xc3)));
  EXPECT_EQ(address_hex(*r.address), "343085");
  ASSERT_EQ(r.mode_s_mb.size(), 1u);
  EXPECT_EQ(r.mode_s_mb[0][7], 0x10);
  EXPECT_EQ(*r.track_number, 0x79);
  EXPECT_DOUBLE_EQ(r.velocity->ground_speed_nm_s, 0x03da / 16384.0);
  EXPECT_DOUBLE_EQ(r.velocity->heading_deg, 0xd18f * 360.0 / 65536.0);
  EXPECT_EQ(r.track_status, Bytes{0x46});
  EXPECT_EQ(r.comms->com, 1);
  EXPECT_EQ(r.comms->b1b, 6);
}

// Items the decoder does not interpret are skipped by their format: fixed (I048/210), extended
// (I048/030), compound with a repetitive subfield (I048/120), explicit (SP); the item after them
// (I048/230) and the next record are read correctly.
TEST(AsterixDecoder, SkipsUninterpretedItemsByTheirLength) {
  // FSPEC: FRN 1, 4 | none | FRN 15, 16, 20, 21 | FRN 27 (SP)
  const Bytes rec = hex("91 01 c7 04") + hex("14 09") + hex("12 34 56 78") + hex("aa bb cc dd") + hex("03 05 00") +
                    hex("40 02 11 11 11 11 11 11 22 22 22 22 22 22") + hex("20 56") + hex("04 de ad be");
  const Bytes second = hex("90") + hex("14 0a") + hex("00 80 40 00");
  const Bytes b = block_of(48, rec + second);
  const DecodedBlock d = decode_block(b.data(), b.size());
  ASSERT_EQ(d.records, 2);
  EXPECT_EQ(d.cat048[0].source->sic, 9);
  EXPECT_DOUBLE_EQ(d.cat048[0].position->rho_nm, 0x1234 / 256.0);
  EXPECT_EQ(d.cat048[0].comms->com, 1);  // 0x2056: COM 001, STAT 000, …, B1B 6
  EXPECT_EQ(d.cat048[0].comms->b1b, 6);
  EXPECT_EQ(d.cat048[1].source->sic, 10);
  EXPECT_DOUBLE_EQ(d.cat048[1].position->rho_nm, 0.5);
  EXPECT_DOUBLE_EQ(d.cat048[1].position->theta_deg, 90.0);
}

TEST(AsterixDecoder, NegativeValuesAreTwosComplement) {
  Cat048Report r;
  r.flight_level = FlightLevel{false, false, -12.25};
  r.cartesian_nm = std::array<double, 2>{-1.5, -200.0};
  const Bytes b = make_block(48, {encode_record(r)});
  const Cat048Report d = decode_block(b.data(), b.size()).cat048.at(0);
  EXPECT_DOUBLE_EQ(d.flight_level->fl, -12.25);
  EXPECT_DOUBLE_EQ((*d.cartesian_nm)[0], -1.5);
  EXPECT_DOUBLE_EQ((*d.cartesian_nm)[1], -200.0);
  Cat021Report a;
  a.position_deg = std::array<double, 2>{-33.5, -70.25};
  a.geometric_height_ft = -125.0;
  a.barometric_vertical_rate_ft_min = -1500.0;
  const Bytes c = make_block(21, {encode_record(a)});
  const Cat021Report e = decode_block(c.data(), c.size()).cat021.at(0);
  EXPECT_NEAR((*e.position_deg)[0], -33.5, 0.5 * 180.0 / 8388608.0);  // half the LSB
  EXPECT_NEAR((*e.position_deg)[1], -70.25, 0.5 * 180.0 / 8388608.0);
  EXPECT_LT((*e.position_deg)[0], -33.4);
  EXPECT_DOUBLE_EQ(*e.geometric_height_ft, -125.0);
  EXPECT_DOUBLE_EQ(*e.barometric_vertical_rate_ft_min, -1500.0);
}

// What cannot be skipped is an error naming the offset: an FRN the UAP does not define, a spare
// compound subfield, RFS; and every kind of truncation.
TEST(AsterixDecoder, WhatCannotBeSkippedIsAnError) {
  // CAT034 has 14 FRNs: FRN 15 (third FSPEC octet, first bit) is undefined.
  auto e = decode_error(block_of(34, hex("81 01 80") + hex("14 04")));
  ASSERT_TRUE(e);
  EXPECT_NE(e->what.find("undefined"), std::string::npos);
  EXPECT_EQ(e->field, "CAT034 FRN 15");
  // CAT001 plot UAP: FRN 16 is spare.
  e = decode_error(block_of(1, hex("01 01 40") + hex("00")));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "CAT001 FRN 16");
  // I034/050 subfield 2 is spare.
  e = decode_error(block_of(34, hex("04") + hex("40 00")));
  ASSERT_TRUE(e);
  EXPECT_NE(e->what.find("subfield 2"), std::string::npos);
  EXPECT_EQ(e->offset, 104u);
  // CAT002 RFS (FRN 14).
  e = decode_error(block_of(2, hex("01 02") + hex("01")));
  ASSERT_TRUE(e);
  EXPECT_NE(e->what.find("Random Field Sequencing"), std::string::npos);
  // A fixed item cut by the block's end: I048/040 needs 4 octets.
  e = decode_error(block_of(48, hex("10") + hex("12 34 56")));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->field, "I048/040");
  EXPECT_EQ(e->offset, 104u);
  // An extended item without its last octet, a repetitive item short of its elements, an FSPEC
  // without end, an explicit length of 0.
  EXPECT_TRUE(decode_error(block_of(48, hex("20") + hex("01 01"))));
  EXPECT_TRUE(decode_error(block_of(48, hex("01 20") + hex("02") + Bytes(9, 0))));
  EXPECT_TRUE(decode_error(block_of(48, hex("01 01 01"))));
  EXPECT_TRUE(decode_error(block_of(48, hex("01 01 01 02") + hex("00"))));
  // The block header: LEN < 3, LEN beyond the data.
  EXPECT_TRUE(decode_error(hex("30 00 02")));
  EXPECT_TRUE(decode_error(hex("30 00 09 80 14")));
}

TEST(AsterixDecoder, Cat001PicksItsUapByTyp) {
  // Plot: I001/010, I001/020 (TYP 0), I001/040 (LSB 1/128 NM), I001/141.
  const Bytes plot = hex("e2") + hex("14 02") + hex("20") + hex("0c 41 ad f8") + hex("40 d4");
  // Track: I001/010, 020 (TYP 1), 161, 040, 200.
  const Bytes track = hex("f4") + hex("08 18") + hex("a0") + hex("01 23") + hex("02 dc 49 80") + hex("00 80 40 00");
  const Bytes b = block_of(1, plot + track);
  const DecodedBlock d = decode_block(b.data(), b.size());
  ASSERT_EQ(d.cat001.size(), 2u);
  EXPECT_FALSE(d.cat001[0].track);
  EXPECT_DOUBLE_EQ(d.cat001[0].position->rho_nm, 0x0c41 / 128.0);
  EXPECT_DOUBLE_EQ(*d.cat001[0].truncated_time_s, 0x40d4 / 128.0);
  EXPECT_TRUE(d.cat001[1].track);
  EXPECT_EQ(*d.cat001[1].track_number, 0x123);
  EXPECT_DOUBLE_EQ(d.cat001[1].position->rho_nm, 0x02dc / 128.0);
  EXPECT_DOUBLE_EQ(d.cat001[1].velocity->heading_deg, 90.0);
}

TEST(AsterixContainers, SameBlocksInEveryContainer) {
  std::vector<Bytes> blocks;
  for (int k = 0; k < 70; ++k) {
    Cat048Report r;
    r.source = DataSource{20, 4};
    r.time_of_day_s = 1000.0 + k;
    r.position = PolarPosition{10.0 + k, 3.0 * k};
    blocks.push_back(make_block(48, {encode_record(r)}));
  }
  Bytes raw;
  for (const Bytes& b : blocks) raw.insert(raw.end(), b.begin(), b.end());
  const std::vector<std::pair<Bytes, Container>> files = {
      {raw, Container::kRaw}, {make_gps(blocks), Container::kGps},
      {make_pcap(blocks, 4000), Container::kPcap}, {make_pcap(blocks, 21001, true), Container::kPcap}};
  for (const auto& [bytes, kind] : files) {
    EXPECT_EQ(detect_container(bytes), kind);
    const FileContents fc = decode_bytes(bytes, "f", {});
    ASSERT_EQ(fc.blocks.size(), blocks.size());
    for (std::size_t k = 0; k < blocks.size(); ++k)
      EXPECT_DOUBLE_EQ(*fc.blocks[k].cat048.at(0).time_of_day_s, 1000.0 + static_cast<double>(k));
  }
  // The recordings are GPS files.
  EXPECT_EQ(detect_container(read_file_bytes(kData + "068test_rrd3.gps")), Container::kGps);
  EXPECT_EQ(detect_container(read_file_bytes(kData + "068test_bds30.gps")), Container::kGps);
  // pcapng is named.
  EXPECT_NE(input_error([] { decode_bytes(hex("0a 0d 0d 0a 00 00 00 00"), "x.pcapng", {}); }).find("pcapng"), std::string::npos);
}

TEST(AsterixContainers, TruncationNamesTheByteOffsetAndSkippingCounts) {
  const Bytes full = read_file_bytes(kData + "068test_rrd3.gps");
  const FileContents all = decode_bytes(full, "rrd3", {});
  // Cut in the middle of the 100th block.
  const DecodedBlock& b100 = all.blocks.at(100);
  const Bytes cut(full.begin(), full.begin() + static_cast<long>(b100.offset + b100.length / 2));
  const std::string msg = input_error([&] { decode_bytes(cut, "cut.gps", {}); });
  EXPECT_NE(msg.find("cut.gps"), std::string::npos) << msg;
  EXPECT_NE(msg.find("byte offset " + std::to_string(b100.offset)), std::string::npos) << msg;
  ReadOptions skip;
  skip.skip_bad_blocks = true;
  const FileContents part = decode_bytes(cut, "cut.gps", skip);
  EXPECT_EQ(part.blocks.size(), 100u);
  EXPECT_EQ(part.stats.bad_blocks_skipped, 1);
  EXPECT_EQ(part.stats.bytes_skipped, static_cast<long>(cut.size() - b100.offset));
  // A corrupt record inside a block (an FSPEC naming an undefined FRN): the block is skipped by
  // its LEN and the following ones are read.
  Bytes bad = full;
  std::size_t i50 = 50;
  while (all.blocks.at(i50).category != 48) ++i50;
  const DecodedBlock& b50 = all.blocks.at(i50);
  bad[b50.offset + 3] = 0x01;  // FSPEC: FX only …
  bad[b50.offset + 4] = 0x01;
  bad[b50.offset + 5] = 0x01;
  bad[b50.offset + 6] = 0x03;  // … FRN 27 set in the 4th octet, then FX → a 5th octet: FRN 29+
  bad[b50.offset + 7] = 0x80;
  EXPECT_NE(input_error([&] { decode_bytes(bad, "bad.gps", {}); }).find("byte offset"), std::string::npos);
  const FileContents rest = decode_bytes(bad, "bad.gps", skip);
  EXPECT_EQ(rest.blocks.size(), all.blocks.size() - 1);
  EXPECT_EQ(rest.stats.bad_blocks_skipped, 1);
  EXPECT_EQ(rest.stats.bytes_skipped, static_cast<long>(b50.length));
}

// The CLI: a truncated recording is exit status 2, the offset named, nothing written.
TEST(AsterixCli, TruncatedRecordingWritesNothing) {
  const fs::path dir = regbench::test_support::scratch_path("regbench_asterix_cli");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Bytes full = read_file_bytes(kData + "068test_rrd3.gps");
  {
    std::ofstream o(dir / "cut.gps", std::ios::binary);
    o.write(reinterpret_cast<const char*>(full.data()), 50000);
  }
  const std::string cmd = kBinary + " import asterix " + (dir / "cut.gps").string() + " --sites " + kData +
                          "sites.json --out " + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::ifstream e(dir / "err");
  const std::string err((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find("cut.gps"), std::string::npos) << err;
  EXPECT_NE(err.find("byte offset"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out" / "PLOTS.csv"));
  EXPECT_FALSE(fs::exists(dir / "out" / "SENSORS.json"));
  const int rc2 = std::system((kBinary + " import asterix " + (dir / "cut.gps").string() + " --sites " + kData +
                               "sites.json --skip-bad-blocks --out " + (dir / "out").string() + " 2>/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(rc2), 0);
  EXPECT_TRUE(fs::exists(dir / "out" / "PLOTS.csv"));
  fs::remove_all(dir);
}

namespace {

std::vector<RadarSite> two_sites() {
  RadarSite a{"north", 20, 1, 41.0, -3.0, 700.0, 20.0, 5.0, "ModeS"};
  RadarSite b{"south", 20, 2, 40.0, -3.5, 600.0, 10.0, 4.0, "ModeS"};
  return {a, b};
}

// A CAT048 report of the aircraft at geodetic g seen from site s at time t.
Cat048Report report_of(const RadarSite& s, const Geodetic& g, double t, std::uint32_t address, double fl) {
  const Polar p = enu_to_polar(geodetic_to_common_enu(s.antenna(), g));
  Cat048Report r;
  r.source = DataSource{s.sac, s.sic};
  r.time_of_day_s = std::fmod(t, 86400.0);
  r.descriptor = {0xA0};
  r.position = PolarPosition{p.range_m / 1852.0, p.azimuth_deg};
  r.address = address;
  r.flight_level = FlightLevel{false, false, fl};
  return r;
}

FileContents contents_of(const std::vector<Cat048Report>& reports) {
  std::vector<Bytes> blocks;
  for (const Cat048Report& r : reports) blocks.push_back(make_block(48, {encode_record(r)}));
  return decode_bytes(make_gps(blocks), "synthetic.gps", {});
}

}  // namespace

// A feed of more candidates than the importer keeps in one block of its storage (three blocks),
// in an order that scatters the times over the whole file (report k of the file is the p(k)-th in
// time, p a permutation): the plots come out in time order, every one of them, each with its own
// sensor and target, on one thread and on two. The times are distinct multiples of 1/128 s (the
// LSB of I048/140), so the time order is the plots' only order; the aircraft stand still, so
// that the gate keeps them all.
TEST(AsterixImport, ScatteredFeedLargerThanTheStorageBlocksComesOutInTimeOrder) {
  const auto sites = two_sites();
  constexpr std::size_t kReports = 200000, kStride = 7919;  // 7919 is prime to 200,000
  constexpr std::uint32_t kAircraft = 400, kFirstAddress = 0x100000;
  auto time_of = [](std::size_t j) { return 1000.0 + static_cast<double>(j) / 128.0; };
  auto address_of = [&](std::size_t j) { return kFirstAddress + static_cast<std::uint32_t>(j % kAircraft); };
  std::vector<Cat048Report> reports;
  reports.reserve(kReports);
  for (std::size_t k = 0; k < kReports; ++k) {
    const std::size_t j = k * kStride % kReports;
    const std::uint32_t a = address_of(j) - kFirstAddress;
    const Geodetic g{40.5 + 0.002 * (a % 20), -3.2 + 0.002 * (a / 20), 300 * 30.48};
    reports.push_back(report_of(sites[j % 2], g, time_of(j), address_of(j), 300.0));
  }
  const FileContents fc = contents_of(reports);
  std::vector<Plot> first;
  for (unsigned threads : {1u, 2u}) {
    ImportOptions o;
    o.threads = threads;
    const ImportResult r = import_reports({fc}, sites, o);
    ASSERT_EQ(r.dataset.plots.size(), kReports) << r.summary.dump();
    for (std::size_t j = 0; j < kReports; ++j) {
      const Plot& p = r.dataset.plots[j];
      ASSERT_EQ(p.time_s, time_of(j)) << "plot " << j;
      ASSERT_EQ(r.dataset.sensors[static_cast<std::size_t>(p.sensor)].id, sites[j % 2].id) << "plot " << j;
      char name[8];
      std::snprintf(name, sizeof name, "%06X", address_of(j));
      ASSERT_EQ(r.target_names.at(p.target), name) << "plot " << j;
    }
    if (first.empty()) {
      first = r.dataset.plots;
      continue;
    }
    for (std::size_t j = 0; j < kReports; ++j) {
      const Plot &a = first[j], &b = r.dataset.plots[j];
      ASSERT_TRUE(a.sensor == b.sensor && a.target == b.target && a.range_m == b.range_m &&
                  a.azimuth_deg == b.azimuth_deg && a.height_m == b.height_m)
          << "plot " << j;
    }
  }
}

// Midnight, identities, sites, height borrowing and the gate on a hand-made feed.
TEST(AsterixImport, MidnightGateHeightsAndSites) {
  const auto sites = two_sites();
  std::vector<Cat048Report> reports;
  // An aircraft flying east at 200 m/s at FL 300, seen by both radars around midnight.
  for (int k = 0; k < 12; ++k) {
    const double t = 86380.0 + 4.0 * k;
    const Geodetic g{40.5, -3.2 + 200.0 * 4.0 * k / 85000.0, 300 * 30.48};
    reports.push_back(report_of(sites[static_cast<std::size_t>(k % 2)], g, t, 0x3C660C, 300.0));
  }
  // A garbled plot of the same address 40 km away, a report without Mode C (height borrowed), a
  // report of an unknown radar, a report without identity.
  reports.push_back(report_of(sites[0], {40.9, -3.2, 9144.0}, 86402.0, 0x3C660C, 300.0));
  Cat048Report no_fl = report_of(sites[1], {40.5, -3.2 + 200.0 * 22.0 / 85000.0, 9144.0}, 86402.0 + 0.25, 0x3C660C, 0);
  no_fl.flight_level.reset();
  reports.push_back(no_fl);
  Cat048Report unknown = reports[0];
  unknown.source = DataSource{20, 7};
  reports.push_back(unknown);
  Cat048Report anonymous = reports[1];
  anonymous.address.reset();
  reports.push_back(anonymous);
  const ImportResult r = import_reports({contents_of(reports)}, sites, {});
  EXPECT_EQ(r.summary["gate"]["rejected"], 1);
  EXPECT_EQ(r.summary["height"]["from_another_report_of_the_aircraft"], 1);
  EXPECT_EQ(r.summary["left_out"]["radar without a site"], 1);
  EXPECT_EQ(r.summary["left_out"]["no identity (no Mode S address, no track number)"], 1);
  ASSERT_EQ(r.dataset.plots.size(), 13u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("SIC 7"), std::string::npos);
  EXPECT_EQ(r.summary["time"]["midnight_rollovers"], 1);
  // Times continue over midnight, increasing; every plot of target 3C660C.
  for (std::size_t k = 1; k < r.dataset.plots.size(); ++k) EXPECT_GT(r.dataset.plots[k].time_s, r.dataset.plots[k - 1].time_s);
  EXPECT_NEAR(r.dataset.plots.back().time_s, 86380.0 + 44.0, 1.0 / 256.0);
  EXPECT_EQ(r.target_names.at(0), "3C660C");
  EXPECT_EQ(r.dataset.sensors.size(), 2u);
  EXPECT_EQ(r.dataset.sensors[0].id, "north");
  // Each plot, put back through the core's geometry, is at the aircraft's height (the FL quantum
  // is exact here: FL 300) and near its true position.
  for (std::size_t k = 0; k < r.dataset.plots.size(); ++k) {
    const Plot& p = r.dataset.plots[k];
    const Geodetic site = r.dataset.sensors[static_cast<std::size_t>(p.sensor)].site.geodetic;
    const Geodetic g = ecef_to_geodetic(geodetic_to_ecef(site) + enu_to_ecef_rotation(site) *
                                                                   polar_to_enu(p.range_m, p.azimuth_deg, p.elevation_deg));
    const double r_isa = 6356766.0, h_fl300 = 9144.0;  // FL 300's geopotential, as geometric height
    EXPECT_NEAR(g.height_m, r_isa * h_fl300 / (r_isa - h_fl300), 1e-3);
    EXPECT_NEAR(g.lat_deg, 40.5, 1e-4);
  }
}

TEST(AsterixImport, RealRecordingsReadBackAsRecordedData) {
  const std::vector<RadarSite> sites = read_sites_json(kData + "sites.json");
  const fs::path dir = regbench::test_support::scratch_path("regbench_asterix_real");
  for (const char* name : {"068test_rrd3.gps", "068test_bds30.gps"}) {
    const FileContents fc = read_asterix_file(kData + name, {});
    const ImportResult r = import_reports({fc}, sites, {});
    // Every report with a position is accounted for: kept or left out for a reason.
    for (const auto& s : r.summary["sources"]) {
      long left = 0;
      for (const auto& [why, n] : s["left_out"].items()) left += n.get<long>();
      EXPECT_EQ(s["with_position"].get<long>(), s["kept"].get<long>() + left) << name;
    }
    fs::remove_all(dir);
    fs::create_directories(dir);
    write_import(r, dir.string());
    if (r.dataset.sensors.size() < 2) {  // the one-radar recording: said so, and read back
      EXPECT_NE(r.warnings.back().find("relative biases need two"), std::string::npos);
      EXPECT_EQ(read_sensors_json((dir / "SENSORS.json").string()).sensors.size(), 1u) << name;
      continue;
    }
    const SensorsFile sf = read_sensors_json((dir / "SENSORS.json").string());
    const RecordedData back = read_recorded((dir / "SENSORS.json").string(), (dir / "PLOTS.csv").string());
    ASSERT_EQ(back.dataset.plots.size(), r.dataset.plots.size());
    const PlotsFile pf = read_plots_csv((dir / "PLOTS.csv").string(), sf.sensors, 3);
    EXPECT_TRUE(pf.has_kinematics);
    long with_fl = 0;
    for (const auto& k : pf.kinematics) with_fl += k.flight_level.has_value();
    EXPECT_GT(with_fl, 0);
    // The five-radar recording: SIC 7 has no site.
    bool warned = false;
    for (const auto& w : r.warnings) warned = warned || w.find("SIC 7") != std::string::npos;
    EXPECT_TRUE(warned);
  }
  fs::remove_all(dir);
}

// An altitude-aided scenario (ssr-3d): the export writes each radar plot's measured height as its
// Mode C, the import reads it back as height_m within half the Mode C step (0.125 FL = 3.81 m); with
// --derive-elevation the radars are elevation sensors again.
TEST(AsterixRoundTrip, AltitudeAidedRadarsKeepTheirMeasuredHeight) {
  const ScenarioSpec spec = load_preset("ssr-3d");
  const Simulation sim = simulate(spec, 4);
  const ExportResult ex = export_simulation(sim, spec, {});
  const FileContents fc = decode_bytes(make_gps(ex.blocks), "sim.gps", {});
  const ImportResult r = import_reports({fc}, ex.sites, {});
  std::map<std::tuple<std::string, std::string, long>, const Plot*> imported;
  for (const Plot& p : r.dataset.plots)
    imported[{r.dataset.sensors[static_cast<std::size_t>(p.sensor)].id, r.target_names.at(p.target),
              std::lround(p.time_s * 128.0)}] = &p;
  long matched = 0;
  for (const Plot& p : sim.dataset.plots) {
    const Sensor& s = sim.dataset.sensors[static_cast<std::size_t>(p.sensor)];
    auto it = imported.find({s.id, address_hex(simulated_address(p.target)), std::lround((ExportOptions{}.base_time_of_day_s + p.time_s) * 128.0)});
    if (it == imported.end()) continue;  // left out by the gate or not encodable
    ++matched;
    // Half a Mode C step (1/4 FL) in pressure altitude, stretched by the ISA's geometric conversion
    // (dh/dH = (R/(R − H))² ≤ 1.0064 below 20 km; core/barometric.hpp).
    EXPECT_NEAR(it->second->height_m, p.height_m, 0.125 * 30.48 * 1.0064 + 1e-3);
  }
  EXPECT_GT(matched, static_cast<long>(sim.dataset.plots.size()) * 9 / 10);
  for (const Sensor& s : r.dataset.sensors) EXPECT_EQ(s.measures_height(), !s.reference) << s.id;
  ImportOptions derive;
  derive.derive_elevation = true;
  const ImportResult rd = import_reports({fc}, ex.sites, derive);
  for (const Sensor& s : rd.dataset.sensors) EXPECT_FALSE(s.measures_height()) << s.id;
  for (const Plot& p : rd.dataset.plots) EXPECT_TRUE(std::isnan(p.height_m));
}

// Simulate → encode → GPS container → decode → import: the same plots within the LSBs (range
// 1/256 NM, azimuth 360/2^16 °, time 1/128 s: half a step each, rounding), across midnight; the
// reference sensor's CAT021 positions come back within their LSBs (180/2^30 °, 6.25 ft).
TEST(AsterixRoundTrip, SimulateEncodeImport) {
  nlohmann::json spec_json = to_json(load_preset("network-3d"));
  // A reference sensor (ADS-B) at the first site.
  nlohmann::json ref = spec_json["sensors"][0];
  ref["id"] = "ADSB";
  ref["reference"] = true;
  ref.erase("bias");
  ref.erase("estimate");
  ref.erase("bounds");
  ref["scan_period_s"] = 2.0;
  ref["sigma"] = {{"range_m", 15.0}, {"azimuth_deg", 0.01}, {"elevation_deg", 0.01}};
  spec_json["sensors"].push_back(ref);
  const ScenarioSpec spec = parse_scenario(spec_json, "roundtrip");
  const Simulation sim = simulate(spec, 7);
  ExportOptions eo;
  eo.base_time_of_day_s = 86400.0 - 100.0;
  const ExportResult ex = export_simulation(sim, spec, eo);
  ASSERT_EQ(ex.not_encodable, 0);
  const FileContents fc = decode_bytes(make_gps(ex.blocks), "sim.gps", {});
  const ImportResult r = import_reports({fc}, ex.sites, {});
  ASSERT_EQ(r.dataset.plots.size(), sim.dataset.plots.size());
  EXPECT_EQ(r.summary["gate"]["rejected"], 0);
  EXPECT_EQ(r.dataset.sensors.back().id, "ADSB");
  EXPECT_TRUE(r.dataset.sensors.back().reference);
  // Match by (sensor id, address, time).
  std::map<std::tuple<std::string, std::string, long>, const Plot*> imported;
  for (const Plot& p : r.dataset.plots)
    imported[{r.dataset.sensors[static_cast<std::size_t>(p.sensor)].id, r.target_names.at(p.target),
              std::lround(p.time_s * 128.0)}] = &p;
  const double range_tol = 1852.0 / 256.0 / 2.0 + 1e-6, az_tol = 360.0 / 65536.0 / 2.0 + 1e-9;
  const double time_tol = 1.0 / 256.0 + 1e-9;
  const Geodetic origin =
      sim.dataset.has_common_origin ? sim.dataset.common_origin : sim.dataset.sensors.front().site.geodetic;
  for (std::size_t k = 0; k < sim.dataset.plots.size(); ++k) {
    const Plot& p = sim.dataset.plots[k];
    const Sensor& s = sim.dataset.sensors[static_cast<std::size_t>(p.sensor)];
    const double t = eo.base_time_of_day_s + p.time_s;
    auto it = imported.find({s.id, address_hex(simulated_address(p.target)), std::lround(t * 128.0)});
    ASSERT_NE(it, imported.end()) << s.id << " plot " << k;
    const Plot& q = *it->second;
    EXPECT_NEAR(q.time_s, t, time_tol);
    double daz = std::remainder(q.azimuth_deg - p.azimuth_deg, 360.0);
    if (!s.reference) {
      EXPECT_NEAR(q.range_m, p.range_m, range_tol);
      EXPECT_NEAR(daz, 0.0, az_tol);
      // The derived elevation puts the plot at the encoded flight level: the true height within
      // the FL step's half (0.125 FL = 3.81 m).
      const Geodetic site = s.site.geodetic;
      const double h = ecef_to_geodetic(geodetic_to_ecef(site) + enu_to_ecef_rotation(site) *
                                                                    polar_to_enu(q.range_m, q.azimuth_deg, q.elevation_deg)).height_m;
      const double true_h = common_enu_to_geodetic(origin, sim.truth[k].position).height_m;
      EXPECT_NEAR(h, true_h, 0.125 * 30.48 + 1e-3);
      // Imported as an altitude-aided radar: the Mode C height itself.
      EXPECT_TRUE(r.dataset.sensors[static_cast<std::size_t>(q.sensor)].measures_height());
      EXPECT_NEAR(q.height_m, true_h, 0.125 * 30.48 + 1e-3);
    } else {
      // Position steps: 180/2^30 ° (< 2.1 cm) horizontally, height 6.25 ft / 2 = 0.95 m.
      const double pos_tol = 0.021 + 0.9525 + 1e-3;
      EXPECT_NEAR(q.range_m, p.range_m, pos_tol);
      EXPECT_NEAR(daz * M_PI / 180.0 * p.range_m * std::cos(p.elevation_deg * M_PI / 180.0), 0.0, pos_tol);
      EXPECT_NEAR((q.elevation_deg - p.elevation_deg) * M_PI / 180.0 * p.range_m, 0.0, pos_tol);
    }
  }
  EXPECT_EQ(r.summary["time"]["midnight_rollovers"], 1);
  // The north markers: one per scan of each radar.
  long markers = 0;
  for (const auto& s : r.summary["sources"]) markers += s.value("north_markers", 0L);
  EXPECT_EQ(markers, ex.cat034);
  EXPECT_GT(markers, 0);
}

// The optional kinematic columns of PLOTS.csv: empty cells allowed, numbers checked, old files valid.
TEST(AsterixPlotsCsv, OptionalKinematicColumns) {
  Sensor a, b;
  a.id = "A";
  b.id = "B";
  const std::vector<Sensor> sensors = {a, b};
  std::istringstream in(
      "sensor,target,time_s,range_m,azimuth_deg,flight_level,ground_speed_mps,heading_deg\n"
      "A,3C660C,1,1000,10,350.25,231.5,90\n"
      "B,3C660C,2,2000,20,,,\n");
  const PlotsFile f = parse_plots_csv(in, "P.csv", sensors, 2);
  ASSERT_TRUE(f.has_kinematics);
  ASSERT_EQ(f.kinematics.size(), 2u);
  EXPECT_DOUBLE_EQ(*f.kinematics[0].flight_level, 350.25);
  EXPECT_DOUBLE_EQ(*f.kinematics[0].heading_deg, 90.0);
  EXPECT_FALSE(f.kinematics[1].ground_speed_mps);
  std::istringstream bad("sensor,target,time_s,range_m,azimuth_deg,flight_level\nA,X,1,1000,10,FL350\n");
  const std::string msg = input_error([&] { parse_plots_csv(bad, "P.csv", sensors, 2); });
  EXPECT_NE(msg.find("P.csv:2: field 'flight_level'"), std::string::npos) << msg;
  std::istringstream neg("sensor,target,time_s,range_m,azimuth_deg,ground_speed_mps\nA,X,1,1000,10,-3\n");
  EXPECT_NE(input_error([&] { parse_plots_csv(neg, "P.csv", sensors, 2); }).find("ground_speed_mps"), std::string::npos);
  std::istringstream old("sensor,target,time_s,range_m,azimuth_deg\nA,X,1,1000,10\n");
  EXPECT_FALSE(parse_plots_csv(old, "P.csv", sensors, 2).has_kinematics);
}

// simulate --asterix (pcap) → import → solve through the CLI; a flat scenario cannot be encoded.
TEST(AsterixCli, SimulateImportSolve) {
  const fs::path dir = regbench::test_support::scratch_path("regbench_asterix_sim");
  fs::remove_all(dir);
  auto run = [&](const std::string& args) {
    return regbench::test_support::run_regbench(args, dir / "err");
  };
  fs::create_directories(dir);
  const std::string d = dir.string();
  ASSERT_EQ(run("simulate network-3d --out " + d + "/sim --asterix " + d + "/sim.pcap --asterix-container pcap"), 0);
  ASSERT_EQ(run("import asterix " + d + "/sim.pcap --sites " + d + "/sim/SITES.json --out " + d + "/imp"), 0);
  EXPECT_EQ(run("solve --sensors " + d + "/imp/SENSORS.json --plots " + d + "/imp/PLOTS.csv --method ls-linear --out " +
                d + "/imp/RESULT.json"), 0);
  EXPECT_TRUE(fs::exists(dir / "imp" / "RESULT.json"));
  EXPECT_EQ(run("simulate crossing --out " + d + "/flat --asterix " + d + "/flat.ast"), 2);
  EXPECT_FALSE(fs::exists(dir / "flat.ast"));
  EXPECT_FALSE(fs::exists(dir / "flat" / "PLOTS.csv"));
  fs::remove_all(dir);
}

// `regbench solve` accepts the imported five-radar recording (its tracks are one or two plots per
// radar: the spline alignment keeps only the targets with at least two plots on two radars).
TEST(AsterixCli, SolveAcceptsTheFiveRadarRecording) {
  const fs::path dir = regbench::test_support::scratch_path("regbench_asterix_rrd3");
  fs::remove_all(dir);
  const std::string d = dir.string();
  auto run = [&](const std::string& args) {
    return regbench::test_support::run_regbench(args, "/dev/null");
  };
  ASSERT_EQ(run("import asterix " + kData + "068test_rrd3.gps --sites " + kData + "sites.json --out " + d), 0);
  ASSERT_EQ(run("solve --sensors " + d + "/SENSORS.json --plots " + d + "/PLOTS.csv --method ceres-ml --out " + d +
                "/RESULT.json"), 0);
  const nlohmann::json r = read_json_file((dir / "RESULT.json").string());
  EXPECT_EQ(r["methods"][0]["biases"].size(), 4u);  // four radars with sites
  EXPECT_GT(r["aligned_epochs"].get<long>(), 0);
  fs::remove_all(dir);
}

// --qnh-hpa lifts every Mode C height by R·T(H)/(g·QNH) per hPa (the model of core/barometric.hpp,
// derived there): between 6.2 m/hPa at the tropopause and 8.4 m/hPa at sea level. An impossible
// QNH is refused before anything is read.
TEST(AsterixCli, QnhLiftsModeCHeightsByTheHydrostaticSlope) {
  const fs::path dir = regbench::test_support::scratch_path("regbench_asterix_qnh");
  fs::remove_all(dir);
  const std::string d = dir.string();
  auto run = [&](const std::string& args) {
    return regbench::test_support::run_regbench(args, "/dev/null");
  };
  const std::string in = "import asterix " + kData + "068test_rrd3.gps --sites " + kData + "sites.json";
  ASSERT_EQ(run(in + " --out " + d + "/std"), 0);
  ASSERT_EQ(run(in + " --qnh-hpa 1023.25 --out " + d + "/qnh"), 0);
  EXPECT_EQ(run(in + " --qnh-hpa 2000 --out " + d + "/bad"), 2);
  EXPECT_FALSE(fs::exists(dir / "bad"));
  auto heights = [](const fs::path& csv) {
    std::ifstream f(csv);
    std::string line;
    std::getline(f, line);
    std::vector<std::string> header;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) header.push_back(line);
    const auto col = std::find(header.begin(), header.end(), "height_m") - header.begin();
    std::vector<double> h;
    while (std::getline(f, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      h.push_back(static_cast<std::size_t>(col) < cells.size() && !cells[col].empty() ? std::stod(cells[col]) : NAN);
    }
    return h;
  };
  const std::vector<double> a = heights(dir / "std" / "PLOTS.csv"), b = heights(dir / "qnh" / "PLOTS.csv");
  ASSERT_EQ(a.size(), b.size());
  int compared = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (std::isnan(a[k])) continue;
    EXPECT_GE(b[k] - a[k], 10 * 6.1) << k;
    EXPECT_LE(b[k] - a[k], 10 * 8.5) << k;
    ++compared;
  }
  EXPECT_GT(compared, 500);
  fs::remove_all(dir);
}

namespace {

// An aircraft flying east at FL 300 seen by both radars of two_sites(), every 4 s.
std::vector<Cat048Report> cruising_aircraft(const std::vector<RadarSite>& sites) {
  std::vector<Cat048Report> reports;
  for (int k = 0; k < 12; ++k) {
    const Geodetic g{40.5, -3.2 + 200.0 * 4.0 * k / 85000.0, 300 * 30.48};
    reports.push_back(report_of(sites[static_cast<std::size_t>(k % 2)], g, 36000.0 + 4.0 * k, 0x3C660C, 300.0));
  }
  return reports;
}

Cat021Report adsb_report(const DataSource& source, double lat_deg, double lon_deg, double t, std::uint32_t address) {
  Cat021Report r;
  r.source = source;
  r.time_applicability_position_s = t;
  r.position_hr_deg = std::array<double, 2>{lat_deg, lon_deg};
  r.geometric_height_ft = 30000.0;
  r.flight_level = 300.0;
  r.address = address;
  return r;
}

FileContents contents_of(const std::vector<Cat048Report>& radar, const std::vector<Cat021Report>& adsb) {
  std::vector<Bytes> blocks;
  for (const Cat048Report& r : radar) blocks.push_back(make_block(48, {encode_record(r)}));
  for (const Cat021Report& r : adsb) blocks.push_back(make_block(21, {encode_record(r)}));
  return decode_bytes(make_gps(blocks), "synthetic.gps", {});
}

// What `regbench solve` reads of the import: SENSORS.json and PLOTS.csv through their parsers.
void reads_back(const ImportResult& r) {
  EXPECT_NO_THROW(import_as_recorded(r, "SENSORS.json", "PLOTS.csv"));
  for (const Plot& p : r.dataset.plots) {
    EXPECT_TRUE(std::isnan(p.height_m) ? std::isfinite(p.elevation_deg) : plausible::kPlotHeight.contains(p.height_m))
        << p.height_m;
    EXPECT_TRUE(std::isfinite(p.range_m) && std::isfinite(p.azimuth_deg));
  }
  for (const PlotExtras& e : r.extras) {
    EXPECT_TRUE(!e.flight_level || plausible::kFlightLevel.contains(*e.flight_level)) << *e.flight_level;
  }
}

}  // namespace

// A flight level of -2,048 (the lowest I048/090 code) is no aircraft's: it gives no height (nor a
// flight_level cell), so the plot borrows one or is left out, never a height of -61,816 m that
// PLOTS.csv's reader refuses.
TEST(AsterixImport, ImplausibleFlightLevelsGiveNoHeight) {
  const auto sites = two_sites();
  std::vector<Cat048Report> reports = cruising_aircraft(sites);
  reports.push_back(report_of(sites[0], {40.0, -2.0, 9000.0}, 36010.0, 0x4CA123, -2048.0));
  const ImportResult r = import_reports({contents_of(reports)}, sites, {});
  EXPECT_EQ(r.dataset.plots.size(), 12u);
  EXPECT_EQ(r.summary["left_out"].value("no height (no valid Mode C, none of the same aircraft within the window)", 0), 1)
      << r.summary["left_out"].dump();
  reads_back(r);
}

// A CAT021 latitude of 100° (I021/131 holds up to ±180°) is left out with its reason, not
// written as a row of NaN.
TEST(AsterixImport, AdsbPositionsOutsideTheGlobeAreLeftOut) {
  const auto sites = two_sites();
  const DataSource station{20, 9};
  const std::vector<Cat021Report> adsb = {adsb_report(station, 40.5, -3.2, 36000.5, 0x3C660C),
                                          adsb_report(station, 100.0, -3.2, 36004.5, 0x3C660C)};
  const ImportResult r = import_reports({contents_of(cruising_aircraft(sites), adsb)}, sites, {});
  EXPECT_EQ(r.summary["left_out"].value("position outside the latitudes and longitudes (I021/130, I021/131)", 0), 1)
      << r.summary["left_out"].dump();
  EXPECT_EQ(r.dataset.plots.size(), 13u);
  reads_back(r);
}

// An ADS-B ground station reporting with a radar's SAC/SIC (one site for both) is a sensor of
// its own, "<site>-adsb": SENSORS.json's ids stay unique.
TEST(AsterixImport, AdsbStationSharingARadarsSourceHasItsOwnId) {
  const auto sites = two_sites();
  const DataSource shared{sites[0].sac, sites[0].sic};
  const std::vector<Cat021Report> adsb = {adsb_report(shared, 40.5, -3.2, 36000.5, 0x3C660C),
                                          adsb_report(shared, 40.5, -3.19, 36004.5, 0x3C660C)};
  const ImportResult r = import_reports({contents_of(cruising_aircraft(sites), adsb)}, sites, {});
  std::set<std::string> ids;
  for (const Sensor& s : r.dataset.sensors) EXPECT_TRUE(ids.insert(s.id).second) << s.id;
  EXPECT_EQ(ids, (std::set<std::string>{"north", "south", "north-adsb"}));
  reads_back(r);
}

// Import options and SITES.json fields that become SENSORS.json fields are held to SENSORS.json's
// plausible ranges (core/plausible.hpp), and a file of the three that cannot be written leaves
// none of them behind.
TEST(AsterixCli, ImportRefusesWhatItsReaderWouldRefuse) {
  const ScratchCli run("regbench_asterix_plausible");
  const fs::path& dir = run.dir();
  const std::string d = dir.string();
  auto err = [&] { return run.err(); };
  const std::string rec = kData + "068test_rrd3.gps";
  const std::string in = "import asterix " + rec + " --sites " + kData + "sites.json";
  // The gate's and the height borrowing's options too: a window of 1e300 s would compare each plot
  // with every other of its target.
  for (const std::string option : {"--sigma-azimuth-deg 100", "--sigma-range-m 1e9", "--sigma-height-m 0",
                                    "--geoid-m 5000", "--gate-speed-mps 1e300", "--gate-distance-m 1e300",
                                    "--gate-window-s 1e300", "--height-window-s 1e300", "--qnh-hpa 2000",
                                    "--isa-deviation-k -300"}) {
    EXPECT_EQ(run(in + " " + option + " --out " + d + "/bad"), 2) << option;
    EXPECT_NE(err().find(option.substr(0, option.find(' '))), std::string::npos) << err();
    EXPECT_FALSE(fs::exists(dir / "bad")) << option;
  }
  // SITES.json: a site height, an antenna height and a rotation period out of range.
  nlohmann::json sites = read_json_file(kData + "sites.json");
  for (const auto& [field, value] : {std::pair<std::string, double>{"ground_height_m", 1e9},
                                     {"antenna_height_m", -1e6}, {"rotation_period_s", -4.0}}) {
    nlohmann::json s = sites;
    s["sites"][0][field] = value;
    std::ofstream(dir / "sites.json") << s.dump(1);
    EXPECT_EQ(run("import asterix " + rec + " --sites " + d + "/sites.json --out " + d + "/bad"), 2) << field;
    EXPECT_NE(err().find(field), std::string::npos) << err();
    EXPECT_FALSE(fs::exists(dir / "bad")) << field;
  }
  // PLOTS.csv cannot be written (a directory of that name): no SENSORS.json nor IMPORT.json either;
  // without --force the directory, not empty, is refused first.
  fs::create_directories(dir / "out" / "PLOTS.csv");
  EXPECT_EQ(run(in + " --out " + d + "/out"), 2);
  EXPECT_NE(err().find("--force"), std::string::npos) << err();
  EXPECT_EQ(run(in + " --out " + d + "/out --force"), 2);
  EXPECT_NE(err().find("PLOTS.csv"), std::string::npos) << err();
  EXPECT_FALSE(fs::exists(dir / "out" / "SENSORS.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "IMPORT.json"));
  // An earlier import is not replaced without --force.
  ASSERT_EQ(run(in + " --out " + d + "/again"), 0) << err();
  const std::string first = read_json_file(d + "/again/IMPORT.json").dump();
  EXPECT_EQ(run(in + " --sigma-range-m 70 --out " + d + "/again"), 2);
  EXPECT_NE(err().find("--force"), std::string::npos) << err();
  EXPECT_EQ(read_json_file(d + "/again/IMPORT.json").dump(), first);
  EXPECT_EQ(run(in + " --sigma-range-m 70 --out " + d + "/again --force"), 0) << err();
}

// simulate --asterix writes ESTIMATE.json; the import given it (or the same lists by --estimate)
// estimates what ssr-3d does — B's range gain, C's clock offset — and solve then finds no lack in
// the model, while the plain import (range and azimuth only) is warned about by model_check.
// Bad --estimate values and files are input errors that write nothing.
TEST(AsterixCli, EstimateKeepsTheScenariosRangeGainAndClockOffset) {
  const ScratchCli run("regbench_asterix_estimate");
  const fs::path& dir = run.dir();
  const std::string d = dir.string();
  auto err = [&] { return run.err(); };
  ASSERT_EQ(run("simulate ssr-3d --out " + d + "/sim --asterix " + d + "/sim.ast"), 0) << err();
  const std::string import = "import asterix " + d + "/sim.ast --sites " + d + "/sim/SITES.json ";
  ASSERT_EQ(run(import + "--out " + d + "/plain"), 0) << err();
  ASSERT_EQ(run(import + "--estimate-file " + d + "/sim/ESTIMATE.json --out " + d + "/kept"), 0) << err();
  ASSERT_EQ(run(import + "--estimate B=range,azimuth,range_gain --estimate C=range,azimuth,time --out " + d + "/opts"),
            0)
      << err();
  // The import says what it estimates, and that range and azimuth alone are its default.
  ASSERT_EQ(run(import + "--out " + d + "/plain2"), 0) << err();
  EXPECT_NE(err().find("estimated per sensor: A, B, D, C: range, azimuth (the import's default"), std::string::npos)
      << err();
  ASSERT_EQ(run(import + "--estimate-file " + d + "/sim/ESTIMATE.json --out " + d + "/kept2"), 0) << err();
  EXPECT_NE(err().find("estimated per sensor: A, D: range, azimuth; B: range, azimuth, range_gain; C: range, "
                       "azimuth, time\n"),
            std::string::npos)
      << err();
  const nlohmann::json kept = read_json_file(d + "/kept/SENSORS.json");
  EXPECT_EQ(kept, read_json_file(d + "/opts/SENSORS.json"));
  std::map<std::string, nlohmann::json> estimate;
  for (const auto& s : kept["sensors"]) estimate[s["id"].get<std::string>()] = s["estimate"];
  EXPECT_EQ(estimate["A"], nlohmann::json({"range", "azimuth"}));
  EXPECT_EQ(estimate["B"], nlohmann::json({"range", "azimuth", "range_gain"}));
  EXPECT_EQ(estimate["C"], nlohmann::json({"range", "azimuth", "time"}));

  const nlohmann::json truth = read_json_file(d + "/sim/TRUTH.json");
  auto solve = [&](const std::string& in) {
    EXPECT_EQ(run("solve --sensors " + d + "/" + in + "/SENSORS.json --plots " + d + "/" + in +
                  "/PLOTS.csv --method ml-track --threads 2 --out " + d + "/" + in + "/RESULT.json"),
              0)
        << err();
    return read_json_file(d + "/" + in + "/RESULT.json");
  };
  const nlohmann::json with = solve("kept");
  EXPECT_TRUE(with["model_check"]["warnings"].empty()) << with["model_check"].dump(1);
  // C's clock offset and B's gain are estimated within 5 of ml-track's own sigma of the truth.
  const auto& m = with["methods"][0];
  for (const auto& [sensor, field] : {std::pair<std::string, std::string>{"C", "time_s"}, {"B", "range_gain"},
                                      {"C", "range_m"}}) {
    const double e = m["biases"][sensor][field].get<double>() - truth["biases"][sensor][field].get<double>();
    EXPECT_LE(std::abs(e), 5.0 * m["sigma"][sensor][field].get<double>()) << sensor << "." << field;
  }
  const nlohmann::json without = solve("plain");
  EXPECT_TRUE(without["model_check"]["sensors"]["C"]["exceeds"].get<bool>()) << without["model_check"].dump(1);
  EXPECT_FALSE(without["model_check"]["warnings"].empty());
  EXPECT_NE(err().find("warning: sensor C"), std::string::npos) << err();

  // Bad values: exit status 2, the option or the file's field named, nothing written.
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--estimate Z=range", "no sensor 'Z'"},
      {"--estimate B=range,elevation", "range_azimuth_height"},
      {"--estimate B=range,range", "listed twice"},
      {"--estimate B", "expected SENSOR=COMPONENT"},
      {"--estimate B=gain", "unknown bias component"},
  };
  for (const auto& [args, what] : bad) {
    EXPECT_EQ(run(import + args + " --out " + d + "/bad"), 2) << args;
    EXPECT_NE(err().find(what), std::string::npos) << args << ": " << err();
    EXPECT_NE(err().find("--estimate"), std::string::npos) << err();
    EXPECT_FALSE(fs::exists(dir / "bad")) << args;
  }
  std::ofstream(dir / "typo.json") << "{\"sensors\": [\n {\"id\": \"B\", \"estmate\": [\"range\"]}]}\n";
  EXPECT_EQ(run(import + "--estimate-file " + d + "/typo.json --out " + d + "/bad"), 2);
  EXPECT_NE(err().find(d + "/typo.json:2"), std::string::npos) << err();
  EXPECT_NE(err().find("estmate"), std::string::npos) << err();
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// A raw recording whose first block is corrupt: whichever container the detection guesses, the
// error names byte offset 0 (the first invalid block of the raw reading), not a later offset of
// another container's reading of the same bytes, and says how to choose the container.
TEST(AsterixContainers, ACorruptFirstBlockIsNamedAtItsOffset) {
  const Bytes gps = read_file_bytes(kData + "068test_rrd3.gps");
  const FileContents all = decode_bytes(gps, "rrd3", {});
  Bytes raw;
  for (const DecodedBlock& b : all.blocks)
    raw.insert(raw.end(), gps.begin() + static_cast<long>(b.offset),
               gps.begin() + static_cast<long>(b.offset + b.length));
  ASSERT_EQ(decode_bytes(raw, "raw", {}).blocks.size(), all.blocks.size());
  for (const std::uint8_t len : {std::uint8_t{0}, std::uint8_t{2}}) {  // LEN 2 < 3; LEN 0
    Bytes bad = raw;
    bad[1] = 0;
    bad[2] = len;
    const std::string msg = input_error([&] { decode_bytes(bad, "bad.raw", {}); });
    EXPECT_NE(msg.find("byte offset 0"), std::string::npos) << msg;
    // Read as raw, the error is at offset 0 itself; read as another container (a guess), the
    // guess is said and --container offered.
    if (msg.find("byte offset 0:") == std::string::npos) {
      EXPECT_NE(msg.find("--container"), std::string::npos) << msg;
    }
  }
}

// A recording of which only one sensor has plots (here: a sites file naming one of its radars) is
// written for inspection (results/real inspects one), with the import's warning that solve can
// estimate nothing from it. Its SENSORS.json reads back, and solve, a degenerate problem rather
// than an error, writes a RESULT.json that says every free component is unobservable, with no
// method claiming an answer: exit status 1 (no method has one), as when every method fails.
TEST(AsterixCli, ImportOfOneSensorWarnsAndSolveSaysNothingIsObservable) {
  const ScratchCli run("regbench_asterix_one_sensor");
  nlohmann::json sites = read_json_file(kData + "sites.json");
  sites["sites"] = nlohmann::json::array({sites["sites"][0]});
  std::ofstream(run.dir() / "one.json") << sites.dump(1);
  const std::string d = run.dir().string();
  EXPECT_EQ(run("import asterix " + kData + "068test_rrd3.gps --sites " + d + "/one.json --out " + d + "/out"), 0);
  EXPECT_NE(run.err().find("relative biases need two"), std::string::npos) << run.err();
  ASSERT_TRUE(fs::exists(run.dir() / "out" / "PLOTS.csv"));

  const std::string data = " --sensors " + d + "/out/SENSORS.json --plots " + d + "/out/PLOTS.csv";
  const std::vector<std::string> methods = {"ml-track", "gls", "askf", "paper-ga", "median"};
  std::string args = "solve" + data + " --threads 1 --out " + d + "/RESULT.json";
  for (const std::string& m : methods) args += " --method " + m;
  EXPECT_EQ(run(args), 1) << run.err();
  EXPECT_NE(run.err().find("nothing can be estimated"), std::string::npos) << run.err();  // said, not only in the file
  const nlohmann::json result = read_json_file(d + "/RESULT.json");
  ASSERT_EQ(result.at("methods").size(), methods.size());
  for (const auto& m : result.at("methods")) {
    EXPECT_FALSE(m.at("ok").get<bool>()) << m;
    EXPECT_EQ(m.at("termination"), "failed") << m;
    EXPECT_NE(m.at("message").get<std::string>().find("one sensor"), std::string::npos) << m;
    EXPECT_FALSE(m.contains("biases")) << m;
  }
  const std::size_t free = result.at("parameters").size();
  ASSERT_GT(free, 0u);
  const auto& obs = result.at("observability");
  EXPECT_EQ(obs.at("rank"), 0);
  EXPECT_EQ(obs.at("parameters"), free);
  EXPECT_FALSE(obs.at("full_rank").get<bool>());
  EXPECT_EQ(obs.at("unobservable").size(), free);  // every free component, in words
  for (const auto& [id, components] : result.at("crlb").at("sigma").items())
    for (const auto& [c, sigma] : components.items()) EXPECT_TRUE(sigma.is_null()) << id << " " << c;
  EXPECT_NE(result.at("single_sensor").get<std::string>().find("add a second sensor"), std::string::npos);

  // A window shard has no part to write: refused as input, nothing written.
  EXPECT_EQ(run("solve" + data + " --method gls --window 600 --window-shard 1/2 --out " + d + "/part.json"), 2);
  EXPECT_NE(run.err().find("one sensor"), std::string::npos) << run.err();
  EXPECT_FALSE(fs::exists(run.dir() / "part.json"));
}
