// PLOTS.csv reading (scenarios/FORMAT.md): one pass over the text in blocks, no allocation per
// field, the plots stored as they are parsed. A network-day file holds tens of millions of rows, so
// the reader keeps per row only what the Dataset needs (the plot, its line, its target's spelling
// as an index into the distinct spellings) and groups rows into tracks by counting sort instead of
// ordered maps: time and memory linear in the rows.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <istream>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string_view>
#include <unordered_map>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "regbench/core/error.hpp"
#include "regbench/core/evaluation_pool.hpp"
#include "regbench/core/plausible.hpp"
#include "regbench/scenarios/io/input_files.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "huge_pages.hpp"

namespace regbench::scenarios {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim_view(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && is_blank(s[a])) ++a;
  while (b > a && (is_blank(s[b - 1]) || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

// Splits one CSV line; fields may be double-quoted ("" inside quotes is a quote).
std::vector<std::string> split_csv(const std::string& line, const std::string& file, long line_no) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += ch;
      }
    } else if (ch == '"') {
      if (!trim(cur).empty()) throw InputError(file, line_no, "", "stray quote inside a field");
      cur.clear();
      quoted = was_quoted = true;
    } else if (ch == ',') {
      out.push_back(was_quoted ? cur : trim(cur));
      cur.clear();
      was_quoted = false;
    } else {
      if (was_quoted && ch != ' ' && ch != '\t' && ch != '\r')
        throw InputError(file, line_no, "", "text after a closing quote");
      if (!was_quoted) cur += ch;
    }
  }
  if (quoted) throw InputError(file, line_no, "", "unterminated quote");
  out.push_back(was_quoted ? cur : trim(cur));
  return out;
}

// A regular file mapped read-only, so that its text is parsed where the page cache holds it
// instead of being copied into a buffer first. release() gives back the pages of text already
// parsed: the file's length costs no memory beyond a block.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path, 0, "", "cannot open file");
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      ::close(fd);
      throw InputError(path, 0, "", "cannot open file");
    }
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ > 0) {
      void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
      if (p == MAP_FAILED) {
        ::close(fd);
        throw InputError(path, 0, "", "cannot map file");
      }
      data_ = static_cast<const char*>(p);
      ::madvise(const_cast<char*>(data_), size_, MADV_SEQUENTIAL);
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view text() const { return {data_, size_}; }

  // The pages of `part` (of text()) mapped at once, before they are read: one system call instead
  // of a page fault per few pages (each costly under a hypervisor). Only a hint.
  void populate(std::string_view part) const { huge_pages::populate_for_reading(part.data(), part.size()); }
  // The whole pages inside `done` (a part of text()) are dropped from memory.
  void release(std::string_view done) const {
    const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
    const auto begin = reinterpret_cast<std::uintptr_t>(done.data());
    const std::uintptr_t first = (begin + page - 1) / page * page, last = (begin + done.size()) / page * page;
    if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
  }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

// A text read in blocks that end at a line break (the last block at the text's end): each a view
// valid until the next call, empty at the end. A line ends at \n, \r\n or a lone \r (old Mac files);
// a last line without its break counts. The text is a stream (copied into a buffer block by block)
// or a mapped file (blocks are views into it).
class BlockReader {
 public:
  // More than max_bytes (0: no limit) read is refuse_endless_pipe(file).
  BlockReader(std::istream& in, std::string file, std::uintmax_t max_bytes)
      : in_(&in), buf_(new char[kBlock]), size_(kBlock), file_(std::move(file)), max_bytes_(max_bytes) {}
  explicit BlockReader(const MappedFile& mapped) : mapped_(&mapped) {}

  std::string_view next() { return mapped_ ? next_mapped() : next_buffered(); }

  bool bad() const { return in_ && in_->bad(); }

 private:
  static constexpr std::size_t kBlock = 1 << 24;

  // The block's end: after its last \n, or else its last \r that is not the block's final byte (it
  // may be half of \r\n); 0 when the block holds no line break.
  static std::size_t cut_after_last_break(const char* text, std::size_t size) {
    for (std::size_t k = size; k-- > 0;)
      if (text[k] == '\n' || (text[k] == '\r' && k + 1 < size)) return k + 1;
    return 0;
  }

  std::string_view next_buffered() {
    std::copy(buf_.get() + cut_, buf_.get() + end_, buf_.get());
    end_ -= cut_;
    cut_ = 0;
    for (;;) {
      if (!eof_) fill();
      if (eof_) {
        cut_ = end_;
        return {buf_.get(), end_};
      }
      cut_ = cut_after_last_break(buf_.get(), end_);
      if (cut_ > 0) return {buf_.get(), cut_};
      grow();  // a line longer than the block
    }
  }

  std::string_view next_mapped() {
    const std::string_view text = mapped_->text();
    mapped_->release(text.substr(released_, pos_ - released_));
    released_ = pos_;
    if (pos_ >= text.size()) return {};
    std::size_t length = 0;
    for (std::size_t want = kBlock; length == 0; want *= 2) {
      if (want >= text.size() - pos_) {
        length = text.size() - pos_;
      } else {
        length = cut_after_last_break(text.data() + pos_, want);  // 0: a line longer than the block
      }
    }
    const std::string_view block = text.substr(pos_, length);
    pos_ += length;
    mapped_->populate(block);
    return block;
  }

  void fill() {
    in_->read(buf_.get() + end_, static_cast<std::streamsize>(size_ - end_));
    end_ += static_cast<std::size_t>(in_->gcount());
    read_ += static_cast<std::uintmax_t>(in_->gcount());
    if (max_bytes_ > 0 && read_ > max_bytes_) refuse_endless_pipe(file_);
    if (!*in_) eof_ = true;
  }

  void grow() {
    std::unique_ptr<char[]> bigger(new char[2 * size_]);
    std::copy(buf_.get(), buf_.get() + end_, bigger.get());
    buf_ = std::move(bigger);
    size_ *= 2;
  }

  std::istream* in_ = nullptr;
  const MappedFile* mapped_ = nullptr;
  std::size_t pos_ = 0, released_ = 0;  // mapped: where the next block starts, what was given back
  std::unique_ptr<char[]> buf_;  // not zero-filled: only what was read is looked at
  std::size_t size_ = 0, cut_ = 0, end_ = 0;
  bool eof_ = false;
  std::string file_;
  std::uintmax_t max_bytes_ = 0, read_ = 0;
};

// The length of the line break at text[pos] (a break character): 2 for \r\n, else 1.
std::size_t break_length(std::string_view text, std::size_t pos) {
  return text[pos] == '\r' && pos + 1 < text.size() && text[pos + 1] == '\n' ? 2 : 1;
}

// The lines of a text one at a time, as views into it.
class LineCursor {
 public:
  // A text without \r (the common case) is cut at each \n by memchr.
  explicit LineCursor(std::string_view text)
      : text_(text), has_cr_(text.find('\r') != std::string_view::npos) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t brk = std::min(has_cr_ ? text_.find_first_of("\r\n", pos_) : text_.find('\n', pos_), text_.size());
    line = text_.substr(pos_, brk - pos_);
    pos_ = brk < text_.size() ? brk + break_length(text_, brk) : brk;
    return true;
  }
  std::size_t position() const { return pos_; }

 private:
  std::string_view text_;
  bool has_cr_ = false;
  std::size_t pos_ = 0;
};

