#include "proprio/datasets/csv.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>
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

/// Number of '\n' in [b, e). Byte counters over runs of 255 bytes let the compiler vectorize
/// (std::count's size_t counter does not, and memchr per line costs a call per line).
std::size_t countNewlines(const char* b, const char* e) {
  std::size_t n = 0;
  while (b < e) {
    const auto len = static_cast<std::size_t>(std::min<std::ptrdiff_t>(e - b, 255));
    unsigned char c = 0;
    for (std::size_t i = 0; i < len; ++i) c = static_cast<unsigned char>(c + (b[i] == '\n' ? 1 : 0));
    n += c;
    b += len;
  }
  return n;
}

const char* fieldEnd(const char* p, const char* end) {
  while (p < end && *p != ',' && *p != '\n' && *p != '\r') ++p;
  return p;
}

[[noreturn]] void fail(const std::string& file, ErrorKind kind, std::size_t row, const char* where, const char* line_start,
                       const std::string& message) {
  throw InputError(kind, file, static_cast<int>(row) + 2, static_cast<int>(where - line_start) + 1, message);
}

std::string timeMessage(double v, double t_prev) {
  std::string msg = "time ";
  appendShortest(msg, v);
  msg += v == t_prev ? " repeats the previous row's time" : " goes backwards (previous row: ";
  if (v != t_prev) {
    appendShortest(msg, t_prev);
    msg += ")";
  }
  msg += "; expected strictly increasing t";
  return msg;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// CsvFile
// ------------------------------------------------------------------------------------------------

struct CsvFile::Mapping {
  const char* data = nullptr;
  std::size_t size = 0;
  Mapping(const char* d, std::size_t n) : data(d), size(n) {}
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  ~Mapping() { ::munmap(const_cast<char*>(data), size); }
};

/// A block of whole lines parsed by one thread, and what the merge needs from it.
struct CsvFile::Block {
  const char* begin = nullptr;
  const char* end = nullptr;
  std::size_t row0 = 0;  ///< data row index of the block's first line
  std::size_t rows = 0;
  bool have_t_first = false;  ///< the first row's time parsed (and its separator checked)
  double t_first = 0.0;
  int t_first_column = 0;  ///< 1-based byte column of that field
  double t_last = 0.0;
  std::exception_ptr error;  ///< the block's first error (an InputError, or anything else thrown)
};

/// openStream(): the file is read with read(2) into `buf`, whose bytes [begin, end) are read but
/// not yet parsed; `chunk` is where the last readRows() call's lines start (for errorAt).
struct CsvFile::Stream {
  int fd = -1;
  std::string buf;
  std::size_t begin = 0, end = 0;
  std::size_t scanned = 0;        ///< bytes from `begin` known to hold fewer than the wanted lines
  std::size_t scanned_lines = 0;  ///< line ends in them
  bool eof = false;
  std::size_t file_bytes = 0;
  std::size_t consumed = 0;  ///< bytes parsed so far, header included
  bool have_t = false;       ///< a row's time was parsed (t_last is the file's so far)
  double t_last = 0.0;
  std::size_t chunk_begin = 0, chunk_end = 0, chunk_row0 = 0;
  bool failed = false;
  ~Stream() {
    if (fd >= 0) ::close(fd);
  }
  /// Reads more bytes after `end` (the buffer compacted, and grown when full); false at the end.
  bool fill(const std::string& name) {
    if (eof) return false;
    if (begin > 0) {
      std::memmove(buf.data(), buf.data() + begin, end - begin);
      end -= begin;
      chunk_begin = chunk_end = 0;
      begin = 0;
    }
    if (end == buf.size()) buf.resize(buf.size() * 2);
    while (true) {
      const ssize_t got = ::read(fd, buf.data() + end, buf.size() - end);
      if (got > 0) {
        end += static_cast<std::size_t>(got);
        return true;
      }
      if (got == 0) {
        eof = true;
        return false;
      }
      if (errno != EINTR) throw InputError(ErrorKind::kIo, name, 0, 0, "read failed");
    }
  }
};

CsvFile::CsvFile() = default;
CsvFile::CsvFile(CsvFile&&) noexcept = default;
CsvFile& CsvFile::operator=(CsvFile&&) noexcept = default;
CsvFile::~CsvFile() = default;

const char* CsvFile::data() const {
  if (stream_) return stream_->buf.data();
  return map_ ? map_->data : text_.data();
}
std::size_t CsvFile::size() const {
  if (stream_) return stream_->end;
  return map_ ? map_->size : text_.size();
}

void CsvFile::requireWhole(const char* what) const {
  if (stream_) throw std::logic_error(std::string("CsvFile::") + what + ": not for a file opened with openStream (" + name_ + ")");
}

CsvFile CsvFile::open(const std::filesystem::path& path, std::string display_name) {
  CsvFile f;
  f.name_ = display_name.empty() ? path.string() : std::move(display_name);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(ErrorKind::kIo, f.name_, 0, 0, "cannot open file for reading");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    throw InputError(ErrorKind::kIo, f.name_, 0, 0, "cannot determine the file size");
  }
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    // Map the page-cache pages (no copy, no zero-filled buffer); countLines populates the page
    // tables, on as many threads as it counts with.
    const auto n = static_cast<std::size_t>(st.st_size);
    void* m = ::mmap(nullptr, n, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m != MAP_FAILED) f.map_ = std::make_shared<const Mapping>(static_cast<const char*>(m), n);
  }
  if (!f.map_) {
    // Not a regular file, empty, or not mappable: read it.
    char buf[1 << 16];
    while (true) {
      const ssize_t got = ::read(fd, buf, sizeof buf);
      if (got == 0) break;
      if (got < 0) {
        if (errno == EINTR) continue;
        ::close(fd);
        throw InputError(ErrorKind::kIo, f.name_, 0, 0, "read failed");
      }
      f.text_.append(buf, static_cast<std::size_t>(got));
    }
  }
  ::close(fd);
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

