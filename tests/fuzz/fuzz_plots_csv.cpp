// libFuzzer target: PLOTS.csv (scenarios::read_recorded) against a fixed, valid SENSORS.json of two
// radars (3-D when the input names an elevation_deg column), then the time-aligned Problem that
// `regbench solve` builds from it. Accepted or InputError; nothing else.
#include <string>

#include "fuzz_input.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace {

std::string sensors_json(int dimension) {
  const std::string sigma = dimension == 3 ? R"({"range_m": 50, "azimuth_deg": 0.02, "elevation_deg": 0.05})"
                                           : R"({"range_m": 50, "azimuth_deg": 0.02})";
  return R"({"dimension": )" + std::to_string(dimension) + R"(, "frame": "enu", "sensors": [
    {"id": "A", "site": [0, 0, 0], "sigma": )" + sigma + R"(},
    {"id": "B", "site": [80000, 0, 0], "sigma": )" + sigma + R"(, "estimate": ["range", "azimuth", "range_gain", "time"]}]})";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace regbench;
  static const std::string sensors2 = fuzz::write_scratch("SENSORS2.json", sensors_json(2));
  static const std::string sensors3 = fuzz::write_scratch("SENSORS3.json", sensors_json(3));
  const std::string text(reinterpret_cast<const char*>(data), size);
  const bool three_d = text.find("elevation_deg") != std::string::npos;
  const std::string plots = fuzz::write_scratch("PLOTS.csv", data, size);
  return fuzz::expect_success_or_input_error([&] {
    scenarios::RecordedData rec = scenarios::read_recorded(three_d ? sensors3 : sensors2, plots);
    const Problem problem(std::move(rec.dataset));
    (void)problem.num_epochs();
  });
}