// The first position at or after `pos` that follows a line break (or the text's end).
std::size_t next_line_start(std::string_view text, std::size_t pos) {
  const std::size_t brk = text.find_first_of("\r\n", pos);
  return brk == std::string_view::npos ? text.size() : brk + break_length(text, brk);
}

// A line's fields as views: into the line when it holds no quote (the common case), else into the
// strings of split_csv's RFC 4180 reading.
class FieldSplitter {
 public:
  const std::vector<std::string_view>& split(std::string_view line, const std::string& file, long line_no) {
    fields_.clear();
    if (line.find('"') != std::string_view::npos) {
      owned_ = split_csv(std::string(line), file, line_no);
      for (const std::string& f : owned_) fields_.push_back(f);
      return fields_;
    }
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = line.find(',', start);
      fields_.push_back(trim_view(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
      if (comma == std::string_view::npos) return fields_;
      start = comma + 1;
    }
  }

 private:
  std::vector<std::string_view> fields_;
  std::vector<std::string> owned_;
};

double parse_number(std::string_view text, const std::string& file, long line, const char* field) {
  if (text.empty()) throw InputError(file, line, field, "empty value (expected a number)");
  double v = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;
  const auto res = std::from_chars(first, last, v);
  if (res.ec == std::errc::result_out_of_range)
    throw InputError(file, line, field, "number out of range: '" + excerpt(text) + "'");
  if (res.ec != std::errc() || res.ptr != last)
    throw InputError(file, line, field, "not a number: '" + excerpt(text) + "'");
  if (!std::isfinite(v)) throw InputError(file, line, field, "not a finite number: '" + excerpt(text) + "'");
  return v;
}

bool parse_int_exact(std::string_view text, long& out) {
  if (text.empty()) return false;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), out);
  return res.ec == std::errc() && res.ptr == text.data() + text.size() && out >= -2147483647L &&
         out <= 2147483647L;
}

