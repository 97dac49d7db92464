// Containers of ASTERIX blocks: raw, pcap, GPS recorder; detection; reading a file.
#include "regbench/scenarios/asterix/container.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>

#include "regbench/core/error.hpp"

namespace regbench::scenarios::asterix {

namespace {

constexpr std::size_t kGpsHeader = 2200;
constexpr std::size_t kGpsTrailer = 10;

std::string at_offset(std::size_t offset, const std::string& what) {
  return "byte offset " + std::to_string(offset) + ": " + what;
}

// A region of the file that holds data blocks back to back.
struct Chunk {
  std::size_t offset = 0;
  std::size_t length = 0;
};

// How many consistent block headers a walk from `start` meets (stride LEN + trailer), up to `limit`;
// `complete` when it ends exactly at the end of the file.
int walk(const std::vector<std::uint8_t>& b, std::size_t start, std::size_t trailer, int limit, bool& complete) {
  int n = 0;
  std::size_t pos = start;
  complete = false;
  while (n < limit) {
    if (pos == b.size()) {
      complete = n > 0;
      break;
    }
    if (pos + 4 > b.size()) break;
    const std::size_t len = (static_cast<std::size_t>(b[pos + 1]) << 8) | b[pos + 2];
    if (b[pos] == 0 || len < 4 || pos + len + trailer > b.size() || b[pos + 3] == 0) break;
    pos += len + trailer;
    ++n;
  }
  return n;
}

bool is_pcap_magic(const std::vector<std::uint8_t>& b, bool& swapped, bool& nanos) {
  if (b.size() < 4) return false;
  const std::uint32_t le = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  const std::uint32_t be = (static_cast<std::uint32_t>(b[0]) << 24) | (b[1] << 16) | (b[2] << 8) | b[3];
  for (std::uint32_t magic : {0xa1b2c3d4u, 0xa1b23c4du}) {
    if (le == magic) { swapped = false; nanos = magic == 0xa1b23c4du; return true; }
    if (be == magic) { swapped = true; nanos = magic == 0xa1b23c4du; return true; }
  }
  return false;
}

std::vector<Chunk> pcap_chunks(const std::vector<std::uint8_t>& b, const std::string& file, ReadStats& st) {
  bool big = false, nanos = false;
  is_pcap_magic(b, big, nanos);
  auto u32 = [&](std::size_t at) -> std::uint32_t {
    return big ? (static_cast<std::uint32_t>(b[at]) << 24) | (b[at + 1] << 16) | (b[at + 2] << 8) | b[at + 3]
               : b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<std::uint32_t>(b[at + 3]) << 24);
  };
  auto be16 = [&](std::size_t at) -> std::size_t { return (static_cast<std::size_t>(b[at]) << 8) | b[at + 1]; };
  if (b.size() < 24) throw InputError(file, 0, "pcap", at_offset(0, "pcap header truncated"));
  const std::uint32_t linktype = u32(20);
  std::vector<Chunk> out;
  std::size_t pos = 24;
  while (pos < b.size()) {
    if (pos + 16 > b.size())
      throw InputError(file, 0, "pcap", at_offset(pos, "pcap record header truncated"));
    const std::size_t incl = u32(pos + 8);
    const std::size_t rec = pos + 16;
    if (rec + incl > b.size())
      throw InputError(file, 0, "pcap", at_offset(pos, "pcap record of " + std::to_string(incl) +
                                                           " octets runs past the end of the file (truncated)"));
    ++st.packets;
    pos = rec + incl;
    const std::size_t end = rec + incl;
    // Link layer → network protocol and the start of the IP header.
    std::size_t ip = rec;
    int proto = 0;  // 4 or 6
    auto ether_proto = [&](std::size_t type) { return type == 0x0800 ? 4 : type == 0x86DD ? 6 : 0; };
    if (linktype == 1) {
      if (rec + 14 > end) { ++st.packets_skipped; continue; }
      std::size_t type = be16(rec + 12);
      ip = rec + 14;
      while ((type == 0x8100 || type == 0x88A8) && ip + 4 <= end) {
        type = be16(ip + 2);
        ip += 4;
      }
      proto = ether_proto(type);
    } else if (linktype == 113) {
      if (rec + 16 > end) { ++st.packets_skipped; continue; }
      proto = ether_proto(be16(rec + 14));
      ip = rec + 16;
    } else if (linktype == 276) {
      if (rec + 20 > end) { ++st.packets_skipped; continue; }
      proto = ether_proto(be16(rec));
      ip = rec + 20;
    } else if (linktype == 0 || linktype == 108) {
      if (rec + 4 > end) { ++st.packets_skipped; continue; }
      ip = rec + 4;
      proto = ip < end ? (b[ip] >> 4) : 0;
    } else if (linktype == 101 || linktype == 12 || linktype == 14) {
      proto = rec < end ? (b[rec] >> 4) : 0;
    } else {
      throw InputError(file, 0, "pcap", "link type " + std::to_string(linktype) +
                                            " is not read (Ethernet, Linux cooked, loopback, raw IP are)");
    }
    std::size_t udp = 0;
    if (proto == 4 && ip + 20 <= end && (b[ip] >> 4) == 4) {
      const std::size_t ihl = static_cast<std::size_t>(b[ip] & 15) * 4;
      const std::size_t frag = be16(ip + 6);
      if (b[ip + 9] != 17 || ihl < 20 || (frag & 0x3FFF) != 0) { ++st.packets_skipped; continue; }
      udp = ip + ihl;
    } else if (proto == 6 && ip + 40 <= end && (b[ip] >> 4) == 6) {
      if (b[ip + 6] != 17) { ++st.packets_skipped; continue; }
      udp = ip + 40;
    } else {
      ++st.packets_skipped;
      continue;
    }
    if (udp + 8 > end) { ++st.packets_skipped; continue; }
    const std::size_t ulen = be16(udp + 4);
    const std::size_t payload = udp + 8;
    const std::size_t payload_end = std::min(end, udp + std::max<std::size_t>(ulen, 8));
    if (payload_end > payload) out.push_back({payload, payload_end - payload});
  }
  return out;
}

std::vector<Chunk> gps_chunks(const std::vector<std::uint8_t>& b, const std::string& file,
                              const ReadOptions& opt, ReadStats& st) {
  std::vector<Chunk> out;
  if (b.size() < kGpsHeader) throw InputError(file, 0, "gps", at_offset(0, "GPS header truncated"));
  std::size_t pos = kGpsHeader;
  while (pos < b.size()) {
    std::string problem;
    std::size_t len = 0;
    if (pos + 3 > b.size()) {
      problem = "data block header truncated";
    } else {
      len = (static_cast<std::size_t>(b[pos + 1]) << 8) | b[pos + 2];
      if (len < 3) problem = "data block LEN " + std::to_string(len) + " < 3";
      else if (pos + len > b.size())
        problem = "data block of CAT" + std::to_string(b[pos]) + " declares " + std::to_string(len) +
                  " octets, only " + std::to_string(b.size() - pos) + " remain (truncated)";
      else if (pos + len + kGpsTrailer > b.size())
        problem = "the recorder's 10 octets after the block are missing (truncated)";
    }
    if (!problem.empty()) {
      if (!opt.skip_bad_blocks) throw InputError(file, 0, "block", at_offset(pos, problem));
      ++st.bad_blocks_skipped;
      st.bytes_skipped += static_cast<long>(b.size() - pos);
      if (st.skipped_reasons.size() < 10) st.skipped_reasons.push_back(at_offset(pos, problem));
      break;
    }
    out.push_back({pos, len});
    pos += len + kGpsTrailer;
  }
  return out;
}

}  // namespace

