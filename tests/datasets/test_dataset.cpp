// Dataset round trips, deterministic output, atomic writes, summary and playback.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <optional>
#include <thread>

#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "proprio/datasets/io.hpp"
#include "alloc_counter.hpp"
#include "test_util.hpp"

using namespace proprio;
using namespace proprio::data;
using namespace proprio::test;

namespace {

void expectBitEqual(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(bitEqual(a[i], b[i])) << i;
}

void expectBitEqual(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(bitEqual(a[i][c], b[i][c])) << i;
}

void expectBitEqual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())), 0);
}

/// The sensor streams (imu, joints) of two datasets, bit for bit.
void expectSameSensors(const Dataset& a, const Dataset& b) {
  expectBitEqual(a.imu.t, b.imu.t);
  expectBitEqual(a.imu.gyro, b.imu.gyro);
  expectBitEqual(a.imu.acc, b.imu.acc);
  expectBitEqual(a.joints.t, b.joints.t);
  expectBitEqual(a.joints.q, b.joints.q);
  expectBitEqual(a.joints.qd, b.joints.qd);
  expectBitEqual(a.joints.tau, b.joints.tau);
}

/// The first n quaternions of a and b, bit for bit.
void expectSameQuaternions(const std::vector<Quat>& a, const std::vector<Quat>& b, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k)
    EXPECT_EQ(std::memcmp(a[k].coeffs().data(), b[k].coeffs().data(), 4 * sizeof(double)), 0);
}

const char* kFiles[] = {"meta.yaml", "imu.csv", "joints.csv", "groundtruth.csv", "contacts.csv"};

/// A size the compiler cannot fold (keeps test allocations from being elided).
int ds_size_hint() {
  static volatile int n = 1000;
  return n;
}

}  // namespace

TEST(Dataset, RoundTripIsBitIdentical) {
  const Dataset ds = smallDataset();
  const fs::path dir = tempDir("roundtrip");
  writeDataset(ds, dir);
  const Dataset back = readDataset(dir);

  EXPECT_EQ(back.meta.format_version, 1);
  EXPECT_EQ(back.meta.robot, "hyq");
  EXPECT_EQ(back.meta.imu_name, ds.meta.imu_name);
  // R_b_imu is stored as a quaternion: equal to rounding on the first trip ...
  EXPECT_LT((back.meta.R_b_imu - ds.meta.R_b_imu).cwiseAbs().maxCoeff(), 4.5e-16);
  EXPECT_NEAR(back.meta.R_b_imu.determinant(), 1.0, 1e-15);
  // ... and bit-identical from then on.
  const fs::path dir2 = tempDir("roundtrip2");
  writeDataset(back, dir2);
  EXPECT_TRUE(readDataset(dir2).meta.R_b_imu == back.meta.R_b_imu);
  EXPECT_TRUE(back.meta.p_b_imu == ds.meta.p_b_imu);
  EXPECT_EQ(back.meta.terrain, "mixed");
  ASSERT_EQ(back.meta.segments.size(), 2u);
  EXPECT_EQ(back.meta.segments[1].t_begin, 0.03);
  EXPECT_EQ(back.meta.segments[1].label, "soft");
  EXPECT_EQ(back.meta.description, ds.meta.description);
  EXPECT_EQ(back.meta.source, ds.meta.source);

  expectSameSensors(back, ds);
  ASSERT_TRUE(back.groundtruth.has_value());
  expectBitEqual(back.groundtruth->t, ds.groundtruth->t);
  expectBitEqual(back.groundtruth->p_w_b, ds.groundtruth->p_w_b);
  expectBitEqual(back.groundtruth->v_w_b, ds.groundtruth->v_w_b);
  expectSameQuaternions(back.groundtruth->q_w_b, ds.groundtruth->q_w_b, ds.groundtruth->size());
  ASSERT_TRUE(back.contacts.has_value());
  EXPECT_EQ(back.contacts->feet, ds.contacts->feet);
  expectBitEqual(back.contacts->t, ds.contacts->t);
  EXPECT_TRUE(back.contacts->contact == ds.contacts->contact);
  expectBitEqual(back.contacts->force_w, ds.contacts->force_w);
}

TEST(Dataset, ExtremeNumbersRoundTrip) {
  Dataset ds = smallDataset(5, 5);
  const double specials[] = {5e-324, -2.2250738585072014e-308, 1.7976931348623157e308, -0.0, 0.1, 1.0 / 3.0, -1e-300, 123456789.12345679};
  for (std::size_t i = 0; i < 5; ++i) ds.imu.gyro[i] = Vec3(specials[i], specials[i + 1], specials[i + 2]);
  const fs::path dir = tempDir("extreme");
  writeDataset(ds, dir);
  const Dataset back = readDataset(dir);
  expectBitEqual(back.imu.gyro, ds.imu.gyro);
  EXPECT_TRUE(std::signbit(back.imu.gyro[3].x()));  // -0 survives
}

