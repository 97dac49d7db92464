// Our ASTERIX decoder against Wireshark's dissector (tshark): the two public recordings and a set
// of encoded reports (CAT021 included, which the recordings lack) are wrapped one data block per
// UDP datagram in a pcap, decoded by `tshark -T json`, and every field our decoder produces is
// compared, report by report, with tshark's value of the same item and subfield. Skipped when
// tshark is not installed. Numbers agree when they differ by less than tshark's printing
// precision (15 significant digits).
//
// Two known differences of Wireshark 4.0 from the specifications, where ours follows the
// specification: it reads every CAT001 record with the plot UAP (CAT001 chooses plot or track by
// I001/020 TYP), so blocks with CAT001 track reports are not compared; and it reads I048/090 as
// unsigned (two's complement in the specification), so the encoded flight levels are >= 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/asterix/encoder.hpp"
#include "support/scratch.hpp"

using namespace regbench::scenarios::asterix;
using nlohmann::json;

namespace {

bool have_tshark() { return std::system("command -v tshark >/dev/null 2>&1") == 0; }

// One field we decoded: where tshark keeps it (keys from the message down; "#k" = element k of a
// repetitive item) and its value.
struct Expect {
  std::vector<std::string> path;
  std::variant<double, std::string> value;
};

class Fields {
 public:
  explicit Fields(std::string prefix) : prefix_(std::move(prefix)) {}
  // item "040", subfield "RHO" → asterix.048_040 / asterix.048_040_RHO
  void num(const std::string& item, const std::string& sub, double v) {
    out.push_back({{key(item), key(item) + "_" + sub}, v});
  }
  void str(const std::string& item, const std::string& sub, const std::string& v) {
    out.push_back({{key(item), key(item) + "_" + sub}, v});
  }
  void num_path(std::vector<std::string> path, double v) { out.push_back({std::move(path), v}); }
  std::string key(const std::string& item) const { return "asterix." + prefix_ + "_" + item; }
  std::vector<Expect> out;