CsvFile CsvFile::openStream(const std::filesystem::path& path, std::string display_name, std::size_t buffer_bytes) {
  CsvFile f;
  f.name_ = display_name.empty() ? path.string() : std::move(display_name);
  auto s = std::make_unique<Stream>();
  s->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (s->fd < 0) throw InputError(ErrorKind::kIo, f.name_, 0, 0, "cannot open file for reading");
  struct stat st {};
  if (::fstat(s->fd, &st) == 0 && S_ISREG(st.st_mode)) s->file_bytes = static_cast<std::size_t>(st.st_size);
  s->buf.resize(std::max<std::size_t>(buffer_bytes, 4096));
  // The header line whole (a longer one grows the buffer).
  while (!std::memchr(s->buf.data(), '\n', s->end) && s->fill(f.name_)) {
  }
  f.stream_ = std::move(s);
  f.parseHeader();
  f.stream_->begin = f.stream_->chunk_begin = f.stream_->chunk_end = f.data_begin_;
  f.stream_->consumed = f.data_begin_;
  return f;
}

std::size_t CsvFile::bytesRead() const { return stream_ ? stream_->consumed : size(); }
std::size_t CsvFile::fileBytes() const { return stream_ ? stream_->file_bytes : size(); }

std::size_t CsvFile::readRows(int time_column, const std::vector<ColumnSink>& sinks, std::size_t max_rows) {
  if (!stream_) throw std::logic_error("CsvFile::readRows: the file was not opened with openStream (" + name_ + ")");
  if (sinks.size() != columns_.size())
    throw std::invalid_argument("CsvFile::readRows: one sink per column expected (" + name_ + ")");
  if (max_rows == 0) throw std::invalid_argument("CsvFile::readRows: max_rows must be > 0 (" + name_ + ")");
  Stream& s = *stream_;
  if (s.failed) throw std::logic_error("CsvFile::readRows: " + name_ + " is not to be read on after an error");
  // Whole lines, at most max_rows of them: after the max_rows-th '\n', or the file's end.
  std::size_t cut = 0;
  while (true) {
    const char* const base = s.buf.data();
    const char* p = base + s.begin + s.scanned;
    const char* const e = base + s.end;
    std::size_t lines = s.scanned_lines;
    while (lines < max_rows && p < e) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(e - p)));
      if (!nl) {
        p = e;
        break;
      }
      p = nl + 1;
      ++lines;
    }
    if (lines == max_rows) {
      cut = static_cast<std::size_t>(p - base);
      break;
    }
    s.scanned = s.end - s.begin;
    s.scanned_lines = lines;
    bool more = false;
    try {
      more = s.fill(name_);
    } catch (...) {
      s.failed = true;
      throw;
    }
    if (!more) {
      cut = s.end;  // the last lines, the last perhaps without a line end
      break;
    }
  }
  s.scanned = 0;
  s.scanned_lines = 0;
  if (cut == s.begin) {
    if (rows_ == 0) {
      s.failed = true;
      throw InputError(ErrorKind::kEmptyFile, name_, 2, 1, "header only: expected at least one data row");
    }
    return 0;
  }
  Block b;
  b.begin = s.buf.data() + s.begin;
  b.end = s.buf.data() + cut;
  b.row0 = rows_;
  parseBlock(b, time_column, sinks.data(), rows_);
  s.chunk_begin = s.begin;
  s.chunk_end = cut;
  s.chunk_row0 = rows_;
  try {
    checkBoundary(b, s.have_t, s.t_last, time_column);
  } catch (...) {
    s.failed = true;
    throw;
  }
  if (b.have_t_first) {
    s.have_t = true;
    s.t_last = b.t_last;
  }
  rows_ += b.rows;
  s.consumed += cut - s.begin;
  s.begin = cut;
  return b.rows;
}

int CsvFile::columnIndex(std::string_view column) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == column) return static_cast<int>(i);
  return -1;
}

