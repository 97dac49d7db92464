// ASTERIX decoding: the generic record machinery (FSPEC, UAP, item formats) and the category
// interpreters. Item layouts from the EUROCONTROL specifications (Part 2a CAT001, 2b CAT002 and
// CAT034, Part 4 CAT048, Part 12 CAT021 edition 2.x).
#include "regbench/scenarios/io/asterix/decoder.hpp"

#include <cstdio>
#include <utility>

namespace regbench::scenarios::asterix {

namespace {

// ---- item formats -------------------------------------------------------------------------------

enum class Kind { kSpare, kFixed, kExtended, kRepetitive, kCompound, kExplicit, kRfs };

struct Format {
  std::string name;  // "I048/040"
  Kind kind = Kind::kSpare;
  int n = 0;  // fixed: octets; repetitive: octets per element
  std::vector<Format> sub;  // compound: subfields in the order of the primary subfield's bits
};

Format spare() { return {"", Kind::kSpare, 0, {}}; }
Format fixed(std::string name, int n) { return {std::move(name), Kind::kFixed, n, {}}; }
Format extended(std::string name) { return {std::move(name), Kind::kExtended, 1, {}}; }
Format repetitive(std::string name, int n) { return {std::move(name), Kind::kRepetitive, n, {}}; }
Format explicit_(std::string name) { return {std::move(name), Kind::kExplicit, 0, {}}; }
Format rfs() { return {"RFS", Kind::kRfs, 0, {}}; }
Format compound(std::string name, std::vector<Format> sub) {
  return {std::move(name), Kind::kCompound, 0, std::move(sub)};
}

using Uap = std::vector<Format>;  // index = FRN − 1

const Uap& uap048() {
  static const Uap u = {
      fixed("I048/010", 2), fixed("I048/140", 3), extended("I048/020"), fixed("I048/040", 4),
      fixed("I048/070", 2), fixed("I048/090", 2),
      compound("I048/130", {fixed("SRL", 1), fixed("SRR", 1), fixed("SAM", 1), fixed("PRL", 1),
                            fixed("PAM", 1), fixed("RPD", 1), fixed("APD", 1)}),
      fixed("I048/220", 3), fixed("I048/240", 6), repetitive("I048/250", 8), fixed("I048/161", 2),
      fixed("I048/042", 4), fixed("I048/200", 4), extended("I048/170"),
      fixed("I048/210", 4), extended("I048/030"), fixed("I048/080", 2), fixed("I048/100", 4),
      fixed("I048/110", 2), compound("I048/120", {fixed("CAL", 2), repetitive("RDS", 6)}),
      fixed("I048/230", 2),
      fixed("I048/260", 7), fixed("I048/055", 1), fixed("I048/050", 2), fixed("I048/065", 1),
      fixed("I048/060", 2), explicit_("I048/SP"), explicit_("I048/RE")};
  return u;
}

const Uap& uap034() {
  static const Uap u = {
      fixed("I034/010", 2), fixed("I034/000", 1), fixed("I034/030", 3), fixed("I034/020", 1),
      fixed("I034/041", 2),
      compound("I034/050", {fixed("COM", 1), spare(), spare(), fixed("PSR", 1), fixed("SSR", 1),
                            fixed("MDS", 2)}),
      compound("I034/060", {fixed("COM", 1), spare(), spare(), fixed("PSR", 1), fixed("SSR", 1),
                            fixed("MDS", 1)}),
      repetitive("I034/070", 2), fixed("I034/100", 8), fixed("I034/110", 1), fixed("I034/120", 8),
      fixed("I034/090", 2), explicit_("I034/RE"), explicit_("I034/SP")};
  return u;
}

const Uap& uap002() {
  static const Uap u = {
      fixed("I002/010", 2), fixed("I002/000", 1), fixed("I002/020", 1), fixed("I002/030", 3),
      fixed("I002/041", 2), extended("I002/050"), extended("I002/060"),
      repetitive("I002/070", 2), fixed("I002/100", 8), fixed("I002/090", 2), extended("I002/080"),
      spare(), explicit_("I002/SP"), rfs()};
  return u;
}

const Uap& uap001_plot() {
  static const Uap u = {
      fixed("I001/010", 2), extended("I001/020"), fixed("I001/040", 4), fixed("I001/070", 2),
      fixed("I001/090", 2), extended("I001/130"), fixed("I001/141", 2),
      fixed("I001/050", 2), fixed("I001/120", 1), fixed("I001/131", 1), fixed("I001/080", 2),
      fixed("I001/100", 4), fixed("I001/060", 2), extended("I001/030"),
      fixed("I001/150", 1), spare(), spare(), spare(), spare(), explicit_("I001/SP"), rfs()};
  return u;
}

const Uap& uap001_track() {
  static const Uap u = {
      fixed("I001/010", 2), extended("I001/020"), fixed("I001/161", 2), fixed("I001/040", 4),
      fixed("I001/042", 4), fixed("I001/200", 4), fixed("I001/070", 2),
      fixed("I001/090", 2), fixed("I001/141", 2), extended("I001/130"), fixed("I001/131", 1),
      fixed("I001/120", 1), extended("I001/170"), extended("I001/210"),
      fixed("I001/050", 2), fixed("I001/080", 2), fixed("I001/100", 4), fixed("I001/060", 2),
      extended("I001/030"), explicit_("I001/SP"), rfs(),
      fixed("I001/150", 1)};
  return u;
}

std::vector<Format> ages021() {
  std::vector<Format> age;
  for (const char* s : {"AOS", "TRD", "M3A", "QI", "TI", "MAM", "GH", "FL", "ISA", "FSA", "AS",
                        "TAS", "MH", "BVR", "GVR", "GV", "TAR", "TI", "TS", "MET", "ROA", "ARA",
                        "SCC"})
    age.push_back(fixed(s, 1));
  return age;
}

const Uap& uap021() {
  static const Uap u = {
      fixed("I021/010", 2), extended("I021/040"), fixed("I021/161", 2), fixed("I021/015", 1),
      fixed("I021/071", 3), fixed("I021/130", 6), fixed("I021/131", 8),
      fixed("I021/072", 3), fixed("I021/150", 2), fixed("I021/151", 2), fixed("I021/080", 3),
      fixed("I021/073", 3), fixed("I021/074", 4), fixed("I021/075", 3),
      fixed("I021/076", 4), fixed("I021/140", 2), extended("I021/090"), fixed("I021/210", 1),
      fixed("I021/070", 2), fixed("I021/230", 2), fixed("I021/145", 2),
      fixed("I021/152", 2), fixed("I021/200", 1), fixed("I021/155", 2), fixed("I021/157", 2),
      fixed("I021/160", 4), fixed("I021/165", 2), fixed("I021/077", 3),
      fixed("I021/170", 6), fixed("I021/020", 1),
      compound("I021/220", {fixed("WS", 2), fixed("WD", 2), fixed("TMP", 2), fixed("TRB", 1)}),
      fixed("I021/146", 2), fixed("I021/148", 2),
      compound("I021/110", {extended("TIS"), repetitive("TID", 15)}), fixed("I021/016", 1),
      fixed("I021/008", 1), extended("I021/271"), fixed("I021/132", 1), repetitive("I021/250", 8),
      fixed("I021/260", 7), fixed("I021/400", 1), compound("I021/295", ages021()),
      spare(), spare(), spare(), spare(), spare(), explicit_("I021/RE"), explicit_("I021/SP")};
  return u;
}

// ---- bounded reading ------------------------------------------------------------------------

struct Span {
  const std::uint8_t* p = nullptr;
  std::size_t size = 0;
  std::size_t offset = 0;  // in the file
};

[[noreturn]] void fail(std::size_t offset, std::string field, std::string what) {
  throw DecodeError{offset, std::move(field), std::move(what)};
}

// The name of an item for errors: "I048/130", or "I048/130 SRL" for a subfield.
std::string item_name(const Format& f, const Format* parent) {
  return parent ? parent->name + " " + f.name : f.name;
}

// Length of one item of format f starting at s.p[at], not beyond s.size (parent: the compound
// item f is a subfield of, for the name in errors).
std::size_t item_length(const Format& f, const Span& s, std::size_t at, const Format* parent = nullptr) {
  const std::size_t avail = s.size - at;
  auto need = [&](std::size_t n) {
    if (n > avail)
      fail(s.offset + at, item_name(f, parent),
           "item needs " + std::to_string(n) + " octets, the record has " + std::to_string(avail) +
               " left (truncated or corrupt)");
  };
  switch (f.kind) {
    case Kind::kFixed:
      need(static_cast<std::size_t>(f.n));
      return static_cast<std::size_t>(f.n);
    case Kind::kExtended: {
      std::size_t n = 0;
      do {
        need(n + 1);
        ++n;
      } while (s.p[at + n - 1] & 1);
      return n;
    }
    case Kind::kRepetitive: {
      need(1);
      const std::size_t n = 1 + static_cast<std::size_t>(s.p[at]) * static_cast<std::size_t>(f.n);
      need(n);
      return n;
    }
    case Kind::kExplicit: {
      need(1);
      const std::size_t n = s.p[at];
      if (n == 0) fail(s.offset + at, item_name(f, parent), "explicit length 0 (must count its own octet)");
      need(n);
      return n;
    }
    case Kind::kCompound: {
      std::size_t primary = 0;
      do {
        need(primary + 1);
        ++primary;
      } while (s.p[at + primary - 1] & 1);
      std::size_t n = primary;
      for (std::size_t octet = 0; octet < primary; ++octet)
        for (int bit = 0; bit < 7; ++bit) {
          if (!(s.p[at + octet] & (0x80 >> bit))) continue;
          const std::size_t k = octet * 7 + static_cast<std::size_t>(bit);
          if (k >= f.sub.size() || f.sub[k].kind == Kind::kSpare)
            fail(s.offset + at, item_name(f, parent),
                 "subfield " + std::to_string(k + 1) + " is not defined (its length is unknown)");
          n += item_length(f.sub[k], s, at + n, &f);
        }
      return n;
    }
    case Kind::kRfs:
      fail(s.offset + at, item_name(f, parent), "Random Field Sequencing is not supported (the record cannot be parsed)");
    case Kind::kSpare:
      break;
  }
  fail(s.offset + at, item_name(f, parent), "undefined item (its length is unknown)");
}

// The FRNs an FSPEC names: FRN 1–63 as bits of `mask` (bit k−1 for FRN k), and the first FRN
// beyond 63 (no UAP defines one: an error when reached), 0 when none.
struct Fspec {
  std::uint64_t mask = 0;
  int beyond = 0;
  bool has(int frn) const { return frn <= 63 && ((mask >> (frn - 1)) & 1); }
};

// The items of one record, by FRN: presence in the FSPEC's mask, bytes here.
struct Items {
  std::uint64_t mask = 0;
  std::array<Span, 64> at;  // only the present ones are set
};

// Reads the FSPEC at s.p[at] and advances `at` past it.
Fspec read_fspec(const Span& s, std::size_t& at) {
  Fspec f;
  std::size_t octet = 0;
  const std::size_t start = at;
  do {
    if (at >= s.size) fail(s.offset + start, "FSPEC", "FSPEC runs past the end of the block");
    const std::uint8_t b = s.p[at];
    for (int bit = 0; bit < 7; ++bit) {
      if (!(b & (0x80 >> bit))) continue;
      const int frn = static_cast<int>(octet) * 7 + bit + 1;
      if (frn <= 63) f.mask |= std::uint64_t{1} << (frn - 1);
      else if (f.beyond == 0) f.beyond = frn;
    }
    ++octet;
    ++at;
  } while (s.p[at - 1] & 1);
  if (f.mask == 0 && f.beyond == 0) fail(s.offset + start, "FSPEC", "empty FSPEC (a record with no items)");
  return f;
}

[[noreturn]] void undefined_frn(int frn, int category, std::size_t offset) {
  char cat[8];
  std::snprintf(cat, sizeof cat, "%03d", category);
  fail(offset, std::string("CAT") + cat + " FRN " + std::to_string(frn),
       "FSPEC names a field that the UAP leaves undefined (its length is unknown)");
}

void read_items(const Uap& uap, const Fspec& fs, const Span& s, std::size_t& at, int category, Items& items) {
  items.mask = fs.mask;
  for (std::uint64_t m = fs.mask; m != 0; m &= m - 1) {
    const int frn = __builtin_ctzll(m) + 1;
    if (frn > static_cast<int>(uap.size()) || uap[static_cast<std::size_t>(frn - 1)].kind == Kind::kSpare)
      undefined_frn(frn, category, s.offset + at);
    const Format& f = uap[static_cast<std::size_t>(frn - 1)];
    const std::size_t n = item_length(f, s, at);
    items.at[static_cast<std::size_t>(frn)] = Span{s.p + at, n, s.offset + at};
    at += n;
  }
  if (fs.beyond != 0) undefined_frn(fs.beyond, category, s.offset + at);
}

// ---- field helpers ------------------------------------------------------------------------------

std::uint32_t u(const Span& s, std::size_t at, int octets) {
  std::uint32_t v = 0;
  for (int k = 0; k < octets; ++k) v = (v << 8) | s.p[at + static_cast<std::size_t>(k)];
  return v;
}
// Two's complement of the low `bits` bits.
double sign(std::uint64_t v, int bits) {
  const std::uint64_t m = std::uint64_t{1} << (bits - 1);
  v &= (m << 1) - 1;
  return static_cast<double>(static_cast<std::int64_t>(v ^ m) - static_cast<std::int64_t>(m));
}
const Span* find(const Items& it, int frn) {
  return ((it.mask >> (frn - 1)) & 1) ? &it.at[static_cast<std::size_t>(frn)] : nullptr;
}
DataSource source_of(const Span& s) { return {s.p[0], s.p[1]}; }
double time_of_day(const Span& s) { return u(s, 0, 3) / 128.0; }
PolarPosition polar(const Span& s, double rho_lsb_nm) {
  return {u(s, 0, 2) * rho_lsb_nm, u(s, 2, 2) * (360.0 / 65536.0)};
}
Mode3A mode3a(const Span& s, bool flags) {
  const std::uint32_t v = u(s, 0, 2);
  Mode3A m;
  if (flags) {
    m.v = (v >> 15) & 1;
    m.g = (v >> 14) & 1;
    m.l = (v >> 13) & 1;
  }
  m.code = static_cast<int>(v & 0x0FFF);
  return m;
}
FlightLevel flight_level(const Span& s) {
  const std::uint32_t v = u(s, 0, 2);
  return {((v >> 15) & 1) != 0, ((v >> 14) & 1) != 0, sign(v, 14) / 4.0};
}
PolarVelocity polar_velocity(const Span& s) {
  return {u(s, 0, 2) * (1.0 / 16384.0), u(s, 2, 2) * (360.0 / 65536.0)};
}
std::vector<std::uint8_t> raw(const Span& s) { return {s.p, s.p + s.size}; }
std::string identification(const Span& s) {
  std::uint64_t v = 0;
  for (int k = 0; k < 6; ++k) v = (v << 8) | s.p[k];
  std::string out;
  for (int c = 7; c >= 0; --c) {
    const int x = static_cast<int>((v >> (6 * c)) & 0x3F);
    if (x >= 1 && x <= 26) out += static_cast<char>('A' + x - 1);
    else if (x == 32) out += ' ';
    else if (x >= 48 && x <= 57) out += static_cast<char>('0' + x - 48);
    else out += ' ';  // outside the 6-bit character set (the padding is 0 or 32)
  }
  return out;
}

// ---- categories ---------------------------------------------------------------------------------

// The report of `v` at n to decode into: an earlier block's when the storage holds one (a block is
// decoded into the storage of blocks already imported), its values reset but its vectors' memory
// kept: else every report's items cost allocations, and freeing them, as many.
Cat048Report& report_at(std::vector<Cat048Report>& v, std::size_t n) {
  if (n == v.size()) return v.emplace_back();
  Cat048Report& r = v[n];
  std::vector<std::uint8_t> descriptor = std::move(r.descriptor), status = std::move(r.track_status);
  std::vector<std::array<std::uint8_t, 8>> mb = std::move(r.mode_s_mb);
  r = Cat048Report{};
  descriptor.clear();
  status.clear();
  mb.clear();
  r.descriptor = std::move(descriptor);
  r.track_status = std::move(status);
  r.mode_s_mb = std::move(mb);
  return r;
}

// Into r, reset (report_at).
void interpret048(const Items& it, Cat048Report& r) {
  if (auto s = find(it, 1)) r.source = source_of(*s);
  if (auto s = find(it, 2)) r.time_of_day_s = time_of_day(*s);
  if (auto s = find(it, 3)) r.descriptor.assign(s->p, s->p + s->size);
  if (auto s = find(it, 4)) r.position = polar(*s, 1.0 / 256.0);
  if (auto s = find(it, 5)) r.mode3a = mode3a(*s, true);
  if (auto s = find(it, 6)) r.flight_level = flight_level(*s);
  if (auto s = find(it, 7)) {
    PlotCharacteristics pc;
    std::size_t primary = 0;
    while (s->p[primary++] & 1) {
    }
    std::size_t at = primary;
    for (std::size_t bitno = 0; bitno < primary * 7; ++bitno) {  // every subfield is one octet
      if (!(s->p[bitno / 7] & (0x80 >> (bitno % 7)))) continue;
      const int k = static_cast<int>(bitno);
      const std::uint8_t b = s->p[at++];
      const auto sb = static_cast<int>(static_cast<std::int8_t>(b));
      switch (k) {
        case 0: pc.srl_deg = b * (360.0 / 8192.0); break;
        case 1: pc.srr = b; break;
        case 2: pc.sam_dbm = sb; break;
        case 3: pc.prl_deg = b * (360.0 / 8192.0); break;
        case 4: pc.pam_dbm = sb; break;
        case 5: pc.rpd_nm = sb / 256.0; break;
        case 6: pc.apd_deg = sb * (360.0 / 16384.0); break;
        default: break;
      }
    }
    r.plot = pc;
  }
  if (auto s = find(it, 8)) r.address = u(*s, 0, 3);
  if (auto s = find(it, 9)) r.identification = identification(*s);
  if (auto s = find(it, 10))
    for (std::size_t k = 0; k < s->p[0]; ++k) {
      std::array<std::uint8_t, 8> mb;
      for (std::size_t j = 0; j < 8; ++j) mb[j] = s->p[1 + 8 * k + j];
      r.mode_s_mb.push_back(mb);
    }
  if (auto s = find(it, 11)) r.track_number = static_cast<int>(u(*s, 0, 2) & 0x0FFF);
  if (auto s = find(it, 12))
    r.cartesian_nm = std::array<double, 2>{static_cast<double>(sign(u(*s, 0, 2), 16)) / 128.0,
                                           static_cast<double>(sign(u(*s, 2, 2), 16)) / 128.0};
  if (auto s = find(it, 13)) r.velocity = polar_velocity(*s);
  if (auto s = find(it, 14)) r.track_status.assign(s->p, s->p + s->size);
  if (auto s = find(it, 21)) {
    const std::uint32_t v = u(*s, 0, 2);
    CommsCapability c;
    c.com = static_cast<int>((v >> 13) & 7);
    c.stat = static_cast<int>((v >> 10) & 7);
    c.si = static_cast<int>((v >> 9) & 1);
    c.mssc = static_cast<int>((v >> 7) & 1);
    c.arc = static_cast<int>((v >> 6) & 1);
    c.aic = static_cast<int>((v >> 5) & 1);
    c.b1a = static_cast<int>((v >> 4) & 1);
    c.b1b = static_cast<int>(v & 15);
    r.comms = c;
  }
}

Cat001Report interpret001(const Items& it, bool track) {
  Cat001Report r;
  r.track = track;
  if (auto s = find(it, 1)) r.source = source_of(*s);
  if (auto s = find(it, 2)) r.descriptor = raw(*s);
  const int f040 = track ? 4 : 3, f070 = track ? 7 : 4, f090 = track ? 8 : 5, f141 = track ? 9 : 7;
  if (auto s = find(it, f040)) r.position = polar(*s, 1.0 / 128.0);
  if (auto s = find(it, f070)) r.mode3a = mode3a(*s, true);
  if (auto s = find(it, f090)) r.flight_level = flight_level(*s);
  if (auto s = find(it, f141)) r.truncated_time_s = u(*s, 0, 2) / 128.0;
  if (track) {
    if (auto s = find(it, 3)) r.track_number = static_cast<int>(u(*s, 0, 2));
    if (auto s = find(it, 6)) r.velocity = polar_velocity(*s);
  }
  return r;
}

ServiceMessage interpret_service(const Items& it, int category) {
  ServiceMessage m;
  m.category = category;
  const bool c2 = category == 2;
  if (auto s = find(it, 1)) m.source = source_of(*s);
  if (auto s = find(it, 2)) m.message_type = s->p[0];
  if (auto s = find(it, c2 ? 4 : 3)) m.time_of_day_s = time_of_day(*s);
  if (auto s = find(it, c2 ? 3 : 4)) m.sector_deg = s->p[0] * (360.0 / 256.0);
  if (auto s = find(it, 5)) m.rotation_period_s = u(*s, 0, 2) / 128.0;
  return m;
}

Cat021Report interpret021(const Items& it) {
  Cat021Report r;
  if (auto s = find(it, 1)) r.source = source_of(*s);
  if (auto s = find(it, 2)) r.descriptor = raw(*s);
  if (auto s = find(it, 3)) r.track_number = static_cast<int>(u(*s, 0, 2) & 0x0FFF);
  if (auto s = find(it, 5)) r.time_applicability_position_s = time_of_day(*s);
  if (auto s = find(it, 6))
    r.position_deg = std::array<double, 2>{sign(u(*s, 0, 3), 24) * (180.0 / 8388608.0),
                                           sign(u(*s, 3, 3), 24) * (180.0 / 8388608.0)};
  if (auto s = find(it, 7))
    r.position_hr_deg = std::array<double, 2>{sign(u(*s, 0, 4), 32) * (180.0 / 1073741824.0),
                                              sign(u(*s, 4, 4), 32) * (180.0 / 1073741824.0)};
  if (auto s = find(it, 8)) r.time_applicability_velocity_s = time_of_day(*s);
  if (auto s = find(it, 9)) {
    const std::uint32_t v = u(*s, 0, 2);
    const bool mach = (v >> 15) & 1;
    r.air_speed = Cat021Report::AirSpeed{mach, (v & 0x7FFF) * (mach ? 0.001 : 1.0 / 16384.0)};
  }
  if (auto s = find(it, 11)) r.address = u(*s, 0, 3);
  if (auto s = find(it, 12)) r.time_reception_position_s = time_of_day(*s);
  if (auto s = find(it, 14)) r.time_reception_velocity_s = time_of_day(*s);
  if (auto s = find(it, 16)) r.geometric_height_ft = static_cast<double>(sign(u(*s, 0, 2), 16)) * 6.25;
  if (auto s = find(it, 17)) r.quality = raw(*s);
  if (auto s = find(it, 19)) r.mode3a = mode3a(*s, false);
  if (auto s = find(it, 21)) r.flight_level = static_cast<double>(sign(u(*s, 0, 2), 16)) / 4.0;
  if (auto s = find(it, 24)) r.barometric_vertical_rate_ft_min = static_cast<double>(sign(u(*s, 0, 2), 15)) * 6.25;
  if (auto s = find(it, 25)) r.geometric_vertical_rate_ft_min = static_cast<double>(sign(u(*s, 0, 2), 15)) * 6.25;
  if (auto s = find(it, 26))
    r.ground_vector = PolarVelocity{(u(*s, 0, 2) & 0x7FFF) / 16384.0, u(*s, 2, 2) * (360.0 / 65536.0)};
  if (auto s = find(it, 28)) r.time_transmission_s = time_of_day(*s);
  if (auto s = find(it, 29)) r.identification = identification(*s);
  return r;
}

}  // namespace

bool category_known(int category) {
  return category == 1 || category == 2 || category == 21 || category == 34 || category == 48;
}

std::string address_hex(std::uint32_t address) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%06X", address & 0xFFFFFFu);
  return buf;
}