 private:
  std::string prefix_;
};

void source(Fields& f, const std::optional<DataSource>& s, const char* item = "010") {
  if (!s) return;
  f.num(item, "SAC", s->sac);
  f.num(item, "SIC", s->sic);
}

std::vector<Expect> fields_of(const Cat048Report& r) {
  Fields f("048");
  source(f, r.source);
  if (r.time_of_day_s) f.num("140", "VALUE", *r.time_of_day_s);
  if (!r.descriptor.empty()) {
    const int b = r.descriptor[0];
    f.num("020", "TYP", b >> 5);
    f.num("020", "SIM", (b >> 4) & 1);
    f.num("020", "RDP", (b >> 3) & 1);
    f.num("020", "SPI", (b >> 2) & 1);
    f.num("020", "RAB", (b >> 1) & 1);
  }
  if (r.position) {
    f.num("040", "RHO", r.position->rho_nm);
    f.num("040", "THETA", r.position->theta_deg);
  }
  if (r.mode3a) {
    f.num("070", "V", r.mode3a->v);
    f.num("070", "G", r.mode3a->g);
    f.num("070", "L", r.mode3a->l);
    f.num("070", "MODE3A", r.mode3a->code);  // tshark prints the 12-bit code in decimal
  }
  if (r.flight_level) {
    f.num("090", "V", r.flight_level->v);
    f.num("090", "G", r.flight_level->g);
    f.num("090", "FL", r.flight_level->fl);
  }
  if (r.plot) {
    const PlotCharacteristics& p = *r.plot;
    auto sub = [&](const char* name, const auto& v) {
      if (v) f.num_path({f.key("130"), f.key("130") + "_" + name, f.key("130") + "_" + name + "_VALUE"}, static_cast<double>(*v));
    };
    sub("SRL", p.srl_deg); sub("SRR", p.srr); sub("SAM", p.sam_dbm); sub("PRL", p.prl_deg);
    sub("PAM", p.pam_dbm); sub("RPD", p.rpd_nm); sub("APD", p.apd_deg);
  }
  if (r.address) f.num("220", "VALUE", *r.address);
  if (r.identification) f.str("240", "VALUE", *r.identification);
  if (!r.mode_s_mb.empty()) {
    f.num_path({f.key("250"), "asterix.counter"}, static_cast<double>(r.mode_s_mb.size()));
    for (std::size_t k = 0; k < r.mode_s_mb.size(); ++k) {
      const auto& mb = r.mode_s_mb[k];
      double v = 0;
      for (int j = 0; j < 7; ++j) v = v * 256 + mb[static_cast<std::size_t>(j)];
      const std::string e = "#" + std::to_string(k);
      f.num_path({f.key("250"), f.key("250"), e, f.key("250") + "_MBDATA"}, v);
      f.num_path({f.key("250"), f.key("250"), e, f.key("250") + "_BDS1"}, mb[7] >> 4);
      f.num_path({f.key("250"), f.key("250"), e, f.key("250") + "_BDS2"}, mb[7] & 15);
    }
  }
  if (r.track_number) f.num("161", "TRN", *r.track_number);
  if (r.cartesian_nm) {
    f.num("042", "X", (*r.cartesian_nm)[0]);
    f.num("042", "Y", (*r.cartesian_nm)[1]);
  }
  if (r.velocity) {
    f.num("200", "GSP", r.velocity->ground_speed_nm_s);
    f.num("200", "HDG", r.velocity->heading_deg);
  }
  if (!r.track_status.empty()) {
    const int b = r.track_status[0];
    f.num("170", "CNF", b >> 7);
    f.num("170", "RAD", (b >> 5) & 3);
    f.num("170", "DOU", (b >> 4) & 1);
    f.num("170", "MAH", (b >> 3) & 1);
    f.num("170", "CDM", (b >> 1) & 3);
  }
  if (r.comms) {
    const CommsCapability& c = *r.comms;
    f.num("230", "COM", c.com); f.num("230", "STAT", c.stat); f.num("230", "SI", c.si);
    f.num("230", "MSSC", c.mssc); f.num("230", "ARC", c.arc); f.num("230", "AIC", c.aic);
    f.num("230", "B1A", c.b1a); f.num("230", "B1B", c.b1b);
  }
  return f.out;
}

std::vector<Expect> fields_of(const Cat001Report& r) {
  Fields f("001");
  source(f, r.source);
  if (!r.descriptor.empty()) f.num("020", "TYP", r.descriptor[0] >> 7);
  if (r.position) {
    f.num("040", "RHO", r.position->rho_nm);
    f.num("040", "THETA", r.position->theta_deg);
  }
  if (r.mode3a) f.num("070", "MODE3A", r.mode3a->code);  // tshark prints the 12-bit code in decimal
  if (r.flight_level) f.num("090", "HGT", r.flight_level->fl);
  if (r.truncated_time_s) f.num("141", "VALUE", *r.truncated_time_s);
  if (r.track_number) f.num("161", "TPN", *r.track_number);
  if (r.velocity) {
    f.num("200", "GSP", r.velocity->ground_speed_nm_s);
    f.num("200", "HDG", r.velocity->heading_deg);
  }
  return f.out;
}

std::vector<Expect> fields_of(const ServiceMessage& m) {
  Fields f(m.category == 2 ? "002" : "034");
  source(f, m.source);
  const bool c2 = m.category == 2;
  if (m.message_type) f.num("000", "VALUE", *m.message_type);
  if (m.time_of_day_s) f.num("030", "VALUE", *m.time_of_day_s);
  if (m.sector_deg) f.num("020", "VALUE", *m.sector_deg);
  if (m.rotation_period_s) f.num("041", "VALUE", *m.rotation_period_s);
  (void)c2;
  return f.out;
}

std::vector<Expect> fields_of(const Cat021Report& r) {
  Fields f("021");
  source(f, r.source);
  if (!r.descriptor.empty()) f.num("040", "ATP", r.descriptor[0] >> 5);
  if (r.track_number) f.num("161", "TRNUM", *r.track_number);
  if (r.time_applicability_position_s) f.num("071", "VALUE", *r.time_applicability_position_s);
  if (r.time_applicability_velocity_s) f.num("072", "VALUE", *r.time_applicability_velocity_s);
  if (r.time_reception_position_s) f.num("073", "VALUE", *r.time_reception_position_s);
  if (r.time_reception_velocity_s) f.num("075", "VALUE", *r.time_reception_velocity_s);
  if (r.time_transmission_s) f.num("077", "VALUE", *r.time_transmission_s);
  if (r.position_deg) {
    f.num("130", "LAT", (*r.position_deg)[0]);
    f.num("130", "LON", (*r.position_deg)[1]);
  }
  if (r.position_hr_deg) {
    f.num("131", "LAT", (*r.position_hr_deg)[0]);
    f.num("131", "LON", (*r.position_hr_deg)[1]);
  }
  if (r.geometric_height_ft) f.num("140", "VALUE", *r.geometric_height_ft);
  if (r.flight_level) f.num("145", "VALUE", *r.flight_level);
  if (r.address) f.num("080", "VALUE", *r.address);
  if (!r.quality.empty()) {
    f.num("090", "NUCRNACV", r.quality[0] >> 5);
    f.num("090", "NUCPNIC", (r.quality[0] >> 1) & 15);
  }
  if (r.mode3a) f.num("070", "MODE3A", r.mode3a->code);  // tshark prints the 12-bit code in decimal
  if (r.air_speed) {
    f.num("150", "IM", r.air_speed->mach);
    // tshark prints the raw count (its LSB depends on IM).
    f.num("150", "AS", std::round(r.air_speed->value / (r.air_speed->mach ? 0.001 : 1.0 / 16384.0)));
  }
  if (r.barometric_vertical_rate_ft_min) f.num("155", "BVR", *r.barometric_vertical_rate_ft_min);
  if (r.geometric_vertical_rate_ft_min) f.num("157", "GVR", *r.geometric_vertical_rate_ft_min);
  if (r.ground_vector) {
    f.num("160", "GS", r.ground_vector->ground_speed_nm_s);
    f.num("160", "TA", r.ground_vector->heading_deg);
  }
  if (r.identification) f.str("170", "VALUE", *r.identification);
  return f.out;
}

const json* walk(const json& msg, const std::vector<std::string>& path) {
  const json* j = &msg;
  for (const std::string& k : path) {
    if (k[0] == '#') {
      const std::size_t i = std::stoul(k.substr(1));
      if (j->is_array()) {
        if (i >= j->size()) return nullptr;
        j = &(*j)[i];
      } else if (i != 0) {
        return nullptr;
      }
      continue;
    }
    if (!j->is_object() || !j->contains(k)) return nullptr;
    j = &(*j)[k];
  }
  return j;
}

double tshark_number(const std::string& s) {
  if (s.rfind("0x", 0) == 0) return static_cast<double>(std::stoull(s, nullptr, 16));
  return std::stod(s);
}

struct Tally {
  long reports = 0, fields = 0, mismatches = 0, track_blocks_skipped = 0;
  std::vector<std::string> first;
};

void compare(const json& msg, const std::vector<Expect>& ex, const std::string& where, Tally& t) {
  ++t.reports;
  for (const Expect& e : ex) {
    ++t.fields;
    std::string path;
    for (const auto& k : e.path) path += "/" + k;
    const json* v = walk(msg, e.path);
    std::string problem;
    if (!v || !v->is_string()) {
      problem = "tshark has no such field";
    } else if (std::holds_alternative<double>(e.value)) {
      const double ours = std::get<double>(e.value), theirs = tshark_number(v->get<std::string>());
      if (!(std::abs(ours - theirs) <= 1e-12 * std::max(1.0, std::abs(ours)) + 1e-12))
        problem = "ours " + std::to_string(ours) + ", tshark " + v->get<std::string>();
    } else if (std::get<std::string>(e.value) != v->get<std::string>()) {
      problem = "ours '" + std::get<std::string>(e.value) + "', tshark '" + v->get<std::string>() + "'";
    }
    if (!problem.empty()) {
      ++t.mismatches;
      if (t.first.size() < 20) t.first.push_back(where + " " + path + ": " + problem);
    }
  }
}

json run_tshark(const std::vector<std::vector<std::uint8_t>>& blocks, const std::string& name) {
  const std::filesystem::path pcap = regbench::test_support::scratch_path("tshark_" + name + ".pcap");
  const auto bytes = make_pcap(blocks, 8600);
  std::ofstream(pcap, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  const std::string cmd = "tshark -r '" + pcap.string() +
                          "' -d udp.port==8600,asterix -T json --no-duplicate-keys -J asterix 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string text;
  char buf[65536];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  pclose(p);
  std::filesystem::remove(pcap);
  return json::parse(text);
}

std::vector<json> messages_of(const json& packet) {
  const json& a = packet["_source"]["layers"]["asterix"];
  const json& m = a["asterix.message"];
  if (m.is_array()) return {m.begin(), m.end()};
  return {m};
}

// Decodes `blocks` with ours and with tshark and compares them.
Tally compare_blocks(const std::vector<std::vector<std::uint8_t>>& blocks, const std::string& name) {
  const json packets = run_tshark(blocks, name);
  EXPECT_EQ(packets.size(), blocks.size());
  Tally t;
  for (std::size_t k = 0; k < blocks.size() && k < packets.size(); ++k) {
    const DecodedBlock b = decode_block(blocks[k].data(), blocks[k].size(), 0);
    if (!b.known_category) continue;
    // Wireshark 4.0 reads every CAT001 record with the plot UAP; CAT001 chooses plot or track by
    // I001/020 TYP. Blocks holding track reports are therefore not comparable.
    if (std::any_of(b.cat001.begin(), b.cat001.end(), [](const Cat001Report& r) { return r.track; })) {
      ++t.track_blocks_skipped;
      continue;
    }
    const std::vector<json> msgs = messages_of(packets[k]);
    EXPECT_EQ(static_cast<int>(msgs.size()), b.records) << name << " block " << k;
    std::size_t i = 0;
    const std::string where = name + " block " + std::to_string(k) + " CAT" + std::to_string(b.category);
    auto each = [&](const auto& reports) {
      for (const auto& r : reports)
        if (i < msgs.size()) {
          compare(msgs[i], fields_of(r), where + " record " + std::to_string(i), t);
          ++i;
        }
    };
    each(b.cat048);
    each(b.cat001);
    each(b.service);
    each(b.cat021);
  }
  return t;
}

std::vector<std::vector<std::uint8_t>> file_blocks(const std::string& path) {
  const auto bytes = read_file_bytes(path);
  const FileContents fc = decode_bytes(bytes, path, {});
  std::vector<std::vector<std::uint8_t>> out;
  for (const DecodedBlock& b : fc.blocks)
    out.emplace_back(bytes.begin() + static_cast<long>(b.offset), bytes.begin() + static_cast<long>(b.offset + b.length));
  return out;
}

std::vector<std::vector<std::uint8_t>> recording_blocks(const std::string& file) {
  return file_blocks(std::string(REGBENCH_SOURCE_DIR) + "/scenarios/data/realdata/" + file);
}

void report(const Tally& t, const std::string& name) {
  std::cout << name << ": " << t.reports << " reports, " << t.fields << " fields compared with tshark, "
            << t.mismatches << " mismatches; " << t.track_blocks_skipped
            << " blocks of CAT001 track reports not compared\n";
  for (const auto& s : t.first) std::cout << "  " << s << "\n";
}

}  // namespace

TEST(AsterixTshark, FiveRadarRecording) {
  if (!have_tshark()) GTEST_SKIP() << "tshark is not installed";
  const Tally t = compare_blocks(recording_blocks("068test_rrd3.gps"), "rrd3");
  report(t, "068test_rrd3.gps");
  EXPECT_GT(t.reports, 2000);
  EXPECT_EQ(t.mismatches, 0);
}

TEST(AsterixTshark, LongOneRadarRecording) {
  if (!have_tshark()) GTEST_SKIP() << "tshark is not installed";
  const Tally t = compare_blocks(recording_blocks("068test_bds30.gps"), "bds30");
  report(t, "068test_bds30.gps");
  EXPECT_GT(t.reports, 2700);
  EXPECT_EQ(t.mismatches, 0);
}

// Encoded reports with every field the encoder writes, signs and extremes included (CAT021 is not
// in the recordings): tshark must read back what the decoder reads.
TEST(AsterixTshark, EncodedReports) {
  if (!have_tshark()) GTEST_SKIP() << "tshark is not installed";
  std::vector<std::vector<std::uint8_t>> blocks;
  for (int k = 0; k < 8; ++k) {
    const double s = k / 7.0;
    Cat048Report r;
    r.source = DataSource{20 + k, 200 - k};
    r.time_of_day_s = 86399.99 * s;
    r.descriptor = {static_cast<std::uint8_t>((k << 5) | (k & 1 ? 0x08 : 0x04))};
    r.position = PolarPosition{255.9 * s, 359.99 * s};
    r.mode3a = Mode3A{k % 2 == 0, k % 3 == 0, false, (01234 + 511 * k) & 07777};
    // Non-negative: Wireshark 4.0 reads I048/090 as unsigned, the specification as two's
    // complement (ours; see test_asterix.cpp for negative flight levels).
    r.flight_level = FlightLevel{false, k == 3, 0.25 + 150.5 * k};
    PlotCharacteristics pc;
    pc.srl_deg = 0.5 + k; pc.srr = k; pc.sam_dbm = -70 + 9 * k; pc.prl_deg = 1.0 + 0.1 * k;
    pc.pam_dbm = -k; pc.rpd_nm = -0.4 + 0.1 * k; pc.apd_deg = -0.3 + 0.08 * k;
    r.plot = pc;
    r.address = 0x3C660Cu + 0x111111u * static_cast<unsigned>(k);
    r.identification = k % 2 ? "IBE1234 " : "DLH9   Z";
    r.mode_s_mb = {{{0x10, 0, 1, 6, 0, 0x26, 0, 0x10}}, {{0xA0, 0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0x40}}};
    r.track_number = 4095 - 500 * k;
    r.cartesian_nm = std::array<double, 2>{-200.0 + 55.5 * k, 180.25 - 40.0 * k};
    r.velocity = PolarVelocity{0.01 * k, 45.0 * k + 0.3};
    r.track_status = {static_cast<std::uint8_t>(0x80 * (k & 1) | (k % 4) << 5 | (k % 4) << 1)};
    r.comms = CommsCapability{k % 8, (k + 3) % 8, k & 1, 1, 0, 1, k & 1, 15 - k};
    blocks.push_back(make_block(48, {encode_record(r)}));

    ServiceMessage m;
    m.category = 34;
    m.source = DataSource{20, 4};
    m.message_type = 1 + k % 2;
    m.time_of_day_s = 43200.5 + k;
    m.sector_deg = 45.0 * k;
    m.rotation_period_s = 4.0 + 0.125 * k;
    blocks.push_back(make_block(34, {encode_record(m)}));

    Cat021Report a;
    a.source = DataSource{20, 100 + k};
    a.descriptor = {static_cast<std::uint8_t>(k << 5 & 0x60)};
    a.track_number = 17 * k;
    a.time_applicability_position_s = 1000.0 + 7777.5 * k;
    a.time_applicability_velocity_s = 1000.25 + 7777.5 * k;
    a.time_reception_position_s = 1000.5 + 7777.5 * k;
    a.time_reception_velocity_s = 1000.75 + 7777.5 * k;
    a.time_transmission_s = 1001.0 + 7777.5 * k;
    a.position_deg = std::array<double, 2>{-89.0 + 25.3 * k, -179.5 + 51.2 * k};
    a.position_hr_deg = std::array<double, 2>{40.123456789 - 11.0 * k, -3.987654321 + 20.0 * k};
    a.geometric_height_ft = -1000.0 + 6000.0 * k;
    a.flight_level = -10.0 + 60.25 * k;
    a.address = 0x340000u + static_cast<unsigned>(k);
    a.quality = {static_cast<std::uint8_t>(((k % 8) << 5) | ((k + 5) % 16) << 1)};
    a.mode3a = Mode3A{false, false, false, (07000 + 3 * k) & 07777};
    a.air_speed = Cat021Report::AirSpeed{k % 2 == 1, k % 2 ? 0.78 : 0.07};
    a.barometric_vertical_rate_ft_min = -3000.0 + 1000.0 * k;
    a.geometric_vertical_rate_ft_min = 2500.0 - 900.0 * k;
    a.ground_vector = PolarVelocity{0.05 + 0.01 * k, 359.0 - 40.0 * k};
    a.identification = "EZY" + std::to_string(100 + k) + "  ";
    blocks.push_back(make_block(21, {encode_record(a)}));
  }
  const Tally t = compare_blocks(blocks, "encoded");
  report(t, "encoded reports");
  EXPECT_EQ(t.reports, 24);
  EXPECT_EQ(t.mismatches, 0);
}

// Any recording (raw, pcap or GPS; e.g. one the project does not have):
// REGBENCH_ASTERIX_FILE=path build/bin/test_asterix_tshark --gtest_filter='*AnyFile*'
TEST(AsterixTshark, AnyFileFromTheEnvironment) {
  const char* path = std::getenv("REGBENCH_ASTERIX_FILE");
  if (!path) GTEST_SKIP() << "REGBENCH_ASTERIX_FILE is not set";
  if (!have_tshark()) GTEST_SKIP() << "tshark is not installed";
  const Tally t = compare_blocks(file_blocks(path), "file");
  report(t, path);
  EXPECT_GT(t.reports, 0);
  EXPECT_EQ(t.mismatches, 0);
}