const char* const kColumns[] = {"sensor",        "target",       "time_s",           "range_m",     "azimuth_deg",
                                "elevation_deg", "flight_level", "ground_speed_mps", "heading_deg", "height_m"};
enum { kSensor, kTarget, kTime, kRange, kAzimuth, kElevation, kFlightLevel, kGroundSpeed, kHeading, kHeight, kNumColumns };

}  // namespace

std::string plots_csv_columns() {
  std::string spec;
  for (int c = 0; c < kElevation; ++c) spec += (c ? "," : "") + std::string(kColumns[c]);
  for (int c : {kElevation, kHeight, kFlightLevel, kGroundSpeed, kHeading}) spec += "[," + std::string(kColumns[c]) + "]";
  return spec;
}

namespace {

std::vector<int> parse_header(const std::vector<std::string_view>& fields, const std::string& file, long line_no,
                              int dimension, const std::vector<Sensor>& sensors) {
  std::vector<int> col(kNumColumns, -1);
  for (std::size_t k = 0; k < fields.size(); ++k) {
    int which = -1;
    for (int c = 0; c < kNumColumns; ++c)
      if (fields[k] == kColumns[c]) which = c;
    if (which < 0)
      throw InputError(file, line_no, fields[k].empty() ? std::string("header") : std::string(fields[k]),
                       "unknown column (expected " + plots_csv_columns() + ": scenarios/FORMAT.md, PLOTS.csv)");
    if (col[which] >= 0) throw InputError(file, line_no, std::string(fields[k]), "column appears twice");
    col[which] = static_cast<int>(k);
  }
  for (int c = 0; c < kElevation; ++c)
    if (col[c] < 0) throw InputError(file, line_no, kColumns[c], "missing column in the header");
  const bool any_height = std::any_of(sensors.begin(), sensors.end(), [](const Sensor& s) { return s.measures_height(); });
  const bool any_elevation = std::any_of(sensors.begin(), sensors.end(), [](const Sensor& s) { return !s.measures_height(); });
  if (dimension == 3 && any_elevation && col[kElevation] < 0)
    throw InputError(file, line_no, "elevation_deg", "missing column in the header (the sensors are 3-D)");
  if (dimension == 3 && any_height && col[kHeight] < 0)
    throw InputError(file, line_no, "height_m",
                     "missing column in the header (a sensor measures range, azimuth and height)");
  return col;
}

// What is kept of every row while the file is read.
struct Rows {
  std::vector<Plot> plots;  // Plot::target is the index of the spelling until the ids are resolved
  std::vector<long> lines;
  std::vector<char> drop;
  std::vector<PlotKinematics> kinematics;  // when the file has a kinematic column
  std::vector<std::string> spellings;      // distinct target ids, by first appearance
  std::size_t size() const { return plots.size(); }
  void reserve(std::size_t n, bool with_kinematics) {
    huge_pages::reserve_faulted_in(plots, n);
    huge_pages::reserve_faulted_in(lines, n);
    huge_pages::reserve_faulted_in(drop, n);
    if (with_kinematics) huge_pages::reserve_faulted_in(kinematics, n);
  }
};

// The index of a target's spelling among the distinct ones (first appearance order).
class SpellingIndex {
 public:
  int of(std::string_view s, std::vector<std::string>& spellings) {
    key_.assign(s.data(), s.size());
    const auto [it, fresh] = index_.try_emplace(key_, static_cast<int>(spellings.size()));
    if (fresh) spellings.push_back(key_);
    return it->second;
  }

 private:
  std::string key_;
  std::unordered_map<std::string, int> index_;
};

// Checks one number of a row against its plausible range (an error, or gated) and its
// instrumented range (a warning, or gated). Returns false when the row is to be dropped.
bool check_value(double v, std::string_view text, const plausible::Range& hard, const plausible::Range* soft,
                 const char* field, long line, const std::string& file, const PlotsReadOptions& options,
                 std::vector<ImplausibleRow>& out) {
  if (!hard.contains(v)) {
    if (!options.gate_implausible) plausible::require(v, hard, field, file, line, std::string(text));
    out.push_back({line, field, excerpt(text), "outside the plausible range " + plausible::describe(hard), true});
    return false;
  }
  if (soft && !soft->contains(v)) {
    out.push_back({line, field, excerpt(text),
                   "outside the instrumented range " + plausible::describe(*soft), options.gate_implausible});
    return !options.gate_implausible;
  }
  return true;
}

// Reads one row into `rows` (its plot, line, kinematics), or throws naming the line and field.
class RowParser {
 public:
  RowParser(const std::vector<int>& col, const std::string& file, const std::vector<Sensor>& sensors,
            const PlotsReadOptions& options, bool kinematics)
      : col_(col), file_(file), sensors_(sensors), options_(options), kinematics_(kinematics) {
    for (std::size_t i = 0; i < sensors.size(); ++i) sensor_of_.emplace(sensors[i].id, static_cast<int>(i));
  }

