#include "regbench/scenarios/csv_table.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/recorded.hpp"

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

CsvTable parse_csv(const std::string& text, const std::string& file, bool tolerate_truncated_tail) {
  CsvTable t;
  std::vector<std::vector<std::string>> records;
  std::vector<long> record_lines;
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false, field_started = false, record_open = false;
  long line = 1, record_line = 1;
  std::size_t i = 0;
  auto end_field = [&] {
    fields.push_back(std::move(field));
    field.clear();
    field_started = false;
  };
  auto end_record = [&] {
    end_field();
    records.push_back(std::move(fields));
    record_lines.push_back(record_line);
    fields.clear();
    record_open = false;
  };
  while (i < text.size()) {
    const char c = text[i];
    if (!record_open) {
      record_open = true;
      record_line = line;
    }
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          i += 2;
          continue;
        }
        quoted = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      ++i;
      continue;
    }
    if (c == '"') {
      if (field_started && !field.empty())
        throw InputError(file, line, "", "a quote inside an unquoted CSV field");
      quoted = true;
      field_started = true;
    } else if (c == ',') {
      end_field();
    } else if (c == '\n') {
      ++line;
      end_record();
    } else if (c == '\r') {
      // tolerated before \n
    } else {
      field += c;
      field_started = true;
    }
    ++i;
  }
  bool truncated = false;
  if (quoted || record_open) {  // no final line break
    if (!tolerate_truncated_tail && !quoted) {
      end_record();
    } else if (!tolerate_truncated_tail) {
      throw InputError(file, record_line, "", "unterminated quoted CSV field");
    } else {
      truncated = true;
    }
  }
  if (records.empty()) throw InputError(file, 1, "", "empty CSV file (no header)");
  t.header = records.front();
  for (std::size_t r = 1; r < records.size(); ++r) {
    if (records[r].size() == 1 && records[r][0].empty()) continue;  // blank line
    if (records[r].size() != t.header.size()) {
      if (tolerate_truncated_tail && r + 1 == records.size()) {
        truncated = true;
        continue;
      }
      throw InputError(file, record_lines[r], "",
                       "expected " + std::to_string(t.header.size()) + " fields, found " +
                           std::to_string(records[r].size()));
    }
    t.rows.push_back(std::move(records[r]));
  }
  t.dropped_tail = truncated;
  return t;
}

CsvTable read_csv_file(const std::string& path, bool tolerate_truncated_tail) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_csv(ss.str(), path, tolerate_truncated_tail);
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