TEST(Dataset, RewriteIsByteIdentical) {
  const Dataset ds = smallDataset();
  const fs::path a = tempDir("rewrite_a"), b = tempDir("rewrite_b"), c = tempDir("rewrite_c");
  writeDataset(ds, a);
  writeDataset(ds, b);               // the same dataset twice
  writeDataset(readDataset(a), c);   // what was read, written again
  for (const char* f : kFiles) {
    SCOPED_TRACE(f);
    const std::string ta = slurp(a / f);
    EXPECT_FALSE(ta.empty());
    EXPECT_EQ(ta, slurp(b / f));
    EXPECT_EQ(ta, slurp(c / f));
  }
}

TEST(Dataset, JointColumnsInAnyOrderAreStoredInModelOrder) {
  const Dataset ds = smallDataset();
  const fs::path dir = tempDir("column_order");
  writeDataset(ds, dir);
  // Reverse the column order of joints.csv (t becomes the last column).
  auto lines = splitLines(slurp(dir / "joints.csv"));
  for (auto& l : lines) {
    auto f = splitFields(l);
    std::reverse(f.begin(), f.end());
    l = joinFields(f);
  }
  spit(dir / "joints.csv", joinLines(lines));
  const Dataset back = readDataset(dir);
  expectBitEqual(back.joints.t, ds.joints.t);
  expectBitEqual(back.joints.q, ds.joints.q);
  expectBitEqual(back.joints.tau, ds.joints.tau);
}

TEST(Dataset, OptionalFilesMayBeAbsent) {
  Dataset ds = smallDataset();
  ds.groundtruth.reset();
  ds.contacts.reset();
  const fs::path dir = tempDir("optional");
  writeDataset(ds, dir);
  EXPECT_FALSE(fs::exists(dir / "groundtruth.csv"));
  const Dataset back = readDataset(dir);
  EXPECT_FALSE(back.groundtruth.has_value());
  EXPECT_FALSE(back.contacts.has_value());
}

TEST(Dataset, GroundTruthWithoutVelocity) {
  Dataset ds = smallDataset();
  ds.groundtruth->v_w_b.clear();
  const fs::path dir = tempDir("gt_novel");
  writeDataset(ds, dir);
  EXPECT_EQ(splitLines(slurp(dir / "groundtruth.csv"))[0], "t,px,py,pz,qw,qx,qy,qz");
  EXPECT_FALSE(readDataset(dir).groundtruth->hasVelocity());
}

TEST(Dataset, WriteReplacesAtomicallyAndFailureKeepsOldFolder) {
  const fs::path dir = tempDir("atomic");
  writeDataset(smallDataset(40, 18, 1), dir);
  const std::string before = slurp(dir / "imu.csv");
  Dataset bad = smallDataset(40, 18, 2);
  bad.joints.tau(3, 7) = std::numeric_limits<double>::infinity();
  try {
    writeDataset(bad, dir);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kNonFinite);
    EXPECT_EQ(e.file(), (dir / "joints.csv").string());
    EXPECT_EQ(e.line(), 9);  // header + rows 0..7
  }
  EXPECT_EQ(slurp(dir / "imu.csv"), before);
  // No staging folders left beside the target.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    if (e.path().filename().string().find("atomic") != std::string::npos) ++entries;
  EXPECT_EQ(entries, 1);
  // A good dataset replaces the folder.
  writeDataset(smallDataset(40, 18, 3), dir);
  EXPECT_NE(slurp(dir / "imu.csv"), before);
}

TEST(Dataset, RobotConfigRelativeToDataset) {
  // A dataset naming its robot by a config inside the folder; the writer copies it along.
  const fs::path src = tempDir("robot_config_src");
  fs::create_directories(src / "robot");
  fs::copy_file(shippedRobotsDir() / "hyq" / "robot.yaml", src / "robot" / "robot.yaml");
  fs::copy_file(shippedRobotsDir() / "hyq" / "hyq.urdf", src / "robot" / "hyq.urdf");
  Dataset ds = smallDataset();
  ds.meta.robot_config = "robot/robot.yaml";
  ds.dir = src;
  const fs::path dir = tempDir("robot_config_dst");
  writeDataset(ds, dir);
  EXPECT_TRUE(fs::exists(dir / "robot" / "hyq.urdf"));
  const Dataset back = readDataset(dir);
  EXPECT_EQ(back.meta.robot_config, "robot/robot.yaml");
  EXPECT_EQ(back.robot->numJoints(), 12);
  expectBitEqual(back.joints.q, ds.joints.q);
}

