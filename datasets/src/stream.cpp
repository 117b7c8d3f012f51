// Reading a dataset front to back in bounded memory (stream.hpp).
#include "proprio/datasets/stream.hpp"

#include <time.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "io_util.hpp"
#include "playback_core.hpp"
#include "proprio/core/error.hpp"
#include "proprio/datasets/csv.hpp"
#include "reader_detail.hpp"

namespace proprio::data {

namespace fs = std::filesystem;

namespace {

using detail::threadCpuSeconds;

/// Wall and CPU time of the calling thread spent in calls to time(f), summed.
struct Stopwatch {
  double wall_s = 0.0, cpu_s = 0.0;
  template <class F>
  auto time(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = threadCpuSeconds();
    struct Add {
      Stopwatch& w;
      std::chrono::steady_clock::time_point t0;
      double c0;
      ~Add() {
        w.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        w.cpu_s += threadCpuSeconds() - c0;
      }
    } add{*this, t0, c0};
    return f();
  }
};

// ------------------------------------------------------------------------------------------------
// One sensor file, a chunk of rows at a time
// ------------------------------------------------------------------------------------------------

struct ImuChunk {
  std::vector<double> t;
  std::vector<Vec3> gyro, acc;
  std::vector<CsvFile::ColumnSink> sinks;
  std::size_t rows = 0;
};

struct JointChunk {
  std::vector<double> t;
  Eigen::MatrixXd q, qd, tau;
  std::vector<CsvFile::ColumnSink> sinks;
  std::size_t rows = 0;
};

/// Rows read so far and the first and last stamps [s].
struct StreamSpan {
  std::size_t rows = 0;
  double first_t = 0.0, last_t = 0.0;
  void add(const double* t, std::size_t n) {
    if (n == 0) return;
    if (rows == 0) first_t = t[0];
    last_t = t[n - 1];
    rows += n;
  }
};

class ImuFile {
 public:
  ImuFile(const fs::path& path, std::size_t chunk_rows) : csv_(CsvFile::openStream(path)), cols_(detail::imuColumns(csv_)), n_(chunk_rows) {}
  void init(ImuChunk& c) const {
    c.t.resize(n_);
    c.gyro.resize(n_);
    c.acc.resize(n_);
    c.sinks = detail::imuSinks(csv_, cols_, c.t.data(), c.gyro.data(), c.acc.data());
  }
  /// The next rows into c (0 at the end); stats of what was read.
  std::size_t read(ImuChunk& c) {
    c.rows = csv_.readRows(cols_.t, c.sinks, n_);
    if (c.rows > 0 && span_.rows == 0) detail::checkTimeUnit(c.t.data(), c.rows, csv_, cols_.t);  // the first chunk's steps
    span_.add(c.t.data(), c.rows);
    bytes_read_.store(csv_.bytesRead(), std::memory_order_relaxed);
    return c.rows;
  }
  /// Fraction of the file consumed (any thread).
  double progress() const {
    const std::size_t total = csv_.fileBytes();  // fixed at open
    return total > 0 ? std::min(1.0, static_cast<double>(bytes_read_.load(std::memory_order_relaxed)) / static_cast<double>(total))
                     : 0.0;
  }
  std::size_t rows() const { return span_.rows; }
  double firstTime() const { return span_.first_t; }
  double lastTime() const { return span_.last_t; }

 private:
  CsvFile csv_;
  detail::ImuColumns cols_;
  std::size_t n_;
  StreamSpan span_;
  std::atomic<std::size_t> bytes_read_{0};
};

class JointFile {
 public:
  JointFile(const fs::path& path, const RobotModel& robot, std::size_t chunk_rows)
      : csv_(CsvFile::openStream(path)), cols_(detail::jointColumns(csv_, robot)), nj_(robot.numJoints()), n_(chunk_rows) {}
  void init(JointChunk& c) const {
    const auto n = static_cast<Eigen::Index>(n_);
    c.t.resize(n_);
    c.q.resize(nj_, n);
    c.qd.resize(nj_, n);
    c.tau.setZero(nj_, n);  // stays zero without .tau columns
    c.sinks = detail::jointSinks(csv_, cols_, c.t.data(), c.q.data(), c.qd.data(), c.tau.data());
  }
  std::size_t read(JointChunk& c) {
    c.rows = csv_.readRows(cols_.t, c.sinks, n_);
    if (c.rows > 0 && span_.rows == 0) detail::checkTimeUnit(c.t.data(), c.rows, csv_, cols_.t);  // the first chunk's steps
    span_.add(c.t.data(), c.rows);
    return c.rows;
  }
  std::size_t rows() const { return span_.rows; }
  double firstTime() const { return span_.first_t; }
  double lastTime() const { return span_.last_t; }

