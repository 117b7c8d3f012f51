// Fast strict CSV for proprio's files (datasets/FORMAT.md): one header line, comma separated,
// `.` decimal point, no quoting, no blank lines, every data field a finite number.
//
// CsvFile maps the whole file into memory (read-only mmap; a plain read where mapping fails),
// splits the header, and then parses every data row with std::from_chars (no iostreams per field)
// either into one row-major array of doubles (parseRows) or straight into the caller's storage
// (parseRowsInto, no intermediate copy), optionally on several threads, each parsing a block of
// whole lines. A file opened with openStream() is read front to back instead, a bounded number
// of rows at a time (readRows), in memory that does not grow with the file: the same parser, the
// same checks and the same errors. Every error is an InputError naming the file, the 1-based line and the 1-based byte
// column of the offending field and saying what was expected; with several threads the error
// reported is the same one a single thread reports (the first in file order). CsvWriter formats
// numbers in shortest round-trip form (std::to_chars), so a value read back is bit-identical to the
// value written, or, where a file's format says so, rounded to a fixed number of decimals or of
// significant digits (fieldFixed, fieldSignificant).
//
// The mapping assumes the file is not truncated by another process while it is being read.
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
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/error.hpp"

namespace proprio::data {

class CsvFile {
 public:
  /// Maps (or reads) `path` whole (kIo when it cannot) and parses the header line (kEmptyFile for
  /// an empty file, kUnknownColumn for an empty column name, kDuplicateColumn for a repeated one).
  /// `display_name` is the file name used in errors (default: the path as given).
  static CsvFile open(const std::filesystem::path& path, std::string display_name = {});
  /// The same from text in memory.
  static CsvFile fromString(std::string text, std::string display_name);
  /// Opens `path` to be read front to back by readRows(), in memory that does not grow with the
  /// file (read(2) into a buffer of about `buffer_bytes` of whole lines, grown only for a longer
  /// line): only the header line is read now, with open()'s errors. parseRows, parseRowsInto,
  /// parseRowsInOrder, countLines and lastLineValue are for files opened whole.
  static CsvFile openStream(const std::filesystem::path& path, std::string display_name = {},
                            std::size_t buffer_bytes = std::size_t{1} << 20);
  CsvFile(CsvFile&&) noexcept;
  CsvFile& operator=(CsvFile&&) noexcept;
  ~CsvFile();

  const std::string& name() const { return name_; }
  const std::vector<std::string>& columns() const { return columns_; }
  int numColumns() const { return static_cast<int>(columns_.size()); }
  /// Index of a header column, or -1.
  int columnIndex(std::string_view column) const;
  /// 1-based byte column of header field c on line 1.
  int headerPosition(int c) const { return header_pos_.at(static_cast<std::size_t>(c)); }

  /// Parses every data row into values(). Each row must have exactly numColumns() fields, each a
  /// finite number (kBadNumber, kNonFinite, kFieldCount); column `time_column` (if >= 0) must be
  /// strictly increasing (kTimeNotIncreasing). At least one data row is required (kEmptyFile).
  /// `threads` > 1 parses blocks of lines concurrently (same values, same first error).
  void parseRows(int time_column, int threads = 1);

  /// Where parseRowsInto stores column c: data row r at base[r * stride].
  struct ColumnSink {
    double* base = nullptr;
    std::size_t stride = 1;
  };
  /// Number of lines after the header: the number of data rows when the file is valid, and the
  /// number of rows the sinks of parseRowsInto must have room for. Counted once (on `threads`
  /// threads for a large file), then remembered; not to be called from two threads at once.
  std::size_t countLines(int threads = 1) const;
  /// parseRows with the values stored through one sink per column (sinks.size() == numColumns())
  /// instead of into values(); values() stays empty. Concurrency: up to `threads` threads, each
  /// on a block of at least `min_block_bytes` of whole lines (the tests make it small).
  void parseRowsInto(int time_column, const std::vector<ColumnSink>& sinks, int threads = 1,
                     std::size_t min_block_bytes = std::size_t{1} << 20);
  /// parseRowsInto on the calling thread, in file order, one block of about `block_bytes` of
  /// whole lines at a time, calling rows_done(r) after each: rows [0, r) are then stored and
  /// checked. The first error is thrown as parseRowsInto throws it, and no rows_done reports a
  /// row at or after it. For a consumer that starts on the first rows while the rest parse.
  void parseRowsInOrder(int time_column, const std::vector<ColumnSink>& sinks,
                        const std::function<void(std::size_t)>& rows_done, std::size_t block_bytes = std::size_t{1} << 20);
  /// Column `c` of the last data line, parsed alone (no time check), or nullopt when that line
  /// does not parse or there is none; parseRows then reports why.
  std::optional<double> lastLineValue(int c) const;

  /// A file opened with openStream(): parses its next data rows, at most `max_rows` (> 0), into
  /// `sinks` (one per column; row r of this call at base[r * stride]) and returns how many; 0 at
  /// the end of the file. The checks, and the first error with its line and column, are those of
  /// parseRowsInto over the whole file (time increasing across calls too; a file without data
  /// rows throws kEmptyFile at the first call). After an error the file is not to be read on.
  std::size_t readRows(int time_column, const std::vector<ColumnSink>& sinks, std::size_t max_rows);
  bool isStream() const { return stream_ != nullptr; }
  /// A stream's bytes consumed by readRows so far (header included) and the file's size (0 when
  /// unknown, e.g. a pipe): for progress.
  std::size_t bytesRead() const;
  std::size_t fileBytes() const;

