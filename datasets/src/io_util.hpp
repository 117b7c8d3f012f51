// Helpers shared by the dataset reader/writer and the output files (private to proprio::datasets).
#pragma once

#include <array>
#include <optional>
#include <string>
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

/// The time column as a vector.
std::vector<double> timeColumn(const CsvFile& csv, int t_col);

/// A row with a flag column: the value must be exactly 0 or 1 (kBadValue otherwise).
std::uint8_t flagAt(const CsvFile& csv, std::size_t row, int c);

}  // namespace proprio::data::detail