 private:
  StreamSpan span_;
  CsvFile csv_;
  detail::JointColumns cols_;
  int nj_;
  std::size_t n_;
};

/// Chunks of one file passed from a reader (a background thread, or the consumer itself) to the
/// consumer, in file order, in a fixed set of chunks (no allocation after construction).
template <class File, class Chunk>
class ChunkPipe {
 public:
  ChunkPipe(File& file, std::size_t capacity, bool background) : file_(file), chunks_(capacity) {
    for (auto& c : chunks_) file_.init(c);
    for (auto& c : chunks_) free_.push_back(&c);
    ready_.reserve(capacity);
    if (background) {
      try {
        thread_ = std::thread([this] { produce(); });
      } catch (const std::system_error&) {
        // no thread to spare: the consumer reads its chunks itself
      }
    }
  }
  ~ChunkPipe() { stop(); }
  ChunkPipe(const ChunkPipe&) = delete;
  ChunkPipe& operator=(const ChunkPipe&) = delete;

  /// The next chunk in file order (kEnd at the file's end, kFailed after its error).
  detail::Fetch pop(Chunk*& out) {
    if (!thread_.joinable()) {  // read here
      if (end_) return error_ ? detail::Fetch::kFailed : detail::Fetch::kEnd;
      Chunk* c = free_.back();
      free_.pop_back();
      if (readInto(*c)) {
        out = c;
        return detail::Fetch::kRows;
      }
      free_.push_back(c);
      return error_ ? detail::Fetch::kFailed : detail::Fetch::kEnd;
    }
    std::unique_lock<std::mutex> lk(m_);
    cv_.wait(lk, [&] { return head_ < ready_.size() || end_; });
    if (head_ < ready_.size()) {
      out = ready_[head_++];
      if (head_ == ready_.size()) {
        ready_.clear();
        head_ = 0;
      }
      return detail::Fetch::kRows;
    }
    return error_ ? detail::Fetch::kFailed : detail::Fetch::kEnd;
  }
  /// Gives a chunk back for reuse.
  void release(Chunk* c) {
    {
      std::lock_guard<std::mutex> lk(m_);
      free_.push_back(c);
    }
    cv_.notify_all();
  }
  /// Reads the rest of the file, discarding it (the checks still run), then stops the reader.
  void drain() {
    Chunk* c = nullptr;
    while (pop(c) == detail::Fetch::kRows) release(c);
    stop();
  }
  /// The file's error, once pop() has returned kFailed (or after drain()).
  std::exception_ptr error() const {
    std::lock_guard<std::mutex> lk(m_);
    return error_;
  }
  Stopwatch timing() const {
    std::lock_guard<std::mutex> lk(m_);
    return watch_;
  }