void CsvFile::parseHeader() {
  const char* const begin = data();
  const char* const end = begin + size();
  const char* eol = static_cast<const char*>(std::memchr(begin, '\n', size()));
  if (!eol) eol = end;
  const char* line_end = eol;
  if (line_end > begin && line_end[-1] == '\r') --line_end;
  // A UTF-8 byte-order mark (what some spreadsheet exports write first) is not part of the first
  // column's name; columns keep their byte positions in the line.
  const char* p = begin;
  if (line_end - begin >= 3 && std::memcmp(begin, "\xEF\xBB\xBF", 3) == 0) p += 3;
  if (line_end == p)
    throw InputError(ErrorKind::kEmptyFile, name_, 1, 1, "empty file: expected a header line of column names");
  std::unordered_set<std::string_view> seen;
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

std::size_t CsvFile::countLines(int threads) const {
  requireWhole("countLines");
  if (lines_ == static_cast<std::size_t>(-1)) {
    // Counted per segment, so that the row index of any line start is found by scanning one
    // segment at most (newlinesBefore); the segments are split between the threads.
    const char* const b = data() + data_begin_;
    const char* const e = data() + size();
    const auto bytes = static_cast<std::size_t>(e - b);
    segment_bytes_ = std::max<std::size_t>(1, (bytes + kSegments - 1) / kSegments);
    const std::size_t segments = (bytes + segment_bytes_ - 1) / segment_bytes_;
    segment_newlines_.assign(segments, 0);
    const auto count = [&](std::size_t first, std::size_t last) {
      if (map_ && last > first) {
        // Map this thread's part of the file in one call rather than a fault per 64 KB (an
        // optimisation only: without it the pages fault in as they are read).
        constexpr std::uintptr_t kPage = 4096;
        const auto lo = reinterpret_cast<std::uintptr_t>(b + first * segment_bytes_) & ~(kPage - 1);
        const auto hi = reinterpret_cast<std::uintptr_t>(std::min(e, b + last * segment_bytes_));
#ifdef MADV_POPULATE_READ
        ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_POPULATE_READ);
#endif
      }
      for (std::size_t i = first; i < last; ++i) {
        const char* p = b + i * segment_bytes_;
        segment_newlines_[i] = countNewlines(p, p + std::min<std::size_t>(segment_bytes_, static_cast<std::size_t>(e - p)));
      }
    };
    std::size_t nt = static_cast<std::size_t>(std::max(1, threads));
    if (bytes < (std::size_t{4} << 20)) nt = 1;
    nt = std::min(nt, std::max<std::size_t>(1, segments));
    std::vector<std::thread> workers;
    for (std::size_t t = 1; t < nt; ++t) {
      try {
        workers.emplace_back(count, segments * t / nt, segments * (t + 1) / nt);
      } catch (const std::system_error&) {
        count(segments * t / nt, segments * (t + 1) / nt);
      }
    }
    count(0, segments / nt);
    for (auto& w : workers) w.join();
    std::size_t n = 0;
    for (const std::size_t c : segment_newlines_) n += c;
    if (e > b && e[-1] != '\n') ++n;
    lines_ = n;
  }
  return lines_;
}

std::size_t CsvFile::newlinesBefore(const char* q) const {
  countLines();
  const char* const b = data() + data_begin_;
  const auto seg = static_cast<std::size_t>(q - b) / segment_bytes_;
  std::size_t n = 0;
  for (std::size_t i = 0; i < seg && i < segment_newlines_.size(); ++i) n += segment_newlines_[i];
  return n + countNewlines(b + seg * segment_bytes_, q);
}

void CsvFile::parseRows(int time_column, int threads) {
  requireWhole("parseRows");
  const std::size_t ncols = columns_.size();
  // At least one row: the sinks below point into values_ even when there is no data row (the
  // parse then throws kEmptyFile), and nullptr + c would be undefined behaviour.
  const std::size_t n = std::max<std::size_t>(countLines(), 1);
  values_.assign(n * ncols, 0.0);
  std::vector<ColumnSink> sinks(ncols);
  for (std::size_t c = 0; c < ncols; ++c) sinks[c] = {values_.data() + c, ncols};
  try {
    parseRowsInto(time_column, sinks, threads);
  } catch (...) {
    values_.clear();
    throw;
  }
  values_.resize(rows_ * ncols);
}

