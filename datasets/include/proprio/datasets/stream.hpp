// Reading a dataset front to back in memory that does not grow with the log: what `proprio run`
// uses, so that an hour of log runs in the memory of a minute.
//
// - readDatasetHead(): meta.yaml, the robot and which files exist (what readDataset reads before
//   the CSV files).
// - SensorStream: imu.csv and joints.csv, each parsed a chunk of rows at a time on a background
//   thread into a bounded set of chunks, replayed exactly as SensorPlayback replays the dataset in
//   memory (the same frames, bit for bit).
// - GroundTruthReader, ContactTruthReader: groundtruth.csv and contacts.csv row by row, on the
//   calling thread (the evaluation's), a chunk at a time.
//
// Errors: every reader reports the errors readDataset reports for its files (the same kind, file,
// line, column and message), and in readDataset's order when the caller asks them in file order:
// readDatasetHead() throws those of meta.yaml and the robot; SensorStream's constructor those of
// imu.csv's header (or, when joints.csv's header is bad, the first error of imu.csv, else that of
// joints.csv); SensorStream::finish() the first error of the rows of imu.csv, then of joints.csv;
// then GroundTruthReader::finish(), then ContactTruthReader::finish(). A stream whose file has an
// error ends early (next() returns false): what was computed from it is to be discarded, which
// finish() makes plain by throwing. The evaluation readers never throw before finish().
#pragma once

#include <cstdint>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "proprio/datasets/dataset.hpp"
#include "proprio/legged/sample.hpp"

namespace proprio::data {

/// What readDataset reads before the CSV files: meta.yaml, the robot, and the files present
/// (imu.csv and joints.csv are required). Throws readDataset's errors for them.
struct DatasetHead {
  std::filesystem::path dir;
  DatasetMeta meta;
  std::shared_ptr<const RobotModel> robot;
  bool has_groundtruth = false;
  bool has_contacts = false;
  bool has_feet = false;  ///< feet.csv exists
  /// From the headers (what a run can check before it starts): joints.csv has .tau columns
  /// (also true when its header is bad: SensorStream reports that error), feet.csv has
  /// <leg>.force / <leg>.contact columns; feet_error holds feet.csv's header error, if any.
  bool joints_have_tau = true;
  bool feet_have_force = false;
  bool feet_have_contact = false;
  std::exception_ptr feet_error;
};
DatasetHead readDatasetHead(const std::filesystem::path& dir);

struct StreamOptions {
  std::size_t chunk_rows = 4096;  ///< rows parsed at a time (> 0)
  /// Chunks a background reader may hold parsed ahead of the playback, per file (> 0). Memory:
  /// (chunks_ahead + 2) chunks per file.
  std::size_t chunks_ahead = 4;
  /// Parse on background threads (one per file); false: on the calling thread, in next().
  bool background = true;
  /// Read feet.csv (when the dataset has it) into each sample's foot_force / foot_contact; false:
  /// leave the file alone (no estimator needs it).
  bool read_feet = true;
};

/// Time spent parsing one file: wall time of its reader and CPU time of the thread that parsed it
/// (user + system) [s].
struct FileTiming {
  std::string file;
  double wall_s = 0.0;
  double cpu_s = 0.0;
};

/// imu.csv and joints.csv of a dataset, replayed IMU sample by IMU sample as SensorPlayback does
/// (io.hpp): over the span where both exist, the joint state linearly interpolated at each IMU
/// time. Memory: a few chunks of rows per file, whatever the length of the log. feet.csv, when
/// present (and options.read_feet), is read a chunk at a time on the calling thread and held:
/// each sample gets the latest feet row at or before its time (feet_dt its age; no foot values
/// before the first row). Its errors come from finish(), after those of joints.csv.
class SensorStream {
 public:
  /// Opens both files and checks their headers (errors: see the top of this header).
  explicit SensorStream(const DatasetHead& head, const StreamOptions& options = {});
  ~SensorStream();  ///< stops the background readers
  SensorStream(const SensorStream&) = delete;
  SensorStream& operator=(const SensorStream&) = delete;