 private:
  /// Reads the next rows into c; false at the end or at an error (recorded).
  bool readInto(Chunk& c) {
    try {
      Stopwatch w;
      const std::size_t rows = w.time([&] { return file_.read(c); });
      std::lock_guard<std::mutex> lk(m_);
      watch_.wall_s += w.wall_s;
      watch_.cpu_s += w.cpu_s;
      if (rows == 0) end_ = true;
      return rows > 0;
    } catch (...) {
      std::lock_guard<std::mutex> lk(m_);
      error_ = std::current_exception();
      end_ = true;
      return false;
    }
  }
  void produce() {
    for (;;) {
      Chunk* c = nullptr;
      {
        std::unique_lock<std::mutex> lk(m_);
        cv_.wait(lk, [&] { return !free_.empty() || stop_; });
        if (stop_) return;
        c = free_.back();
        free_.pop_back();
      }
      const bool got = readInto(*c);
      {
        std::lock_guard<std::mutex> lk(m_);
        if (got)
          ready_.push_back(c);
        else
          free_.push_back(c);
      }
      cv_.notify_all();
      if (!got) return;
    }
  }
  void stop() {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  File& file_;
  std::vector<Chunk> chunks_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::vector<Chunk*> free_;   ///< under m_
  std::vector<Chunk*> ready_;  ///< read, in file order from head_ (under m_)
  std::size_t head_ = 0;
  bool end_ = false;           ///< no more chunks will come (under m_)
  bool stop_ = false;
  std::exception_ptr error_;
  Stopwatch watch_;
  std::thread thread_;  ///< last: started after everything above exists
};

}  // namespace

namespace {

/// What both evaluation readers share: the file opened (its error kept), a chunk of rows parsed
/// at a time, the rows checked after the parse (quaternions, flags), and readDataset's order of
/// errors: a malformed row anywhere in the file before the first failed check.
class EvalFile {
 public:
  EvalFile(const fs::path& path, std::size_t chunk_rows) : path_(path), n_(chunk_rows) {
    if (n_ == 0) throw std::invalid_argument("evaluation reader: chunk_rows must be > 0");
  }
  /// Opens the file, or keeps its error; true when open.
  template <class OpenHeader>
  bool open(OpenHeader&& header) {
    try {
      watch_.time([&] {
        csv_.emplace(CsvFile::openStream(path_));
        header(*csv_);
      });
      return true;
    } catch (...) {
      error_ = std::current_exception();
      return false;
    }
  }
  const CsvFile& csv() const { return *csv_; }
  bool failed() const { return error_ || check_error_; }
  /// Parses the next rows and runs check(r) on each (r: the row in the chunk, `row0` + r in the
  /// file); the rows before a failed check stay usable. Returns the usable rows (0 at the end or
  /// at an error).
  template <class Check>
  std::size_t read(int t_col, const std::vector<CsvFile::ColumnSink>& sinks, Check&& check) {
    if (failed() || ended_) return 0;
    try {
      return watch_.time([&]() -> std::size_t {
        const std::size_t n = csv_->readRows(t_col, sinks, n_);
        if (n == 0) ended_ = true;
        row0_ = csv_->rows() - n;
        for (std::size_t r = 0; r < n; ++r) {
          try {
            check(r, row0_ + r);
          } catch (...) {
            check_error_ = std::current_exception();
            return r;
          }
        }
        return n;
      });
    } catch (...) {
      error_ = std::current_exception();
      return 0;
    }
  }
  /// Reads to the end (parsing only) and throws the file's first error.
  void finish(int t_col, const std::vector<CsvFile::ColumnSink>& sinks) {
    if (!error_ && !ended_) {
      try {
        watch_.time([&] {
          while (csv_->readRows(t_col, sinks, n_) > 0) {
          }
        });
      } catch (...) {
        error_ = std::current_exception();
      }
      ended_ = true;
    }
    if (error_) std::rethrow_exception(error_);
    if (check_error_) std::rethrow_exception(check_error_);
  }
  std::size_t chunkRows() const { return n_; }
  std::size_t rows() const { return csv_ ? csv_->rows() : 0; }
  FileTiming timing(const char* name) const { return {name, watch_.wall_s, watch_.cpu_s}; }

