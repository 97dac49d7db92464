#pragma once
// ASTERIX encoding of the reports the decoder reads (CAT048, CAT034, CAT021), so that simulated
// data can travel the whole real-data path (encode → container → decode → import → solve).
// Values are rounded to the nearest step of each item's LSB; a value outside an item's range
// is an InputError naming the item. Only the fields present in the report are written.
#include <cstdint>
#include <vector>

#include "regbench/scenarios/io/asterix/decoder.hpp"

namespace regbench::scenarios::asterix {

using Bytes = std::vector<std::uint8_t>;

// Records (FSPEC + items).
// CAT048: I048/010, 140, 020, 040, 070, 090, 130, 220, 240, 250, 161, 042, 200, 170, 230.
Bytes encode_record(const Cat048Report& r);
// CAT034 (and CAT002 layout is not written): I034/010, 000, 030, 020, 041.
Bytes encode_record(const ServiceMessage& m);
// CAT021 ed. 2.x: I021/010, 040, 161, 071, 130, 131, 072, 150, 080, 073, 075, 140, 090, 070,
// 145, 155, 157, 160, 077, 170.
Bytes encode_record(const Cat021Report& r);

// One data block of `category` holding `records` (LEN must stay ≤ 65,535).
Bytes make_block(int category, const std::vector<Bytes>& records);

}  // namespace regbench::scenarios::asterix
