#pragma once
// A small CSV table for the Monte Carlo journal and reports (RFC 4180 quoting: a field holding a
// comma, a quote or a line break is quoted, quotes doubled). Numbers are written in the shortest
// round-trip form (format_number), so a table read back gives the very same doubles; this is what
// makes a summary recomputed from a CSV (resume, merge) identical to one computed in memory.
#include <cstdint>
#include <istream>
#include <memory>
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

// Reads CSV records one at a time, so that a file of any length is processed in constant memory
// (the Monte Carlo journal of 10⁵ trials is hundreds of MB). It also gives each record's byte
// range in the file, which is how the journal is re-ordered without being held in memory.
//
// A malformed record is an InputError naming the file and line. With tolerate_truncated_tail, a
// final record without its line break, or a final record with the wrong number of fields (an
// interrupted write), is dropped and dropped_tail() says so. Blank lines are skipped.
class CsvReader {
 public:
  explicit CsvReader(const std::string& path, bool tolerate_truncated_tail = false);
  // Over a stream that outlives the reader; `name` is the file named in errors.
  CsvReader(std::istream& in, std::string name, bool tolerate_truncated_tail = false);
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::vector<std::string>& header() const { return header_; }
  const std::string& file() const { return name_; }
  int column(const std::string& name) const;          // −1 when absent
  int require_column(const std::string& name) const;  // InputError naming file and column

  // The next record into `fields`; false at the end of the file.
  bool next(std::vector<std::string>& fields);
  // Of the record last returned: its first line (1-based) and its bytes [begin, end) in the file.
  long record_line() const { return record_line_; }
  std::uint64_t record_begin() const { return record_begin_; }
  std::uint64_t record_end() const { return record_end_; }
  bool dropped_tail() const { return dropped_tail_; }

 private:
  enum class Read { kRecord, kEnd, kTruncated };
  Read read_record(std::vector<std::string>& fields);
  void open();

  std::unique_ptr<std::istream> owned_;
  std::istream* in_ = nullptr;
  std::string name_;
  bool tolerate_ = false;
  std::vector<std::string> header_;
  long line_ = 1, record_line_ = 0;
  std::uint64_t pos_ = 0, record_begin_ = 0, record_end_ = 0;
  bool dropped_tail_ = false;
};

// Reads a whole CSV file into memory (small files; see CsvReader for the rules).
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
