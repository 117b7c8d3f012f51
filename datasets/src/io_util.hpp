// Helpers shared by the dataset reader/writer and the output files (private to proprio::datasets).
#pragma once

#include <time.h>

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/so3.hpp"
#include "proprio/datasets/csv.hpp"

namespace proprio::data::detail {

/// A quaternion read from a file may differ from unit length by at most this much
/// (| |q| - 1 | <= 1e-3); it is then normalised. Larger deviations are rejected as kBadValue.
inline constexpr double kQuatNormTolerance = 1e-3;

/// Normalises q unless it is already unit to rounding (| |q|^2 - 1 | <= 8 eps), so that a
/// quaternion written by proprio reads back bit-identical. Returns false when | |q| - 1 | exceeds
/// kQuatNormTolerance or q is zero.
bool normaliseQuaternion(Quat& q);

/// Column bookkeeping for one header: which columns a reader consumed. check() reports, in this
/// order, a column nothing consumed (kUnknownColumn at its header position) and then the first
/// missing column recorded by require()/optionalBlock() (kMissingColumn), so that a misspelt
/// column is reported as unknown rather than as the column it was meant to be.
class HeaderSchema {
 public:
  explicit HeaderSchema(const CsvFile& csv) : csv_(csv), used_(static_cast<std::size_t>(csv.numColumns()), false) {}

  /// Index of a required column; -1 when absent (recorded for check()).
  int require(const std::string& name);
  /// Index of an optional column, or -1.
  int optional(const std::string& name);
  /// Three columns that are required together (absent ones recorded for check()).
  std::array<int, 3> requireBlock(const std::array<std::string, 3>& names);
  /// Three columns present all together or not at all ({-1, -1, -1}); when only some are there
  /// check() reports kMissingColumn at the position of a present one.
  std::array<int, 3> optionalBlock(const std::array<std::string, 3>& names);
  void markUsed(int c) { used_.at(static_cast<std::size_t>(c)) = true; }
  /// Throws kUnknownColumn at the first column nothing consumed (`known` lists what is
  /// accepted), else the first recorded missing column.
  void check(const std::string& known) const;

 private:
  void recordMissing(InputError e) {
    if (!missing_) missing_ = std::move(e);
  }
  const CsvFile& csv_;
  std::vector<bool> used_;
  std::optional<InputError> missing_;
};

/// Reads the Vec3 at columns idx of a row.
inline Vec3 vec3At(const CsvFile& csv, std::size_t row, const std::array<int, 3>& idx) {
  return {csv.value(row, idx[0]), csv.value(row, idx[1]), csv.value(row, idx[2])};
}

/// Quaternion from columns (w, x, y, z) of a row, normalised; kBadValue at the qw field when far
/// from unit length.
Quat quaternionAt(const CsvFile& csv, std::size_t row, const std::array<int, 4>& wxyz);
/// The same check for a quaternion already read from row `row` (qw in column `qw_column`).
void checkQuaternion(const CsvFile& csv, std::size_t row, int qw_column, Quat& q);

/// The doubles of a vector of Vec3 / Quat (x, y, z per Vec3; x, y, z, w per Quat, Eigen's
/// order), for CsvFile::ColumnSink.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double));
inline double* vec3Data(Vec3* v) { return reinterpret_cast<double*>(v); }
inline double* quatData(Quat* q) { return reinterpret_cast<double*>(q); }

/// The time column as a vector.
std::vector<double> timeColumn(const CsvFile& csv, int t_col);

/// A row with a flag column: the value must be exactly 0 or 1 (kBadValue otherwise).
std::uint8_t flagAt(const CsvFile& csv, std::size_t row, int c);
/// The same check for a value already read from row `row`, column `c`.
std::uint8_t flagValue(const CsvFile& csv, std::size_t row, int c, double v);

/// A file written piece by piece to a temporary sibling (`<name>.part.<pid>.<n>`) and renamed
/// to `path` by commit(), so that a long output never sits in memory whole and is still never seen
/// half-written (the streaming counterpart of core's writeFileAtomic). Destroyed uncommitted, the
/// temporary is removed. Errors are InputError(kIo) naming `display` (default: `path`), never
/// the temporary.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path, std::filesystem::path display = {});
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void write(std::string_view bytes);
  /// Writes out the writer's text and clears it once it holds at least `threshold` bytes.
  void drain(CsvWriter& w, std::size_t threshold) {
    if (w.sizeBytes() >= threshold) {
      write(w.str());
      w.clear();
    }
  }
  /// Writes the rest of `w`, closes and renames into place.
  void commit(CsvWriter& w);

 private:
  std::filesystem::path path_;
  std::string label_;  ///< what errors name
  std::filesystem::path tmp_;
  int fd_ = -1;
};

/// CPU time of the calling thread [s] (precise, unlike getrusage's per-thread times).
inline double threadCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace proprio::data::detail
