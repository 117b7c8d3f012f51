// The threaded writer of an estimator's output files (output_writer.hpp): the bytes of the
// one-shot writers whatever the threads do, consumers that see every block once and in order,
// errors that name the final file's line and column, and nothing left behind by a failed run.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "proprio/core/error.hpp"
#include "proprio/datasets/output_writer.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace proprio;
using namespace proprio::data;

namespace {

legged::EstimateLayout fullLayout() {
  legged::EstimateLayout l;
  l.estimator = "filter";
  l.feet = {"LF", "RF", "LH"};
  l.acc_bias = l.covariance = l.acc_bias_covariance = l.contact_weights = true;
  return l;
}

/// n estimates of a random walk, with their legs.
struct Estimates {
  std::vector<legged::LeggedEstimate> e;
  std::vector<legged::LegEstimate> legs;
  legged::LeggedEstimate at(std::size_t k) const {
    legged::LeggedEstimate x = e[k];
    x.legs = std::span<const legged::LegEstimate>(legs.data() + 3 * k, 3);
    return x;
  }
};

Estimates randomEstimates(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(1e-9, 1e-2);
  auto rv = [&] { return Vec3(N(rng), N(rng), N(rng)); };
  auto rpos = [&] { return Vec3(U(rng), U(rng), U(rng)); };
  Estimates out;
  for (std::size_t k = 0; k < n; ++k) {
    legged::LeggedEstimate x;
    x.t = 3.0 + 0.001 * static_cast<double>(k);
    x.R_w_b = rotationFromQuaternion(Quat(N(rng), N(rng), N(rng), N(rng)).normalized());
    x.p_w_b = 10.0 * rv();
    x.v_w_b = rv();
    x.gyro_bias = 1e-3 * rv();
    x.acc_bias = 1e-2 * rv();
    x.var_theta = rpos();
    x.var_p = rpos();
    x.var_v = rpos();
    x.var_gyro_bias = rpos();
    x.var_acc_bias = rpos();
    x.legodom_v_b = rv();
    x.legodom_v_w = rv();
    x.n_stance = static_cast<int>(rng() % 4);
    out.e.push_back(x);
    for (int l = 0; l < 3; ++l) {
      legged::LegEstimate leg;
      leg.contact = (rng() % 2) != 0;
      leg.force_norm = 200.0 * U(rng) * 100.0;
      leg.weight = U(rng) * 100.0;
      out.legs.push_back(leg);
    }
  }
  return out;
}

/// The four files written at once (the one-shot writers) from the same rows.
void writeOneShot(const Estimates& es, const legged::EstimateLayout& layout, const fs::path& dir) {
  OutputBlock all = makeOutputBlock(layout, es.e.size());
  for (std::size_t k = 0; k < es.e.size(); ++k) putEstimate(all, k, es.at(k), layout);
  fs::create_directories(dir);
  writeTrajectoryCsv(all.trajectory, dir / "trajectory.csv");
  writeTrajectoryTum(all.trajectory, dir / "trajectory.tum");
  writeLegOdometryCsv(all.legodom, dir / "legodom.csv");
  writeContactsCsv(all.contacts, dir / "contacts.csv");
}

const char* const kFiles[] = {"trajectory.csv", "trajectory.tum", "legodom.csv", "contacts.csv"};

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

/// Streams the estimates through an EstimateFileSink; `consumer` (optional) sees every block.
void writeStreamed(const Estimates& es, const legged::EstimateLayout& layout, const fs::path& dir,
                   const OutputWriter::Options& o, BlockConsumer consumer = {}, std::function<void()> at_end = {}) {
  fs::create_directories(dir);
  EstimateFileSink sink(dir, dir, o);
  if (consumer) sink.addConsumer(std::move(consumer), std::move(at_end));
  sink.begin(layout);
  for (std::size_t k = 0; k < es.e.size(); ++k) sink.write(es.at(k));
  sink.end();
  EXPECT_EQ(sink.rows(), es.e.size());
  sink.finish();
}

}  // namespace

