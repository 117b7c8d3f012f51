// The threaded writer of an estimator's output files (output_writer.hpp).
#include "proprio/datasets/output_writer.hpp"

#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <condition_variable>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "proprio/datasets/csv.hpp"
#include "io_util.hpp"

namespace proprio::data {

namespace fs = std::filesystem;

namespace {

using detail::threadCpuSeconds;

constexpr std::size_t kNoPiece = std::numeric_limits<std::size_t>::max();

}  // namespace

OutputBlock makeOutputBlock(const legged::EstimateLayout& layout, std::size_t n) {
  OutputBlock b;
  Trajectory& traj = b.trajectory;
  traj.estimator = layout.estimator;
  traj.t.resize(n);
  traj.q_w_b.resize(n);
  traj.p_w_b.resize(n);
  traj.v_w_b.resize(n);
  traj.gyro_bias.resize(n);
  if (layout.acc_bias) traj.acc_bias.resize(n);
  if (layout.covariance) {
    for (auto* v : {&traj.var_p, &traj.var_v, &traj.var_theta, &traj.var_gyro_bias}) v->resize(n);
    if (layout.acc_bias_covariance) traj.var_acc_bias.resize(n);
  }
  ContactEstimates& contacts = b.contacts;
  contacts.feet = layout.feet;
  const auto nl = static_cast<Eigen::Index>(layout.feet.size());
  contacts.t.resize(n);
  contacts.alpha.resize(nl, static_cast<Eigen::Index>(n));
  contacts.force_norm.resize(nl, static_cast<Eigen::Index>(n));
  if (layout.contact_weights) contacts.weight.resize(nl, static_cast<Eigen::Index>(n));
  LegOdometryLog& legodom = b.legodom;
  legodom.t.resize(n);
  legodom.v_b.resize(n);
  legodom.v_w.resize(n);
  legodom.n_stance.resize(n);
  return b;
}

void putEstimate(OutputBlock& b, std::size_t i, const legged::LeggedEstimate& e, const legged::EstimateLayout& layout) {
  Trajectory& traj = b.trajectory;
  traj.t[i] = e.t;
  traj.p_w_b[i] = e.p_w_b;
  traj.q_w_b[i] = quaternionFromRotation(e.R_w_b);
  traj.v_w_b[i] = e.v_w_b;
  traj.gyro_bias[i] = e.gyro_bias;
  if (layout.acc_bias) traj.acc_bias[i] = e.acc_bias;
  if (layout.covariance) {
    traj.var_p[i] = e.var_p;
    traj.var_v[i] = e.var_v;
    traj.var_theta[i] = e.var_theta;
    traj.var_gyro_bias[i] = e.var_gyro_bias;
    if (layout.acc_bias_covariance) traj.var_acc_bias[i] = e.var_acc_bias;
  }
  ContactEstimates& contacts = b.contacts;
  const auto col = static_cast<Eigen::Index>(i);
  contacts.t[i] = e.t;
  for (std::size_t l = 0; l < e.legs.size(); ++l) {
    const auto row = static_cast<Eigen::Index>(l);
    contacts.alpha(row, col) = e.legs[l].contact ? 1 : 0;
    contacts.force_norm(row, col) = e.legs[l].force_norm;
    if (layout.contact_weights) contacts.weight(row, col) = e.legs[l].weight;
  }
  LegOdometryLog& legodom = b.legodom;
  legodom.t[i] = e.t;
  legodom.v_b[i] = e.legodom_v_b;
  legodom.v_w[i] = e.legodom_v_w;
  legodom.n_stance[i] = e.n_stance;
}

// ------------------------------------------------------------------------------------------------
// OutputWriter
// ------------------------------------------------------------------------------------------------

struct OutputWriter::Impl {
  using Piece = std::unique_ptr<CsvWriter>;