// Parses the lines of [b.begin, b.end) (whole lines; b.end is the file's end or just after a
// '\n'). The checks, their order and the error positions are those of a single pass over the file;
// the only thing a block cannot check is its first row's time against the previous block's last,
// which the merge in parseRowsInto does.
void CsvFile::parseBlock(Block& b, int time_column, const ColumnSink* sinks, std::size_t sink_row0) const {
  try {
    const std::size_t ncols = columns_.size();
    const char* p = b.begin;
    const char* const end = b.end;
    std::size_t row = b.row0;
    double t_prev = 0.0;
    bool have_prev = false;
    while (p < end) {
      const char* const line_start = p;
      // A line ending at the start of a row is a blank line (the previous row's own line ending
      // has been consumed already, so a file ending in one newline never gets here).
      if (*p == '\n' || *p == '\r')
        fail(name_, ErrorKind::kFieldCount, row, p, line_start,
             "empty line: expected " + std::to_string(ncols) + " comma-separated fields");
      for (std::size_t c = 0; c < ncols; ++c) {
        const char* const field = p;
        double v;
        const auto res = std::from_chars(p, end, v, std::chars_format::general);
        if (res.ec != std::errc()) {
          const char* fe = fieldEnd(field, end);
          if (fe == field)
            fail(name_, ErrorKind::kBadNumber, row, field, line_start,
                 "empty field in column '" + columns_[c] + "': expected a number");
          const std::string text(field, fe);
          if (res.ec == std::errc::result_out_of_range)
            fail(name_, ErrorKind::kBadNumber, row, field, line_start,
                 "'" + text + "' in column '" + columns_[c] + "' is out of the range of a double");
          if (spellsNonFinite(field, fe))
            fail(name_, ErrorKind::kNonFinite, row, field, line_start,
                 "'" + text + "' in column '" + columns_[c] + "': expected a finite number");
          fail(name_, ErrorKind::kBadNumber, row, field, line_start,
               "'" + text + "' in column '" + columns_[c] + "': expected a number");
        }
        p = res.ptr;
        if (!std::isfinite(v))
          fail(name_, ErrorKind::kNonFinite, row, field, line_start,
               "'" + std::string(field, p) + "' in column '" + columns_[c] + "': expected a finite number");
        if (c + 1 < ncols) {
          if (p < end && *p == ',') {
            ++p;
          } else if (isLineEnd(p, end)) {
            fail(name_, ErrorKind::kFieldCount, row, p, line_start,
                 "truncated line: " + std::to_string(c + 1) + " of " + std::to_string(ncols) +
                     " fields, expected a ',' and column '" + columns_[c + 1] + "'");
          } else {
            fail(name_, ErrorKind::kBadNumber, row, field, line_start,
                 "'" + std::string(field, fieldEnd(field, end)) + "' in column '" + columns_[c] + "': expected a number");
          }
        } else if (!isLineEnd(p, end)) {
          if (*p == ',')
            fail(name_, ErrorKind::kFieldCount, row, p + 1, line_start,
                 "too many fields: expected " + std::to_string(ncols) + " (the header's column count)");
          fail(name_, ErrorKind::kBadNumber, row, field, line_start,
               "'" + std::string(field, fieldEnd(field, end)) + "' in column '" + columns_[c] + "': expected a number");
        }
        if (static_cast<int>(c) == time_column) {
          if (have_prev && !(v > t_prev))
            fail(name_, ErrorKind::kTimeNotIncreasing, row, field, line_start, timeMessage(v, t_prev));
          if (!have_prev) {
            b.have_t_first = true;
            b.t_first = v;
            b.t_first_column = static_cast<int>(field - line_start) + 1;
          }
          t_prev = v;
          have_prev = true;
        }
        const ColumnSink& s = sinks[c];
        s.base[(row - sink_row0) * s.stride] = v;
      }
      // Skip the line ending.
      if (p < end && *p == '\r') ++p;
      if (p < end && *p == '\n') ++p;
      ++row;
    }
    b.rows = row - b.row0;
    b.t_last = t_prev;
  } catch (...) {
    b.error = std::current_exception();
  }
}

void CsvFile::parseRowsInto(int time_column, const std::vector<ColumnSink>& sinks, int threads,
                            std::size_t min_block_bytes) {
  requireWhole("parseRowsInto");
  if (sinks.size() != columns_.size())
    throw std::invalid_argument("CsvFile::parseRowsInto: one sink per column expected (" + name_ + ")");
  rows_ = 0;
  const char* const begin = data() + data_begin_;
  const char* const end = data() + size();
  if (begin == end) throw InputError(ErrorKind::kEmptyFile, name_, 2, 1, "header only: expected at least one data row");

  const auto bytes = static_cast<std::size_t>(end - begin);
  std::size_t k = static_cast<std::size_t>(std::max(1, threads));
  k = std::max<std::size_t>(1, std::min(k, bytes / std::max<std::size_t>(1, min_block_bytes)));
  std::vector<Block> blocks = splitBlocks(k);

  std::vector<std::thread> workers;
  for (std::size_t i = 1; i < blocks.size(); ++i) {
    try {
      workers.emplace_back([this, &blocks, i, time_column, &sinks] { parseBlock(blocks[i], time_column, sinks.data()); });
    } catch (const std::system_error&) {
      parseBlock(blocks[i], time_column, sinks.data());  // no thread to spare: parse it here
    }
  }
  parseBlock(blocks[0], time_column, sinks.data());
  for (auto& w : workers) w.join();

  // The first error in file order: block by block.
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    checkBlock(blocks, i, time_column);
    rows_ += blocks[i].rows;
  }
  if (rows_ == 0) throw InputError(ErrorKind::kEmptyFile, name_, 2, 1, "header only: expected at least one data row");
}

void CsvFile::parseRowsInOrder(int time_column, const std::vector<ColumnSink>& sinks,
                               const std::function<void(std::size_t)>& rows_done, std::size_t block_bytes) {
  requireWhole("parseRowsInOrder");
  if (sinks.size() != columns_.size())
    throw std::invalid_argument("CsvFile::parseRowsInOrder: one sink per column expected (" + name_ + ")");
  rows_ = 0;
  const char* const begin = data() + data_begin_;
  const char* const end = data() + size();
  if (begin == end) throw InputError(ErrorKind::kEmptyFile, name_, 2, 1, "header only: expected at least one data row");
  const auto bytes = static_cast<std::size_t>(end - begin);
  std::vector<Block> blocks = splitBlocks(std::max<std::size_t>(1, bytes / std::max<std::size_t>(1, block_bytes)));
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    parseBlock(blocks[i], time_column, sinks.data());
    checkBlock(blocks, i, time_column);
    rows_ += blocks[i].rows;
    if (rows_done) rows_done(rows_);
  }
  if (rows_ == 0) throw InputError(ErrorKind::kEmptyFile, name_, 2, 1, "header only: expected at least one data row");
}

