// libFuzzer target: SENSORS.json (scenarios::read_sensors_json), then, when accepted, the full
// recorded-data read with a fixed PLOTS.csv naming sensors A and B (their ids are the seeds').
// Accepted or InputError; nothing else.
#include <string>

#include "fuzz_input.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace {

const char* kPlots =
    "sensor,target,time_s,range_m,azimuth_deg,elevation_deg\n"
    "A,1,0,100000,10,1\nA,1,10,101000,11,1\nA,1,20,102000,12,1\nA,1,30,103000,13,1\n"
    "B,1,2,90000,350,1\nB,1,12,91000,351,1\nB,1,22,92000,352,1\nB,1,32,93000,353,1\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace regbench;
  static const std::string plots = fuzz::write_scratch("PLOTS.csv", kPlots);
  const std::string sensors = fuzz::write_scratch("SENSORS.json", data, size);
  return fuzz::expect_success_or_input_error([&] {
    (void)scenarios::read_sensors_json(sensors);
    (void)scenarios::read_recorded(sensors, plots);
  });
}