 private:
  fs::path path_;
  std::size_t n_;
  std::optional<CsvFile> csv_;
  std::exception_ptr error_, check_error_;
  bool ended_ = false;
  std::size_t row0_ = 0;
  Stopwatch watch_;
};

}  // namespace

namespace {

/// feet.csv for a SensorStream: a chunk of rows at a time on the calling thread, held onto the
/// samples (detail::FeetHold); its errors kept for finish().
struct FeetFeed {
  EvalFile file;
  detail::FeetColumns cols;
  int nl = 0;
  std::vector<double> t, force, contact;
  std::vector<CsvFile::ColumnSink> sinks;
  std::size_t rows = 0, k = 0;
  detail::FeetHold hold;
  FeetFeed(const fs::path& path, const RobotModel& robot, std::size_t chunk_rows) : file(path, chunk_rows), nl(robot.numLegs()) {
    if (!file.open([&](const CsvFile& csv) { cols = detail::feetColumns(csv, robot); })) return;
    const auto n = chunk_rows * static_cast<std::size_t>(nl);
    t.resize(chunk_rows);
    force.resize(n);
    contact.resize(n);
    sinks = detail::feetSinks(file.csv(), cols, t.data(), force.data(), contact.data());
    hold.init(nl, cols.hasForce(), cols.hasContact());
  }
  /// Row k of the chunk available (false at the end or at an error).
  bool peek() {
    if (k < rows) return true;
    if (sinks.empty()) return false;
    k = 0;
    const auto nlu = static_cast<std::size_t>(nl);
    rows = file.read(cols.t, sinks, [&](std::size_t r, std::size_t row) {
      if (cols.hasContact())
        for (std::size_t l = 0; l < nlu; ++l)
          contact[r * nlu + l] = detail::flagValue(file.csv(), row, cols.contact[l], contact[r * nlu + l]);
    });
    return rows > 0;
  }
  /// The latest row at or before s.t into s.
  void fill(legged::LeggedSample& s) {
    const auto nlu = static_cast<std::size_t>(nl);
    while (peek() && t[k] <= s.t) {
      hold.take(t[k], force.data() + k * nlu, contact.data() + k * nlu);
      ++k;
    }
    hold.fill(s);
  }
  void finish() { file.finish(cols.t, sinks); }
};

}  // namespace

// ------------------------------------------------------------------------------------------------
// readDatasetHead
// ------------------------------------------------------------------------------------------------

DatasetHead readDatasetHead(const fs::path& dir) {
  DatasetHead h;
  Dataset ds;
  detail::readHead(ds, dir);
  h.dir = ds.dir;
  h.meta = std::move(ds.meta);
  h.robot = std::move(ds.robot);
  h.has_groundtruth = fs::exists(dir / "groundtruth.csv");
  h.has_contacts = fs::exists(dir / "contacts.csv");
  h.has_feet = fs::exists(dir / "feet.csv");
  try {  // a bad header is reported by SensorStream, in readDataset's order
    const CsvFile csv = CsvFile::openStream(dir / "joints.csv");
    h.joints_have_tau = detail::jointColumns(csv, *h.robot).has_tau;
  } catch (...) {
  }
  if (h.has_feet) {
    try {
      const CsvFile csv = CsvFile::openStream(dir / "feet.csv");
      const detail::FeetColumns fc = detail::feetColumns(csv, *h.robot);
      h.feet_have_force = fc.hasForce();
      h.feet_have_contact = fc.hasContact();
    } catch (...) {
      h.feet_error = std::current_exception();
    }
  }
  return h;
}

// ------------------------------------------------------------------------------------------------
// SensorStream
// ------------------------------------------------------------------------------------------------

struct SensorStream::Impl {
  using ImuPipe = ChunkPipe<ImuFile, ImuChunk>;
  using JointPipe = ChunkPipe<JointFile, JointChunk>;

  /// The playback's source: chunks from the two pipes.
  struct Source {
    Impl& s;
    ImuChunk* imu = nullptr;
    JointChunk* held[2] = {nullptr, nullptr};  ///< oldest first
    detail::Fetch nextImu(detail::ImuRows& r) {
      if (imu) s.imu_pipe->release(imu);
      imu = nullptr;
      const detail::Fetch f = s.imu_pipe->pop(imu);
      if (f == detail::Fetch::kRows) r = {imu->t.data(), imu->gyro.data(), imu->acc.data(), imu->rows};
      return f;
    }
    detail::Fetch nextJoints(detail::JointRows& r) {
      JointChunk* c = nullptr;
      const detail::Fetch f = s.joint_pipe->pop(c);
      if (f != detail::Fetch::kRows) return f;
      (held[0] ? held[1] : held[0]) = c;
      r = {c->t.data(), c->q.data(), c->qd.data(), c->tau.data(), c->rows};
      return f;
    }
    void releaseJoints() {
      if (held[0]) s.joint_pipe->release(held[0]);
      held[0] = held[1];
      held[1] = nullptr;
    }
  };

