#pragma once
// ASTERIX decoding (EUROCONTROL ASTERIX Part 1 framing; categories 001, 002, 034, 048, 021).
//
// Framing. A data block is CAT (1 octet), LEN (2 octets, big-endian, the whole block including
// these three) and one or more records. A record is an FSPEC — octets of 7 presence bits and an
// FX bit (bit 1, the least significant) that says whether another FSPEC octet follows — and then
// the data items whose bits are set, in the order of the category's User Application Profile
// (UAP): FSPEC bit k (k = 1 is the most significant bit of the first octet, FX bits not counted)
// is Field Reference Number (FRN) k.
//
// Item formats, and how their length is found:
//   fixed        n octets;
//   extended     octets until one has FX (its least significant bit) = 0;
//   repetitive   REP (1 octet), then REP elements of n octets;
//   compound     a primary subfield (presence bits + FX, like an FSPEC) then the present
//                subfields, each in one of the formats above;
//   explicit     LEN (1 octet, counting itself) then LEN − 1 octets (SP, RE fields).
// Every item whose format the UAP gives is therefore skipped by its declared or implied length,
// also when this decoder does not interpret it. What cannot be skipped: an FSPEC bit at an FRN the
// UAP leaves spare or undefined (its length is unknown), a compound subfield marked spare, and the
// Random Field Sequencing field of CAT001/CAT002 (RFS). Such a record, and the rest of its block,
// cannot be parsed: that is an error like a truncated block. Blocks of categories without a UAP
// here are skipped whole by their LEN.
//
// CAT001 has two UAPs, chosen by the TYP bit of I001/020 (0 plot, 1 track). CAT021 is read with
// the UAP of edition 2.x (2.1–2.6); the older 0.2x editions differ and are not read.
//
// Octets of value 0 filling a block after its last record are accepted as padding (an FSPEC
// cannot be 0). I048/240 and I021/170 characters outside the 6-bit ICAO set read as spaces.
//
// Units: as the specifications give them (NM, degrees, seconds of the day, flight levels, NM/s);
// conversion to metres happens in the importer. Time of day is seconds since midnight UTC, in
// [0, 86400); the importer unrolls it over midnight.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace regbench::scenarios::asterix {

struct DataSource {
  int sac = 0;
  int sic = 0;
  bool operator<(const DataSource& o) const { return sac != o.sac ? sac < o.sac : sic < o.sic; }
  bool operator==(const DataSource& o) const { return sac == o.sac && sic == o.sic; }
};

struct PolarPosition {  // I048/040, I001/040
  double rho_nm = 0.0;
  double theta_deg = 0.0;
};
struct Mode3A {  // I048/070, I001/070, I021/070 (V, G, L as flags; code as octal digits' value)
  bool v = false, g = false, l = false;
  int code = 0;  // 12 bits; printed in octal (e.g. 07000)
};
struct FlightLevel {  // I048/090, I001/090
  bool v = false, g = false;
  double fl = 0.0;  // flight levels (hundreds of feet), LSB 1/4
};
struct PolarVelocity {  // I048/200, I001/200
  double ground_speed_nm_s = 0.0;
  double heading_deg = 0.0;
};
struct PlotCharacteristics {  // I048/130 (each subfield optional)
  std::optional<double> srl_deg, prl_deg, rpd_nm, apd_deg;
  std::optional<int> srr, sam_dbm, pam_dbm;
};
struct CommsCapability {  // I048/230
  int com = 0, stat = 0, si = 0, mssc = 0, arc = 0, aic = 0, b1a = 0, b1b = 0;
};

// One CAT048 target report.
struct Cat048Report {
  std::optional<DataSource> source;            // I048/010
  std::optional<double> time_of_day_s;         // I048/140, LSB 1/128 s
  std::vector<std::uint8_t> descriptor;        // I048/020, raw octets (TYP = bits 8–6 of octet 1)
  std::optional<PolarPosition> position;       // I048/040, LSB 1/256 NM, 360/2^16 °
  std::optional<Mode3A> mode3a;                // I048/070
  std::optional<FlightLevel> flight_level;     // I048/090
  std::optional<PlotCharacteristics> plot;     // I048/130
  std::optional<std::uint32_t> address;        // I048/220, 24-bit Mode S address
  std::optional<std::string> identification;   // I048/240, 8 characters
  std::vector<std::array<std::uint8_t, 8>> mode_s_mb;  // I048/250, raw (MB data 56 bits, BDS1, BDS2)
  std::optional<int> track_number;             // I048/161
  std::optional<std::array<double, 2>> cartesian_nm;  // I048/042, LSB 1/128 NM
  std::optional<PolarVelocity> velocity;       // I048/200, LSB 2^-14 NM/s, 360/2^16 °
  std::vector<std::uint8_t> track_status;      // I048/170, raw octets
  std::optional<CommsCapability> comms;        // I048/230

  int typ() const { return descriptor.empty() ? -1 : descriptor[0] >> 5; }
};