  /// Data rows parsed so far (all of them after a whole-file parse).
  std::size_t rows() const { return rows_; }
  /// Row-major values: row r, column c at values()[r * numColumns() + c].
  const std::vector<double>& values() const { return values_; }
  double value(std::size_t row, int c) const { return values_[row * columns_.size() + static_cast<std::size_t>(c)]; }

  /// 1-based file line of data row r.
  int lineOfRow(std::size_t row) const { return static_cast<int>(row) + 2; }
  /// An InputError at data row r, column c (its line and the byte column of the field; finding the
  /// line scans the file, which is fine for an error). For a stream, r must be a row of the last
  /// readRows() call.
  InputError errorAt(ErrorKind kind, std::size_t row, int c, const std::string& message) const;
  /// An InputError at header column c.
  InputError headerError(ErrorKind kind, int c, const std::string& message) const;
  /// kMissingColumn at line 1, column 1.
  InputError missingColumn(const std::string& message) const;

 private:
  struct Mapping;
  struct Block;
  struct Stream;
  CsvFile();
  const char* data() const;
  std::size_t size() const;
  void parseHeader();
  void requireWhole(const char* what) const;
  /// Parses the lines of b into the sinks, data row r at base[(r - sink_row0) * stride].
  void parseBlock(Block& b, int time_column, const ColumnSink* sinks, std::size_t sink_row0 = 0) const;
  /// Block b's first time against the previous block's last (when there is one), then b's own error.
  void checkBoundary(const Block& b, bool have_prev, double prev_t_last, int time_column) const;
  std::vector<Block> splitBlocks(std::size_t k) const;
  /// The boundary time check of block i against block i - 1, then block i's own error.
  void checkBlock(const std::vector<Block>& blocks, std::size_t i, int time_column) const;
  const char* rowStart(std::size_t row) const;
  std::size_t newlinesBefore(const char* q) const;  ///< '\n' in [first data line, q)

  std::string name_;
  std::shared_ptr<const Mapping> map_;  ///< the mapped file, or null: the text is text_
  std::string text_;
  std::size_t data_begin_ = 0;  ///< offset of the first data line
  std::vector<std::string> columns_;
  std::vector<int> header_pos_;
  std::size_t rows_ = 0;
  mutable std::size_t lines_ = static_cast<std::size_t>(-1);  ///< countLines(), once counted
  static constexpr std::size_t kSegments = 64;
  mutable std::size_t segment_bytes_ = 1;
  mutable std::vector<std::size_t> segment_newlines_;  ///< '\n' per segment of the data lines
  std::vector<double> values_;
  std::unique_ptr<Stream> stream_;  ///< openStream(): the file descriptor, buffer and position
};

/// Builds CSV text: header(), then fields row by row, then str(). field() writes numbers in
/// shortest round-trip form; fieldFixed() and fieldSignificant() round them. A NaN or inf throws
/// InputError(kNonFinite) naming `file_name` and the line and column it would have been written at
/// (proprio never writes non-finite values).
class CsvWriter {
 public:
  explicit CsvWriter(std::string file_name, std::size_t reserve_bytes = 0, char separator = ',');

  void header(const std::vector<std::string>& columns);
  void field(double v);
  /// The same text as field(v), several times faster when v has at most 6 decimals (time
  /// stamps on a micro-second grid); as fast otherwise.
  void fieldTime(double v);
  void field(long long v);
  /// A text field as is (a name: throws std::invalid_argument when it holds the separator, a
  /// quote or a line break, which would need quoting).
  void fieldName(std::string_view text);
  /// v rounded to `decimals` (0..15) digits after the point, correctly (as printf's %.<d>f, ties
  /// to even), trailing zeros and a bare point dropped, no "-0": 1.25 -> "1.25", -1.2e-12 at 9
  /// decimals -> "0". Absolute error <= 0.5e-decimals. When |v| * 10^decimals >= 1e15 v is written
  /// in shortest round-trip form instead (exact). Writing a value read back from such a field
  /// gives the same text again.
  void fieldFixed(double v, int decimals);
  /// v rounded to `digits` (1..15) significant digits, the same text as printf's %.<digits>g
  /// (correctly rounded, ties to even, trailing zeros dropped: "0.00123457", "1.5e-07",
  /// "12345.7"; 0 -> "0"): relative error <= 0.5e-(digits-1). Writing a value read back from such
  /// a field gives the same text again.
  void fieldSignificant(double v, int digits);
  void endRow();
  /// The text so far.
  std::string_view str() const { return {buf_.data(), len_}; }
  /// Moves the text out (the writer is empty afterwards; line numbers keep counting).
  std::string take();
  /// Forgets the text so far (after it has been written out); line numbers keep counting.
  void clear();
  /// Forgets the text so far and counts lines from `line` on (a writer formatting one piece of
  /// a file, whose first row is that line of the file).
  void restartAt(int line) {
    clear();
    row_started_ = false;
    fields_in_row_ = 0;
    line_ = line;
  }
  std::size_t sizeBytes() const { return len_; }

 private:
  void ensure(std::size_t n) {
    if (buf_.size() - len_ < n) grow(n);
  }
  void grow(std::size_t n);
  void separate() {
    if (row_started_) buf_[len_++] = sep_;
    row_started_ = true;
    ++fields_in_row_;
  }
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