  std::optional<ImuFile> imu_file;
  std::optional<JointFile> joint_file;
  std::unique_ptr<ImuPipe> imu_pipe;
  std::unique_ptr<JointPipe> joint_pipe;
  Source source{*this};
  std::optional<detail::PlaybackCore<Source>> core;
  std::unique_ptr<FeetFeed> feet;  ///< feet.csv when read
  bool finished = false;
};

SensorStream::SensorStream(const DatasetHead& head, const StreamOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.chunk_rows == 0 || options.chunks_ahead == 0)
    throw std::invalid_argument("SensorStream: chunk_rows and chunks_ahead must be > 0");
  Impl& s = *impl_;
  s.imu_file.emplace(head.dir / "imu.csv", options.chunk_rows);
  try {
    s.joint_file.emplace(head.dir / "joints.csv", *head.robot, options.chunk_rows);
  } catch (...) {
    // readDataset reads imu.csv whole before joints.csv: its first error comes first.
    ImuChunk c;
    s.imu_file->init(c);
    while (s.imu_file->read(c) > 0) {
    }
    throw;
  }
  // The playback holds one IMU chunk and up to two joint chunks.
  s.imu_pipe = std::make_unique<Impl::ImuPipe>(*s.imu_file, options.chunks_ahead + 1, options.background);
  s.joint_pipe = std::make_unique<Impl::JointPipe>(*s.joint_file, options.chunks_ahead + 2, options.background);
  s.core.emplace(s.source, head.robot->numJoints());
  if (options.read_feet && fs::exists(head.dir / "feet.csv"))
    s.feet = std::make_unique<FeetFeed>(head.dir / "feet.csv", *head.robot, options.chunk_rows);
}

SensorStream::~SensorStream() {
  // The pipes stop their readers before the files go.
  impl_->core.reset();
  impl_->imu_pipe.reset();
  impl_->joint_pipe.reset();
}

bool SensorStream::next(legged::LeggedSample& sample) {
  if (impl_->finished || !impl_->core->next(sample)) return false;
  if (impl_->feet) impl_->feet->fill(sample);
  return true;
}

double SensorStream::progress() const { return impl_->imu_file->progress(); }

void SensorStream::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  s.finished = true;
  // Both files to their ends (the readers run on meanwhile), then their errors in file order.
  s.source.releaseJoints();
  s.source.releaseJoints();
  if (s.source.imu) s.imu_pipe->release(s.source.imu);
  s.source.imu = nullptr;
  s.imu_pipe->drain();
  s.joint_pipe->drain();
  if (const auto e = s.imu_pipe->error()) std::rethrow_exception(e);
  if (const auto e = s.joint_pipe->error()) std::rethrow_exception(e);
  if (s.feet) s.feet->finish();
}

std::size_t SensorStream::imuRows() const { return impl_->imu_file->rows(); }
double SensorStream::imuFirstTime() const { return impl_->imu_file->firstTime(); }
double SensorStream::imuLastTime() const { return impl_->imu_file->lastTime(); }
std::size_t SensorStream::jointRows() const { return impl_->joint_file->rows(); }
double SensorStream::jointFirstTime() const { return impl_->joint_file->firstTime(); }
double SensorStream::jointLastTime() const { return impl_->joint_file->lastTime(); }

std::vector<FileTiming> SensorStream::timings() const {
  const Stopwatch a = impl_->imu_pipe->timing(), b = impl_->joint_pipe->timing();
  return {{"imu.csv", a.wall_s, a.cpu_s}, {"joints.csv", b.wall_s, b.cpu_s}};
}

// ------------------------------------------------------------------------------------------------
// GroundTruthReader, ContactTruthReader
// ------------------------------------------------------------------------------------------------


struct GroundTruthReader::Impl {
  EvalFile file;
  detail::GroundTruthColumns cols;
  std::vector<double> t;
  std::vector<Vec3> p, v;
  std::vector<Quat> q;
  std::vector<CsvFile::ColumnSink> sinks;
  std::size_t rows = 0, k = 0;
  Impl(const fs::path& path, std::size_t n) : file(path, n) {}
};

GroundTruthReader::GroundTruthReader(const DatasetHead& head, std::size_t chunk_rows)
    : impl_(std::make_unique<Impl>(head.dir / "groundtruth.csv", chunk_rows)) {
  Impl& s = *impl_;
  if (!s.file.open([&](const CsvFile& csv) { s.cols = detail::groundTruthColumns(csv); })) return;
  s.t.resize(chunk_rows);
  s.p.resize(chunk_rows);
  s.q.resize(chunk_rows);
  if (s.cols.hasVelocity()) s.v.resize(chunk_rows);
  s.sinks = detail::groundTruthSinks(s.file.csv(), s.cols, s.t.data(), s.p.data(), s.q.data(), s.v.data());
}

GroundTruthReader::~GroundTruthReader() = default;

bool GroundTruthReader::hasVelocity() const { return impl_->cols.hasVelocity(); }