// Blocks of whole lines of about equal size (k at most); each knows the row index of its first
// line.
std::vector<CsvFile::Block> CsvFile::splitBlocks(std::size_t k) const {
  const char* const begin = data() + data_begin_;
  const char* const end = data() + size();
  const auto bytes = static_cast<std::size_t>(end - begin);
  std::vector<Block> blocks(1);
  blocks[0].begin = begin;
  for (std::size_t i = 1; i < k; ++i) {
    const char* target = begin + bytes / k * i;
    if (target <= blocks.back().begin) continue;
    const char* nl = static_cast<const char*>(std::memchr(target, '\n', static_cast<std::size_t>(end - target)));
    if (!nl || nl + 1 >= end) break;
    Block nb;
    nb.begin = nl + 1;
    nb.row0 = newlinesBefore(nb.begin);
    blocks.back().end = nb.begin;
    blocks.push_back(nb);
  }
  blocks.back().end = end;
  return blocks;
}

// Block i's first row's time against block i - 1's last (a block's first error never precedes
// its first row's time when that parsed), then block i's own first error. Called in file order
// after blocks 0..i-1 passed, this throws the error a single pass would.
void CsvFile::checkBlock(const std::vector<Block>& blocks, std::size_t i, int time_column) const {
  checkBoundary(blocks[i], i > 0, i > 0 ? blocks[i - 1].t_last : 0.0, time_column);
}

void CsvFile::checkBoundary(const Block& b, bool have_prev, double prev_t_last, int time_column) const {
  if (have_prev && time_column >= 0 && b.have_t_first && !(b.t_first > prev_t_last))
    throw InputError(ErrorKind::kTimeNotIncreasing, name_, lineOfRow(b.row0), b.t_first_column,
                     timeMessage(b.t_first, prev_t_last));
  if (b.error) std::rethrow_exception(b.error);
}

std::optional<double> CsvFile::lastLineValue(int c) const {
  requireWhole("lastLineValue");
  if (c < 0 || c >= numColumns()) return std::nullopt;
  const char* const begin = data() + data_begin_;
  const char* end = data() + size();
  if (end == begin) return std::nullopt;
  const char* line_end = end;
  if (line_end[-1] == '\n') --line_end;
  if (line_end > begin && line_end[-1] == '\r') --line_end;
  const char* start = line_end;
  while (start > begin && start[-1] != '\n') --start;
  if (start == line_end) return std::nullopt;
  std::vector<double> row(columns_.size());
  std::vector<ColumnSink> sinks(columns_.size());
  for (std::size_t k = 0; k < sinks.size(); ++k) sinks[k] = {row.data() + k, 1};
  Block b;
  b.begin = start;
  b.end = end;
  parseBlock(b, -1, sinks.data());
  if (b.error || b.rows != 1) return std::nullopt;
  return row[static_cast<std::size_t>(c)];
}

const char* CsvFile::rowStart(std::size_t row) const {
  const char* p = data() + data_begin_;
  const char* const end = data() + size();
  for (std::size_t r = 0; r < row && p < end; ++r) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    p = nl ? nl + 1 : end;
  }
  return p;
}

InputError CsvFile::errorAt(ErrorKind kind, std::size_t row, int c, const std::string& message) const {
  const char* end = data() + size();
  const char* start = nullptr;
  if (stream_) {
    // A row of the last readRows() call: its lines are still in the buffer.
    const Stream& s = *stream_;
    if (row < s.chunk_row0 || row >= rows_) throw std::logic_error("CsvFile::errorAt: row not in the last chunk read (" + name_ + ")");
    start = data() + s.chunk_begin;
    end = data() + s.chunk_end;
    for (std::size_t r = s.chunk_row0; r < row && start < end; ++r) {
      const char* nl = static_cast<const char*>(std::memchr(start, '\n', static_cast<std::size_t>(end - start)));
      start = nl ? nl + 1 : end;
    }
  } else {
    start = rowStart(row);
  }
  const char* p = start;
  for (int k = 0; k < c; ++k) {
    p = fieldEnd(p, end);
    if (p < end && *p == ',') ++p;
  }
  return InputError(kind, name_, lineOfRow(row), static_cast<int>(p - start) + 1, message);
}

InputError CsvFile::headerError(ErrorKind kind, int c, const std::string& message) const {
  return InputError(kind, name_, 1, headerPosition(c), message);
}

InputError CsvFile::missingColumn(const std::string& message) const {
  return InputError(ErrorKind::kMissingColumn, name_, 1, 1, message);
}

// ------------------------------------------------------------------------------------------------
// Number formatting
// ------------------------------------------------------------------------------------------------

