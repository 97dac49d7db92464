// libFuzzer entry for the ASTERIX decoder: the bytes as a file of any container (auto-detected,
// so raw blocks, pcap and the GPS recorder format are all reached), decoded strictly and with
// --skip-bad-blocks, then imported. Bad input must be an InputError, never a crash, a hang or
// another exception.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/asterix/container.hpp"
#include "regbench/scenarios/io/asterix/import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace regbench::scenarios::asterix;
  const std::vector<std::uint8_t> bytes(data, data + size);
  static const std::vector<RadarSite> sites = {{"a", 20, 4, 41.0, -2.5, 1287.8, 15.0, 5.0, "ModeS"},
                                               {"b", 20, 9, 41.7, -4.9, 844.9, 19.7, 5.0, "ModeS"}};
  for (bool skip : {false, true}) {
    ReadOptions o;
    o.skip_bad_blocks = skip;
    try {
      const FileContents fc = decode_bytes(bytes, "fuzz", o);
      (void)import_reports({fc}, sites, {});
    } catch (const regbench::InputError&) {
    }
  }
  return 0;
}