bool GroundTruthReader::next(GroundTruthSample& out) {
  Impl& s = *impl_;
  if (s.k == s.rows) {
    s.k = 0;
    s.rows = s.sinks.empty() ? 0 : s.file.read(s.cols.t, s.sinks, [&](std::size_t r, std::size_t row) {
      detail::checkQuaternion(s.file.csv(), row, s.cols.q[0], s.q[r]);
    });
    if (s.rows == 0) return false;
  }
  out.t = s.t[s.k];
  out.p_w_b = s.p[s.k];
  out.q_w_b = s.q[s.k];
  out.v_w_b = s.cols.hasVelocity() ? s.v[s.k] : Vec3::Zero();
  ++s.k;
  return true;
}

void GroundTruthReader::finish() { impl_->file.finish(impl_->cols.t, impl_->sinks); }
std::size_t GroundTruthReader::rows() const { return impl_->file.rows(); }
FileTiming GroundTruthReader::timing() const { return impl_->file.timing("groundtruth.csv"); }

struct ContactTruthReader::Impl {
  EvalFile file;
  detail::ContactColumns cols;
  std::vector<std::string> feet;
  std::vector<double> t, flags, force;
  std::vector<std::uint8_t> contact;  ///< legs per row
  std::vector<CsvFile::ColumnSink> sinks;
  std::size_t rows = 0, k = 0;
  Impl(const fs::path& path, std::size_t n) : file(path, n) {}
};

ContactTruthReader::ContactTruthReader(const DatasetHead& head, std::size_t chunk_rows)
    : impl_(std::make_unique<Impl>(head.dir / "contacts.csv", chunk_rows)) {
  Impl& s = *impl_;
  for (const auto& leg : head.robot->legs()) s.feet.push_back(leg.name);
  if (!s.file.open([&](const CsvFile& csv) { s.cols = detail::contactColumns(csv, *head.robot); })) return;
  const std::size_t nl = s.feet.size();
  s.t.resize(chunk_rows);
  s.flags.resize(chunk_rows * nl);
  s.force.resize(chunk_rows * 3 * nl);
  s.contact.resize(chunk_rows * nl);
  s.sinks = detail::contactSinks(s.file.csv(), s.cols, s.t.data(), s.flags.data(), s.force.data());
}

ContactTruthReader::~ContactTruthReader() = default;

const std::vector<std::string>& ContactTruthReader::feet() const { return impl_->feet; }

bool ContactTruthReader::next(ContactTruthSample& out) {
  Impl& s = *impl_;
  const std::size_t nl = s.feet.size();
  if (s.k == s.rows) {
    s.k = 0;
    s.rows = s.sinks.empty() ? 0 : s.file.read(s.cols.t, s.sinks, [&](std::size_t r, std::size_t row) {
      for (std::size_t l = 0; l < nl; ++l)
        s.contact[r * nl + l] = detail::flagValue(s.file.csv(), row, s.cols.cols[l][0], s.flags[r * nl + l]);
    });
    if (s.rows == 0) return false;
  }
  out.t = s.t[s.k];
  out.contact = s.contact.data() + s.k * nl;
  ++s.k;
  return true;
}

void ContactTruthReader::finish() { impl_->file.finish(impl_->cols.t, impl_->sinks); }
FileTiming ContactTruthReader::timing() const { return impl_->file.timing("contacts.csv"); }

// ------------------------------------------------------------------------------------------------
// In-memory sources
// ------------------------------------------------------------------------------------------------

bool GroundTruthStreamSource::next(GroundTruthSample& s) {
  if (k_ >= gt_.size()) return false;
  s.t = gt_.t[k_];
  s.p_w_b = gt_.p_w_b[k_];
  s.q_w_b = gt_.q_w_b[k_];
  s.v_w_b = gt_.hasVelocity() ? gt_.v_w_b[k_] : Vec3::Zero();
  ++k_;
  return true;
}

ContactStreamSource::ContactStreamSource(const ContactStream& c) : c_(c) {}

bool ContactStreamSource::next(ContactTruthSample& s) {
  if (k_ >= c_.size()) return false;
  s.t = c_.t[k_];
  s.contact = c_.contact.data() + k_ * static_cast<std::size_t>(c_.contact.rows());
  ++k_;
  return true;
}

}  // namespace proprio::data