TEST(Dataset, TerrainAtFollowsSegments) {
  const Dataset ds = smallDataset();
  EXPECT_EQ(terrainAt(ds.meta, 0.01), "rigid");
  EXPECT_EQ(terrainAt(ds.meta, 0.03), "soft");
  EXPECT_EQ(terrainAt(ds.meta, 0.5), "mixed");
}

TEST(Summary, RatesSpansAndGaps) {
  Dataset ds = smallDataset(100, 40);
  // Drop IMU samples 50..59: one gap from t[49] to t[60].
  ds.imu.t.erase(ds.imu.t.begin() + 50, ds.imu.t.begin() + 60);
  ds.imu.gyro.erase(ds.imu.gyro.begin() + 50, ds.imu.gyro.begin() + 60);
  ds.imu.acc.erase(ds.imu.acc.begin() + 50, ds.imu.acc.begin() + 60);
  const DatasetSummary s = summarize(ds);
  ASSERT_EQ(s.streams.size(), 4u);
  const StreamSummary& imu = s.streams[0];
  EXPECT_EQ(imu.file, "imu.csv");
  EXPECT_EQ(imu.rows, 90u);
  EXPECT_EQ(imu.columns.size(), 7u);
  EXPECT_NEAR(imu.rate_hz, 1000.0, 1e-6);
  EXPECT_NEAR(imu.max_dt, 0.011, 1e-12);
  ASSERT_EQ(imu.gaps.size(), 1u);
  EXPECT_DOUBLE_EQ(imu.gaps[0].first, 0.0123 + 0.049);
  EXPECT_DOUBLE_EQ(imu.gaps[0].second, 0.0123 + 0.060);
  const StreamSummary& joints = s.streams[1];
  EXPECT_EQ(joints.columns.size(), 37u);
  EXPECT_NEAR(joints.rate_hz, 500.0, 1e-6);
  EXPECT_TRUE(joints.gaps.empty());
  EXPECT_EQ(s.streams[2].columns.size(), 11u);
  EXPECT_EQ(s.streams[3].columns.size(), 17u);
  // Common span: later start (joints, 0.015) to earlier end (joints: 0.015 + 39 * 0.002 = 0.093).
  EXPECT_DOUBLE_EQ(s.t_begin, 0.0150);
  EXPECT_DOUBLE_EQ(s.t_end, 0.0150 + 0.002 * 39);
}

TEST(Playback, InterpolatesJointsAtImuTimes) {
  Dataset ds = smallDataset(60, 20);
  // Joint signals linear in time, so interpolation must reproduce them at any IMU time.
  const int nj = ds.robot->numJoints();
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(ds.joints.size()); ++k) {
    const double t = ds.joints.t[static_cast<std::size_t>(k)];
    for (int j = 0; j < nj; ++j) {
      ds.joints.q(j, k) = 0.1 * j - 2.0 * t;
      ds.joints.qd(j, k) = -0.5 * j + 30.0 * t;
      ds.joints.tau(j, k) = 10.0 + j * t;
    }
  }
  SensorPlayback pb(ds);
  // IMU from 0.0123 (1 kHz, 60 samples: last 0.0713); joints 0.0150 .. 0.0530.
  // IMU samples inside [0.0150, 0.0530]: k = 3 (0.0153) .. 40 (0.0523) -> 38 frames.
  EXPECT_EQ(pb.size(), 38u);
  legged::LeggedSample f;
  std::size_t count = 0;
  double max_err = 0.0;
  while (pb.next(f)) {
    const std::size_t k = pb.imuIndex() - 1;
    EXPECT_EQ(f.t, ds.imu.t[k]);
    EXPECT_TRUE(f.gyro == ds.imu.gyro[k]);
    EXPECT_TRUE(f.acc == ds.imu.acc[k]);
    ASSERT_EQ(f.q.size(), nj);
    for (int j = 0; j < nj; ++j) {
      max_err = std::max(max_err, std::abs(f.q[j] - (0.1 * j - 2.0 * f.t)));
      max_err = std::max(max_err, std::abs(f.qd[j] - (-0.5 * j + 30.0 * f.t)));
      max_err = std::max(max_err, std::abs(f.tau[j] - (10.0 + j * f.t)));
    }
    ++count;
  }
  EXPECT_EQ(count, 38u);
  EXPECT_LT(max_err, 1e-12);
  EXPECT_FALSE(pb.next(f));

  // A non-linear signal: the frame at IMU k = 10 (t = 0.0223) lies between joint samples 3
  // (0.0210) and 4 (0.0230) with weight 0.65 on sample 4.
  Dataset ds2 = smallDataset(60, 20);
  SensorPlayback pb2(ds2);
  legged::LeggedSample g;
  while (pb2.next(g) && pb2.imuIndex() - 1 < 10) {
  }
  EXPECT_NEAR(g.t, 0.0223, 1e-15);
  for (int j = 0; j < nj; ++j) {
    EXPECT_NEAR(g.q[j], 0.35 * ds2.joints.q(j, 3) + 0.65 * ds2.joints.q(j, 4), 1e-12);
    EXPECT_NEAR(g.tau[j], 0.35 * ds2.joints.tau(j, 3) + 0.65 * ds2.joints.tau(j, 4), 1e-10);
  }
}

