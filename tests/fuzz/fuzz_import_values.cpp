// libFuzzer entry for the import's decoded values (fuzz_asterix mutates the bytes, so most of its
// inputs die in the framing): the input is read as a list of well-formed reports whose values are
// the fuzzer's — CAT048 range, azimuth, time, flight level (valid or not), Mode S address, ground
// vector; CAT021 positions (in range or not), heights and flight levels — encoded (a value outside
// an item's range is left out, as the encoder refuses it), decoded and imported. The property:
// whatever the import keeps, its own reader accepts (SENSORS.json and PLOTS.csv read back through
// the same parsers and checks as `regbench solve`); an InputError there is a finding, as is any
// exception but the import's own InputError. (An import of one sensor is written, with a warning,
// and read back: solve says nothing can be estimated from it.)
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fuzz_input.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/asterix/encoder.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"

namespace {

using namespace regbench::scenarios::asterix;

// The input consumed a few bytes at a time; zeros once it is spent.
class Values {
 public:
  Values(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool more() const { return pos_ < size_; }
  std::uint32_t bits(int n) {  // n ≤ 32
    std::uint32_t v = 0;
    for (int k = 0; k < n; k += 8) v = (v << 8) | (pos_ < size_ ? data_[pos_++] : 0);
    return n >= 32 ? v : v & ((std::uint32_t{1} << n) - 1);
  }
  // A value in [lo, hi] from 16 bits, or (one time in 16) any double the 64 bits make.
  double in(double lo, double hi) {
    if (bits(4) == 0) {
      std::uint64_t raw = (static_cast<std::uint64_t>(bits(32)) << 32) | bits(32);
      double d;
      std::memcpy(&d, &raw, sizeof d);
      return d;
    }
    return lo + (hi - lo) * bits(16) / 65535.0;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
};

Cat048Report radar_report(Values& v, double time_s) {
  Cat048Report r;
  r.source = DataSource{20, v.bits(1) ? 4 : 9};
  r.time_of_day_s = time_s;
  r.descriptor = {static_cast<std::uint8_t>(0x20 * (1 + v.bits(2)))};  // TYP 1–4
  r.position = PolarPosition{v.in(0.0, 256.0), v.in(0.0, 360.0)};
  if (v.bits(1)) r.flight_level = FlightLevel{v.bits(1) == 1, v.bits(1) == 1, v.in(-12.0, 1270.0)};
  r.address = 0x3C0000 + v.bits(3);  // a few aircraft, so that the gate has neighbours to compare
  if (v.bits(1)) r.velocity = PolarVelocity{v.in(0.0, 0.2), v.in(0.0, 360.0)};
  return r;
}

Cat021Report adsb_report(Values& v, double time_s) {
  Cat021Report r;
  r.source = DataSource{20, 50};
  r.descriptor = {0x00};
  r.time_applicability_position_s = time_s;
  r.position_hr_deg = std::array<double, 2>{v.in(40.0, 42.5), v.in(-5.5, -1.5)};
  if (v.bits(1)) r.geometric_height_ft = v.in(-1500.0, 150000.0);
  if (v.bits(1)) r.flight_level = v.in(-15.0, 1500.0);
  r.address = 0x3C0000 + v.bits(3);
  return r;
}

template <class Report>
void add(std::vector<Bytes>& records, const Report& r) {
  try {
    records.push_back(encode_record(r));
  } catch (const regbench::InputError&) {  // a value outside its item's range: not encodable
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<RadarSite> sites = {{"a", 20, 4, 41.0, -2.5, 1287.8, 15.0, 5.0, "ModeS"},
                                               {"b", 20, 9, 41.7, -4.9, 844.9, 19.7, 5.0, "ModeS"},
                                               {"g", 20, 50, 41.3, -3.5, 700.0, 10.0, 0.0, "ADS-B"}};
  Values v(data, size);
  std::vector<Bytes> cat048, cat021;
  double time_s = 43200.0;
  for (int n = 0; v.more() && n < 400; ++n) {
    time_s += v.bits(8) / 16.0;
    if (v.bits(2) == 0)
      add(cat021, adsb_report(v, time_s));
    else
      add(cat048, radar_report(v, time_s));
  }
  Bytes file;
  for (const auto* records : {&cat048, &cat021})
    for (std::size_t k = 0; k < records->size(); k += 40) {  // blocks of 40 records: LEN stays small
      const std::vector<Bytes> part(records->begin() + static_cast<long>(k),
                                    records->begin() + static_cast<long>(std::min(k + 40, records->size())));
      const Bytes block = make_block(records == &cat048 ? 48 : 21, part);
      file.insert(file.end(), block.begin(), block.end());
    }
  ImportResult imported;
  bool ok = false;
  regbench::fuzz::expect_success_or_input_error([&] {
    ReadOptions o;
    o.container = Container::kRaw;
    imported = import_reports({decode_bytes(file, "fuzz", o)}, sites, {});
    ok = true;
  });
  // No plot: `regbench import` refuses to write that (bench/cli/cmd_import.cpp).
  if (!ok || imported.dataset.plots.empty()) return 0;
  try {
    (void)import_as_recorded(imported, "SENSORS.json", "PLOTS.csv");
  } catch (const regbench::InputError& e) {
    std::fprintf(stderr, "fuzz: the import kept what its own reader refuses: %s\n", e.what());
    std::abort();
  }
  return 0;
}