  void parse(const std::vector<std::string_view>& f, long line_no, Rows& rows, std::vector<ImplausibleRow>& implausible) {
    Plot p;
    p.sensor = sensor_index(f[col_[kSensor]], line_no);
    const std::string_view target = f[col_[kTarget]];
    if (target.empty()) throw InputError(file_, line_no, "target", "empty target id");
    p.target = spellings_.of(target, rows.spellings);
    p.time_s = parse_number(f[col_[kTime]], file_, line_no, "time_s");
    p.range_m = parse_number(f[col_[kRange]], file_, line_no, "range_m");
    if (p.range_m < 0.0) throw InputError(file_, line_no, "range_m", "negative range");
    p.azimuth_deg = parse_number(f[col_[kAzimuth]], file_, line_no, "azimuth_deg");
    // A range–azimuth–height sensor's row may leave the elevation empty; every other row names it.
    const bool height_sensor = sensors_[static_cast<std::size_t>(p.sensor)].measures_height();
    const bool has_el = col_[kElevation] >= 0 && !(height_sensor && f[col_[kElevation]].empty());
    if (has_el) p.elevation_deg = parse_number(f[col_[kElevation]], file_, line_no, "elevation_deg");
    if (col_[kHeight] >= 0 && !f[col_[kHeight]].empty())
      p.height_m = parse_number(f[col_[kHeight]], file_, line_no, "height_m");
    else if (height_sensor)
      throw InputError(file_, line_no, "height_m",
                       "empty: sensor '" + excerpt(f[col_[kSensor]]) + "' measures range, azimuth and height");
    if (kinematics_) rows.kinematics.push_back(kinematics(f, line_no));
    using namespace plausible;
    bool keep = check_value(p.time_s, f[col_[kTime]], kPlotTime, nullptr, "time_s", line_no, file_, options_, implausible);
    keep &= check_value(p.range_m, f[col_[kRange]], kPlotRange, &kInstrumentedRange, "range_m", line_no, file_,
                        options_, implausible);
    keep &= check_value(p.azimuth_deg, f[col_[kAzimuth]], kPlotAzimuth, nullptr, "azimuth_deg", line_no, file_,
                        options_, implausible);
    if (has_el)
      keep &= check_value(p.elevation_deg, f[col_[kElevation]], kPlotElevation, &kInstrumentedElevation,
                          "elevation_deg", line_no, file_, options_, implausible);
    if (!std::isnan(p.height_m))
      keep &= check_value(p.height_m, f[col_[kHeight]], kPlotHeight, &kInstrumentedHeight, "height_m", line_no,
                          file_, options_, implausible);
    rows.plots.push_back(p);
    rows.lines.push_back(line_no);
    rows.drop.push_back(keep ? 0 : 1);
  }

 private:
  int sensor_index(std::string_view id, long line_no) {
    key_.assign(id.data(), id.size());
    const auto it = sensor_of_.find(key_);
    if (it != sensor_of_.end()) return it->second;
    std::string known;
    for (const Sensor& s : sensors_) known += (known.empty() ? "" : ", ") + s.id;
    throw InputError(file_, line_no, "sensor", "unknown sensor id '" + excerpt(id) + "' (known: " + excerpt(known) + ")");
  }

  // Optional kinematic columns: empty where absent.
  PlotKinematics kinematics(const std::vector<std::string_view>& f, long line_no) const {
    auto cell = [&](int c) -> std::optional<double> {
      if (col_[c] < 0 || f[col_[c]].empty()) return std::nullopt;
      return parse_number(f[col_[c]], file_, line_no, kColumns[c]);
    };
    PlotKinematics kin;
    kin.flight_level = cell(kFlightLevel);
    kin.ground_speed_mps = cell(kGroundSpeed);
    kin.heading_deg = cell(kHeading);
    auto check = [&](const std::optional<double>& v, int c, const plausible::Range& range) {
      if (v) plausible::require(*v, range, kColumns[c], file_, line_no, std::string(f[col_[c]]));
    };
    check(kin.flight_level, kFlightLevel, plausible::kFlightLevel);
    check(kin.ground_speed_mps, kGroundSpeed, plausible::kGroundSpeed);
    check(kin.heading_deg, kHeading, plausible::kReportedHeading);
    return kin;
  }

