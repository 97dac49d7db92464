// Containers of ASTERIX blocks: raw, pcap, GPS recorder; detection; reading a file in chunks.
#include "regbench/scenarios/io/asterix/container.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/input_files.hpp"

namespace regbench::scenarios::asterix {

namespace {

constexpr std::size_t kGpsHeader = 2200;
constexpr std::size_t kGpsTrailer = 10;
constexpr int kDetectBlocks = 64;
// Enough for the detection's walks: 64 blocks of the largest LEN, with trailers, after the header.
constexpr std::size_t kDetectPrefix = kGpsHeader + kDetectBlocks * (65535 + kGpsTrailer) + 4;

std::string at_offset(std::size_t offset, const std::string& what) {
  return "byte offset " + std::to_string(offset) + ": " + what;
}

// The bytes of a file, or of a buffer, as the readers ask for them: a sliding window read in
// chunks, so that a file's length does not decide the memory held. Positions asked for never go
// back before an earlier request's start, and never past the end of the file.
class Window {
 public:
  Window(const std::uint8_t* data, std::size_t size) : memory_(true), data_(data), size_(size) {}
  Window(int fd, std::size_t size, const ReadOptions& o, std::string file)
      : fd_(fd), size_(size), chunk_(std::max<std::size_t>(o.chunk_bytes, 1)), progress_(o.progress),
        file_(std::move(file)) {}

  std::size_t size() const { return size_; }

  // Bytes [pos, pos + n); needs pos + n <= size().
  const std::uint8_t* at(std::size_t pos, std::size_t n) {
    if (memory_) return data_ + pos;
    if (pos < base_ || pos + n > base_ + len_) fill(pos, n);
    return buf_.data() + (pos - base_);
  }

 private:
  void fill(std::size_t pos, std::size_t n) {
    if (pos < base_ + len_) {  // keep the part still needed
      const std::size_t keep = base_ + len_ - pos;
      std::memmove(buf_.data(), buf_.data() + (pos - base_), keep);
      len_ = keep;
    } else {
      if (pos > base_ + len_ && ::lseek(fd_, static_cast<off_t>(pos), SEEK_SET) < 0)
        throw InputError(file_, 0, "", "read error (seek)");
      len_ = 0;
    }
    base_ = pos;
    while (len_ < n) {
      const std::size_t want = std::min(chunk_, size_ - (base_ + len_));
      if (buf_.size() < len_ + want) buf_.resize(std::max(len_ + want, buf_.size() * 2));
      const ssize_t r = ::read(fd_, buf_.data() + len_, want);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) throw InputError(file_, 0, "", r == 0 ? "the file became shorter while read" : "read error");
      len_ += static_cast<std::size_t>(r);
      if (progress_) progress_(file_, static_cast<long>(base_ + len_), static_cast<long>(size_));
    }
  }

  bool memory_ = false;  // a buffer: everything is there
  const std::uint8_t* data_ = nullptr;
  int fd_ = -1;
  std::size_t size_ = 0;
  std::size_t chunk_ = 1;
  std::function<void(const std::string&, long, long)> progress_;
  std::string file_;
  std::vector<std::uint8_t> buf_;
  std::size_t base_ = 0, len_ = 0;  // buf_ holds the file's bytes [base_, base_ + len_)
};

// What a reading of one file accumulates, and where its blocks go.
struct Reader {
  Window& w;
  const std::string& file;
  const ReadOptions& opt;
  const std::function<void(DecodedBlock&)>& sink;
  ReadStats& st;
  DecodedBlock block{};  // decoded into block after block (the sink may swap in another's storage)