std::string mode3a_octal(int code) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", code & 0x0FFF);
  return buf;
}

DecodedBlock decode_block(const std::uint8_t* data, std::size_t size, std::size_t offset) {
  DecodedBlock b;
  decode_block(data, size, offset, b);
  return b;
}

void decode_block(const std::uint8_t* data, std::size_t size, std::size_t offset, DecodedBlock& b) {
  if (size < 3) fail(offset, "block", "data block header truncated (" + std::to_string(size) + " of 3 octets)");
  std::size_t cat048 = 0;  // the reports decoded (b.cat048 is resized to them at the end)
  b.cat001.clear();
  b.service.clear();
  b.cat021.clear();
  b.records = 0;
  b.category = data[0];
  b.offset = offset;
  b.length = (static_cast<std::size_t>(data[1]) << 8) | data[2];
  if (b.length < 3) fail(offset, "block", "data block LEN " + std::to_string(b.length) + " < 3");
  if (b.length > size)
    fail(offset, "block",
         "data block of CAT" + std::to_string(b.category) + " declares " + std::to_string(b.length) +
             " octets, only " + std::to_string(size) + " remain (truncated)");
  b.known_category = category_known(b.category);
  if (!b.known_category) {
    b.cat048.clear();
    return;
  }
  const Span s{data, b.length, offset};
  Items items;  // reused: only the present items are read
  std::size_t at = 3;
  while (at < b.length) {
    // Trailing zero padding after the last record (some recorders pad blocks): an FSPEC of 0
    // is not a record. Accept it only when everything left is zero.
    if (data[at] == 0) {
      std::size_t k = at;
      while (k < b.length && data[k] == 0) ++k;
      if (k == b.length) break;
    }
    const Fspec fs = read_fspec(s, at);
    const Uap* uap = nullptr;
    bool track = false;
    switch (b.category) {
      case 48: uap = &uap048(); break;
      case 34: uap = &uap034(); break;
      case 2: uap = &uap002(); break;
      case 21: uap = &uap021(); break;
      case 1: {
        // TYP of I001/020 (FRN 2, after the 2 octets of I001/010 when present) picks the UAP.
        const std::size_t p020 = at + (fs.has(1) ? 2 : 0);
        if (fs.has(2) && p020 < b.length) track = (data[p020] & 0x80) != 0;
        uap = track ? &uap001_track() : &uap001_plot();
        break;
      }
      default: break;
    }
    read_items(*uap, fs, s, at, b.category, items);
    ++b.records;
    switch (b.category) {
      case 48: interpret048(items, report_at(b.cat048, cat048++)); break;
      case 1: b.cat001.push_back(interpret001(items, track)); break;
      case 2:
      case 34: b.service.push_back(interpret_service(items, b.category)); break;
      case 21: b.cat021.push_back(interpret021(items)); break;
      default: break;
    }
  }
  b.cat048.resize(cat048);
}

}  // namespace regbench::scenarios::asterix
