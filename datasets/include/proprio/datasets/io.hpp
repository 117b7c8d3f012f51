// Reading, writing, summarising and replaying datasets of format v1.
#pragma once

#include <filesystem>
#include <future>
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
/// error reported do not depend on it.
Dataset readDataset(const std::filesystem::path& dir, int threads = 0);

/// readDataset in two steps, for a caller with work to do on the sensor streams meanwhile (an
/// estimator): the constructor reads meta.yaml, the robot, imu.csv (on `threads` threads) and the
/// header and the last line of joints.csv, and starts one background thread that reads the rows
/// of joints.csv in file order (dataset().joints_progress tells which are final; SensorPlayback
/// waits for them), then groundtruth.csv and contacts.csv, the evaluation-only streams. finish()
/// waits for all of it and completes the dataset. The errors are readDataset's and come in its
/// order provided the caller calls finish() before it reports any error of its own: the
/// constructor throws those of meta.yaml, the robot, imu.csv and the header of joints.csv,
/// finish() those of the rows of joints.csv, groundtruth.csv, then contacts.csv. (When the read
/// of joints.csv fails, a SensorPlayback on the dataset ends early: the caller's results are
/// then to be discarded, which finish() makes plain by throwing.)
class DatasetLoader {
 public:
  explicit DatasetLoader(const std::filesystem::path& dir, int threads = 0);
  ~DatasetLoader();  ///< waits for the background thread
  DatasetLoader(const DatasetLoader&) = delete;
  DatasetLoader& operator=(const DatasetLoader&) = delete;

  /// The dataset; until finish() its joints are read only through SensorPlayback and
  /// groundtruth and contacts are empty.
  const Dataset& dataset() const { return ds_; }
  /// Waits for the evaluation streams (rethrowing their error) and returns the whole dataset.
  /// Must not be called while another thread uses dataset().
  const Dataset& finish();
  /// Time spent reading each CSV file so far (the background ones once finish()ed): wall and
  /// CPU (user + system, of every thread that parsed it) [s].
  struct FileTiming {
    std::string file;
    double wall_s = 0.0;
    double cpu_s = 0.0;
  };
  const std::vector<FileTiming>& timings() const { return timings_; }

 private:
  struct EvalStreams {
    std::optional<GroundTruthStream> groundtruth;
    std::optional<ContactStream> contacts;
    std::vector<FileTiming> timings;
  };
  Dataset ds_;
  std::future<EvalStreams> eval_;
  std::vector<FileTiming> timings_;
};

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

/// Replays a dataset IMU sample by IMU sample over the span where both IMU and joints exist: each
/// sample is the IMU sample k and the joint state at the same time (linear interpolation between
/// the two joint samples around it). On a DatasetLoader's dataset it waits for the joint rows it
/// needs (and ends early if the read of joints.csv fails).
class SensorPlayback {
 public:
  explicit SensorPlayback(const Dataset& dataset);
  /// Fills `sample` with the next sample (sizing its joint vectors on first use); false at the end.
  bool next(legged::LeggedSample& sample);
  std::size_t imuIndex() const { return k_; }
  std::size_t size() const;  ///< number of frames the playback yields

 private:
  const Dataset& ds_;
  std::size_t k_ = 0;      ///< next IMU index
  std::size_t k_begin_ = 0;  ///< first IMU index in the common span
  std::size_t k_end_ = 0;  ///< one past the last IMU index in the common span
  std::size_t j_ = 0;      ///< joint index with t_joint[j] <= t < t_joint[j+1]
  const StreamProgress* progress_ = nullptr;  ///< joints.csv still being read, or null
  std::size_t joints_ready_ = 0;               ///< joint rows known to be final
};

}  // namespace proprio::data
