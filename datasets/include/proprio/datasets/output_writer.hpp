// Writing an estimator's output files while it runs, in memory that does not grow with the log:
// its estimates become rows of blocks (EstimateFileSink), a bounded set of blocks reused once
// written; each block is formatted into a piece of each file by any of the writer's threads, and
// the pieces go to the files in order (OutputWriter). Blocks may also be handed, in order, to
// consumers that need every row (the metrics of `proprio run`).
//
// Guarantees: every file's bytes are those of writing all its rows at once (writeTrajectoryCsv
// and the others), whatever the threads' timing; an error names the final file (never a
// temporary path) and the line and column of the whole file; the error reported for a file is the
// one of its first failing piece, and finish() reports the files' errors in file order; a failed
// run leaves no file at all (each is written to a temporary and renamed only when every file is
// complete).
#pragma once

#include <cstddef>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proprio/datasets/outputs.hpp"
#include "proprio/legged/estimator.hpp"

namespace proprio::data {

/// A block of an estimator's rows: the rows of trajectory.csv / .tum, contacts.csv and
/// legodom.csv, each block sized for capacity() rows (the last block of a run may hold fewer).
struct OutputBlock {
  Trajectory trajectory;
  ContactEstimates contacts;
  LegOdometryLog legodom;
  std::size_t first_row = 0;  ///< index in the files of the block's first row
  std::size_t rows = 0;       ///< rows filled
  std::size_t capacity() const { return trajectory.size(); }
};

/// Which columns an estimator's files have (from its EstimateLayout): a block sized for `rows`.
OutputBlock makeOutputBlock(const legged::EstimateLayout& layout, std::size_t rows);
/// Estimate into row `row` of a block (the block made for the estimator's layout).
void putEstimate(OutputBlock& block, std::size_t row, const legged::LeggedEstimate& estimate,
                 const legged::EstimateLayout& layout);

/// Called with every block, in order, once (on one of the writer's threads, never two at once).
/// An exception stops the consumer (no more calls); OutputWriter::consumerError() returns it.
using BlockConsumer = std::function<void(const OutputBlock& block)>;

class OutputWriter {
 public:
  struct Options {
    std::size_t block_rows = 2048;  ///< rows per block (and per piece of every file)
    std::size_t max_blocks = 8;     ///< blocks in all: what the writer may hold (>= 2)
    /// A background thread formats and consumes blocks while they come; at the lowest priority
    /// (nice 19: it takes the time the estimator and the readers leave) unless false.
    bool background = true;
    bool lowest_priority = true;
  };

  /// The files trajectory.csv, trajectory.tum, legodom.csv and contacts.csv of an estimator with
  /// `layout`, written into `dir` and named in errors as in `final_dir` (the folder `dir` becomes,
  /// e.g. when `dir` is staged; empty: `dir`). Opens them (their headers now). Throws kIo.
  OutputWriter(const std::filesystem::path& dir, const std::filesystem::path& final_dir,
               const legged::EstimateLayout& layout, Options options);
  OutputWriter(const std::filesystem::path& dir, const std::filesystem::path& final_dir,
               const legged::EstimateLayout& layout)
      : OutputWriter(dir, final_dir, layout, Options{}) {}
  ~OutputWriter();  ///< stops the threads; files not committed are removed
  OutputWriter(const OutputWriter&) = delete;
  OutputWriter& operator=(const OutputWriter&) = delete;

  /// Before the first block: a consumer of every block (in order of addition), and what it does
  /// after the last block (`at_end`: run once by finish(), on one of its threads beside the
  /// formatting of the rest of the files; not run when the consumer failed).
  void addConsumer(BlockConsumer consumer, std::function<void()> at_end = {});
  /// A free block to fill (its `rows` and `first_row` are set by submit()). When every block is
  /// in use, the calling thread formats pieces itself until one is free (no waiting on a thread
  /// that may not get the CPU).
  OutputBlock& acquire();
  /// Hands over the block with its first `rows` rows filled; blocks are written in the order
  /// submitted. Only the last block may have fewer than Options::block_rows rows.
  void submit(OutputBlock& block, std::size_t rows);
  /// After the last block: formats and consumes the rest (on this thread and a helper thread),
  /// then, when every file is complete, renames them into place. Throws the first file's error
  /// (file order: trajectory.csv, trajectory.tum, legodom.csv, contacts.csv), leaving none of them.
  void finish();
  /// Rows submitted in all.
  std::size_t rows() const;
  /// A consumer's exception, or null (after finish()).
  std::exception_ptr consumerError(std::size_t consumer) const;

  /// CPU time (all threads) spent formatting and writing each file, and in each consumer [s].
  struct Timing {
    std::string what;
    double cpu_s = 0.0;
  };
  std::vector<Timing> timings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The columns of terrain.csv (datasets/FORMAT.md, "Outputs"): one row per finished stance of a
/// terrain-aware estimator.
const std::vector<std::string>& terrainCsvColumns();
/// One row of terrain.csv for `stance` (its leg named from `feet`, model order). Throws
/// std::logic_error for a leg outside `feet`, InputError(kNonFinite) for a non-finite value.
void putStanceRow(CsvWriter& w, const legged::StanceEstimate& stance, const std::vector<std::string>& feet);

/// The estimate sink `proprio run` hands an estimator: every estimate as a row of an
/// OutputWriter's blocks. The writer is made at begin() (the layout fixes the columns). A
/// terrain-aware layout (EstimateLayout::terrain) also gets terrain.csv, one row per stance as the
/// estimator finishes it (a few per second: written on the estimator's thread, drained to the file
/// every 64 KiB), renamed into place by finish() after the other files.
class EstimateFileSink final : public legged::EstimateSink {
 public:
  EstimateFileSink(std::filesystem::path dir, std::filesystem::path final_dir, OutputWriter::Options options = {});
  ~EstimateFileSink() override;
  /// Before begin(): see OutputWriter::addConsumer.
  void addConsumer(BlockConsumer consumer, std::function<void()> at_end = {});
  void begin(const legged::EstimateLayout& layout) override;
  void write(const legged::LeggedEstimate& estimate) override;
  void writeStance(const legged::StanceEstimate& stance) override;
  void end() override;
  /// After end(): OutputWriter::finish() (nothing to do when begin() never came).
  void finish();
  std::size_t rows() const { return rows_; }
  std::size_t stances() const { return stances_; }
  /// The writer (null before begin()).
  OutputWriter* writer() { return writer_.get(); }

 private:
  std::filesystem::path dir_, final_dir_;
  OutputWriter::Options options_;
  std::vector<std::pair<BlockConsumer, std::function<void()>>> consumers_;
  legged::EstimateLayout layout_;
  std::unique_ptr<OutputWriter> writer_;
  OutputBlock* block_ = nullptr;
  std::size_t in_block_ = 0, rows_ = 0, stances_ = 0;
  struct TerrainFile;
  std::unique_ptr<TerrainFile> terrain_;
};

}  // namespace proprio::data