std::string container_name(Container c) {
  switch (c) {
    case Container::kAuto: return "auto";
    case Container::kRaw: return "raw";
    case Container::kPcap: return "pcap";
    case Container::kGps: return "gps";
  }
  return "?";
}

Container parse_container(const std::string& name) {
  for (Container c : {Container::kAuto, Container::kRaw, Container::kPcap, Container::kGps})
    if (container_name(c) == name) return c;
  throw InputError("", 0, "--container", "must be auto, raw, pcap or gps (got '" + name + "')");
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, 0, "", "read error");
  return b;
}

Container detect_container(const std::vector<std::uint8_t>& bytes) {
  bool swapped = false, nanos = false;
  if (is_pcap_magic(bytes, swapped, nanos)) return Container::kPcap;
  constexpr int kLimit = 64;
  bool raw_complete = false, gps_complete = false;
  const int raw = walk(bytes, 0, 0, kLimit, raw_complete);
  const int gps = bytes.size() > kGpsHeader ? walk(bytes, kGpsHeader, kGpsTrailer, kLimit, gps_complete) : 0;
  if (raw_complete || raw >= kLimit) return Container::kRaw;
  if (gps_complete || gps >= kLimit) return Container::kGps;
  return gps > raw ? Container::kGps : Container::kRaw;
}