  /// Fills `sample` with the next frame (sizing its joint vectors on first use); false at the end
  /// of the common span, or early when a file has an error. Does not allocate once sized.
  bool next(legged::LeggedSample& sample);
  /// Fraction of imu.csv's bytes consumed so far, in [0, 1] (for a progress bar).
  double progress() const;
  /// Reads the rest of both files (discarding it) and throws the first error of imu.csv, then of
  /// joints.csv, as readDataset reports them. Call once, after the last next().
  void finish();

  /// After finish(): imu.csv's and joints.csv's rows and first and last time stamps [s], and
  /// each file's parse time.
  std::size_t imuRows() const;
  double imuFirstTime() const;
  double imuLastTime() const;
  std::size_t jointRows() const;
  double jointFirstTime() const;
  double jointLastTime() const;
  std::vector<FileTiming> timings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One row of groundtruth.csv (groundtruth.hpp's stream, one sample at a time). v_w_b is zero
/// when the file has no velocity columns.
struct GroundTruthSample {
  double t = 0.0;
  Vec3 p_w_b = Vec3::Zero();
  Quat q_w_b = Quat::Identity();
  Vec3 v_w_b = Vec3::Zero();
};

/// Ground truth one sample at a time, in time order (the evaluation's input).
class GroundTruthSource {
 public:
  virtual ~GroundTruthSource() = default;
  virtual bool hasVelocity() const = 0;
  /// The next sample; false at the end (or, for a file, at an error: see finish()).
  virtual bool next(GroundTruthSample& sample) = 0;
};

/// One row of contacts.csv: per leg (model order) the true contact flag.
struct ContactTruthSample {
  double t = 0.0;
  const std::uint8_t* contact = nullptr;  ///< feet().size() flags, valid until the next next()
};

class ContactTruthSource {
 public:
  virtual ~ContactTruthSource() = default;
  virtual const std::vector<std::string>& feet() const = 0;
  virtual bool next(ContactTruthSample& sample) = 0;
};

/// A dataset's groundtruth.csv, read a chunk at a time on the calling thread.
class GroundTruthReader final : public GroundTruthSource {
 public:
  /// Opens the file (an error is kept for finish()).
  explicit GroundTruthReader(const DatasetHead& head, std::size_t chunk_rows = 4096);
  ~GroundTruthReader() override;
  bool hasVelocity() const override;
  /// False at the end of the file or at its first error.
  bool next(GroundTruthSample& sample) override;
  /// Reads the rest of the file and throws its first error, as readDataset reports it (a
  /// malformed row anywhere before a quaternion far from unit length). Rows in all after it.
  void finish();
  std::size_t rows() const;
  FileTiming timing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A dataset's contacts.csv, read a chunk at a time on the calling thread.
class ContactTruthReader final : public ContactTruthSource {
 public:
  explicit ContactTruthReader(const DatasetHead& head, std::size_t chunk_rows = 4096);
  ~ContactTruthReader() override;
  const std::vector<std::string>& feet() const override;
  bool next(ContactTruthSample& sample) override;
  /// As GroundTruthReader::finish() (a malformed row anywhere before a flag other than 0 or 1).
  void finish();
  FileTiming timing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// In-memory sources over a Dataset's streams (evaluateRun, tests).
class GroundTruthStreamSource final : public GroundTruthSource {
 public:
  explicit GroundTruthStreamSource(const GroundTruthStream& gt) : gt_(gt) {}
  bool hasVelocity() const override { return gt_.hasVelocity(); }
  bool next(GroundTruthSample& s) override;

 private:
  const GroundTruthStream& gt_;
  std::size_t k_ = 0;
};

class ContactStreamSource final : public ContactTruthSource {
 public:
  explicit ContactStreamSource(const ContactStream& c);
  const std::vector<std::string>& feet() const override { return c_.feet; }
  bool next(ContactTruthSample& s) override;

 private:
  const ContactStream& c_;
  std::size_t k_ = 0;
};

}  // namespace proprio::data
