#pragma once
// A small CSV table for the Monte Carlo journal and reports (RFC 4180 quoting: a field holding a
// comma, a quote or a line break is quoted, quotes doubled). Numbers are written in the shortest
// round-trip form (format_number), so a table read back gives the very same doubles; this is what
// makes a summary recomputed from a CSV (resume, merge) identical to one computed in memory.
#include <cstdint>
#include <string>
#include <vector>

namespace regbench::scenarios {

// One CSV record with its line break.
std::string csv_line(const std::vector<std::string>& fields);
std::string csv_escape(const std::string& field);

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  // A last record without its line break, or with the wrong number of fields (an interrupted
  // write), dropped when reading with tolerate_truncated_tail.
  bool dropped_tail = false;

  int column(const std::string& name) const;          // −1 when absent
  int require_column(const std::string& name, const std::string& file) const;  // InputError
  std::string text() const;                            // header + rows, as written
};

// Reads a CSV file. A malformed record is an InputError naming file and line, except a truncated
// final record when tolerate_truncated_tail (then dropped_tail is set).
CsvTable read_csv_file(const std::string& path, bool tolerate_truncated_tail = false);
CsvTable parse_csv(const std::string& text, const std::string& file,
                   bool tolerate_truncated_tail = false);

// Numeric cells: format_number for doubles ("nan", "inf" for non-finite), decimal for integers.
std::string cell(double v);
std::string cell(long v);
std::string cell(int v);
std::string cell(std::uint64_t v);
std::string cell(bool v);
double parse_double_cell(const std::string& s);  // NaN for "" or unparsable
long parse_long_cell(const std::string& s);      // 0 for ""; InputError when unparsable

}  // namespace regbench::scenarios