  struct Slot {
    std::unique_ptr<OutputBlock> block;
    std::size_t pending = 0;  ///< lanes and consumers still to see it
  };
  /// One file: its pieces, formatted by any thread in any order, written in order.
  struct Lane {
    std::string file;
    int header_lines = 0;
    std::function<Piece()> new_piece;
    std::function<void(CsvWriter&, const OutputBlock&)> format;  ///< the block's rows
    std::function<void(const CsvWriter&)> write;
    std::function<void()> commit;
    std::function<void()> discard;  ///< removes the file after its commit (another failed)
    std::size_t claimed = 0;             ///< pieces (blocks) handed out
    /// Formatted pieces waiting for their turn, with their block: a block is reused only once
    /// its pieces are written, so that formatted text cannot pile up behind a slow write.
    std::map<std::size_t, std::pair<Piece, Slot*>> ready;
    std::size_t written = 0;
    bool writing = false;
    std::vector<Piece> spare;  ///< written pieces, for reuse
    std::exception_ptr error;  ///< of the first failing piece
    std::size_t error_piece = kNoPiece;
    double cpu_s = 0.0;
  };
  struct Consumer {
    BlockConsumer fn;
    std::function<void()> at_end;
    std::size_t next = 0;  ///< block to consume next
    bool busy = false;
    bool ended = false;  ///< at_end has run (or had nothing to do)
    std::exception_ptr error;
    double cpu_s = 0.0;
  };


  Options opt;
  legged::EstimateLayout layout;
  std::vector<Slot> slots;
  // Under m:
  std::mutex m;
  std::condition_variable cv;
  std::vector<Slot*> free;
  std::map<std::size_t, Slot*> live;  ///< submitted blocks not yet seen by everyone, by number
  std::size_t submitted = 0, total_rows = 0;
  bool short_block = false;  ///< a block of fewer rows was submitted (the last one)
  std::vector<std::unique_ptr<Lane>> lanes;
  std::vector<Consumer> consumers;
  bool stop = false;
  bool finishing = false;  ///< finish(): no more blocks, the consumers may end
  std::thread background;

  Slot* slotOf(const OutputBlock& b) {
    for (auto& s : slots)
      if (s.block.get() == &b) return &s;
    throw std::logic_error("OutputWriter: a block that is not the writer's");
  }

  void done(Slot* s, std::size_t number) {
    if (--s->pending == 0) {
      live.erase(number);
      free.push_back(s);
    }
  }

  static void fail(Lane& lane, std::size_t piece, std::exception_ptr e) {
    if (piece < lane.error_piece) {
      lane.error = std::move(e);
      lane.error_piece = piece;
    }
  }