  const std::vector<int>& col_;
  const std::string& file_;
  const std::vector<Sensor>& sensors_;
  const PlotsReadOptions& options_;
  bool kinematics_;
  std::unordered_map<std::string, int> sensor_of_;
  std::string key_;
  SpellingIndex spellings_;
};

// The rows whose key is ≥ 0 grouped by key in key order, each group ordered by time and then file
// order. Returns the row indices; *starts receives the groups' boundaries (empty groups included
// or not, as the path taken decides: callers only walk the groups). Counting sort where the keys
// are few against the rows (a recording: sensors × targets), a comparison sort otherwise, so that
// hostile ids cannot make the key table larger than the rows.
std::vector<int> group_rows(const Rows& rows, const std::vector<long>& key, long num_keys, std::vector<long>* starts) {
  auto earlier = [&](int a, int b) {
    const double ta = rows.plots[static_cast<std::size_t>(a)].time_s, tb = rows.plots[static_cast<std::size_t>(b)].time_s;
    return ta < tb || (ta == tb && a < b);
  };
  std::vector<long>& start = *starts;
  std::vector<int> order;
  if (num_keys > 2 * static_cast<long>(rows.size()) + 1024) {
    for (std::size_t i = 0; i < key.size(); ++i)
      if (key[i] >= 0) order.push_back(static_cast<int>(i));
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return key[static_cast<std::size_t>(a)] != key[static_cast<std::size_t>(b)]
                 ? key[static_cast<std::size_t>(a)] < key[static_cast<std::size_t>(b)]
                 : earlier(a, b);
    });
    start.assign(1, 0);
    for (std::size_t k = 1; k <= order.size(); ++k)
      if (k == order.size() || key[static_cast<std::size_t>(order[k])] != key[static_cast<std::size_t>(order[k - 1])])
        start.push_back(static_cast<long>(k));
    return order;
  }
  start.assign(static_cast<std::size_t>(num_keys) + 1, 0);
  for (long k : key)
    if (k >= 0) ++start[static_cast<std::size_t>(k) + 1];
  for (long k = 0; k < num_keys; ++k) start[static_cast<std::size_t>(k) + 1] += start[static_cast<std::size_t>(k)];
  order.resize(static_cast<std::size_t>(start.back()));
  std::vector<long> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < key.size(); ++i)
    if (key[i] >= 0) order[static_cast<std::size_t>(fill[static_cast<std::size_t>(key[i])]++)] = static_cast<int>(i);
  for (long k = 0; k < num_keys; ++k) {
    const auto b = order.begin() + start[static_cast<std::size_t>(k)], e = order.begin() + start[static_cast<std::size_t>(k) + 1];
    if (!std::is_sorted(b, e, earlier)) std::sort(b, e, earlier);
  }
  return order;
}

// The kept rows grouped by track, (sensor, index[the row's spelling]) with `num` indices, in that
// order (group_rows).
std::vector<int> group_tracks(const Rows& rows, const std::vector<int>& index, long num, long num_sensors,
                              std::vector<long>* starts) {
  std::vector<long> key(rows.size(), -1);
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (!rows.drop[i])
      key[i] = static_cast<long>(rows.plots[i].sensor) * num + index[static_cast<std::size_t>(rows.plots[i].target)];
  return group_rows(rows, key, num_sensors * num, starts);
}

// Plots more than kMaxIsolation_s from every other plot of their track (sensor, target as
// written): a time stamp that jumped. Reported in the order of the tracks (sensor, then the
// target's spelling) and of time, and dropped when gating.
void flag_isolated(Rows& rows, const std::vector<Sensor>& sensors, const PlotsReadOptions& options,
                   std::vector<ImplausibleRow>& implausible) {
  const int num_spellings = static_cast<int>(rows.spellings.size());
  std::vector<int> rank(rows.spellings.size());
  {
    std::vector<int> by_text(rows.spellings.size());
    for (int s = 0; s < num_spellings; ++s) by_text[static_cast<std::size_t>(s)] = s;
    std::sort(by_text.begin(), by_text.end(), [&](int a, int b) { return rows.spellings[a] < rows.spellings[b]; });
    for (int r = 0; r < num_spellings; ++r) rank[static_cast<std::size_t>(by_text[r])] = r;
  }
  std::vector<long> start;
  const std::vector<int> order = group_tracks(rows, rank, num_spellings, static_cast<long>(sensors.size()), &start);
  std::vector<int> isolated;
  for (std::size_t g = 0; g + 1 < start.size(); ++g) {
    const long b = start[g], e = start[g + 1];
    if (e - b < 2) continue;
    for (long k = b; k < e; ++k) {
      const double t = rows.plots[static_cast<std::size_t>(order[k])].time_s;
      double gap = std::numeric_limits<double>::infinity();
      if (k > b) gap = std::min(gap, t - rows.plots[static_cast<std::size_t>(order[k - 1])].time_s);
      if (k + 1 < e) gap = std::min(gap, rows.plots[static_cast<std::size_t>(order[k + 1])].time_s - t);
      if (!(gap > plausible::kMaxIsolation_s)) continue;
      const std::size_t r = static_cast<std::size_t>(order[k]);
      implausible.push_back({rows.lines[r], "time_s", format_number(t),
                             "a time jump: " + format_number(gap) + " s from every other plot of its track (sensor '" +
                                 excerpt(sensors[rows.plots[r].sensor].id) + "', target '" +
                                 excerpt(rows.spellings[static_cast<std::size_t>(rows.plots[r].target)]) +
                                 "'; at most " + format_number(plausible::kMaxIsolation_s) + " s)",
                             options.gate_implausible});
      isolated.push_back(static_cast<int>(r));
    }
  }
  if (options.gate_implausible)
    for (int r : isolated) rows.drop[static_cast<std::size_t>(r)] = 1;
}

