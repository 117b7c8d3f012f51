#include "proprio/datasets/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <unordered_set>

namespace proprio::data {

namespace {

bool isLineEnd(const char* p, const char* end) { return p == end || *p == '\n' || (*p == '\r' && (p + 1 == end || p[1] == '\n')); }

/// True when [b, e) spells nan or inf (any case, optional sign), which from_chars accepts but
/// proprio rejects as non-finite.
bool spellsNonFinite(const char* b, const char* e) {
  if (b < e && (*b == '-' || *b == '+')) ++b;
  std::string s(b, e);
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s.rfind("nan", 0) == 0 || s.rfind("inf", 0) == 0;
}

const char* fieldEnd(const char* p, const char* end) {
  while (p < end && *p != ',' && *p != '\n' && *p != '\r') ++p;
  return p;
}

}  // namespace

CsvFile CsvFile::open(const std::filesystem::path& path, std::string display_name) {
  CsvFile f;
  f.name_ = display_name.empty() ? path.string() : std::move(display_name);
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(ErrorKind::kIo, f.name_, 0, 0, "cannot open file for reading");
  const std::streamsize size = in.tellg();
  if (size < 0) throw InputError(ErrorKind::kIo, f.name_, 0, 0, "cannot determine the file size");
  in.seekg(0);
  f.text_.resize(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(f.text_.data(), size))
    throw InputError(ErrorKind::kIo, f.name_, 0, 0, "read failed");
  f.parseHeader();
  return f;
}

CsvFile CsvFile::fromString(std::string text, std::string display_name) {
  CsvFile f;
  f.name_ = std::move(display_name);
  f.text_ = std::move(text);
  f.parseHeader();
  return f;
}

int CsvFile::columnIndex(std::string_view column) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == column) return static_cast<int>(i);
  return -1;
}

void CsvFile::parseHeader() {
  const char* const begin = text_.data();
  const char* const end = begin + text_.size();
  const char* eol = static_cast<const char*>(std::memchr(begin, '\n', text_.size()));
  if (!eol) eol = end;
  const char* line_end = eol;
  if (line_end > begin && line_end[-1] == '\r') --line_end;
  if (line_end == begin)
    throw InputError(ErrorKind::kEmptyFile, name_, 1, 1, "empty file: expected a header line of column names");
  std::unordered_set<std::string_view> seen;
  const char* p = begin;
  while (true) {
    const char* e = p;
    while (e < line_end && *e != ',') ++e;
    const int col = static_cast<int>(p - begin) + 1;
    if (e == p) throw InputError(ErrorKind::kUnknownColumn, name_, 1, col, "empty column name in the header");
    std::string_view nm(p, static_cast<std::size_t>(e - p));
    if (!seen.insert(nm).second)
      throw InputError(ErrorKind::kDuplicateColumn, name_, 1, col, "column '" + std::string(nm) + "' appears twice");
    columns_.emplace_back(nm);
    header_pos_.push_back(col);
    if (e == line_end) break;
    p = e + 1;
  }
  data_begin_ = static_cast<std::size_t>(eol - begin) + (eol < end ? 1 : 0);
}

void CsvFile::failAt(ErrorKind kind, const char* where, std::size_t row, const std::string& message) const {
  const std::size_t off = static_cast<std::size_t>(where - text_.data());
  const std::size_t line_start = row_offset_.empty() ? data_begin_ : row_offset_.back();
  throw InputError(kind, name_, lineOfRow(row), static_cast<int>(off - line_start) + 1, message);
}