TEST(OutputWriter, GivesTheOneShotBytesWhateverTheBlocksAndThreads) {
  // Blocks of 1 to 1000 rows, 2 to 9 of them, with and without the background thread, the
  // caller formatting pieces when every block is in use: the files are those written at once.
  const legged::EstimateLayout layout = fullLayout();
  const Estimates es = randomEstimates(777, 3);
  const fs::path root = test::tempDir("writer_bytes");
  writeOneShot(es, layout, root / "one");
  struct Case {
    std::size_t rows, blocks;
    bool background;
  };
  for (const Case c : {Case{1, 2, false}, Case{7, 2, true}, Case{64, 3, true}, Case{100, 9, true}, Case{1000, 2, true},
                       Case{13, 4, false}}) {
    SCOPED_TRACE(std::to_string(c.rows) + " rows x " + std::to_string(c.blocks) + (c.background ? ", background" : ""));
    const fs::path d = root / ("s" + std::to_string(c.rows) + "_" + std::to_string(c.blocks));
    writeStreamed(es, layout, d, OutputWriter::Options{c.rows, c.blocks, c.background, false});
    for (const char* f : kFiles) EXPECT_EQ(test::slurp(d / f), test::slurp(root / "one" / f)) << f;
    EXPECT_EQ(entries(d), 4u);  // the four files, no temporaries
  }
}

TEST(OutputWriter, PiecesFormattedOutOfOrderGiveTheSameBytes) {
  // A consumer that stalls on some blocks keeps them in use while the other threads format later
  // blocks first: the pieces are formatted out of order, and written in order. Repeated, since
  // the threads' timing varies.
  const legged::EstimateLayout layout = fullLayout();
  const Estimates es = randomEstimates(3000, 5);
  const fs::path root = test::tempDir("writer_order");
  writeOneShot(es, layout, root / "one");
  for (int run = 0; run < 6; ++run) {
    SCOPED_TRACE(run);
    const fs::path d = root / ("run" + std::to_string(run));
    std::size_t next_first_row = 0, blocks = 0;
    bool in_order = true;
    writeStreamed(es, layout, d, OutputWriter::Options{50, 6, true, run % 2 == 0},
                  [&](const OutputBlock& b) {
                    in_order = in_order && b.first_row == next_first_row;
                    next_first_row += b.rows;
                    if (++blocks % 5 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
                  });
    EXPECT_TRUE(in_order);
    EXPECT_EQ(next_first_row, es.e.size());
    EXPECT_EQ(blocks, 60u);
    for (const char* f : kFiles) EXPECT_EQ(test::slurp(d / f), test::slurp(root / "one" / f)) << f;
  }
}

TEST(OutputWriter, ConsumersSeeEveryBlockOnceInOrderThenEnd) {
  const legged::EstimateLayout layout = fullLayout();
  const Estimates es = randomEstimates(1001, 9);
  const fs::path d = test::tempDir("writer_consumers");
  std::vector<double> times;
  bool ended_after_last = false;
  writeStreamed(
      es, layout, d, OutputWriter::Options{100, 3, true, true},
      [&](const OutputBlock& b) {
        for (std::size_t k = 0; k < b.rows; ++k) times.push_back(b.trajectory.t[k]);
      },
      [&] { ended_after_last = times.size() == es.e.size(); });
  ASSERT_EQ(times.size(), es.e.size());
  for (std::size_t k = 0; k < times.size(); ++k) ASSERT_EQ(times[k], es.e[k].t) << k;
  EXPECT_TRUE(ended_after_last);
}

TEST(OutputWriter, AConsumerErrorIsKeptAndTheFilesAreStillWritten) {
  const legged::EstimateLayout layout = fullLayout();
  const Estimates es = randomEstimates(500, 2);
  const fs::path d = test::tempDir("writer_consumer_error");
  fs::create_directories(d);
  int calls = 0;
  bool ended = false;
  EstimateFileSink sink(d, d, OutputWriter::Options{64, 2, true, true});
  sink.addConsumer(
      [&](const OutputBlock&) {
        if (++calls == 3) throw std::runtime_error("consumer failed");
      },
      [&] { ended = true; });
  sink.begin(layout);
  for (std::size_t k = 0; k < es.e.size(); ++k) sink.write(es.at(k));
  sink.end();
  sink.finish();
  EXPECT_EQ(calls, 3);  // no calls after its error
  EXPECT_FALSE(ended);
  ASSERT_TRUE(sink.writer()->consumerError(0) != nullptr);
  EXPECT_THROW(std::rethrow_exception(sink.writer()->consumerError(0)), std::runtime_error);
  EXPECT_EQ(entries(d), 4u);
}

TEST(OutputWriter, ErrorsNameTheFinalFileAndItsLineAndLeaveNothing) {
  // Non-finite values in two blocks: the error is the first one in the file (line and column of
  // the whole file, as the one-shot writer reports it), names the final folder, never the folder
  // written to, and no file is left (not even the complete ones).
  const legged::EstimateLayout layout = fullLayout();
  Estimates es = randomEstimates(900, 4);
  es.e[812].var_v.y() = std::numeric_limits<double>::quiet_NaN();
  es.e[305].var_v.z() = std::numeric_limits<double>::infinity();
  const fs::path root = test::tempDir("writer_error");
  const fs::path staged = root / ".filter.tmp.123";
  const fs::path final_dir = root / "filter";
  // The one-shot writer's error, to compare with.
  InputError want(ErrorKind::kIo, "", 0, 0, "");
  {
    OutputBlock all = makeOutputBlock(layout, es.e.size());
    for (std::size_t k = 0; k < es.e.size(); ++k) putEstimate(all, k, es.at(k), layout);
    fs::create_directories(root / "one");
    try {
      writeTrajectoryCsv(all.trajectory, root / "one" / "trajectory.csv");
      FAIL() << "no InputError from the one-shot writer";
    } catch (const InputError& e) {
      want = e;
    }
    EXPECT_EQ(want.line(), 2 + 305);
  }
  for (bool background : {false, true}) {
    SCOPED_TRACE(background);
    fs::remove_all(staged);
    fs::create_directories(staged);
    try {
      EstimateFileSink sink(staged, final_dir, OutputWriter::Options{100, 4, background, true});
      sink.begin(layout);
      for (std::size_t k = 0; k < es.e.size(); ++k) sink.write(es.at(k));
      sink.end();
      sink.finish();
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), want.kind());
      EXPECT_EQ(e.file(), (final_dir / "trajectory.csv").string());
      EXPECT_EQ(e.line(), want.line());
      EXPECT_EQ(e.column(), want.column());
      EXPECT_EQ(e.message(), want.message());
      EXPECT_EQ(std::string(e.what()).find(staged.string()), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find(".part."), std::string::npos) << e.what();
    }
    EXPECT_EQ(entries(staged), 0u) << "a failed write left files";
  }
}

