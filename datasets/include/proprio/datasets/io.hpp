// Reading, writing, summarising and replaying datasets of format v1.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/datasets/dataset.hpp"
#include "proprio/legged/sample.hpp"

namespace proprio::data {

/// Reads and validates a dataset folder. Strict: every problem throws InputError naming the file,
/// line and column and what was expected (a non-number, NaN or inf, time going backwards or
/// repeated, a missing, unknown or duplicated column, a truncated line, an empty file, a missing
/// meta key, an unsupported version, a joint the URDF lacks or a URDF joint without columns, ...).
/// Each CSV file is parsed on `threads` threads (0: the hardware's, at most 4); the result and the
/// error reported do not depend on it. The whole dataset is in memory: for a long log, read it
/// front to back instead (stream.hpp), as `proprio run` does.
Dataset readDataset(const std::filesystem::path& dir, int threads = 0);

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

/// A file written into a dataset folder along with the dataset (e.g. `proprio import bag`'s
/// feet.csv and import.json): `name` relative to the folder (no `..`), the whole content.
struct ExtraFile {
  std::string name;
  std::string content;
};
/// writeDataset, with `extra_files` in the same atomic step (in the staging folder, renamed with
/// it). Errors name the files at `dir`, never the staging folder.
void writeDataset(const Dataset& dataset, const std::filesystem::path& dir, const std::vector<ExtraFile>& extra_files);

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

/// Replays a dataset IMU sample by IMU sample over the span where both IMU and joints exist: each
/// sample is the IMU sample k and the joint state at the same time (linear interpolation between
/// the two joint samples around it). The same replay, bit for bit, as SensorStream's of the
/// dataset's files (stream.hpp).
class SensorPlayback {
 public:
  explicit SensorPlayback(const Dataset& dataset);
  ~SensorPlayback();
  SensorPlayback(const SensorPlayback&) = delete;
  SensorPlayback& operator=(const SensorPlayback&) = delete;
  /// Fills `sample` with the next sample (sizing its joint vectors on first use); false at the end.
  bool next(legged::LeggedSample& sample);
  /// The IMU index of the next sample to consider (one past the last frame's after next()).
  std::size_t imuIndex() const;
  std::size_t size() const { return size_; }  ///< number of frames the playback yields

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t size_ = 0;
};

}  // namespace proprio::data
