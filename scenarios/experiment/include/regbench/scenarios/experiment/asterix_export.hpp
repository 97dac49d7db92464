#pragma once
// A simulated trial as an ASTERIX recording, so that the real-data path (decode → import →
// solve) runs on data whose truth is known.
//
//  - every radar plot → a CAT048 report: I048/010 (SAC, SIC = sensor index + 1), I048/140 (time
//    of day = base + measured time, modulo one day), I048/020 (TYP 5, Mode S roll-call), I048/040
//    (the measured slant range and azimuth), I048/070 (Mode 3/A), I048/090 (flight level = the
//    target's true ellipsoidal height / 30.48 m: the importer's inverse standard atmosphere with
//    geoid 0), I048/220 (address 0x400000 + target id), I048/161 (track number), I048/200 (the
//    true horizontal velocity in the common frame);
//  - every scan of a radar → a CAT034 north marker (I034/000 = 1) at phase + k·period + the
//    radar's clock offset, with I034/041 = the scan period;
//  - every plot of a reference sensor → a CAT021 report: the measured position as WGS-84
//    latitude and longitude (I021/130 and I021/131) and geometric height (I021/140), times
//    I021/071 and I021/073, address I021/080, flight level I021/145, ground vector I021/160.
// Records are in time order, grouped into data blocks of one category and one source.
// Needs a 3-D WGS-84 scenario (geodetic sites and heights). Plots whose range exceeds I048/040's
// 256 NM are not encoded (counted).
#include <vector>

#include "regbench/scenarios/io/asterix/encoder.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::scenarios::asterix {

struct ExportOptions {
  int sac = 0;
  double base_time_of_day_s = 0.0;
  int records_per_block = 32;
};

struct ExportResult {
  std::vector<Bytes> blocks;
  std::vector<RadarSite> sites;  // one per sensor (id, SAC/SIC, site, scan period)
  long cat048 = 0, cat034 = 0, cat021 = 0, not_encodable = 0;
};

ExportResult export_simulation(const Simulation& sim, const ScenarioSpec& spec, const ExportOptions& options);

// The Mode S address given to a simulated target.
inline std::uint32_t simulated_address(int target) { return 0x400000u + static_cast<std::uint32_t>(target); }

}  // namespace regbench::scenarios::asterix
