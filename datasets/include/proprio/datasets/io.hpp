// Reading, writing, summarising and replaying datasets of format v1.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/datasets/dataset.hpp"

namespace proprio::data {

/// Reads and validates a dataset folder. Strict: every problem throws InputError naming the file,
/// line and column and what was expected (a non-number, NaN or inf, time going backwards or
/// repeated, a missing, unknown or duplicated column, a truncated line, an empty file, a missing
/// meta key, an unsupported version, a joint the URDF lacks or a URDF joint without columns, ...).
Dataset readDataset(const std::filesystem::path& dir);

/// Checks every file of a dataset folder independently (meta.yaml, then each CSV) and returns
/// the first error of each file; empty when readDataset would succeed. For `proprio validate`.
std::vector<InputError> validateDataset(const std::filesystem::path& dir);

/// Writes a dataset atomically: into a staging folder next to `dir`, renamed when complete.
/// Numbers are written with enough digits to read back bit-identical (shortest round trip), and
/// the same dataset always gives byte-identical files. Uses dataset.robot for the joint and leg
/// names (loaded from the meta when null). A robot given by `robot_config` is copied into the new
/// folder (robot.yaml and its URDF) when the source folder `dataset.dir` holds it. Refuses
/// non-finite values and non-increasing time stamps (InputError naming the output file, row and
/// column); streams of inconsistent sizes throw std::invalid_argument.
void writeDataset(const Dataset& dataset, const std::filesystem::path& dir);

/// Per-stream facts for `proprio validate`.
struct StreamSummary {
  std::string file;
  std::vector<std::string> columns;
  std::size_t rows = 0;
  double t_first = 0.0;
  double t_last = 0.0;
  double rate_hz = 0.0;     ///< median sample rate
  double max_dt = 0.0;      ///< largest step [s]
  /// Gaps: steps longer than 1.5 x the median step, as (t_before, t_after).
  std::vector<std::pair<double, double>> gaps;
};

struct DatasetSummary {
  double t_begin = 0.0;  ///< latest first sample over IMU and joints (common span)
  double t_end = 0.0;    ///< earliest last sample over IMU and joints
  std::vector<StreamSummary> streams;
};

DatasetSummary summarize(const Dataset& dataset);

/// One synchronised sample for an estimator: the IMU sample k and the joint state at the same
/// time (linear interpolation between the two joint samples around it). Vectors are views into
/// the playback's own buffers, valid until the next call.
struct SensorFrame {
  double t = 0.0;
  Vec3 gyro = Vec3::Zero();
  Vec3 acc = Vec3::Zero();
  Eigen::Map<const Eigen::VectorXd> q{nullptr, 0};
  Eigen::Map<const Eigen::VectorXd> qd{nullptr, 0};
  Eigen::Map<const Eigen::VectorXd> tau{nullptr, 0};
};

/// Replays a dataset IMU sample by IMU sample over the span where both IMU and joints exist.
class SensorPlayback {
 public:
  explicit SensorPlayback(const Dataset& dataset);
  /// Fills `frame` with the next sample; false at the end.
  bool next(SensorFrame& frame);
  std::size_t imuIndex() const { return k_; }
  std::size_t size() const;  ///< number of frames the playback yields

 private:
  const Dataset& ds_;
  std::size_t k_ = 0;      ///< next IMU index
  std::size_t k_begin_ = 0;  ///< first IMU index in the common span
  std::size_t k_end_ = 0;  ///< one past the last IMU index in the common span
  std::size_t j_ = 0;      ///< joint index with t_joint[j] <= t < t_joint[j+1]
  Eigen::VectorXd q_, qd_, tau_;
};

}  // namespace proprio::data