TEST(Playback, NextDoesNotAllocate) {
  // The counter works: a std::vector and (outside ASan) an Eigen vector allocation are seen.
  {
    startCountingAllocations();
    std::vector<double> v(static_cast<std::size_t>(ds_size_hint()));
    Eigen::VectorXd e = Eigen::VectorXd::Constant(ds_size_hint(), 1.0);
    const long seen = stopCountingAllocations();
    EXPECT_GE(seen, countsMalloc() ? 2 : 1);
    EXPECT_EQ(v.size() + static_cast<std::size_t>(e.size()), 2u * static_cast<std::size_t>(ds_size_hint()));
  }
  const Dataset ds = smallDataset(400, 150);
  SensorPlayback pb(ds);
  legged::LeggedSample f(ds.robot->numJoints());  // sized once: the playback only overwrites it
  double sum = 0.0;
  startCountingAllocations();
  std::size_t n = 0;
  while (pb.next(f)) {
    sum += f.q.sum() + f.tau[0];
    ++n;
  }
  const long allocations = stopCountingAllocations();
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(n, 250u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Playback, NoOverlapGivesNoFrames) {
  Dataset ds = smallDataset(10, 5);
  for (auto& t : ds.joints.t) t += 10.0;
  SensorPlayback pb(ds);
  legged::LeggedSample f;
  EXPECT_EQ(pb.size(), 0u);
  EXPECT_FALSE(pb.next(f));
}

namespace {

/// Sets field `index` of 1-based line `line` of a CSV file to `text`.
void setField(const fs::path& p, std::size_t line, std::size_t index, const std::string& text) {
  auto lines = splitLines(slurp(p));
  auto f = splitFields(lines.at(line - 1));
  f.at(index) = text;
  lines[line - 1] = joinFields(f);
  spit(p, joinLines(lines));
}

/// readDataset's error for `dir`, or nullopt.
std::optional<InputError> readError(const fs::path& dir, int threads) {
  try {
    readDataset(dir, threads);
  } catch (const InputError& e) {
    return e;
  }
  return std::nullopt;
}

void expectSameError(const std::optional<InputError>& a, const std::optional<InputError>& b) {
  ASSERT_TRUE(a.has_value());
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(a->kind(), b->kind());
  EXPECT_EQ(a->file(), b->file());
  EXPECT_EQ(a->line(), b->line());
  EXPECT_EQ(a->column(), b->column());
  EXPECT_STREQ(a->what(), b->what());
}

void expectSameDataset(const Dataset& a, const Dataset& b) {
  expectSameSensors(a, b);
  ASSERT_EQ(a.groundtruth.has_value(), b.groundtruth.has_value());
  expectBitEqual(a.groundtruth->t, b.groundtruth->t);
  expectBitEqual(a.groundtruth->p_w_b, b.groundtruth->p_w_b);
  expectSameQuaternions(a.groundtruth->q_w_b, b.groundtruth->q_w_b, a.groundtruth->size());
  ASSERT_EQ(a.contacts.has_value(), b.contacts.has_value());
  EXPECT_TRUE(a.contacts->contact == b.contacts->contact);
  expectBitEqual(a.contacts->force_w, b.contacts->force_w);
}

/// A dataset whose imu.csv and joints.csv exceed the parser's 1 MB blocks (several threads).
const fs::path& largeDatasetDir() {
  static const fs::path dir = [] {
    const fs::path d = tempDir("large");
    writeDataset(smallDataset(20000, 12000, 9), d);
    return d;
  }();
  return dir;
}

}  // namespace

TEST(Dataset, ThreadCountChangesNothing) {
  const fs::path dir = largeDatasetDir();
  ASSERT_GT(fs::file_size(dir / "joints.csv"), std::uintmax_t{4} << 20);
  const Dataset one = readDataset(dir, 1);
  EXPECT_EQ(one.joints.size(), 12000u);
  for (int threads : {2, 3, 4}) {
    SCOPED_TRACE(threads);
    expectSameDataset(one, readDataset(dir, threads));
  }
}

TEST(Dataset, ThreadedReadReportsTheSameFirstError) {
  // Defects at the line where the second of two blocks starts (the boundary's time check), just
  // before it, and late in the file: every thread count reports what one thread reports.
  const fs::path good = largeDatasetDir();
  const std::string text = slurp(good / "joints.csv");
  const std::size_t data_begin = text.find('\n') + 1;
  const std::size_t mid = text.find('\n', data_begin + (text.size() - data_begin) / 2) + 1;  // block 2's first line
  const std::size_t before = text.rfind('\n', mid - 2) + 1;                                 // block 1's last line
  const auto lineNo = [&](std::size_t off) { return 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(off), '\n'); };
  struct Edit {
    std::string name;
    std::size_t line_start;
    std::string replace_first_field_by;  // "" = keep
    bool truncate = false;
  };
  const std::string prev_t = text.substr(before, text.find(',', before) - before);
  const std::vector<Edit> edits = {
      {"boundary_time_repeat", mid, prev_t},
      {"boundary_time_back", mid, "0"},
      {"boundary_bad_number", mid, "x"},
      {"last_of_block1_truncated", before, "", true},
      {"late_bad_number", text.rfind('\n', text.size() - 2) + 1, "1e999"},
  };
  for (const auto& e : edits) {
    SCOPED_TRACE(e.name);
    const fs::path dir = tempDir("threaded_error_" + e.name);
    fs::create_directories(dir);
    for (const auto& f : fs::directory_iterator(good)) fs::copy_file(f.path(), dir / f.path().filename());
    std::string t = text;
    const std::size_t comma = t.find(',', e.line_start);
    if (e.truncate)
      t.erase(comma, t.find('\n', e.line_start) - comma);
    else
      t.replace(e.line_start, comma - e.line_start, e.replace_first_field_by);
    spit(dir / "joints.csv", t);
    const auto one = readError(dir, 1);
    ASSERT_TRUE(one.has_value());
    EXPECT_EQ(one->line(), lineNo(e.line_start)) << one->what();
    for (int threads : {2, 3, 4}) expectSameError(one, readError(dir, threads));
  }
}

