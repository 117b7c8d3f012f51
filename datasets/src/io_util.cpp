#include "io_util.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace proprio::data::detail {

bool normaliseQuaternion(Quat& q) {
  const double n2 = q.squaredNorm();
  if (!(n2 > 0.0)) return false;
  if (std::abs(std::sqrt(n2) - 1.0) > kQuatNormTolerance) return false;
  if (std::abs(n2 - 1.0) > 8.0 * std::numeric_limits<double>::epsilon()) q.normalize();
  return true;
}

int HeaderSchema::require(const std::string& name) {
  const int c = csv_.columnIndex(name);
  if (c < 0) {
    recordMissing(csv_.missingColumn("missing column '" + name + "'"));
    return -1;
  }
  markUsed(c);
  return c;
}

int HeaderSchema::optional(const std::string& name) {
  const int c = csv_.columnIndex(name);
  if (c >= 0) markUsed(c);
  return c;
}

std::array<int, 3> HeaderSchema::requireBlock(const std::array<std::string, 3>& names) {
  return {require(names[0]), require(names[1]), require(names[2])};
}

std::array<int, 3> HeaderSchema::optionalBlock(const std::array<std::string, 3>& names) {
  std::array<int, 3> idx{};
  int present = -1;
  for (std::size_t i = 0; i < 3; ++i) {
    idx[i] = optional(names[i]);
    if (idx[i] >= 0 && present < 0) present = idx[i];
  }
  if (present < 0) return {-1, -1, -1};
  for (std::size_t i = 0; i < 3; ++i)
    if (idx[i] < 0) {
      recordMissing(csv_.headerError(ErrorKind::kMissingColumn, present,
                                     "column '" + csv_.columns()[static_cast<std::size_t>(present)] + "' needs '" +
                                         names[i] + "' too (the columns " + names[0] + "," + names[1] + "," +
                                         names[2] + " come together)"));
      return {-1, -1, -1};
    }
  return idx;
}

void HeaderSchema::check(const std::string& known) const {
  for (std::size_t c = 0; c < used_.size(); ++c)
    if (!used_[c])
      throw csv_.headerError(ErrorKind::kUnknownColumn, static_cast<int>(c),
                             "unknown column '" + csv_.columns()[c] + "' (expected " + known + ")");
  if (missing_) throw *missing_;
}

Quat quaternionAt(const CsvFile& csv, std::size_t row, const std::array<int, 4>& wxyz) {
  Quat q(csv.value(row, wxyz[0]), csv.value(row, wxyz[1]), csv.value(row, wxyz[2]), csv.value(row, wxyz[3]));
  checkQuaternion(csv, row, wxyz[0], q);
  return q;
}

void checkQuaternion(const CsvFile& csv, std::size_t row, int qw_column, Quat& q) {
  if (!normaliseQuaternion(q)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "quaternion norm %.9g: expected a unit quaternion (|q| within %g of 1)", q.norm(),
                  kQuatNormTolerance);
    throw csv.errorAt(ErrorKind::kBadValue, row, qw_column, buf);
  }
}

std::vector<double> timeColumn(const CsvFile& csv, int t_col) {
  std::vector<double> t(csv.rows());
  for (std::size_t r = 0; r < t.size(); ++r) t[r] = csv.value(r, t_col);
  return t;
}

std::uint8_t flagAt(const CsvFile& csv, std::size_t row, int c) { return flagValue(csv, row, c, csv.value(row, c)); }

std::uint8_t flagValue(const CsvFile& csv, std::size_t row, int c, double v) {
  if (v == 0.0) return 0;
  if (v == 1.0) return 1;
  throw csv.errorAt(ErrorKind::kBadValue, row, c,
                    "column '" + csv.columns()[static_cast<std::size_t>(c)] + "' is a flag: expected 0 or 1");
}

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path, std::filesystem::path display)
    : path_(std::move(path)), label_(display.empty() ? path_.string() : display.string()) {
  static std::atomic<unsigned> counter{0};
  std::error_code ec;
  const std::filesystem::path parent = path_.parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) throw InputError(ErrorKind::kIo, label_, 0, 0, "cannot create folder: " + ec.message());
  tmp_ = path_.string() + ".part." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) throw InputError(ErrorKind::kIo, label_, 0, 0, std::string("cannot open for writing: ") + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void AtomicFileWriter::write(std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(ErrorKind::kIo, label_, 0, 0, std::string("write failed: ") + std::strerror(errno));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void AtomicFileWriter::commit(CsvWriter& w) {
  write(w.str());
  w.clear();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    ::unlink(tmp_.c_str());
    throw InputError(ErrorKind::kIo, label_, 0, 0, std::string("write failed: ") + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    ::unlink(tmp_.c_str());
    throw InputError(ErrorKind::kIo, label_, 0, 0, "cannot rename into place: " + ec.message());
  }
}

}  // namespace proprio::data::detail