  /// Does one piece of work (the oldest block's first), unlocking meanwhile; false when there is
  /// none to start.
  bool step(std::unique_lock<std::mutex>& lk) {
    // Lanes and consumers that failed see the blocks without work.
    for (auto& lane : lanes)
      for (; lane->error && lane->claimed < submitted; ++lane->claimed) done(live.at(lane->claimed), lane->claimed);
    for (auto& c : consumers)
      for (; c.error && !c.busy && c.next < submitted; ++c.next) done(live.at(c.next), c.next);
    Lane* lane = nullptr;
    Consumer* consumer = nullptr;
    std::size_t oldest = kNoPiece;
    for (auto& l : lanes)
      if (l->claimed < submitted && l->claimed < oldest) {
        oldest = l->claimed;
        lane = l.get();
      }
    for (auto& c : consumers)
      if (!c.busy && c.next < submitted && c.next < oldest) {
        oldest = c.next;
        consumer = &c;
        lane = nullptr;
      }
    if (oldest == kNoPiece) {
      // Nothing to format: a consumer that has seen the last block ends.
      for (auto& c : consumers) {
        if (!finishing || c.busy || c.ended || c.next < submitted) continue;
        c.ended = true;
        if (c.error || !c.at_end) {
          cv.notify_all();  // idle() may hold now
          return true;
        }
        c.busy = true;
        lk.unlock();
        const double c0 = threadCpuSeconds();
        std::exception_ptr error;
        try {
          c.at_end();
        } catch (...) {
          error = std::current_exception();
        }
        const double c1 = threadCpuSeconds();
        lk.lock();
        c.cpu_s += c1 - c0;
        c.busy = false;
        if (error) c.error = error;
        cv.notify_all();
        return true;
      }
      return false;
    }
    Slot* slot = live.at(oldest);
    const OutputBlock& block = *slot->block;
    if (consumer) {
      consumer->busy = true;
      lk.unlock();
      const double c0 = threadCpuSeconds();
      std::exception_ptr error;
      try {
        consumer->fn(block);
      } catch (...) {
        error = std::current_exception();
      }
      const double c1 = threadCpuSeconds();
      lk.lock();
      consumer->cpu_s += c1 - c0;
      consumer->busy = false;
      if (error) consumer->error = error;
      ++consumer->next;
      done(slot, oldest);
      cv.notify_all();
      return true;
    }
    const std::size_t j = lane->claimed++;
    Piece piece;
    if (!lane->spare.empty()) {
      piece = std::move(lane->spare.back());
      lane->spare.pop_back();
    }
    lk.unlock();
    const double c0 = threadCpuSeconds();
    std::exception_ptr error;
    try {
      if (!piece) piece = lane->new_piece();
      piece->restartAt(lane->header_lines + static_cast<int>(block.first_row) + 1);
      lane->format(*piece, block);
    } catch (...) {
      error = std::current_exception();
    }
    double cpu = threadCpuSeconds() - c0;
    lk.lock();
    if (!error) {
      try {
        lane->ready.emplace(j, std::make_pair(std::move(piece), slot));
      } catch (...) {
        error = std::current_exception();
      }
    }
    if (error) {
      fail(*lane, j, error);
      done(slot, j);
    }
    // Write the pieces whose turn has come, unless another thread is at it (it will see them).
    while (!lane->writing && !lane->error) {
      auto it = lane->ready.find(lane->written);
      if (it == lane->ready.end()) break;
      Piece w = std::move(it->second.first);
      Slot* written_slot = it->second.second;
      const std::size_t number = it->first;
      lane->ready.erase(it);
      lane->writing = true;
      lk.unlock();
      const double w0 = threadCpuSeconds();
      std::exception_ptr write_error;
      try {
        lane->write(*w);
      } catch (...) {
        write_error = std::current_exception();
      }
      const double w1 = threadCpuSeconds();
      lk.lock();
      cpu += w1 - w0;
      lane->writing = false;
      done(written_slot, number);
      if (write_error) {
        fail(*lane, lane->written, write_error);
      } else {
        ++lane->written;
        lane->spare.push_back(std::move(w));  // at most one piece per block is ever made
      }
    }
    if (lane->error) {
      for (auto& [number, entry] : lane->ready) done(entry.second, number);
      lane->ready.clear();
    }
    lane->cpu_s += cpu;
    cv.notify_all();
    return true;
  }

  /// Every submitted block seen by everyone and every piece written (or its lane failed).
  bool idle() const {
    if (!live.empty()) return false;
    for (const auto& l : lanes)
      if (l->writing || (!l->error && l->written < submitted)) return false;
    for (const auto& c : consumers)
      if (c.busy || (finishing && !c.ended)) return false;
    return true;
  }

  void backgroundLoop() {
    // Formatting must not slow the estimator or the readers it waits for: the lowest priority
    // (Linux: per thread), so that this thread takes only the time they leave idle.
    if (opt.lowest_priority) (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 19);
    std::unique_lock<std::mutex> lk(m);
    while (!stop) {
      if (!step(lk)) cv.wait(lk);
    }
  }

  void drain() {
    std::unique_lock<std::mutex> lk(m);
    while (!idle())
      if (!step(lk)) cv.wait(lk);
  }

  void stopBackground() {
    {
      std::lock_guard<std::mutex> lk(m);
      stop = true;
    }
    cv.notify_all();
    if (background.joinable()) background.join();
  }