  void note_skip(std::size_t offset, const std::string& what) {
    ++st.bad_blocks_skipped;
    if (st.skipped_reasons.size() < 10) st.skipped_reasons.push_back(at_offset(offset, what));
  }
};

// How many consistent block headers a walk from `start` meets (stride LEN + trailer), up to `limit`;
// `complete` when it ends exactly at the end of the file. `b` holds the file's first `avail`
// bytes, `total` is the file's length; `starved` when the walk stopped because it needs bytes
// beyond `avail` (a longer prefix then decides).
int walk(const std::uint8_t* b, std::size_t avail, std::size_t total, std::size_t start, std::size_t trailer,
         int limit, bool& complete, bool& starved, std::size_t* stop = nullptr) {
  int n = 0;
  std::size_t pos = start;
  complete = starved = false;
  while (n < limit) {
    if (pos == total) {
      complete = n > 0;
      break;
    }
    if (pos + 4 > total) break;
    if (pos + 4 > avail) {
      starved = true;
      break;
    }
    const std::size_t len = (static_cast<std::size_t>(b[pos + 1]) << 8) | b[pos + 2];
    if (b[pos] == 0 || len < 4 || pos + len + trailer > total || b[pos + 3] == 0) break;
    pos += len + trailer;
    ++n;
  }
  if (stop) *stop = pos;  // where the walk ended: the first block it did not take
  return n;
}

bool is_pcap_magic(const std::uint8_t* b, std::size_t size, bool& swapped, bool& nanos) {
  if (size < 4) return false;
  const std::uint32_t le = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  const std::uint32_t be = (static_cast<std::uint32_t>(b[0]) << 24) | (b[1] << 16) | (b[2] << 8) | b[3];
  for (std::uint32_t magic : {0xa1b2c3d4u, 0xa1b23c4du}) {
    if (le == magic) { swapped = false; nanos = magic == 0xa1b23c4du; return true; }
    if (be == magic) { swapped = true; nanos = magic == 0xa1b23c4du; return true; }
  }
  return false;
}

// The walks read only the prefix they need: from 64 KiB, four times longer while a walk is starved,
// up to kDetectPrefix (which every walk fits in), so that detection does not read megabytes of a
// file of small blocks before its first block is decoded.
// `guess` (optional) is set when no walk was convincing (none reached the end or kDetectBlocks): the
// words for an error of the reading, with the byte offset where a raw reading's first blocks stop.
Container detect(Window& w, std::string* guess = nullptr) {
  std::size_t want = std::min<std::size_t>(w.size(), std::size_t{1} << 16);
  for (;;) {
    const std::uint8_t* b = w.at(0, want);
    bool swapped = false, nanos = false;
    if (is_pcap_magic(b, want, swapped, nanos)) return Container::kPcap;
    bool raw_complete = false, gps_complete = false, raw_starved = false, gps_starved = false;
    std::size_t raw_stop = 0;
    const int raw = walk(b, want, w.size(), 0, 0, kDetectBlocks, raw_complete, raw_starved, &raw_stop);
    const int gps = w.size() > kGpsHeader
                        ? walk(b, want, w.size(), kGpsHeader, kGpsTrailer, kDetectBlocks, gps_complete, gps_starved)
                        : 0;
    if ((raw_starved || gps_starved) && want < std::min(w.size(), kDetectPrefix)) {
      want = std::min({w.size(), kDetectPrefix, want * 4});
      continue;
    }
    if (raw_complete || raw >= kDetectBlocks) return Container::kRaw;
    if (gps_complete || gps >= kDetectBlocks) return Container::kGps;
    if (guess)
      *guess = "the container was guessed (" + std::to_string(raw) + " valid raw blocks, " + std::to_string(gps) +
               " GPS blocks from the start): as a raw recording, the block at byte offset " +
               std::to_string(raw_stop) + " is the first that is not valid; give --container raw|pcap|gps";
    return gps > raw ? Container::kGps : Container::kRaw;
  }
}

// Decodes the data blocks back to back in [pos, end) (a raw file, a GPS block, a datagram).
void decode_region(Reader& r, std::size_t pos, std::size_t end) {
  DecodedBlock& b = r.block;
  while (pos < end) {
    const std::size_t left = end - pos;
    const std::uint8_t* p = r.w.at(pos, std::min<std::size_t>(left, 3));
    const std::size_t len = left >= 3 ? ((static_cast<std::size_t>(p[1]) << 8) | p[2]) : 0;
    p = r.w.at(pos, std::min(left, std::max<std::size_t>(len, 3)));
    try {
      decode_block(p, left, pos, b);
      ++r.st.blocks;
      ++r.st.blocks_per_category[b.category];
      if (b.known_category) r.st.records_per_category[b.category] += b.records;
      pos += b.length;
      r.sink(b);
    } catch (const DecodeError& e) {
      if (!r.opt.skip_bad_blocks) throw InputError(r.file, 0, e.field, at_offset(e.offset, e.what));
      r.note_skip(e.offset, e.field + ": " + e.what);
      // Skip the block by its LEN when that is possible, else the rest of the stream.
      const std::size_t skip = (len >= 3 && len <= left) ? len : left;
      r.st.bytes_skipped += static_cast<long>(skip);
      pos += skip;
    }
  }
}

// The start of the IP header and its version (4, 6; 0 when the frame is not IP) of one pcap
// record's frame [rec, end) of link type `linktype`; -1 when the frame is too short.
int pcap_ip(const std::uint8_t* f, std::size_t len, std::uint32_t linktype, std::size_t& ip,
            const std::string& file) {
  auto be16 = [&](std::size_t at) -> std::size_t { return (static_cast<std::size_t>(f[at]) << 8) | f[at + 1]; };
  auto ether_proto = [](std::size_t type) { return type == 0x0800 ? 4 : type == 0x86DD ? 6 : 0; };
  if (linktype == 1) {
    if (14 > len) return -1;
    std::size_t type = be16(12);
    ip = 14;
    while ((type == 0x8100 || type == 0x88A8) && ip + 4 <= len) {
      type = be16(ip + 2);
      ip += 4;
    }
    return ether_proto(type);
  }
  if (linktype == 113) {
    if (16 > len) return -1;
    ip = 16;
    return ether_proto(be16(14));
  }
  if (linktype == 276) {
    if (20 > len) return -1;
    ip = 20;
    return ether_proto(be16(0));
  }
  if (linktype == 0 || linktype == 108) {
    if (4 > len) return -1;
    ip = 4;
    return ip < len ? (f[ip] >> 4) : 0;
  }
  if (linktype == 101 || linktype == 12 || linktype == 14) {
    ip = 0;
    return len > 0 ? (f[0] >> 4) : 0;
  }
  throw InputError(file, 0, "pcap", "link type " + std::to_string(linktype) +
                                        " is not read (Ethernet, Linux cooked, loopback, raw IP are)");
}

// The UDP payload [payload, payload_end) of one frame of `len` octets, relative to the frame (it
// may be empty); false when the frame is not an unfragmented UDP datagram.
bool pcap_udp_payload(const std::uint8_t* f, std::size_t len, std::uint32_t linktype, const std::string& file,
                      std::size_t& payload, std::size_t& payload_end) {
  auto be16 = [&](std::size_t at) -> std::size_t { return (static_cast<std::size_t>(f[at]) << 8) | f[at + 1]; };
  std::size_t ip = 0;
  const int proto = pcap_ip(f, len, linktype, ip, file);
  std::size_t udp = 0;
  if (proto == 4 && ip + 20 <= len && (f[ip] >> 4) == 4) {
    const std::size_t ihl = static_cast<std::size_t>(f[ip] & 15) * 4;
    const std::size_t frag = be16(ip + 6);
    if (f[ip + 9] != 17 || ihl < 20 || (frag & 0x3FFF) != 0) return false;
    udp = ip + ihl;
  } else if (proto == 6 && ip + 40 <= len && (f[ip] >> 4) == 6) {
    if (f[ip + 6] != 17) return false;
    udp = ip + 40;
  } else {
    return false;
  }
  if (udp + 8 > len) return false;
  payload = udp + 8;
  payload_end = std::max(payload, std::min(len, udp + std::max<std::size_t>(be16(udp + 4), 8)));
  return true;
}

void read_pcap(Reader& r) {
  Window& w = r.w;
  const std::size_t size = w.size();
  bool big = false, nanos = false;
  if (!is_pcap_magic(w.at(0, std::min<std::size_t>(size, 4)), size, big, nanos))
    throw InputError(r.file, 0, "pcap", at_offset(0, "not a pcap file (no magic number)"));
  if (size < 24) throw InputError(r.file, 0, "pcap", at_offset(0, "pcap header truncated"));
  auto u32 = [&](const std::uint8_t* b) -> std::uint32_t {
    return big ? (static_cast<std::uint32_t>(b[0]) << 24) | (b[1] << 16) | (b[2] << 8) | b[3]
               : b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  };
  const std::uint32_t linktype = u32(w.at(20, 4));
  std::size_t pos = 24;
  while (pos < size) {
    if (pos + 16 > size) throw InputError(r.file, 0, "pcap", at_offset(pos, "pcap record header truncated"));
    const std::size_t incl = u32(w.at(pos, 16) + 8);
    const std::size_t rec = pos + 16;
    if (rec + incl > size)
      throw InputError(r.file, 0, "pcap", at_offset(pos, "pcap record of " + std::to_string(incl) +
                                                             " octets runs past the end of the file (truncated)"));
    ++r.st.packets;
    pos = rec + incl;
    std::size_t payload = 0, payload_end = 0;
    if (!pcap_udp_payload(w.at(rec, incl), incl, linktype, r.file, payload, payload_end)) {
      ++r.st.packets_skipped;
      continue;
    }
    decode_region(r, rec + payload, rec + payload_end);
  }
}

void read_gps(Reader& r) {
  Window& w = r.w;
  const std::size_t size = w.size();
  if (size < kGpsHeader) throw InputError(r.file, 0, "gps", at_offset(0, "GPS header truncated"));
  std::size_t pos = kGpsHeader;
  while (pos < size) {
    std::string problem;
    std::size_t len = 0;
    if (pos + 3 > size) {
      problem = "data block header truncated";
    } else {
      const std::uint8_t* b = w.at(pos, 3);
      len = (static_cast<std::size_t>(b[1]) << 8) | b[2];
      if (len < 3) problem = "data block LEN " + std::to_string(len) + " < 3";
      else if (pos + len > size)
        problem = "data block of CAT" + std::to_string(b[0]) + " declares " + std::to_string(len) +
                  " octets, only " + std::to_string(size - pos) + " remain (truncated)";
      else if (pos + len + kGpsTrailer > size)
        problem = "the recorder's 10 octets after the block are missing (truncated)";
    }
    if (!problem.empty()) {
      if (!r.opt.skip_bad_blocks) throw InputError(r.file, 0, "block", at_offset(pos, problem));
      // Listed first, as when the framing was checked before any block was decoded.
      ++r.st.bad_blocks_skipped;
      r.st.bytes_skipped += static_cast<long>(size - pos);
      r.st.skipped_reasons.insert(r.st.skipped_reasons.begin(), at_offset(pos, problem));
      if (r.st.skipped_reasons.size() > 10) r.st.skipped_reasons.pop_back();
      break;
    }
    decode_region(r, pos, pos + len);
    pos += len + kGpsTrailer;
  }
}

FileContents stream_window(Window& w, const std::string& name, const ReadOptions& opt,
                           const std::function<void(DecodedBlock&)>& sink) {
  FileContents fc;
  fc.file = name;
  fc.stats.bytes = static_cast<long>(w.size());
  const std::uint8_t* head = w.at(0, std::min<std::size_t>(w.size(), 4));
  if (w.size() >= 4 && head[0] == 0x0A && head[1] == 0x0D && head[2] == 0x0D && head[3] == 0x0A)
    throw InputError(name, 0, "", "pcapng is not read; convert it with `editcap -F pcap IN OUT`");
  std::string guess;
  fc.container = opt.container == Container::kAuto ? detect(w, &guess) : opt.container;
  Reader r{w, name, opt, sink, fc.stats};
  try {
    switch (fc.container) {
      case Container::kPcap: read_pcap(r); break;
      case Container::kGps: read_gps(r); break;
      default: decode_region(r, 0, w.size()); break;
    }
  } catch (const InputError& e) {
    if (guess.empty()) throw;
    throw InputError(e.file(), e.line(), e.field(),
                     e.message() + " (read as " + container_name(fc.container) + "; " + guess + ")");
  }
  return fc;
}

// Closes a file descriptor on every way out.
struct Fd {
  int fd;
  ~Fd() { if (fd >= 0) ::close(fd); }
};

// The rest of a file that is not a regular one (a pipe): its length is known only at its end.
std::vector<std::uint8_t> read_all(int fd, const std::string& path) {
  std::vector<std::uint8_t> b;
  std::uint8_t buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(path, 0, "", "read error");
    if (n == 0) return b;
    b.insert(b.end(), buf, buf + n);
    if (b.size() > kMaxPipeBytes) refuse_endless_pipe(path);
  }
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

Container parse_container(const std::string& name, const std::string& field) {
  for (Container c : {Container::kAuto, Container::kRaw, Container::kPcap, Container::kGps})
    if (container_name(c) == name) return c;
  throw InputError("", 0, field, "must be auto, raw, pcap or gps (got '" + excerpt(name) + "')");
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, 0, "", "read error");
  return b;
}