FileContents decode_bytes(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const ReadOptions& opt) {
  FileContents fc;
  fc.file = name;
  fc.stats.bytes = static_cast<long>(bytes.size());
  if (bytes.size() >= 4 && bytes[0] == 0x0A && bytes[1] == 0x0D && bytes[2] == 0x0D && bytes[3] == 0x0A)
    throw InputError(name, 0, "", "pcapng is not read; convert it with `editcap -F pcap IN OUT`");
  fc.container = opt.container == Container::kAuto ? detect_container(bytes) : opt.container;
  std::vector<Chunk> chunks;
  switch (fc.container) {
    case Container::kPcap: {
      bool s = false, n = false;
      if (!is_pcap_magic(bytes, s, n)) throw InputError(name, 0, "pcap", at_offset(0, "not a pcap file (no magic number)"));
      chunks = pcap_chunks(bytes, name, fc.stats);
      break;
    }
    case Container::kGps: chunks = gps_chunks(bytes, name, opt, fc.stats); break;
    default: chunks.push_back({0, bytes.size()}); break;
  }
  for (const Chunk& c : chunks) {
    std::size_t pos = c.offset;
    const std::size_t end = c.offset + c.length;
    while (pos < end) {
      try {
        DecodedBlock b = decode_block(bytes.data() + pos, end - pos, pos);
        ++fc.stats.blocks;
        ++fc.stats.blocks_per_category[b.category];
        if (b.known_category) fc.stats.records_per_category[b.category] += b.records;
        pos += b.length;
        fc.blocks.push_back(std::move(b));
      } catch (const DecodeError& e) {
        if (!opt.skip_bad_blocks) throw InputError(name, 0, e.field, at_offset(e.offset, e.what));
        ++fc.stats.bad_blocks_skipped;
        if (fc.stats.skipped_reasons.size() < 10)
          fc.stats.skipped_reasons.push_back(at_offset(e.offset, e.field + ": " + e.what));
        // Skip the block by its LEN when that is possible, else the rest of the stream.
        const std::size_t len = end - pos >= 3 ? ((static_cast<std::size_t>(bytes[pos + 1]) << 8) | bytes[pos + 2]) : 0;
        const std::size_t skip = (len >= 3 && pos + len <= end) ? len : end - pos;
        fc.stats.bytes_skipped += static_cast<long>(skip);
        pos += skip;
      }
    }
  }
  return fc;
}

FileContents read_asterix_file(const std::string& path, const ReadOptions& options) {
  return decode_bytes(read_file_bytes(path), path, options);
}

std::vector<std::uint8_t> make_pcap(const std::vector<std::vector<std::uint8_t>>& payloads, int port,
                                    bool linux_cooked) {
  std::vector<std::uint8_t> out;
  auto le32 = [&](std::uint32_t v) { for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::uint8_t>(v >> (8 * k))); };
  auto le16 = [&](std::uint32_t v) { for (int k = 0; k < 2; ++k) out.push_back(static_cast<std::uint8_t>(v >> (8 * k))); };
  le32(0xa1b2c3d4u); le16(2); le16(4); le32(0); le32(0); le32(65535); le32(linux_cooked ? 113 : 1);
  std::uint32_t n = 0;
  for (const auto& p : payloads) {
    std::vector<std::uint8_t> f;
    auto be16 = [&](std::size_t v) { f.push_back(static_cast<std::uint8_t>(v >> 8)); f.push_back(static_cast<std::uint8_t>(v)); };
    if (linux_cooked) {
      be16(0); be16(1); be16(6);
      for (int k = 0; k < 8; ++k) f.push_back(0);
      be16(0x0800);
    } else {
      for (int k = 0; k < 12; ++k) f.push_back(0);
      be16(0x0800);
    }
    const std::size_t ip = f.size();
    const std::size_t total = 20 + 8 + p.size();
    f.push_back(0x45); f.push_back(0); be16(total); be16(n & 0xFFFF); be16(0);
    f.push_back(64); f.push_back(17); be16(0);
    for (int a : {10, 0, 0, 1, 10, 0, 0, 2}) f.push_back(static_cast<std::uint8_t>(a));
    std::uint32_t sum = 0;
    for (std::size_t k = 0; k < 20; k += 2) sum += (static_cast<std::uint32_t>(f[ip + k]) << 8) | f[ip + k + 1];
    while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
    f[ip + 10] = static_cast<std::uint8_t>((~sum) >> 8);
    f[ip + 11] = static_cast<std::uint8_t>(~sum);
    be16(50000); be16(static_cast<std::size_t>(port)); be16(8 + p.size()); be16(0);
    f.insert(f.end(), p.begin(), p.end());
    le32(n); le32(0); le32(static_cast<std::uint32_t>(f.size())); le32(static_cast<std::uint32_t>(f.size()));
    out.insert(out.end(), f.begin(), f.end());
    ++n;
  }
  return out;
}

std::vector<std::uint8_t> make_gps(const std::vector<std::vector<std::uint8_t>>& blocks) {
  std::vector<std::uint8_t> out(kGpsHeader, 0xCD);
  for (const auto& b : blocks) {
    out.insert(out.end(), b.begin(), b.end());
    out.insert(out.end(), kGpsTrailer, 0);
  }
  return out;
}

}  // namespace regbench::scenarios::asterix