  template <class Rows>
  void addLane(const fs::path& dir, const fs::path& final_dir, const std::string& file, Rows OutputBlock::*rows,
               const OutputBlock& layout_block, int header_lines, bool tum = false) {
    auto lane = std::make_unique<Lane>();
    lane->file = file;
    lane->header_lines = header_lines;
    auto stream = std::make_shared<OutputFileStream<Rows>>(dir / file, layout_block.*rows, tum, final_dir / file);
    lane->new_piece = [stream] { return stream->pieceWriter(); };
    lane->format = [stream, rows](CsvWriter& w, const OutputBlock& b) { stream->format(w, b.*rows, 0, b.rows); };
    lane->write = [stream](const CsvWriter& w) { stream->write(w); };
    lane->commit = [stream] { stream->commit(); };
    const fs::path written = dir / file;
    lane->discard = [written] {
      std::error_code ec;
      fs::remove(written, ec);
    };
    lanes.push_back(std::move(lane));
  }
};

OutputWriter::OutputWriter(const fs::path& dir, const fs::path& final_dir, const legged::EstimateLayout& layout,
                           Options options)
    : impl_(std::make_unique<Impl>()) {
  if (options.block_rows == 0 || options.max_blocks < 2)
    throw std::invalid_argument("OutputWriter: block_rows must be > 0 and max_blocks >= 2");
  Impl& s = *impl_;
  s.opt = options;
  s.layout = layout;
  s.slots.resize(options.max_blocks);
  for (auto& slot : s.slots) {
    slot.block = std::make_unique<OutputBlock>(makeOutputBlock(layout, options.block_rows));
    s.free.push_back(&slot);
  }
  const fs::path shown = final_dir.empty() ? dir : final_dir;
  const OutputBlock& b = *s.slots.front().block;
  s.addLane(dir, shown, "trajectory.csv", &OutputBlock::trajectory, b, 1);
  s.addLane(dir, shown, "trajectory.tum", &OutputBlock::trajectory, b, 0, /*tum=*/true);
  s.addLane(dir, shown, "legodom.csv", &OutputBlock::legodom, b, 1);
  s.addLane(dir, shown, "contacts.csv", &OutputBlock::contacts, b, 1);
}

OutputWriter::~OutputWriter() { impl_->stopBackground(); }

void OutputWriter::addConsumer(BlockConsumer consumer, std::function<void()> at_end) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lk(s.m);
  if (s.submitted > 0) throw std::logic_error("OutputWriter: consumers are added before the first block");
  Impl::Consumer c;
  c.fn = std::move(consumer);
  c.at_end = std::move(at_end);
  s.consumers.push_back(std::move(c));
}

OutputBlock& OutputWriter::acquire() {
  Impl& s = *impl_;
  std::unique_lock<std::mutex> lk(s.m);
  if (s.opt.background && !s.background.joinable() && !s.stop) {
    try {
      s.background = std::thread([&s] { s.backgroundLoop(); });
    } catch (const std::system_error&) {
      s.opt.background = false;  // no thread to spare: this thread and finish() do the work
    }
  }
  while (s.free.empty())
    if (!s.step(lk)) s.cv.wait(lk);
  Impl::Slot* slot = s.free.back();
  s.free.pop_back();
  return *slot->block;
}

void OutputWriter::submit(OutputBlock& block, std::size_t rows) {
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lk(s.m);
    Impl::Slot* slot = s.slotOf(block);
    if (rows == 0 || rows > block.capacity()) throw std::invalid_argument("OutputWriter::submit: 1 to block_rows rows");
    if (s.short_block) throw std::logic_error("OutputWriter::submit: only the last block may be short");
    if (rows < s.opt.block_rows) s.short_block = true;
    block.rows = rows;
    block.first_row = s.total_rows;
    s.total_rows += rows;
    slot->pending = s.lanes.size() + s.consumers.size();
    s.live.emplace(s.submitted++, slot);
  }
  s.cv.notify_all();
}

void OutputWriter::finish() {
  Impl& s = *impl_;
  s.stopBackground();  // after the piece it is on; the rest at normal priority
  {
    std::lock_guard<std::mutex> lk(s.m);
    s.finishing = true;
  }
  std::thread helper;
  try {
    helper = std::thread([&s] { s.drain(); });
  } catch (const std::system_error&) {
    // no thread to spare: this thread does the rest alone
  }
  s.drain();
  if (helper.joinable()) helper.join();
  for (const auto& lane : s.lanes)
    if (lane->error) std::rethrow_exception(lane->error);
  for (std::size_t i = 0; i < s.lanes.size(); ++i) {
    try {
      s.lanes[i]->commit();
    } catch (...) {
      for (std::size_t k = 0; k < i; ++k) s.lanes[k]->discard();
      throw;
    }
  }
}

std::size_t OutputWriter::rows() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  return impl_->total_rows;
}

std::exception_ptr OutputWriter::consumerError(std::size_t consumer) const {
  std::lock_guard<std::mutex> lk(impl_->m);
  return impl_->consumers.at(consumer).error;
}

std::vector<OutputWriter::Timing> OutputWriter::timings() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  std::vector<Timing> out;
  for (const auto& l : impl_->lanes) out.push_back({l->file, l->cpu_s});
  for (std::size_t i = 0; i < impl_->consumers.size(); ++i)
    out.push_back({"consumer " + std::to_string(i), impl_->consumers[i].cpu_s});
  return out;
}