// Target ids: the integers when every spelling is one ("7" and "07" are one target, the first
// spelling names it), else the spellings numbered by first appearance.
std::vector<int> resolve_targets(const Rows& rows, std::map<int, std::string>& names) {
  std::vector<int> id(rows.spellings.size());
  bool all_int = true;
  for (std::size_t s = 0; s < rows.spellings.size() && all_int; ++s) {
    long v = 0;
    all_int = parse_int_exact(rows.spellings[s], v);
    id[s] = static_cast<int>(v);
  }
  if (!all_int)
    for (std::size_t s = 0; s < id.size(); ++s) id[s] = static_cast<int>(s);
  for (std::size_t s = 0; s < id.size(); ++s) names.emplace(id[s], rows.spellings[s]);
  return id;
}

// A sensor that has two kept plots of one target at the same time: an error at the later line,
// naming the first.
void refuse_duplicates(const Rows& rows, const std::vector<int>& id, const std::vector<Sensor>& sensors,
                       const std::string& file) {
  std::vector<int> dense(id.size());
  std::map<int, int> index;
  for (std::size_t s = 0; s < id.size(); ++s)
    dense[s] = index.try_emplace(id[s], static_cast<int>(index.size())).first->second;
  const long num_targets = static_cast<long>(index.size());
  std::vector<long> start;
  const std::vector<int> order = group_tracks(rows, dense, num_targets, static_cast<long>(sensors.size()), &start);
  long worst = -1, first = -1;
  std::size_t worst_row = 0;
  for (std::size_t g = 0; g + 1 < start.size(); ++g)
    for (long k = start[g], head = start[g]; k < start[g + 1]; ++k) {
      const auto r = static_cast<std::size_t>(order[k]);
      if (rows.plots[r].time_s != rows.plots[static_cast<std::size_t>(order[head])].time_s) head = k;
      if (head == k || (worst >= 0 && rows.lines[r] >= worst)) continue;
      worst = rows.lines[r];
      worst_row = r;
      first = rows.lines[static_cast<std::size_t>(order[head])];
    }
  if (worst < 0) return;
  const Plot& p = rows.plots[worst_row];
  throw InputError(file, worst, "time_s",
                   "duplicate plot: sensor '" + excerpt(sensors[p.sensor].id) + "', target '" +
                       excerpt(rows.spellings[static_cast<std::size_t>(p.target)]) +
                       "' already has a plot at this time (line " + std::to_string(first) + ")");
}

// The kept rows as the PlotsFile's plots, lines and kinematics, target ids resolved.
void keep_rows(Rows& rows, const std::vector<int>& id, PlotsFile& out) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows.drop[i]) continue;
    rows.plots[n] = rows.plots[i];
    rows.plots[n].target = id[static_cast<std::size_t>(rows.plots[i].target)];
    rows.lines[n] = rows.lines[i];
    if (out.has_kinematics) rows.kinematics[n] = rows.kinematics[i];
    ++n;
  }
  rows.plots.resize(n);
  rows.lines.resize(n);
  if (out.has_kinematics) rows.kinematics.resize(n);
  out.plots = std::move(rows.plots);
  out.lines = std::move(rows.lines);
  out.kinematics = std::move(rows.kinematics);
}

}  // namespace

long PlotsFile::gated() const {
  std::set<long> lines_dropped;
  for (const auto& r : implausible)
    if (r.gated) lines_dropped.insert(r.line);
  return static_cast<long>(lines_dropped.size());
}

