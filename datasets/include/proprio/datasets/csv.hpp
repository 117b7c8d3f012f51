// Fast strict CSV for proprio's files (datasets/FORMAT.md): one header line, comma separated,
// `.` decimal point, no quoting, no blank lines, every data field a finite number.
//
// CsvFile reads the whole file into memory, splits the header, and then parses every data row
// with std::from_chars (no iostreams per field) into one row-major array of doubles. Every error
// is an InputError naming the file, the 1-based line and the 1-based byte column of the offending
// field and saying what was expected. CsvWriter formats numbers in shortest round-trip form
// (std::to_chars), so a value read back is bit-identical to the value written.
//
// Positions used in errors:
//   - a bad field: its line and the column of its first character;
//   - a truncated line: the column just after the line's last character;
//   - a line with too many fields: the column of the first extra field;
//   - an empty file: line 1, column 1; a header with no data rows: line 2, column 1;
//   - a column missing from the header: line 1, column 1 (CsvFile::missingColumn).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/error.hpp"

namespace proprio::data {

class CsvFile {
 public:
  /// Reads `path` whole (kIo when it cannot) and parses the header line (kEmptyFile for an empty
  /// file, kUnknownColumn for an empty column name, kDuplicateColumn for a repeated one).
  /// `display_name` is the file name used in errors (default: the path as given).
  static CsvFile open(const std::filesystem::path& path, std::string display_name = {});
  /// The same from text in memory.
  static CsvFile fromString(std::string text, std::string display_name);

  const std::string& name() const { return name_; }
  const std::vector<std::string>& columns() const { return columns_; }
  int numColumns() const { return static_cast<int>(columns_.size()); }
  /// Index of a header column, or -1.
  int columnIndex(std::string_view column) const;
  /// 1-based byte column of header field c on line 1.
  int headerPosition(int c) const { return header_pos_.at(static_cast<std::size_t>(c)); }

  /// Parses every data row. Each row must have exactly numColumns() fields, each a finite number
  /// (kBadNumber, kNonFinite, kFieldCount); column `time_column` (if >= 0) must be strictly
  /// increasing (kTimeNotIncreasing). At least one data row is required (kEmptyFile).
  void parseRows(int time_column);

  std::size_t rows() const { return rows_; }
  /// Row-major values: row r, column c at values()[r * numColumns() + c].
  const std::vector<double>& values() const { return values_; }
  double value(std::size_t row, int c) const { return values_[row * columns_.size() + static_cast<std::size_t>(c)]; }

  /// 1-based file line of data row r.
  int lineOfRow(std::size_t row) const { return static_cast<int>(row) + 2; }
  /// An InputError at data row r, column c (its line and the byte column of the field).
  InputError errorAt(ErrorKind kind, std::size_t row, int c, const std::string& message) const;
  /// An InputError at header column c.
  InputError headerError(ErrorKind kind, int c, const std::string& message) const;
  /// kMissingColumn at line 1, column 1.
  InputError missingColumn(const std::string& message) const;

 private:
  CsvFile() = default;
  void parseHeader();
  [[noreturn]] void failAt(ErrorKind kind, const char* where, std::size_t row, const std::string& message) const;

  std::string name_;
  std::string text_;
  std::size_t data_begin_ = 0;  ///< offset of the first data line in text_
  std::vector<std::string> columns_;
  std::vector<int> header_pos_;
  std::size_t rows_ = 0;
  std::vector<double> values_;
  std::vector<std::size_t> row_offset_;  ///< offset in text_ of each data row's first character
};

/// Builds CSV text: header(), then fields row by row, then str(). Numbers are written in
/// shortest round-trip form; a NaN or inf throws InputError(kNonFinite) naming `file_name` and
/// the line and column it would have been written at (proprio never writes non-finite values).
class CsvWriter {
 public:
  explicit CsvWriter(std::string file_name, std::size_t reserve_bytes = 0, char separator = ',');

  void header(const std::vector<std::string>& columns);
  void field(double v);
  void field(long long v);
  void endRow();
  /// The text so far.
  std::string_view str() const { return {buf_.data(), len_}; }
  /// Moves the text out (the writer is empty afterwards; line numbers keep counting).
  std::string take();
  /// Forgets the text so far (after it has been written out); line numbers keep counting.
  void clear();
  std::size_t sizeBytes() const { return len_; }

 private:
  void ensure(std::size_t n);
  void separate();
  [[noreturn]] void failNonFinite() const;

  std::string file_;
  std::string buf_;
  std::size_t len_ = 0;
  char sep_;
  bool row_started_ = false;
  int line_ = 1;
  int fields_in_row_ = 0;
  std::size_t line_begin_ = 0;
};

/// Appends the shortest round-trip decimal form of a finite double to `out` (for YAML values).
void appendShortest(std::string& out, double v);

}  // namespace proprio::data