// ------------------------------------------------------------------------------------------------
// EstimateFileSink
// ------------------------------------------------------------------------------------------------

const std::vector<std::string>& terrainCsvColumns() {
  static const std::vector<std::string> columns = {
      "leg",         "id",           "t_touchdown", "t_liftoff",   "foothold_x",  "foothold_y",
      "foothold_z",  "var_foothold_z", "stiffness", "damping",     "mean_load_n", "secant_stiffness_npm",
      "max_sinkage_m", "samples"};
  return columns;
}

void putStanceRow(CsvWriter& w, const legged::StanceEstimate& s, const std::vector<std::string>& feet) {
  if (s.leg < 0 || static_cast<std::size_t>(s.leg) >= feet.size())
    throw std::logic_error("terrain.csv: stance of leg " + std::to_string(s.leg) + " outside the layout's feet");
  w.fieldName(feet[static_cast<std::size_t>(s.leg)]);
  w.field(s.id);
  w.fieldFixed(s.t_touchdown, 6);
  w.fieldFixed(s.t_liftoff, 6);
  for (int i = 0; i < 3; ++i) w.fieldSignificant(s.foothold_w[i], 9);
  w.fieldSignificant(s.var_foothold_z, 6);
  w.fieldSignificant(s.stiffness, 6);
  w.fieldSignificant(s.damping, 6);
  w.fieldSignificant(s.mean_load_n, 6);
  w.fieldSignificant(s.secant_stiffness, 6);
  w.fieldSignificant(s.max_sinkage_m, 6);
  w.field(static_cast<long long>(s.samples));
  w.endRow();
}

struct EstimateFileSink::TerrainFile {
  detail::AtomicFileWriter file;
  CsvWriter w;
  std::vector<std::string> feet;
  TerrainFile(const fs::path& path, const fs::path& display, std::vector<std::string> legs)
      : file(path, display), w(display.string(), 1 << 16), feet(std::move(legs)) {
    w.header(terrainCsvColumns());
  }
};

EstimateFileSink::EstimateFileSink(fs::path dir, fs::path final_dir, OutputWriter::Options options)
    : dir_(std::move(dir)), final_dir_(std::move(final_dir)), options_(options) {}

EstimateFileSink::~EstimateFileSink() = default;

void EstimateFileSink::addConsumer(BlockConsumer consumer, std::function<void()> at_end) {
  if (writer_) throw std::logic_error("EstimateFileSink: consumers are added before begin()");
  consumers_.emplace_back(std::move(consumer), std::move(at_end));
}

void EstimateFileSink::begin(const legged::EstimateLayout& layout) {
  if (writer_) throw std::logic_error("EstimateFileSink: begin() twice");
  layout_ = layout;
  writer_ = std::make_unique<OutputWriter>(dir_, final_dir_, layout, options_);
  for (auto& [fn, at_end] : consumers_) writer_->addConsumer(std::move(fn), std::move(at_end));
  consumers_.clear();
  if (layout.terrain) {
    const fs::path display = (final_dir_.empty() ? dir_ : final_dir_) / "terrain.csv";
    terrain_ = std::make_unique<TerrainFile>(dir_ / "terrain.csv", display, layout.feet);
  }
}

void EstimateFileSink::writeStance(const legged::StanceEstimate& s) {
  if (!terrain_) return;  // a layout without terrain: nothing to write them to
  putStanceRow(terrain_->w, s, terrain_->feet);
  ++stances_;
  terrain_->file.drain(terrain_->w, 1 << 16);
}

void EstimateFileSink::write(const legged::LeggedEstimate& e) {
  if (!block_) {
    block_ = &writer_->acquire();
    in_block_ = 0;
  }
  putEstimate(*block_, in_block_++, e, layout_);
  ++rows_;
  if (in_block_ == block_->capacity()) {
    writer_->submit(*block_, in_block_);
    block_ = nullptr;
  }
}

void EstimateFileSink::end() {
  if (block_) {
    writer_->submit(*block_, in_block_);
    block_ = nullptr;
  }
}

void EstimateFileSink::finish() {
  if (writer_) writer_->finish();
  if (terrain_) terrain_->file.commit(terrain_->w);
}

}  // namespace proprio::data