TEST(OutputWriter, AbandonedWriterLeavesNothing) {
  // The estimator failed: the writer is destroyed without finish(), blocks still in use.
  const legged::EstimateLayout layout = fullLayout();
  const Estimates es = randomEstimates(400, 8);
  const fs::path d = test::tempDir("writer_abandoned");
  fs::create_directories(d);
  {
    EstimateFileSink sink(d, d, OutputWriter::Options{32, 3, true, true});
    sink.begin(layout);
    for (std::size_t k = 0; k < 300; ++k) sink.write(es.at(k));
    EXPECT_GT(entries(d), 0u);  // the temporaries exist while it writes
  }
  EXPECT_EQ(entries(d), 0u);
}

TEST(OutputWriter, RejectsMisuse) {
  const legged::EstimateLayout layout = fullLayout();
  const fs::path d = test::tempDir("writer_misuse");
  fs::create_directories(d);
  EXPECT_THROW(OutputWriter(d, d, layout, OutputWriter::Options{0, 2, false, false}), std::invalid_argument);
  EXPECT_THROW(OutputWriter(d, d, layout, OutputWriter::Options{8, 1, false, false}), std::invalid_argument);
  OutputWriter w(d, d, layout, OutputWriter::Options{8, 2, false, false});
  OutputBlock& a = w.acquire();
  EXPECT_THROW(w.submit(a, 9), std::invalid_argument);  // more than a block
  w.submit(a, 5);                                        // a short block: the last one
  OutputBlock& b = w.acquire();
  EXPECT_THROW(w.submit(b, 8), std::logic_error);
  EXPECT_THROW(w.addConsumer([](const OutputBlock&) {}), std::logic_error);  // after the first block
}