// One CAT001 report (plot or track UAP).
struct Cat001Report {
  bool track = false;                          // TYP of I001/020
  std::optional<DataSource> source;            // I001/010
  std::vector<std::uint8_t> descriptor;        // I001/020 raw
  std::optional<PolarPosition> position;       // I001/040, LSB 1/128 NM, 360/2^16 °
  std::optional<Mode3A> mode3a;                // I001/070
  std::optional<FlightLevel> flight_level;     // I001/090
  std::optional<double> truncated_time_s;      // I001/141, LSB 1/128 s, modulo 512 s
  std::optional<int> track_number;             // I001/161
  std::optional<PolarVelocity> velocity;       // I001/200
};

// One CAT002 or CAT034 service message (north marker, sector crossing, …).
struct ServiceMessage {
  int category = 0;                            // 2 or 34
  std::optional<DataSource> source;            // I002/010, I034/010
  std::optional<int> message_type;             // I002/000, I034/000 (1 north marker, 2 sector crossing)
  std::optional<double> time_of_day_s;         // I002/030, I034/030
  std::optional<double> sector_deg;            // I002/020, I034/020, LSB 360/2^8 °
  std::optional<double> rotation_period_s;     // I002/041, I034/041, LSB 1/128 s
};

// One CAT021 ADS-B report (edition 2.x UAP).
struct Cat021Report {
  std::optional<DataSource> source;            // I021/010
  std::vector<std::uint8_t> descriptor;        // I021/040, raw octets
  std::optional<int> track_number;             // I021/161
  std::optional<double> time_applicability_position_s;   // I021/071
  std::optional<double> time_applicability_velocity_s;   // I021/072
  std::optional<double> time_reception_position_s;       // I021/073
  std::optional<double> time_reception_velocity_s;       // I021/075
  std::optional<double> time_transmission_s;             // I021/077
  std::optional<std::array<double, 2>> position_deg;     // I021/130, LSB 180/2^23 °
  std::optional<std::array<double, 2>> position_hr_deg;  // I021/131, LSB 180/2^30 °
  std::optional<double> geometric_height_ft;   // I021/140, LSB 6.25 ft
  std::optional<double> flight_level;          // I021/145, LSB 1/4 FL
  std::optional<std::uint32_t> address;        // I021/080
  std::vector<std::uint8_t> quality;           // I021/090, raw octets
  std::optional<Mode3A> mode3a;                // I021/070 (V, G, L not present: flags false)
  struct AirSpeed { bool mach = false; double value = 0.0; };  // IAS NM/s (2^-14) or Mach (0.001)
  std::optional<AirSpeed> air_speed;           // I021/150
  std::optional<double> barometric_vertical_rate_ft_min;   // I021/155, LSB 6.25 ft/min
  std::optional<double> geometric_vertical_rate_ft_min;    // I021/157, LSB 6.25 ft/min
  std::optional<PolarVelocity> ground_vector;  // I021/160 (track angle as heading_deg)
  std::optional<std::string> identification;   // I021/170

  // The time of the position: I021/071, else I021/073.
  std::optional<double> position_time_s() const {
    return time_applicability_position_s ? time_applicability_position_s : time_reception_position_s;
  }
  // The best position: I021/131, else I021/130.
  std::optional<std::array<double, 2>> best_position_deg() const {
    return position_hr_deg ? position_hr_deg : position_deg;
  }
};

// What one data block held.
struct DecodedBlock {
  int category = 0;
  std::size_t offset = 0;   // byte offset of the block in its file
  std::size_t length = 0;
  bool known_category = true;  // false: skipped whole by its LEN
  int records = 0;
  std::vector<Cat048Report> cat048;
  std::vector<Cat001Report> cat001;
  std::vector<ServiceMessage> service;  // CAT002 and CAT034
  std::vector<Cat021Report> cat021;
};

// A decoding error: where (byte offset in the file) and what. The importer turns it into an
// InputError naming the file.
struct DecodeError {
  std::size_t offset = 0;
  std::string field;   // "I048/130", "FSPEC", "block", …
  std::string what;
};

// Decodes one data block (`data`, `size` bytes; `offset` = its byte offset in the file, for
// errors). Throws DecodeError when the block is truncated or corrupt: LEN < 3 or beyond `size`,
// a record running past the block, an undefined FRN, an FSPEC without end.
DecodedBlock decode_block(const std::uint8_t* data, std::size_t size, std::size_t offset = 0);
// The same into `into`, whose storage is reused (a reader decoding block after block allocates
// then only when a block holds more reports than any before it). On a throw `into` holds part of
// the block.
void decode_block(const std::uint8_t* data, std::size_t size, std::size_t offset, DecodedBlock& into);

// Categories with a UAP here: 1, 2, 21, 34, 48.
bool category_known(int category);

// The Mode S address as six upper-case hex digits ("3C660C").
std::string address_hex(std::uint32_t address);
// The Mode 3/A code as four octal digits ("7000").
std::string mode3a_octal(int code);

}  // namespace regbench::scenarios::asterix