namespace {

/// Every frame of a playback, flattened (t, gyro, acc, q, qd, tau per frame).
template <class Source>
std::vector<double> framesOf(Source& source) {
  std::vector<double> out;
  legged::LeggedSample f;
  while (source.next(f)) {
    out.push_back(f.t);
    for (int i = 0; i < 3; ++i) out.insert(out.end(), {f.gyro[i], f.acc[i]});
    for (Eigen::Index j = 0; j < f.q.size(); ++j) out.insert(out.end(), {f.q[j], f.qd[j], f.tau[j]});
  }
  return out;
}

std::vector<double> playbackFrames(const Dataset& ds) {
  SensorPlayback pb(ds);
  return framesOf(pb);
}

std::vector<double> streamedFrames(const fs::path& dir, const StreamOptions& o) {
  SensorStream s(readDatasetHead(dir), o);
  std::vector<double> out = framesOf(s);
  s.finish();
  return out;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// A copy of the large dataset with one field changed.
fs::path brokenCopy(const std::string& name, const char* file, std::size_t line, std::size_t field, const std::string& text) {
  const fs::path dir = tempDir(name);
  fs::create_directories(dir);
  for (const auto& f : fs::directory_iterator(largeDatasetDir())) fs::copy_file(f.path(), dir / f.path().filename());
  setField(dir / file, line, field, text);
  return dir;
}

/// streamWholeDataset's error for `dir`, or nullopt.
std::optional<InputError> streamError(const fs::path& dir, const StreamOptions& o = {}) {
  try {
    streamWholeDataset(dir, o);
  } catch (const InputError& e) {
    return e;
  }
  return std::nullopt;
}

std::size_t headerIndex(const fs::path& p, const std::string& column) {
  const auto f = splitFields(splitLines(slurp(p)).at(0));
  return static_cast<std::size_t>(std::find(f.begin(), f.end(), column) - f.begin());
}

}  // namespace

TEST(Stream, GivesThePlaybackFramesBitForBit) {
  // imu.csv and joints.csv read a chunk at a time (on background threads or not): the frames of
  // SensorPlayback on the dataset in memory, bit for bit, whatever the chunks; also when the
  // streams start and end at different times (the small dataset's joints span inside the IMU's).
  const fs::path small = tempDir("stream_small");
  writeDataset(smallDataset(60, 20), small);
  for (const fs::path& dir : {largeDatasetDir(), small}) {
    SCOPED_TRACE(dir.filename().string());
    const Dataset ds = readDataset(dir, 1);
    const std::vector<double> want = playbackFrames(ds);
    ASSERT_EQ(want.size(), SensorPlayback(ds).size() * (1 + 6 + 3 * static_cast<std::size_t>(ds.robot->numJoints())));
    ASSERT_GT(want.size(), 1000u);
    for (const StreamOptions& o :
         {StreamOptions{}, StreamOptions{1, 1, true}, StreamOptions{7, 2, false}, StreamOptions{4096, 4, false}}) {
      SCOPED_TRACE(std::to_string(o.chunk_rows) + (o.background ? " rows, background" : " rows"));
      EXPECT_TRUE(sameBits(streamedFrames(dir, o), want));
    }
  }
  // The IMU summary of a stream after finish().
  const Dataset ds = readDataset(largeDatasetDir(), 1);
  SensorStream s(readDatasetHead(largeDatasetDir()));
  legged::LeggedSample f;
  while (s.next(f)) {
  }
  s.finish();
  EXPECT_EQ(s.imuRows(), ds.imu.size());
  EXPECT_EQ(s.imuFirstTime(), ds.imu.t.front());
  EXPECT_EQ(s.imuLastTime(), ds.imu.t.back());
  EXPECT_EQ(s.progress(), 1.0);
  ASSERT_EQ(s.timings().size(), 2u);
  EXPECT_GT(s.timings()[1].cpu_s, 0.0);
}

TEST(Stream, NextDoesNotAllocate) {
  // Parsing included (no background threads): the rows are parsed into the chunks made at the
  // start, so that memory does not grow with the file.
  SensorStream s(readDatasetHead(largeDatasetDir()), StreamOptions{512, 2, false});
  legged::LeggedSample f(12);
  ASSERT_TRUE(s.next(f));
  double sum = 0.0;
  std::size_t n = 0;
  startCountingAllocations();
  while (s.next(f)) {
    sum += f.q.sum() + f.gyro.x();
    ++n;
  }
  const long allocations = stopCountingAllocations();
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(n, 10000u);
  EXPECT_TRUE(std::isfinite(sum));
  s.finish();
}

TEST(Stream, ReportsErrorsInReadDatasetOrder) {
  // A defect in a later file does not hide one in an earlier file, wherever they are: the
  // streams report what readDataset reports.
  const fs::path dir = brokenCopy("stream_order", "groundtruth.csv", 3, 1, "x");
  EXPECT_NO_THROW((void)readDatasetHead(dir));
  expectSameError(readError(dir, 1), streamError(dir));
  setField(dir / "joints.csv", 11000, 3, "nan");  // joints.csv before groundtruth.csv
  expectSameError(readError(dir, 1), streamError(dir, StreamOptions{64, 1, true}));
  // A late row of imu.csv, and joints.csv's header: imu.csv comes first, although the joints
  // header is read at once and the imu rows only later.
  setField(dir / "imu.csv", 19000, 2, "1e999");
  {
    auto lines = splitLines(slurp(dir / "joints.csv"));
    lines[0] += ",extra";
    spit(dir / "joints.csv", joinLines(lines));
  }
  const auto want = readError(dir, 1);
  ASSERT_TRUE(want.has_value());
  EXPECT_EQ(want->file(), (dir / "imu.csv").string());
  try {
    SensorStream s(readDatasetHead(dir));
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    expectSameError(want, e);
  }
}

TEST(Stream, EndsEarlyWhenAFileFailsAndFinishReportsIt) {
  // A bad row in the middle of joints.csv: the frames end early; finish() reports the error
  // readDataset reports. The same for imu.csv.
  const std::vector<double> full = playbackFrames(readDataset(largeDatasetDir(), 1));
  for (const char* file : {"joints.csv", "imu.csv"}) {
    SCOPED_TRACE(file);
    const fs::path dir = brokenCopy(std::string("stream_fail_") + file, file, 9000, 5, "x");
    const auto want = readError(dir, 1);
    ASSERT_TRUE(want.has_value());
    EXPECT_EQ(want->line(), 9000);
    SensorStream s(readDatasetHead(dir));
    const std::vector<double> got = framesOf(s);
    EXPECT_LT(got.size(), full.size());
    try {
      s.finish();
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      expectSameError(want, e);
    }
  }
}

TEST(Stream, EvaluationReadersGiveTheFileRows) {
  const fs::path dir = largeDatasetDir();
  const Dataset ds = readDataset(dir, 1);
  const DatasetHead head = readDatasetHead(dir);
  ASSERT_TRUE(head.has_groundtruth && head.has_contacts);
  GroundTruthReader gt(head, 5);
  EXPECT_EQ(gt.hasVelocity(), ds.groundtruth->hasVelocity());
  GroundTruthSample g;
  std::size_t k = 0;
  for (; gt.next(g); ++k) {
    ASSERT_LT(k, ds.groundtruth->size());
    EXPECT_TRUE(bitEqual(g.t, ds.groundtruth->t[k]));
    EXPECT_TRUE(g.p_w_b == ds.groundtruth->p_w_b[k]);
    EXPECT_EQ(std::memcmp(g.q_w_b.coeffs().data(), ds.groundtruth->q_w_b[k].coeffs().data(), 4 * sizeof(double)), 0);
    if (gt.hasVelocity()) {
      EXPECT_TRUE(g.v_w_b == ds.groundtruth->v_w_b[k]);
    }
  }
  EXPECT_EQ(k, ds.groundtruth->size());
  gt.finish();
  EXPECT_EQ(gt.rows(), k);
  ContactTruthReader c(head, 3);
  EXPECT_EQ(c.feet(), ds.contacts->feet);
  ContactTruthSample cs;
  k = 0;
  for (; c.next(cs); ++k) {
    ASSERT_LT(k, ds.contacts->size());
    EXPECT_TRUE(bitEqual(cs.t, ds.contacts->t[k]));
    for (Eigen::Index l = 0; l < ds.contacts->contact.rows(); ++l)
      EXPECT_EQ(cs.contact[l], ds.contacts->contact(l, static_cast<Eigen::Index>(k)));
  }
  EXPECT_EQ(k, ds.contacts->size());
  c.finish();
}

TEST(Stream, EvaluationReadersReportAMalformedRowBeforeAnEarlierBadValue) {
  // readDataset parses a whole file before it checks its quaternions and flags: a malformed row
  // late in the file is reported, not the non-unit quaternion (or non-binary flag) before it,
  // although the reader stops handing out rows at the bad value.
  const fs::path gt_dir = brokenCopy("stream_eval_gt", "groundtruth.csv", 3, 4, "0.3");
  setField(gt_dir / "groundtruth.csv", 9, 1, "zz");  // the last row: another chunk of 4 rows
  const fs::path c_dir = brokenCopy("stream_eval_contacts", "contacts.csv", 3, headerIndex(largeDatasetDir() / "contacts.csv", "LF.contact"), "2");
  setField(c_dir / "contacts.csv", 11, 2, "x");
  for (const fs::path& dir : {gt_dir, c_dir}) {
    SCOPED_TRACE(dir.filename().string());
    const auto want = readError(dir, 1);
    ASSERT_TRUE(want.has_value());
    EXPECT_EQ(want->kind(), ErrorKind::kBadNumber) << want->what();
    const DatasetHead head = readDatasetHead(dir);
    std::size_t rows = 0;
    try {
      if (dir == gt_dir) {
        GroundTruthReader r(head, 4);
        GroundTruthSample s;
        while (r.next(s)) ++rows;
        r.finish();
      } else {
        ContactTruthReader r(head, 4);
        ContactTruthSample s;
        while (r.next(s)) ++rows;
        r.finish();
      }
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      expectSameError(want, e);
    }
    EXPECT_EQ(rows, 1u) << "the rows before the bad value";
    expectSameError(want, streamError(dir));
  }
}

// meta.yaml's optional ground parameters on segments and the per-foot segments (FORMAT.md): they
// read back as written, a rewrite is byte-identical, and a broken one is an error at its node.
namespace {
Dataset withTerrainTruth() {
  Dataset ds = smallDataset();
  TerrainSegment& soft = ds.meta.segments[1];
  soft.name = "foam_slow";
  soft.law = "hunt_crossley_slow";
  soft.params = {{"stiffness", 41250.0}, {"damping", 18750.0}, {"exponent", 1.5}, {"recovery_tau_s", 0.4},
                 {"secant_stiffness_npm", 5556.25}, {"mean_stance_load_n", 345.5}};
  TerrainSegment rigid_lf{0.0, 0.05, "rigid"};
  rigid_lf.name = "rigid";
  TerrainSegment soft_lf{0.05, 0.1, "soft"};
  soft_lf.name = "foam_slow";
  soft_lf.params = {{"stiffness", 41250.0}};
  ds.meta.foot_segments = {{"LF", {rigid_lf, soft_lf}}, {"RH", {rigid_lf}}};
  return ds;
}
std::vector<std::pair<std::string, double>> soft_params_of(const Dataset& ds) { return ds.meta.foot_segments[0].second[1].params; }
}  // namespace

TEST(Dataset, TerrainParametersAndFootSegmentsRoundTrip) {
  const Dataset ds = withTerrainTruth();
  const fs::path dir = tempDir("terrain_truth");
  writeDataset(ds, dir);
  const Dataset back = readDataset(dir);
  ASSERT_EQ(back.meta.segments.size(), 2u);
  const TerrainSegment& s = back.meta.segments[1];
  EXPECT_EQ(s.name, "foam_slow");
  EXPECT_EQ(s.law, "hunt_crossley_slow");
  EXPECT_EQ(s.params, ds.meta.segments[1].params);
  EXPECT_EQ(s.param("exponent", 0.0), 1.5);
  EXPECT_EQ(s.param("friction", -1.0), -1.0);  // not given
  EXPECT_TRUE(back.meta.segments[0].name.empty());
  ASSERT_EQ(back.meta.foot_segments.size(), 2u);
  EXPECT_EQ(back.meta.foot_segments[0].first, "LF");
  ASSERT_EQ(back.meta.foot_segments[0].second.size(), 2u);
  EXPECT_EQ(back.meta.foot_segments[0].second[1].t_begin, 0.05);
  EXPECT_EQ(back.meta.foot_segments[0].second[1].params, soft_params_of(ds));
  EXPECT_EQ(back.meta.foot_segments[1].first, "RH");
  const fs::path dir2 = tempDir("terrain_truth2");
  writeDataset(back, dir2);
  EXPECT_EQ(slurp(dir / "meta.yaml"), slurp(dir2 / "meta.yaml"));
  // A file without them (every older file) reads with empty fields.
  const fs::path dir3 = tempDir("terrain_truth3");
  writeDataset(smallDataset(), dir3);
  EXPECT_TRUE(readDataset(dir3).meta.foot_segments.empty());
  EXPECT_TRUE(readDataset(dir3).meta.segments[1].params.empty());
}

TEST(Dataset, BrokenTerrainParametersAreErrorsAtTheirNode) {
  struct Case {
    std::string from, to;
    ErrorKind kind;
    int column_offset;  // from the start of `to` to the reported column
  };
  const std::vector<Case> cases = {
      {"exponent: 1.5", "exponnt: 1.5", ErrorKind::kBadValue, 0},               // unknown key in a segment
      {"exponent: 1.5", "exponent: steep", ErrorKind::kBadValue, 10},           // not a number (as every YAML number)
      {"\"RH\":", "\"XX\":", ErrorKind::kBadValue, 0},                          // no such leg
      {"t_begin: 0.05, t_end: 0.1, label: soft, name: \"foam_slow\", stiffness",
       "t_begin: 0.04, t_end: 0.1, label: soft, name: \"foam_slow\", stiffness", ErrorKind::kBadValue, 9},  // overlap
  };
  for (const Case& c : cases) {
    const fs::path dir = tempDir("terrain_broken");
    writeDataset(withTerrainTruth(), dir);
    std::string text = slurp(dir / "meta.yaml");
    const std::size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from << "\n" << text;
    text.replace(at, c.from.size(), c.to);
    spit(dir / "meta.yaml", text);
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
    const int column = static_cast<int>(at - (text.rfind('\n', at) + 1)) + 1 + c.column_offset;
    try {
      readDataset(dir);
      ADD_FAILURE() << "no error for " << c.to;
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), c.kind) << c.to << ": " << e.what();
      EXPECT_EQ(e.line(), line) << c.to << ": " << e.what();
      EXPECT_EQ(e.column(), column) << c.to << ": " << e.what();
      EXPECT_NE(std::string(e.file()).find("meta.yaml"), std::string::npos);
    }
    EXPECT_EQ(validateDataset(dir).size(), 1u) << c.to;
  }
}

