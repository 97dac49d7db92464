// ASTERIX encoding (the inverse of decoder.cpp's interpreters, same LSBs).
#include "regbench/scenarios/io/asterix/encoder.hpp"

#include <cmath>
#include <map>

#include "regbench/core/error.hpp"

namespace regbench::scenarios::asterix {

namespace {

// Items by FRN; the FSPEC is built from the keys.
class RecordWriter {
 public:
  Bytes& item(int frn) { return items_[frn]; }
  Bytes finish() const {
    int max_frn = items_.empty() ? 1 : items_.rbegin()->first;
    const int octets = (max_frn + 6) / 7;
    Bytes out(static_cast<std::size_t>(octets), 0);
    for (const auto& [frn, bytes] : items_) {
      const int k = frn - 1;
      out[static_cast<std::size_t>(k / 7)] |= static_cast<std::uint8_t>(0x80 >> (k % 7));
    }
    for (int k = 0; k + 1 < octets; ++k) out[static_cast<std::size_t>(k)] |= 1;
    for (const auto& [frn, bytes] : items_) out.insert(out.end(), bytes.begin(), bytes.end());
    return out;
  }

 private:
  std::map<int, Bytes> items_;
};

// Rounds v / lsb to an integer inside [lo, hi]; else an InputError naming the item.
std::int64_t quantise(double v, double lsb, std::int64_t lo, std::int64_t hi, const char* item) {
  const double q = std::round(v / lsb);
  if (!std::isfinite(q) || q < static_cast<double>(lo) || q > static_cast<double>(hi))
    throw InputError("", 0, item, "value " + std::to_string(v) + " cannot be encoded (outside the item's range)");
  return static_cast<std::int64_t>(q);
}
void put(Bytes& b, std::uint64_t v, int octets) {
  for (int k = octets - 1; k >= 0; --k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_time(Bytes& b, double t, const char* item) { put(b, static_cast<std::uint64_t>(quantise(t, 1.0 / 128.0, 0, (1 << 24) - 1, item)), 3); }
void put_source(Bytes& b, const DataSource& s) {
  b.push_back(static_cast<std::uint8_t>(s.sac));
  b.push_back(static_cast<std::uint8_t>(s.sic));
}
void put_mode3a(Bytes& b, const Mode3A& m) {
  put(b, (m.v ? 0x8000u : 0u) | (m.g ? 0x4000u : 0u) | (m.l ? 0x2000u : 0u) | (static_cast<unsigned>(m.code) & 0x0FFFu), 2);
}
std::uint64_t twos(std::int64_t v, int bits) { return static_cast<std::uint64_t>(v) & ((std::uint64_t{1} << bits) - 1); }
void put_angle16(Bytes& b, double deg) {
  double a = std::fmod(deg, 360.0);
  if (a < 0) a += 360.0;
  put(b, static_cast<std::uint64_t>(std::llround(a / (360.0 / 65536.0))) & 0xFFFF, 2);
}
void put_identification(Bytes& b, const std::string& id) {
  std::uint64_t v = 0;
  for (std::size_t k = 0; k < 8; ++k) {
    const char c = k < id.size() ? id[k] : ' ';
    int x = 32;
    if (c >= 'A' && c <= 'Z') x = c - 'A' + 1;
    else if (c >= '0' && c <= '9') x = c - '0' + 48;
    v = (v << 6) | static_cast<std::uint64_t>(x);
  }
  put(b, v, 6);
}

}  // namespace

Bytes encode_record(const Cat048Report& r) {
  RecordWriter w;
  if (r.source) put_source(w.item(1), *r.source);
  if (r.time_of_day_s) put_time(w.item(2), *r.time_of_day_s, "I048/140");
  if (!r.descriptor.empty()) w.item(3) = r.descriptor;
  if (r.position) {
    Bytes& b = w.item(4);
    put(b, static_cast<std::uint64_t>(quantise(r.position->rho_nm, 1.0 / 256.0, 0, 65535, "I048/040 RHO")), 2);
    put_angle16(b, r.position->theta_deg);
  }
  if (r.mode3a) put_mode3a(w.item(5), *r.mode3a);
  if (r.flight_level) {
    const FlightLevel& f = *r.flight_level;
    put(w.item(6), (f.v ? 0x8000u : 0u) | (f.g ? 0x4000u : 0u) |
                       twos(quantise(f.fl, 0.25, -8192, 8191, "I048/090"), 14), 2);
  }
  if (r.plot) {
    const PlotCharacteristics& p = *r.plot;
    Bytes body;
    std::uint8_t primary = 0;
    auto sub = [&](int k, std::int64_t v) {
      primary |= static_cast<std::uint8_t>(0x80 >> k);
      body.push_back(static_cast<std::uint8_t>(v & 0xFF));
    };
    if (p.srl_deg) sub(0, quantise(*p.srl_deg, 360.0 / 8192.0, 0, 255, "I048/130 SRL"));
    if (p.srr) sub(1, *p.srr);
    if (p.sam_dbm) sub(2, *p.sam_dbm);
    if (p.prl_deg) sub(3, quantise(*p.prl_deg, 360.0 / 8192.0, 0, 255, "I048/130 PRL"));
    if (p.pam_dbm) sub(4, *p.pam_dbm);
    if (p.rpd_nm) sub(5, quantise(*p.rpd_nm, 1.0 / 256.0, -128, 127, "I048/130 RPD"));
    if (p.apd_deg) sub(6, quantise(*p.apd_deg, 360.0 / 16384.0, -128, 127, "I048/130 APD"));
    Bytes& b = w.item(7);
    b.push_back(primary);
    b.insert(b.end(), body.begin(), body.end());
  }
  if (r.address) put(w.item(8), *r.address & 0xFFFFFFu, 3);
  if (r.identification) put_identification(w.item(9), *r.identification);
  if (!r.mode_s_mb.empty()) {
    Bytes& b = w.item(10);
    b.push_back(static_cast<std::uint8_t>(r.mode_s_mb.size()));
    for (const auto& mb : r.mode_s_mb) b.insert(b.end(), mb.begin(), mb.end());
  }
  if (r.track_number) put(w.item(11), static_cast<std::uint64_t>(*r.track_number) & 0x0FFF, 2);
  if (r.cartesian_nm) {
    Bytes& b = w.item(12);
    put(b, twos(quantise((*r.cartesian_nm)[0], 1.0 / 128.0, -32768, 32767, "I048/042 X"), 16), 2);
    put(b, twos(quantise((*r.cartesian_nm)[1], 1.0 / 128.0, -32768, 32767, "I048/042 Y"), 16), 2);
  }
  if (r.velocity) {
    Bytes& b = w.item(13);
    put(b, static_cast<std::uint64_t>(quantise(r.velocity->ground_speed_nm_s, 1.0 / 16384.0, 0, 65535, "I048/200 GSP")), 2);
    put_angle16(b, r.velocity->heading_deg);
  }
  if (!r.track_status.empty()) w.item(14) = r.track_status;
  if (r.comms) {
    const CommsCapability& c = *r.comms;
    put(w.item(21), (static_cast<unsigned>(c.com & 7) << 13) | (static_cast<unsigned>(c.stat & 7) << 10) |
                        (static_cast<unsigned>(c.si & 1) << 9) | (static_cast<unsigned>(c.mssc & 1) << 7) |
                        (static_cast<unsigned>(c.arc & 1) << 6) | (static_cast<unsigned>(c.aic & 1) << 5) |
                        (static_cast<unsigned>(c.b1a & 1) << 4) | static_cast<unsigned>(c.b1b & 15), 2);
  }
  return w.finish();
}

Bytes encode_record(const ServiceMessage& m) {
  RecordWriter w;
  if (m.source) put_source(w.item(1), *m.source);
  if (m.message_type) w.item(2).push_back(static_cast<std::uint8_t>(*m.message_type));
  if (m.time_of_day_s) put_time(w.item(3), *m.time_of_day_s, "I034/030");
  if (m.sector_deg) w.item(4).push_back(static_cast<std::uint8_t>(quantise(std::fmod(*m.sector_deg, 360.0), 360.0 / 256.0, 0, 255, "I034/020")));
  if (m.rotation_period_s) put(w.item(5), static_cast<std::uint64_t>(quantise(*m.rotation_period_s, 1.0 / 128.0, 0, 65535, "I034/041")), 2);
  return w.finish();
}

Bytes encode_record(const Cat021Report& r) {
  RecordWriter w;
  if (r.source) put_source(w.item(1), *r.source);
  if (!r.descriptor.empty()) w.item(2) = r.descriptor;
  if (r.track_number) put(w.item(3), static_cast<std::uint64_t>(*r.track_number) & 0x0FFF, 2);
  if (r.time_applicability_position_s) put_time(w.item(5), *r.time_applicability_position_s, "I021/071");
  if (r.position_deg) {
    Bytes& b = w.item(6);
    put(b, twos(quantise((*r.position_deg)[0], 180.0 / 8388608.0, -8388608, 8388607, "I021/130 LAT"), 24), 3);
    put(b, twos(quantise((*r.position_deg)[1], 180.0 / 8388608.0, -8388608, 8388607, "I021/130 LON"), 24), 3);
  }
  if (r.position_hr_deg) {
    Bytes& b = w.item(7);
    put(b, twos(quantise((*r.position_hr_deg)[0], 180.0 / 1073741824.0, -1073741824, 1073741823, "I021/131 LAT"), 32), 4);
    put(b, twos(quantise((*r.position_hr_deg)[1], 180.0 / 1073741824.0, -2147483647, 2147483647, "I021/131 LON"), 32), 4);
  }
  if (r.time_applicability_velocity_s) put_time(w.item(8), *r.time_applicability_velocity_s, "I021/072");
  if (r.air_speed) {
    const auto& a = *r.air_speed;
    put(w.item(9), (a.mach ? 0x8000u : 0u) |
                       static_cast<std::uint64_t>(quantise(a.value, a.mach ? 0.001 : 1.0 / 16384.0, 0, 32767, "I021/150")), 2);
  }
  if (r.address) put(w.item(11), *r.address & 0xFFFFFFu, 3);
  if (r.time_reception_position_s) put_time(w.item(12), *r.time_reception_position_s, "I021/073");
  if (r.time_reception_velocity_s) put_time(w.item(14), *r.time_reception_velocity_s, "I021/075");
  if (r.geometric_height_ft) put(w.item(16), twos(quantise(*r.geometric_height_ft, 6.25, -32768, 32767, "I021/140"), 16), 2);
  if (!r.quality.empty()) w.item(17) = r.quality;
  if (r.mode3a) put(w.item(19), static_cast<std::uint64_t>(r.mode3a->code) & 0x0FFF, 2);
  if (r.flight_level) put(w.item(21), twos(quantise(*r.flight_level, 0.25, -32768, 32767, "I021/145"), 16), 2);
  if (r.barometric_vertical_rate_ft_min)
    put(w.item(24), twos(quantise(*r.barometric_vertical_rate_ft_min, 6.25, -16384, 16383, "I021/155"), 15), 2);
  if (r.geometric_vertical_rate_ft_min)
    put(w.item(25), twos(quantise(*r.geometric_vertical_rate_ft_min, 6.25, -16384, 16383, "I021/157"), 15), 2);
  if (r.ground_vector) {
    Bytes& b = w.item(26);
    put(b, static_cast<std::uint64_t>(quantise(r.ground_vector->ground_speed_nm_s, 1.0 / 16384.0, 0, 32767, "I021/160 GS")), 2);
    put_angle16(b, r.ground_vector->heading_deg);
  }
  if (r.time_transmission_s) put_time(w.item(28), *r.time_transmission_s, "I021/077");
  if (r.identification) put_identification(w.item(29), *r.identification);
  return w.finish();
}

Bytes make_block(int category, const std::vector<Bytes>& records) {
  Bytes b = {static_cast<std::uint8_t>(category), 0, 0};
  for (const Bytes& r : records) b.insert(b.end(), r.begin(), r.end());
  if (b.size() > 65535) throw InputError("", 0, "block", "a data block cannot exceed 65,535 octets");
  b[1] = static_cast<std::uint8_t>(b.size() >> 8);
  b[2] = static_cast<std::uint8_t>(b.size());
  return b;
}

}  // namespace regbench::scenarios::asterix