void CsvFile::parseRows(int time_column) {
  const std::size_t ncols = columns_.size();
  const char* const begin = text_.data();
  const char* const end = begin + text_.size();
  const char* p = begin + data_begin_;
  const std::size_t expected_rows = static_cast<std::size_t>(std::count(p, end, '\n')) + 1;
  values_.clear();
  row_offset_.clear();
  values_.resize(expected_rows * ncols);
  row_offset_.reserve(expected_rows);
  double* out = values_.data();
  double t_prev = 0.0;
  const char* t_prev_pos = nullptr;
  std::size_t row = 0;
  while (p < end) {
    // A line ending at the start of a row is a blank line (the last row's own line ending has
    // been consumed already, so a file ending in one newline never gets here).
    if (*p == '\n' || *p == '\r') {
      row_offset_.push_back(static_cast<std::size_t>(p - begin));
      failAt(ErrorKind::kFieldCount, p, row,
             "empty line: expected " + std::to_string(ncols) + " comma-separated fields");
    }
    row_offset_.push_back(static_cast<std::size_t>(p - begin));
    for (std::size_t c = 0; c < ncols; ++c) {
      const char* const field = p;
      double v;
      const auto res = std::from_chars(p, end, v, std::chars_format::general);
      if (res.ec != std::errc()) {
        const char* fe = fieldEnd(field, end);
        if (fe == field)
          failAt(ErrorKind::kBadNumber, field, row, "empty field in column '" + columns_[c] + "': expected a number");
        const std::string text(field, fe);
        if (res.ec == std::errc::result_out_of_range)
          failAt(ErrorKind::kBadNumber, field, row, "'" + text + "' in column '" + columns_[c] + "' is out of the range of a double");
        if (spellsNonFinite(field, fe))
          failAt(ErrorKind::kNonFinite, field, row, "'" + text + "' in column '" + columns_[c] + "': expected a finite number");
        failAt(ErrorKind::kBadNumber, field, row, "'" + text + "' in column '" + columns_[c] + "': expected a number");
      }
      p = res.ptr;
      if (!std::isfinite(v))
        failAt(ErrorKind::kNonFinite, field, row,
               "'" + std::string(field, p) + "' in column '" + columns_[c] + "': expected a finite number");
      if (c + 1 < ncols) {
        if (p < end && *p == ',') {
          ++p;
        } else if (isLineEnd(p, end)) {
          failAt(ErrorKind::kFieldCount, p, row,
                 "truncated line: " + std::to_string(c + 1) + " of " + std::to_string(ncols) +
                     " fields, expected a ',' and column '" + columns_[c + 1] + "'");
        } else {
          const char* fe = fieldEnd(field, end);
          failAt(ErrorKind::kBadNumber, field, row,
                 "'" + std::string(field, fe) + "' in column '" + columns_[c] + "': expected a number");
        }
      } else if (!isLineEnd(p, end)) {
        if (*p == ',')
          failAt(ErrorKind::kFieldCount, p + 1, row,
                 "too many fields: expected " + std::to_string(ncols) + " (the header's column count)");
        const char* fe = fieldEnd(field, end);
        failAt(ErrorKind::kBadNumber, field, row,
               "'" + std::string(field, fe) + "' in column '" + columns_[c] + "': expected a number");
      }
      if (static_cast<int>(c) == time_column) {
        if (t_prev_pos && !(v > t_prev)) {
          std::string msg = "time ";
          appendShortest(msg, v);
          msg += v == t_prev ? " repeats the previous row's time" : " goes backwards (previous row: ";
          if (v != t_prev) {
            appendShortest(msg, t_prev);
            msg += ")";
          }
          msg += "; expected strictly increasing t";
          failAt(ErrorKind::kTimeNotIncreasing, field, row, msg);
        }
        t_prev = v;
        t_prev_pos = field;
      }
      *out++ = v;
    }
    // Skip the line ending.
    if (p < end && *p == '\r') ++p;
    if (p < end && *p == '\n') ++p;
    ++row;
  }
  if (row == 0)
    throw InputError(ErrorKind::kEmptyFile, name_, 2, 1, "header only: expected at least one data row");
  rows_ = row;
  values_.resize(rows_ * ncols);
}

InputError CsvFile::errorAt(ErrorKind kind, std::size_t row, int c, const std::string& message) const {
  const char* const begin = text_.data();
  const char* const end = begin + text_.size();
  const char* p = begin + row_offset_.at(row);
  for (int k = 0; k < c; ++k) {
    p = fieldEnd(p, end);
    if (p < end && *p == ',') ++p;
  }
  return InputError(kind, name_, lineOfRow(row), static_cast<int>(p - (begin + row_offset_[row])) + 1, message);
}

InputError CsvFile::headerError(ErrorKind kind, int c, const std::string& message) const {
  return InputError(kind, name_, 1, headerPosition(c), message);
}

InputError CsvFile::missingColumn(const std::string& message) const {
  return InputError(ErrorKind::kMissingColumn, name_, 1, 1, message);
}

// ------------------------------------------------------------------------------------------------

CsvWriter::CsvWriter(std::string file_name, std::size_t reserve_bytes, char separator)
    : file_(std::move(file_name)), sep_(separator) {
  buf_.resize(std::max<std::size_t>(reserve_bytes, 256));
}

void CsvWriter::ensure(std::size_t n) {
  if (buf_.size() - len_ < n) buf_.resize(std::max(buf_.size() * 2, len_ + n));
}

void CsvWriter::separate() {
  if (row_started_) {
    buf_[len_++] = sep_;
  }
  row_started_ = true;
  ++fields_in_row_;
}

void CsvWriter::header(const std::vector<std::string>& columns) {
  for (const auto& c : columns) {
    ensure(c.size() + 2);
    separate();
    std::memcpy(buf_.data() + len_, c.data(), c.size());
    len_ += c.size();
  }
  endRow();
}

void CsvWriter::failNonFinite() const {
  throw InputError(ErrorKind::kNonFinite, file_, line_, static_cast<int>(len_ - line_begin_) + 1,
                   "refusing to write a non-finite value (field " + std::to_string(fields_in_row_) + " of the row)");
}

void CsvWriter::field(double v) {
  ensure(40);
  separate();
  if (!std::isfinite(v)) failNonFinite();
  const auto res = std::to_chars(buf_.data() + len_, buf_.data() + buf_.size(), v);
  len_ = static_cast<std::size_t>(res.ptr - buf_.data());
}

void CsvWriter::field(long long v) {
  ensure(40);
  separate();
  const auto res = std::to_chars(buf_.data() + len_, buf_.data() + buf_.size(), v);
  len_ = static_cast<std::size_t>(res.ptr - buf_.data());
}

void CsvWriter::endRow() {
  ensure(1);
  buf_[len_++] = '\n';
  row_started_ = false;
  fields_in_row_ = 0;
  ++line_;
  line_begin_ = len_;
}

std::string CsvWriter::take() {
  buf_.resize(len_);
  std::string out = std::move(buf_);
  buf_.assign(256, '\0');
  len_ = 0;
  return out;
}

void CsvWriter::clear() {
  len_ = 0;
  line_begin_ = 0;
}

void appendShortest(std::string& out, double v) {
  char buf[40];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

}  // namespace proprio::data
