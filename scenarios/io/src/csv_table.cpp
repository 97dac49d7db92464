#include "regbench/scenarios/io/csv_table.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/input_files.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios {

std::string csv_escape(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string s = "\"";
  for (char c : field) {
    if (c == '"') s += '"';
    s += c;
  }
  return s + "\"";
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string s;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) s += ',';
    s += csv_escape(fields[i]);
  }
  s += '\n';
  return s;
}

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

int CsvTable::require_column(const std::string& name, const std::string& file) const {
  const int c = column(name);
  if (c < 0) throw InputError(file, 1, name, "missing column");
  return c;
}

std::string CsvTable::text() const {
  std::string s = csv_line(header);
  for (const auto& r : rows) s += csv_line(r);
  return s;
}

CsvReader::CsvReader(const std::string& path, bool tolerate_truncated_tail)
    : owned_(std::make_unique<std::ifstream>(path, std::ios::binary)), in_(owned_.get()),
      name_(path), tolerate_(tolerate_truncated_tail) {
  require_input_file(path);  // opening a directory or a device succeeds; reading it does not
  if (!*owned_) throw InputError(path, 0, "", "cannot open file");
  open();
}

CsvReader::CsvReader(std::istream& in, std::string name, bool tolerate_truncated_tail)
    : in_(&in), name_(std::move(name)), tolerate_(tolerate_truncated_tail) {
  open();
}

void CsvReader::open() {
  std::vector<std::string> fields;
  for (;;) {
    const Read r = read_record(fields);
    if (r != Read::kRecord) throw InputError(name_, 1, "", "empty CSV file (no header)");
    if (!(fields.size() == 1 && fields[0].empty())) break;  // leading blank lines
  }
  header_ = std::move(fields);
}

int CsvReader::column(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

int CsvReader::require_column(const std::string& name) const {
  const int c = column(name);
  if (c < 0) throw InputError(name_, 1, name, "missing column");
  return c;
}

// One record, RFC 4180: quoted fields may hold commas, doubled quotes and line breaks; a \r before
// a line break is ignored outside quotes.
CsvReader::Read CsvReader::read_record(std::vector<std::string>& fields) {
  std::streambuf* sb = in_->rdbuf();
  using Traits = std::char_traits<char>;
  fields.clear();
  std::string field;
  bool quoted = false, field_started = false;
  record_begin_ = pos_;
  record_line_ = line_;
  int ch = sb->sbumpc();
  if (ch == Traits::eof()) return Read::kEnd;
  for (; ch != Traits::eof(); ch = sb->sbumpc()) {
    ++pos_;
    const char c = static_cast<char>(ch);
    if (quoted) {
      if (c == '"') {
        if (sb->sgetc() == '"') {
          sb->sbumpc();
          ++pos_;
          field += '"';
          continue;
        }
        quoted = false;
      } else {
        if (c == '\n') ++line_;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      if (field_started && !field.empty())
        throw InputError(name_, line_, "", "a quote inside an unquoted CSV field");
      quoted = true;
      field_started = true;
    } else if (c == ',') {
      fields.push_back(std::move(field));
      field.clear();
      field_started = false;
    } else if (c == '\n') {
      ++line_;
      fields.push_back(std::move(field));
      record_end_ = pos_;
      return Read::kRecord;
    } else if (c != '\r') {
      field += c;
      field_started = true;
    }
  }
  // The input ended inside the record: no final line break.
  record_end_ = pos_;
  if (tolerate_) return Read::kTruncated;
  if (quoted) throw InputError(name_, record_line_, "", "unterminated quoted CSV field");
  fields.push_back(std::move(field));
  return Read::kRecord;
}

bool CsvReader::next(std::vector<std::string>& fields) {
  for (;;) {
    const Read r = read_record(fields);
    if (r == Read::kEnd) return false;
    if (r == Read::kTruncated) {
      dropped_tail_ = true;
      return false;
    }
    if (fields.size() == 1 && fields[0].empty()) continue;  // blank line
    if (fields.size() != header_.size()) {
      if (tolerate_ && in_->rdbuf()->sgetc() == std::char_traits<char>::eof()) {
        dropped_tail_ = true;
        return false;
      }
      throw InputError(name_, record_line_, "",
                       "expected " + std::to_string(header_.size()) + " fields, found " +
                           std::to_string(fields.size()));
    }
    return true;
  }
}

namespace {
CsvTable read_all(CsvReader& reader) {
  CsvTable t;
  t.header = reader.header();
  std::vector<std::string> row;
  while (reader.next(row)) t.rows.push_back(row);
  t.dropped_tail = reader.dropped_tail();
  return t;
}
}  // namespace

CsvTable parse_csv(const std::string& text, const std::string& file, bool tolerate_truncated_tail) {
  std::istringstream in(text);
  CsvReader reader(in, file, tolerate_truncated_tail);
  return read_all(reader);
}

CsvTable read_csv_file(const std::string& path, bool tolerate_truncated_tail) {
  CsvReader reader(path, tolerate_truncated_tail);
  return read_all(reader);
}

std::string cell(double v) { return format_number(v); }
std::string cell(long v) { return std::to_string(v); }
std::string cell(int v) { return std::to_string(v); }
std::string cell(std::uint64_t v) { return std::to_string(v); }
std::string cell(bool v) { return v ? "1" : "0"; }

double parse_double_cell(const std::string& s) {
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  double v = 0.0;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  auto res = std::from_chars(b, e, v);
  if (res.ec != std::errc() || res.ptr != e) return std::numeric_limits<double>::quiet_NaN();
  return v;
}

long parse_long_cell(const std::string& s) {
  if (s.empty()) return 0;
  long v = 0;
  auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size())
    throw InputError("not an integer: '" + s + "'");
  return v;
}

}  // namespace regbench::scenarios
