#pragma once
// Containers of ASTERIX data blocks, and reading a file of them block by block.
//
//   raw   data blocks back to back (what a UDP feed carries, concatenated);
//   pcap  classic libpcap capture (µs or ns, either byte order): the payload of every UDP
//         datagram, any port, over Ethernet (VLAN tags allowed), Linux cooked (SLL, SLL2), BSD
//         loopback or raw IP; IPv4 and IPv6. Datagrams that are not UDP are counted and skipped;
//         IP fragments are not reassembled (counted and skipped). pcapng is not read (convert it
//         with `editcap -F pcap`);
//   gps   the recorder format of the "GPS" recording tools (ifsnop/reader_network): a 2,200-octet
//         header, then data blocks each followed by 10 octets added by the recorder (reception
//         time stamp among them; not used: the reports carry their own time of day).
// Auto-detection: the pcap magic number, else whichever of raw (from octet 0) and gps (from octet
// 2,200, 10 octets after every block) walks through more consistent block headers (LEN ≥ 3,
// inside the file, a non-empty FSPEC); raw wins ties.
//
// Errors (truncated file, corrupt block, container damage) are InputErrors naming the file and
// the byte offset. With skip_bad_blocks a block that does not decode is skipped by its LEN and
// counted; when its LEN itself is impossible the rest of that stream (the raw file, the GPS file,
// or the datagram) cannot be resynchronised and is skipped and counted.
//
// Streaming. A file is read in chunks of ReadOptions::chunk_bytes and decoded block by block:
// the memory held is a chunk plus the largest block (or pcap record), whatever the file's length.
// Blocks go to a sink in file order; the first problem in file order is the error.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "regbench/scenarios/io/asterix/decoder.hpp"

namespace regbench::scenarios::asterix {

enum class Container { kAuto, kRaw, kPcap, kGps };
std::string container_name(Container c);
// "auto", "raw", "pcap", "gps"; InputError naming `field` (the interface's option) otherwise.
Container parse_container(const std::string& name, const std::string& field);

struct ReadOptions {
  Container container = Container::kAuto;
  bool skip_bad_blocks = false;
  std::size_t chunk_bytes = std::size_t{1} << 20;  // read size (tests make it tiny)
  // Called after every chunk read with the file's path, the bytes read so far and its length, on
  // the thread that reads (import_asterix_files' calling thread).
  std::function<void(const std::string& file, long done, long total)> progress;
};

struct ReadStats {
  long bytes = 0;
  long blocks = 0;                            // decoded (known or unknown category)
  std::map<int, long> blocks_per_category;
  std::map<int, long> records_per_category;   // of the categories decoded here
  long bad_blocks_skipped = 0;                // with skip_bad_blocks
  long bytes_skipped = 0;                     // in skipped blocks and unsynchronisable tails
  std::vector<std::string> skipped_reasons;   // the first few, "byte offset N: what"
  long packets = 0, packets_skipped = 0;      // pcap: all records; not UDP or fragmented
};

struct FileContents {
  std::string file;
  Container container = Container::kRaw;
  std::vector<DecodedBlock> blocks;  // in file order
  ReadStats stats;
};

std::vector<std::uint8_t> read_file_bytes(const std::string& path);  // InputError when unreadable
Container detect_container(const std::vector<std::uint8_t>& bytes);
FileContents decode_bytes(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const ReadOptions& options);
FileContents read_asterix_file(const std::string& path, const ReadOptions& options);

// Every decoded block, in file order; the block lives only for the call, but the sink may move it
// away or swap it with another block (the pipelined import hands it to another thread and gives
// the reader back the storage of blocks imported, which the next blocks are decoded into).
using BlockSink = std::function<void(DecodedBlock&)>;
// Streams the file (or the bytes) to `sink`; returns the file's name, container and statistics,
// without blocks. Errors as decode_bytes.
FileContents stream_asterix_file(const std::string& path, const ReadOptions& options, const BlockSink& sink);
FileContents stream_bytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                          const ReadOptions& options, const BlockSink& sink);

// A classic pcap (µs, little-endian) holding one UDP datagram per payload, to `port`, over
// Ethernet (linktype 1) or Linux cooked capture (linktype 113).
std::vector<std::uint8_t> make_pcap(const std::vector<std::vector<std::uint8_t>>& payloads, int port,
                                    bool linux_cooked = false);
// The GPS recorder container: a 2,200-octet header (0xCD) and 10 zero octets after each block.
std::vector<std::uint8_t> make_gps(const std::vector<std::vector<std::uint8_t>>& blocks);

}  // namespace regbench::scenarios::asterix