TEST(Dataset, TimeStampsInAnotherUnitAreRefusedNamingIt) {
  // 1 kHz stamps written in nanoseconds, microseconds or milliseconds give steps of 1e6, 1e3 and
  // 1 "seconds" (rates of 1e-6 .. 1 Hz): refused at the second row's time field, with the unit
  // they look like, by the whole-file reader and by the streaming reader alike. Seconds pass.
  struct C {
    double scale;
    const char* file;
    const char* unit;
  };
  for (const C& c : {C{1e9, "imu.csv", "nanoseconds"}, C{1e6, "joints.csv", "microseconds"},
                     C{1e3 * 1.5, "imu.csv", "milliseconds"}}) {
    SCOPED_TRACE(c.unit);
    Dataset ds = smallDataset(40, 18, 5);
    if (std::string(c.file) == "imu.csv")
      for (double& t : ds.imu.t) t *= c.scale;
    else
      for (double& t : ds.joints.t) t *= c.scale;
    const fs::path dir = tempDir(std::string("time_unit_") + c.unit);
    writeDataset(ds, dir);
    const auto expectRefused = [&](const char* what, const std::function<void()>& read) {
      try {
        read();
        ADD_FAILURE() << "accepted stamps in " << c.unit << " (" << what << ")";
      } catch (const InputError& e) {
        EXPECT_EQ(e.kind(), ErrorKind::kBadValue);
        EXPECT_EQ(fs::path(e.file()).filename(), c.file);
        EXPECT_EQ(e.line(), 3);
        EXPECT_NE(e.message().find(c.unit), std::string::npos) << e.message();
      }
    };
    expectRefused("whole file", [&] { readDataset(dir, 1); });
    expectRefused("streamed", [&] {
      SensorStream s(readDatasetHead(dir));
      legged::LeggedSample f;
      while (s.next(f)) {
      }
      s.finish();
    });
  }
  EXPECT_NO_THROW(readDataset([] {
    const fs::path dir = tempDir("time_unit_seconds");
    writeDataset(smallDataset(40, 18, 5), dir);
    return dir;
  }()));
}