namespace {

constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                               1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
constexpr std::uint64_t kPow10u[17] = {1ull,
                                       10ull,
                                       100ull,
                                       1000ull,
                                       10000ull,
                                       100000ull,
                                       1000000ull,
                                       10000000ull,
                                       100000000ull,
                                       1000000000ull,
                                       10000000000ull,
                                       100000000000ull,
                                       1000000000000ull,
                                       10000000000000ull,
                                       100000000000000ull,
                                       1000000000000000ull,
                                       10000000000000000ull};

/// 10^-40 .. 10^40 as the nearest doubles (the compiler rounds the literals).
constexpr int kPowTableBias = 40;
constexpr double kPow10Table[2 * kPowTableBias + 1] = {
    1e-40, 1e-39, 1e-38, 1e-37, 1e-36, 1e-35, 1e-34, 1e-33, 1e-32, 1e-31, 1e-30, 1e-29, 1e-28, 1e-27,
    1e-26, 1e-25, 1e-24, 1e-23, 1e-22, 1e-21, 1e-20, 1e-19, 1e-18, 1e-17, 1e-16, 1e-15, 1e-14, 1e-13,
    1e-12, 1e-11, 1e-10, 1e-9,  1e-8,  1e-7,  1e-6,  1e-5,  1e-4,  1e-3,  1e-2,  1e-1,  1e0,   1e1,
    1e2,   1e3,   1e4,   1e5,   1e6,   1e7,   1e8,   1e9,   1e10,  1e11,  1e12,  1e13,  1e14,  1e15,
    1e16,  1e17,  1e18,  1e19,  1e20,  1e21,  1e22,  1e23,  1e24,  1e25,  1e26,  1e27,  1e28,  1e29,
    1e30,  1e31,  1e32,  1e33,  1e34,  1e35,  1e36,  1e37,  1e38,  1e39,  1e40};

/// "00" .. "99".
constexpr char kDigitPairs[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// Writes the decimal digits of x so that they end just before `end`, at least `min_digits` of
/// them (leading zeros); returns where they begin.
inline char* digitsBackward(char* end, std::uint64_t x, int min_digits) {
  char* q = end;
  while (x >= 100) {
    q -= 2;
    std::memcpy(q, kDigitPairs + 2 * (x % 100), 2);
    x /= 100;
  }
  if (x >= 10) {
    q -= 2;
    std::memcpy(q, kDigitPairs + 2 * x, 2);
  } else {
    *--q = static_cast<char>('0' + x);
  }
  while (end - q < min_digits) *--q = '0';
  return q;
}

/// Writes exactly N decimal digits of x (x < 10^N, leading zeros included) ending just before
/// `end`: a fixed number of steps (unrolled; 32-bit arithmetic while x fits).
template <int N>
inline void digitsExact(char* end, std::uint64_t x) {
  if constexpr (N >= 10) {
    // Low 8 digits, then the rest (< 10^(N-8) < 2^32 for N <= 17).
    digitsExact<8>(end, x % 100000000u);
    digitsExact<N - 8>(end - 8, x / 100000000u);
  } else {
    auto y = static_cast<std::uint32_t>(x);
    char* q = end;
    for (int i = 0; i < N / 2; ++i) {
      q -= 2;
      std::memcpy(q, kDigitPairs + 2 * (y % 100), 2);
      y /= 100;
    }
    if constexpr (N % 2 == 1) *--q = static_cast<char>('0' + y);
  }
}

/// The integer part of a fixed field: one digit mostly.
inline char* writeInteger(char* p, char* last, std::uint64_t x) {
  if (x < 10) {
    *p++ = static_cast<char>('0' + x);
    return p;
  }
  return std::to_chars(p, last, x).ptr;
}

/// hi + lo rounded to the nearest integer, ties to even, where hi + lo is exact, 0 <= hi < 2^52
/// and |lo| <= ulp(hi) / 2 (only the sign of lo matters). Then hi - trunc(hi) - 0.5 is exact for
/// hi >= 1 and a multiple of ulp(hi), so lo decides only an exact tie of hi itself; for hi < 1
/// it is inexact but far from 0.
[[gnu::always_inline]] inline std::uint64_t roundExact(double hi, double lo) {
  const auto f = static_cast<std::uint64_t>(hi);
  const double d = (hi - static_cast<double>(f)) - 0.5;
  const bool up = d > 0.0 || (d == 0.0 && (lo > 0.0 || (lo == 0.0 && (f & 1u) != 0)));
  return f + (up ? 1u : 0u);
}

/// a * 10^k (a >= 0, |k| <= 22, result < 2^52) rounded to an integer exactly as printf rounds
/// the decimal expansion of a (ties to even): the product's rounding error comes from fma.
[[gnu::always_inline]] inline std::uint64_t roundScaled(double a, int k) {
  if (k >= 0) {
    const double p = kPow10[k];
    const double hi = a * p;
    return roundExact(hi, std::fma(a, p, -hi));
  }
  const double p = kPow10[-k];
  const double q = a / p;
  return roundExact(q, std::fma(-q, p, a));  // a - q p exactly: the sign of the remainder
}

/// formatFixed for a compile-time number of decimals (the divisions become multiplications).
template <int D>
char* formatFixedT(char* p, char* last, double v) {
  const double a = std::fabs(v);
  if (!(a * kPow10[D] < 1e15)) return std::to_chars(p, last, v).ptr;
  const std::uint64_t n = roundScaled(a, D);
  if (n == 0) {
    *p++ = '0';
    return p;
  }
  if (v < 0.0) *p++ = '-';
  constexpr std::uint64_t kScale = kPow10u[D];
  p = writeInteger(p, last, n / kScale);
  if constexpr (D > 0) {
    const std::uint64_t frac = n % kScale;
    if (frac != 0) {
      // D digits (leading zeros included) in place, then the trailing zeros dropped.
      *p++ = '.';
      char* e = p + D;
      digitsExact<D>(e, frac);
      while (e[-1] == '0') --e;
      p = e;
    }
  }
  return p;
}

char* formatFixed(char* p, char* last, double v, int decimals) {
  switch (decimals) {
    case 0: return formatFixedT<0>(p, last, v);
    case 1: return formatFixedT<1>(p, last, v);
    case 2: return formatFixedT<2>(p, last, v);
    case 3: return formatFixedT<3>(p, last, v);
    case 4: return formatFixedT<4>(p, last, v);
    case 5: return formatFixedT<5>(p, last, v);
    case 6: return formatFixedT<6>(p, last, v);
    case 7: return formatFixedT<7>(p, last, v);
    case 8: return formatFixedT<8>(p, last, v);
    case 9: return formatFixedT<9>(p, last, v);
    case 10: return formatFixedT<10>(p, last, v);
    case 11: return formatFixedT<11>(p, last, v);
    case 12: return formatFixedT<12>(p, last, v);
    case 13: return formatFixedT<13>(p, last, v);
    case 14: return formatFixedT<14>(p, last, v);
    case 15: return formatFixedT<15>(p, last, v);
    default: throw std::invalid_argument("CsvWriter::fieldFixed: decimals must be 0..15");
  }
}

/// Number of decimal digits of x (x < 10^17; 1 for 0).
inline int decimalDigits(std::uint64_t x) {
  int n = 1;
  while (n < 17 && x >= kPow10u[n]) ++n;
  return n;
}

/// std::to_chars' shortest round-trip text of v, fast when v has at most kMaxDecimals decimals
/// (time stamps): the fewest decimals d with round(v 10^d) / 10^d == v (an exact test: both are
/// exact doubles and the division is correctly rounded) give the shortest digits, and those are
/// laid out as fixed exactly when to_chars would (fixed unless scientific is shorter). Otherwise,
/// or where that reasoning does not apply, std::to_chars itself.
char* formatShortestTime(char* p, char* last, double v) {
  constexpr int kMaxDecimals = 6;
  const double a = std::fabs(v);
  if (a >= 1e-3 && a < 1e9) {  // |v| 10^6 < 2^53 and no exponent of three digits
    for (int d = 0; d <= kMaxDecimals; ++d) {
      const std::uint64_t n = roundScaled(a, d);
      if (static_cast<double>(n) / kPow10[d] != a) continue;
      // Significant digits P of n (d > 0: its last digit is not 0, else d - 1 decimals had done).
      const int nd = decimalDigits(n);
      int trailing = 0;
      if (d == 0)
        for (std::uint64_t x = n; x % 10 == 0 && x != 0; x /= 10) ++trailing;
      const int significant = nd - trailing;
      const int exponent = nd - 1 - d;
      const int fixed_len = (nd > d ? nd - d : 1) + (d > 0 ? 1 + d : 0);
      const int sci_len = significant + (significant > 1 ? 1 : 0) + 2 + (exponent <= -100 || exponent >= 100 ? 3 : 2);
      if (fixed_len > sci_len) break;  // to_chars writes it in scientific form
      if (v < 0.0) *p++ = '-';
      p = std::to_chars(p, last, n / kPow10u[d]).ptr;
      if (d > 0) {
        *p++ = '.';
        digitsBackward(p + d, n % kPow10u[d], d);
        p += d;
      }
      return p;
    }
  }
  return std::to_chars(p, last, v).ptr;
}

template <int digits>
char* formatSignificantT(char* p, char* last, double v) {
  if (v == 0.0) {
    *p++ = '0';
    return p;
  }
  const double a = std::fabs(v);
  std::uint64_t bits;
  std::memcpy(&bits, &a, sizeof bits);
  const int biased = static_cast<int>(bits >> 52);  // 2^(biased - 1023) <= a (normal numbers)
  if (biased == 0) return std::to_chars(p, last, v, std::chars_format::general, digits).ptr;  // subnormal
  // Decimal exponent e with 10^e <= a < 10^(e+1): floor((biased - 1023) log10 2), low by at most
  // one (78913 / 2^18 = log10 2 to 6e-7; >> floors), raised by one without a branch where a
  // reaches the next power of ten; the digit count of m below settles the rare exact boundary.
  int e = ((biased - 1023) * 78913) >> 18;
  if (e >= -kPowTableBias && e + 1 <= kPowTableBias) e += a >= kPow10Table[e + 1 + kPowTableBias] ? 1 : 0;
  std::uint64_t m = 0;
  bool ok = false;
  for (int attempt = 0; attempt < 4 && !ok; ++attempt) {
    const int k = digits - 1 - e;
    if (k < -22 || k > 22) break;
    m = roundScaled(a, k);
    if (m >= kPow10u[digits])
      ++e;
    else if (m < kPow10u[digits - 1])
      --e;
    else
      ok = true;
  }
  if (!ok) return std::to_chars(p, last, v, std::chars_format::general, digits).ptr;
  // The digits of m, then the trailing zeros dropped (nd digits left).
  char d[32];
  digitsExact<digits>(d + digits, m);
  int nd = digits;
  while (nd > 1 && d[nd - 1] == '0') --nd;
  // The caller leaves 40 bytes of room: copies are of a fixed 16 bytes (one move, no call) and the
  // pointer advances by what counts.
  if (v < 0.0) *p++ = '-';
  if (e < -4 || e >= digits) {  // scientific, as %g: d.ddde[+-]XX
    *p++ = d[0];
    if (nd > 1) {
      *p++ = '.';
      std::memcpy(p, d + 1, 15);
      p += nd - 1;
    }
    *p++ = 'e';
    *p++ = e < 0 ? '-' : '+';
    const int ae = e < 0 ? -e : e;  // < 400: at least two digits, as printf
    if (ae >= 100) *p++ = static_cast<char>('0' + ae / 100);
    std::memcpy(p, kDigitPairs + 2 * (ae % 100), 2);
    p += 2;
  } else if (e >= 0) {  // ddd[.ddd]
    std::memcpy(p, d, 16);
    p += e + 1;
    if (nd > e + 1) {
      *p++ = '.';
      std::memcpy(p, d + e + 1, 15);
      p += nd - e - 1;
    }
  } else {  // 0.000ddd
    std::memcpy(p, "0.0000", 6);
    p += 1 - e;
    std::memcpy(p, d, 16);
    p += nd;
  }
  return p;
}

char* formatSignificant(char* p, char* last, double v, int digits) {
  switch (digits) {
    case 1: return formatSignificantT<1>(p, last, v);
    case 2: return formatSignificantT<2>(p, last, v);
    case 3: return formatSignificantT<3>(p, last, v);
    case 4: return formatSignificantT<4>(p, last, v);
    case 5: return formatSignificantT<5>(p, last, v);
    case 6: return formatSignificantT<6>(p, last, v);
    case 7: return formatSignificantT<7>(p, last, v);
    case 8: return formatSignificantT<8>(p, last, v);
    case 9: return formatSignificantT<9>(p, last, v);
    case 10: return formatSignificantT<10>(p, last, v);
    case 11: return formatSignificantT<11>(p, last, v);
    case 12: return formatSignificantT<12>(p, last, v);
    case 13: return formatSignificantT<13>(p, last, v);
    case 14: return formatSignificantT<14>(p, last, v);
    case 15: return formatSignificantT<15>(p, last, v);
    default: throw std::invalid_argument("CsvWriter::fieldSignificant: digits must be 1..15");
  }
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// CsvWriter
// ------------------------------------------------------------------------------------------------

CsvWriter::CsvWriter(std::string file_name, std::size_t reserve_bytes, char separator)
    : file_(std::move(file_name)), sep_(separator) {
  buf_.resize(std::max<std::size_t>(reserve_bytes, 256));
}

void CsvWriter::grow(std::size_t n) { buf_.resize(std::max(buf_.size() * 2, len_ + n)); }

void CsvWriter::header(const std::vector<std::string>& columns) {
  for (const auto& c : columns) {
    ensure(c.size() + 2);
    separate();
    std::memcpy(buf_.data() + len_, c.data(), c.size());
    len_ += c.size();
  }
  endRow();
}

void CsvWriter::fieldName(std::string_view text) {
  for (const char c : text)
    if (c == sep_ || c == '"' || c == '\n' || c == '\r')
      throw std::invalid_argument(file_ + ": the name '" + std::string(text) + "' would need quoting in a CSV field");
  ensure(text.size() + 2);
  separate();
  std::memcpy(buf_.data() + len_, text.data(), text.size());
  len_ += text.size();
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

void CsvWriter::fieldFixed(double v, int decimals) {
  ensure(40);
  separate();
  if (!std::isfinite(v)) failNonFinite();
  char* const p = buf_.data() + len_;
  len_ = static_cast<std::size_t>(formatFixed(p, p + 40, v, decimals) - buf_.data());
}

void CsvWriter::fieldSignificant(double v, int digits) {
  ensure(40);
  separate();
  if (!std::isfinite(v)) failNonFinite();
  char* const p = buf_.data() + len_;
  len_ = static_cast<std::size_t>(formatSignificant(p, p + 40, v, digits) - buf_.data());
}

void CsvWriter::fieldTime(double v) {
  ensure(40);
  separate();
  if (!std::isfinite(v)) failNonFinite();
  char* const p = buf_.data() + len_;
  len_ = static_cast<std::size_t>(formatShortestTime(p, p + 40, v) - buf_.data());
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