namespace {

// What every piece of the file's rows is parsed with, fixed by the header.
struct RowFormat {
  std::vector<int> col;
  std::size_t num_fields = 0;
  bool kinematics = false;
};

// The rows of one piece of the file (whole lines), its line count and its first error, the lines
// numbered within the piece: read_rows shifts them to the file's once the pieces before are counted.
struct Piece {
  Rows rows;
  std::vector<ImplausibleRow> implausible;
  long lines = 0;
  std::exception_ptr error;
  long lines_before = 0;    // the file's lines before the piece, once counted
  std::vector<int> global;  // the file's index of each of its target spellings
};

void parse_piece(std::string_view text, const RowFormat& format, const std::string& file,
                 const std::vector<Sensor>& sensors, const PlotsReadOptions& options, Piece& out) {
  try {
    RowParser parser(format.col, file, sensors, options, format.kinematics);
    // Room for every line at once (a row per line at most): no regrowth copies of the rows.
    const auto lines_at_most = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
    out.rows.reserve(lines_at_most, format.kinematics);
    FieldSplitter splitter;
    LineCursor lines(text);
    std::string_view line;
    while (lines.next(line)) {
      const long line_no = ++out.lines;
      if (trim_view(line).empty()) continue;
      const std::vector<std::string_view>& fields = splitter.split(line, file, line_no);
      if (fields.size() != format.num_fields)
        throw InputError(file, line_no, "",
                         "malformed row: expected " + std::to_string(format.num_fields) + " fields, got " +
                             std::to_string(fields.size()));
      parser.parse(fields, line_no, out.rows, out.implausible);
    }
  } catch (...) {
    out.error = std::current_exception();
  }
}

// A piece's first error, its line shifted by the lines before the piece.
[[noreturn]] void rethrow_shifted(const std::exception_ptr& error, long lines_before) {
  try {
    std::rethrow_exception(error);
  } catch (const InputError& e) {
    throw InputError(e.file(), e.line() > 0 ? e.line() + lines_before : 0, e.field(), e.message());
  }
}

// Numbers a piece in the file: its target spellings among the file's (first-appearance order) and
// its lines after those before it. Serial, in file order; the rows themselves are copied later.
void number_piece(Piece& piece, long lines_before, Rows& rows, SpellingIndex& spellings) {
  piece.global.resize(piece.rows.spellings.size());
  for (std::size_t k = 0; k < piece.global.size(); ++k)
    piece.global[k] = spellings.of(piece.rows.spellings[k], rows.spellings);
  piece.lines_before = lines_before;
}

// Every piece's rows into `rows`, in file order: the targets renumbered, the lines shifted. The
// pieces are copied (and freed) in parallel into storage sized once.
void concatenate_pieces(std::vector<Piece>& pieces, bool kinematics, EvaluationPool& pool, Rows& rows,
                        std::vector<ImplausibleRow>& implausible) {
  std::vector<std::size_t> first(pieces.size() + 1, 0);
  for (std::size_t k = 0; k < pieces.size(); ++k) first[k + 1] = first[k] + pieces[k].rows.size();
  const std::size_t n = first.back();
  rows.reserve(n, kinematics);  // faulted in at once
  // Each array value-initialised on its own thread.
  pool.run(4, [&](int k) {
    if (k == 0) rows.plots.resize(n);
    if (k == 1) rows.lines.resize(n);
    if (k == 2) rows.drop.resize(n);
    if (k == 3 && kinematics) rows.kinematics.resize(n);
  });
  pool.run(static_cast<int>(pieces.size()), [&](int k) {
    Piece& piece = pieces[static_cast<std::size_t>(k)];
    const std::size_t at = first[static_cast<std::size_t>(k)];
    for (std::size_t i = 0; i < piece.rows.size(); ++i) {
      Plot& p = rows.plots[at + i] = piece.rows.plots[i];
      p.target = piece.global[static_cast<std::size_t>(p.target)];
      rows.lines[at + i] = piece.rows.lines[i] + piece.lines_before;
    }
    std::copy(piece.rows.drop.begin(), piece.rows.drop.end(), rows.drop.begin() + static_cast<long>(at));
    if (kinematics)
      std::copy(piece.rows.kinematics.begin(), piece.rows.kinematics.end(), rows.kinematics.begin() + static_cast<long>(at));
    piece.rows = Rows{};
  });
  for (Piece& piece : pieces)
    for (ImplausibleRow& r : piece.implausible) {
      r.line += piece.lines_before;
      implausible.push_back(std::move(r));
    }
}

// Reads the header from the first non-blank line of `block` (line_no counts the lines passed) and
// leaves the rest of the block in `block`; nothing (and an empty block) when it holds no header.
std::optional<RowFormat> read_header(std::string_view& block, long& line_no, const std::string& file, int dimension,
                                     const std::vector<Sensor>& sensors, PlotsFile& out) {
  LineCursor lines(block);
  std::string_view line;
  FieldSplitter splitter;
  while (lines.next(line)) {
    ++line_no;
    if (line_no == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (trim_view(line).empty()) continue;
    const std::vector<std::string_view>& fields = splitter.split(line, file, line_no);
    RowFormat format;
    format.num_fields = fields.size();
    format.col = parse_header(fields, file, line_no, dimension, sensors);
    out.has_elevation = format.col[kElevation] >= 0;
    out.has_kinematics = format.col[kFlightLevel] >= 0 || format.col[kGroundSpeed] >= 0 || format.col[kHeading] >= 0;
    format.kinematics = out.has_kinematics;
    block.remove_prefix(lines.position());
    return format;
  }
  block = {};
  return std::nullopt;
}

// Every row of the file: each block of lines cut into pieces parsed in parallel, numbered in file
// order and copied into the rows at the end, so that the rows, the spellings' order and the first
// error are those of a serial read.
Rows read_rows(BlockReader& reader, const std::string& file, const std::vector<Sensor>& sensors, int dimension,
               const PlotsReadOptions& options, PlotsFile& out) {
  Rows rows;
  SpellingIndex spellings;
  std::optional<RowFormat> format;
  long line_no = 0;
  const int threads = std::max(1, options.threads);
  EvaluationPool pool(threads);
  std::vector<Piece> pieces;
  for (std::string_view block = reader.next(); !block.empty(); block = reader.next()) {
    if (!format) format = read_header(block, line_no, file, dimension, sensors, out);
    if (block.empty()) continue;
    constexpr std::size_t kMinPiece = 1 << 16;
    const std::size_t num_pieces = std::clamp<std::size_t>(block.size() / kMinPiece, 1, static_cast<std::size_t>(threads));
    std::vector<std::string_view> text;
    for (std::size_t k = 0, begin = 0; k < num_pieces; ++k) {
      const std::size_t end = k + 1 == num_pieces ? block.size() : next_line_start(block, block.size() * (k + 1) / num_pieces);
      text.push_back(block.substr(begin, std::max(begin, end) - begin));
      begin = std::max(begin, end);
    }
    const std::size_t base = pieces.size();
    pieces.resize(base + num_pieces);
    pool.run(static_cast<int>(num_pieces), [&](int k) {
      const auto i = static_cast<std::size_t>(k);
      parse_piece(text[i], *format, file, sensors, options, pieces[base + i]);
    });
    for (std::size_t i = base; i < pieces.size(); ++i) {
      if (pieces[i].error) rethrow_shifted(pieces[i].error, line_no);
      number_piece(pieces[i], line_no, rows, spellings);
      line_no += pieces[i].lines;
    }
  }
  if (!format) throw InputError(file, line_no, "header", "empty file: no header line");
  if (reader.bad()) throw InputError(file, line_no, "", "read error");
  concatenate_pieces(pieces, format->kinematics, pool, rows, out.implausible);
  return rows;
}

PlotsFile parse_plots(BlockReader& reader, const std::string& file, const std::vector<Sensor>& sensors,
                      int dimension, const PlotsReadOptions& options) {
  PlotsFile out;
  Rows rows = read_rows(reader, file, sensors, dimension, options, out);
  flag_isolated(rows, sensors, options, out.implausible);
  std::sort(out.implausible.begin(), out.implausible.end(),
            [](const ImplausibleRow& a, const ImplausibleRow& b) { return a.line < b.line; });
  const std::vector<int> id = resolve_targets(rows, out.target_names);
  refuse_duplicates(rows, id, sensors, file);
  keep_rows(rows, id, out);
  return out;
}

}  // namespace

PlotsFile parse_plots_csv(std::istream& in, const std::string& file, const std::vector<Sensor>& sensors,
                          int dimension, const PlotsReadOptions& options) {
  BlockReader reader(in, file, options.max_bytes);
  return parse_plots(reader, file, sensors, dimension, options);
}

PlotsFile read_plots_csv(const std::string& path, const std::vector<Sensor>& sensors, int dimension,
                         const PlotsReadOptions& options) {
  require_input_file(path);
  const bool pipe = is_pipe(path);
  if (!pipe) {
    const MappedFile mapped(path);
    BlockReader reader(mapped);
    // A file whose size says nothing (procfs) is read as a stream.
    if (!mapped.text().empty()) return parse_plots(reader, path, sensors, dimension, options);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  PlotsReadOptions read = options;
  if (pipe) read.max_bytes = kMaxPipeBytes;
  return parse_plots_csv(in, path, sensors, dimension, read);
}

}  // namespace regbench::scenarios