Container detect_container(const std::vector<std::uint8_t>& bytes) {
  Window w(bytes.data(), bytes.size());
  return detect(w);
}

FileContents stream_bytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                          const ReadOptions& options, const BlockSink& sink) {
  Window w(data, size);
  return stream_window(w, name, options, sink);
}

FileContents decode_bytes(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const ReadOptions& opt) {
  std::vector<DecodedBlock> blocks;
  Window w(bytes.data(), bytes.size());
  FileContents fc = stream_window(w, name, opt, [&](DecodedBlock& b) { blocks.push_back(std::move(b)); });
  fc.blocks = std::move(blocks);
  return fc;
}

FileContents stream_asterix_file(const std::string& path, const ReadOptions& options, const BlockSink& sink) {
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) throw InputError(path, 0, "", "cannot open file");
  struct stat st {};
  if (::fstat(f.fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const std::vector<std::uint8_t> bytes = read_all(f.fd, path);
    return stream_bytes(bytes.data(), bytes.size(), path, options, sink);
  }
  Window w(f.fd, static_cast<std::size_t>(st.st_size), options, path);
  return stream_window(w, path, options, sink);
}

FileContents read_asterix_file(const std::string& path, const ReadOptions& options) {
  std::vector<DecodedBlock> blocks;
  FileContents fc = stream_asterix_file(path, options, [&](const DecodedBlock& b) { blocks.push_back(b); });
  fc.blocks = std::move(blocks);
  return fc;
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
