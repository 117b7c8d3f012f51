// Estimator output files (datasets/FORMAT.md, "Outputs").
#include "proprio/datasets/outputs.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "io_util.hpp"
#include "proprio/datasets/csv.hpp"

namespace proprio::data {

namespace {

using Names3 = std::array<std::string, 3>;

/// Output precision (datasets/FORMAT.md, "Output precision"). Time stamps are written exactly
/// (shortest round trip): they are the input's time stamps and the evaluation matches them.
constexpr int kMetreDecimals = 9;     ///< positions [m] and velocities [m/s]: 1 nm, 1 nm/s
constexpr int kQuatDecimals = 12;     ///< quaternion components: 1e-12
constexpr int kBiasDecimals = 12;     ///< biases [rad/s], [m/s^2]: 1e-12
constexpr int kVarianceDigits = 7;    ///< covariance diagonals: 7 significant digits
constexpr int kForceDecimals = 6;     ///< contact force norms [N]: 1 uN
constexpr int kWeightDecimals = 9;    ///< soft-contact probabilities
/// Text a writer accumulates before it goes to the file (the buffer is reused).
constexpr std::size_t kChunkBytes = std::size_t{1} << 20;
constexpr std::size_t kWriterReserve = kChunkBytes + (std::size_t{1} << 16);
/// A piece writer starts small and grows to its pieces' size (then is reused).
constexpr std::size_t kPieceReserve = std::size_t{1} << 18;

/// Optional Vec3 blocks of trajectory.csv in file order, with their member.
struct TrajBlock {
  Names3 names;
  std::vector<Vec3> Trajectory::*member;
};

const std::array<TrajBlock, 7>& trajectoryOptionalBlocks() {
  static const std::array<TrajBlock, 7> blocks{{
      {{"bgx", "bgy", "bgz"}, &Trajectory::gyro_bias},
      {{"bax", "bay", "baz"}, &Trajectory::acc_bias},
      {{"var_px", "var_py", "var_pz"}, &Trajectory::var_p},
      {{"var_vx", "var_vy", "var_vz"}, &Trajectory::var_v},
      {{"var_thx", "var_thy", "var_thz"}, &Trajectory::var_theta},
      {{"var_bgx", "var_bgy", "var_bgz"}, &Trajectory::var_gyro_bias},
      {{"var_bax", "var_bay", "var_baz"}, &Trajectory::var_acc_bias},
  }};
  return blocks;
}

void requireSize(std::size_t got, std::size_t n, const char* what, const std::filesystem::path& path) {
  if (got != n)
    throw std::invalid_argument(path.string() + ": " + what + " has " + std::to_string(got) + " entries, expected " +
                                std::to_string(n));
}

void checkTrajectory(const Trajectory& traj, const std::filesystem::path& path) {
  const std::size_t n = traj.size();
  requireSize(traj.p_w_b.size(), n, "p_w_b", path);
  requireSize(traj.q_w_b.size(), n, "q_w_b", path);
  requireSize(traj.v_w_b.size(), n, "v_w_b", path);
  for (const auto& b : trajectoryOptionalBlocks()) {
    const auto& v = traj.*(b.member);
    if (!v.empty()) requireSize(v.size(), n, b.names[0].c_str(), path);
  }
}

void putFixed(CsvWriter& w, const Vec3& v, int decimals) {
  w.fieldFixed(v.x(), decimals);
  w.fieldFixed(v.y(), decimals);
  w.fieldFixed(v.z(), decimals);
}

void putSignificant(CsvWriter& w, const Vec3& v, int digits) {
  w.fieldSignificant(v.x(), digits);
  w.fieldSignificant(v.y(), digits);
  w.fieldSignificant(v.z(), digits);
}

/// Blocks 0, 1 of trajectoryOptionalBlocks() are biases, the rest variances.
void putBlock(CsvWriter& w, std::size_t block, const Vec3& v) {
  if (block < 2)
    putFixed(w, v, kBiasDecimals);
  else
    putSignificant(w, v, kVarianceDigits);
}

void putQuatFixed(CsvWriter& w, double a, double b, double c, double d) {
  w.fieldFixed(a, kQuatDecimals);
  w.fieldFixed(b, kQuatDecimals);
  w.fieldFixed(c, kQuatDecimals);
  w.fieldFixed(d, kQuatDecimals);
}

std::string fileLabel(const std::filesystem::path& path) { return path.string(); }

}  // namespace

void Trajectory::reserve(std::size_t n, bool with_biases, bool with_covariance) {
  t.reserve(n);
  p_w_b.reserve(n);
  q_w_b.reserve(n);
  v_w_b.reserve(n);
  if (with_biases) {
    gyro_bias.reserve(n);
    acc_bias.reserve(n);
  }
  if (with_covariance) {
    var_p.reserve(n);
    var_v.reserve(n);
    var_theta.reserve(n);
    if (with_biases) {
      var_gyro_bias.reserve(n);
      var_acc_bias.reserve(n);
    }
  }
}

// One State for every Rows type; each specialisation uses the members it needs.
template <class Rows>
struct OutputFileStream<Rows>::State {
  std::filesystem::path path;  ///< what errors name
  detail::AtomicFileWriter file;
  char sep;
  CsvWriter w;  ///< the header, then the rows append() formats
  bool tum = false;
  std::vector<std::size_t> blocks;  ///< trajectory.csv: optional blocks present, in file order
  std::vector<std::string> feet;    ///< contacts.csv: feet in column order
  bool with_weight = false;         ///< contacts.csv: .weight columns
  State(const std::filesystem::path& p, const std::filesystem::path& display, char separator)
      : path(display.empty() ? p : display),
        file(p, path),
        sep(separator),
        w(fileLabel(path), kWriterReserve, separator) {}
};

template <class Rows>
OutputFileStream<Rows>::~OutputFileStream() = default;

template <class Rows>
void OutputFileStream<Rows>::append(const Rows& rows, std::size_t begin, std::size_t end) {
  if (begin > end || end > rows.size()) throw std::invalid_argument(s_->path.string() + ": rows out of range");
  constexpr std::size_t kRowsPerDrain = 2048;  // then the text goes to the file
  for (std::size_t b = begin; b < end;) {
    const std::size_t e = std::min(end, b + kRowsPerDrain);
    put(s_->w, rows, b, e);
    s_->file.drain(s_->w, kChunkBytes);
    b = e;
  }
}

template <class Rows>
void OutputFileStream<Rows>::commit() {
  s_->file.commit(s_->w);
}

template <class Rows>
std::unique_ptr<CsvWriter> OutputFileStream<Rows>::pieceWriter() const {
  return std::make_unique<CsvWriter>(fileLabel(s_->path), kPieceReserve, s_->sep);
}

template <class Rows>
void OutputFileStream<Rows>::format(CsvWriter& piece, const Rows& rows, std::size_t begin, std::size_t end) const {
  if (begin > end || end > rows.size()) throw std::invalid_argument(s_->path.string() + ": rows out of range");
  put(piece, rows, begin, end);
}

template <class Rows>
void OutputFileStream<Rows>::write(const CsvWriter& piece) {
  s_->file.drain(s_->w, 0);  // the header, before the first piece
  s_->file.write(piece.str());
}

// ------------------------------------------------------------------------------------------------
// trajectory.csv and .tum
// ------------------------------------------------------------------------------------------------
template <>
OutputFileStream<Trajectory>::OutputFileStream(const std::filesystem::path& path, const Trajectory& layout, bool tum,
                                               const std::filesystem::path& display) {
  checkTrajectory(layout, display.empty() ? path : display);
  s_ = std::make_unique<State>(path, display, tum ? ' ' : ',');
  s_->tum = tum;
  if (tum) return;  // no header
  std::vector<std::string> cols{"t", "px", "py", "pz", "qw", "qx", "qy", "qz", "vx", "vy", "vz"};
  const auto& blocks = trajectoryOptionalBlocks();
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    if ((layout.*(blocks[b].member)).empty()) continue;
    cols.insert(cols.end(), blocks[b].names.begin(), blocks[b].names.end());
    s_->blocks.push_back(b);
  }
  s_->w.header(cols);
}

template <>
void OutputFileStream<Trajectory>::put(CsvWriter& w, const Trajectory& traj, std::size_t begin, std::size_t end) const {
  checkTrajectory(traj, s_->path);
  if (s_->tum) {
    for (std::size_t k = begin; k < end; ++k) {
      w.fieldTime(traj.t[k]);
      putFixed(w, traj.p_w_b[k], kMetreDecimals);
      const Quat& q = traj.q_w_b[k];
      putQuatFixed(w, q.x(), q.y(), q.z(), q.w());
      w.endRow();
    }
    return;
  }
  if (begin == end) return;
  const auto& blocks = trajectoryOptionalBlocks();
  for (std::size_t b = 0; b < blocks.size(); ++b)
    if ((traj.*(blocks[b].member)).empty() == (std::find(s_->blocks.begin(), s_->blocks.end(), b) != s_->blocks.end()))
      throw std::invalid_argument(s_->path.string() + ": a chunk's optional blocks differ from the first chunk's");
  std::array<const std::vector<Vec3>*, 7> extra{};
  for (std::size_t i = 0; i < s_->blocks.size(); ++i) extra[i] = &(traj.*(blocks[s_->blocks[i]].member));
  for (std::size_t k = begin; k < end; ++k) {
    w.fieldTime(traj.t[k]);
    putFixed(w, traj.p_w_b[k], kMetreDecimals);
    const Quat& q = traj.q_w_b[k];
    putQuatFixed(w, q.w(), q.x(), q.y(), q.z());
    putFixed(w, traj.v_w_b[k], kMetreDecimals);
    for (std::size_t i = 0; i < s_->blocks.size(); ++i) putBlock(w, s_->blocks[i], (*extra[i])[k]);
    w.endRow();
  }
}

void writeTrajectoryCsv(const Trajectory& traj, const std::filesystem::path& path) {
  OutputFileStream<Trajectory> out(path, traj);
  out.append(traj, 0, traj.size());
  out.commit();
}

void writeTrajectoryTum(const Trajectory& traj, const std::filesystem::path& path) {
  OutputFileStream<Trajectory> out(path, traj, /*tum=*/true);
  out.append(traj, 0, traj.size());
  out.commit();
}

Trajectory readTrajectoryCsv(const std::filesystem::path& path) {
  CsvFile csv = CsvFile::open(path);
  detail::HeaderSchema schema(csv);
  const int t_col = schema.require("t");
  const auto p = schema.requireBlock({"px", "py", "pz"});
  const std::array<int, 4> q{schema.require("qw"), schema.require("qx"), schema.require("qy"), schema.require("qz")};
  const auto v = schema.requireBlock({"vx", "vy", "vz"});
  std::vector<std::array<int, 3>> extra_idx;
  for (const auto& b : trajectoryOptionalBlocks()) extra_idx.push_back(schema.optionalBlock(b.names));
  schema.check("t,px,py,pz,qw,qx,qy,qz,vx,vy,vz and the optional bias and var_ blocks");
  csv.parseRows(t_col);

  Trajectory traj;
  traj.estimator = path.stem().string();
  const std::size_t n = csv.rows();
  traj.t = detail::timeColumn(csv, t_col);
  traj.p_w_b.resize(n);
  traj.q_w_b.resize(n);
  traj.v_w_b.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    traj.p_w_b[r] = detail::vec3At(csv, r, p);
    traj.q_w_b[r] = detail::quaternionAt(csv, r, q);
    traj.v_w_b[r] = detail::vec3At(csv, r, v);
  }
  const auto& blocks = trajectoryOptionalBlocks();
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    if (extra_idx[b][0] < 0) continue;
    auto& dst = traj.*(blocks[b].member);
    dst.resize(n);
    for (std::size_t r = 0; r < n; ++r) dst[r] = detail::vec3At(csv, r, extra_idx[b]);
    if (b >= 2) {  // variances
      for (std::size_t r = 0; r < n; ++r)
        for (int i = 0; i < 3; ++i)
          if (dst[r][i] < 0.0)
            throw csv.errorAt(ErrorKind::kBadValue, r, extra_idx[b][static_cast<std::size_t>(i)],
                              "variance '" + blocks[b].names[static_cast<std::size_t>(i)] + "' is negative");
    }
  }
  return traj;
}

// ------------------------------------------------------------------------------------------------
// contacts.csv (estimates)
// ------------------------------------------------------------------------------------------------
namespace {

void checkContacts(const ContactEstimates& c, const std::filesystem::path& path) {
  const auto nf = static_cast<Eigen::Index>(c.feet.size());
  const auto nn = static_cast<Eigen::Index>(c.size());
  if (c.alpha.rows() != nf || c.alpha.cols() != nn)
    throw std::invalid_argument(path.string() + ": alpha must be feet x samples");
  if (c.force_norm.rows() != nf || c.force_norm.cols() != nn)
    throw std::invalid_argument(path.string() + ": force_norm must be feet x samples");
  if (c.weight.size() != 0 && (c.weight.rows() != nf || c.weight.cols() != nn))
    throw std::invalid_argument(path.string() + ": weight must be feet x samples or empty");
}

}  // namespace

template <>
OutputFileStream<ContactEstimates>::OutputFileStream(const std::filesystem::path& path, const ContactEstimates& layout,
                                                     bool /*tum*/, const std::filesystem::path& display) {
  checkContacts(layout, display.empty() ? path : display);
  s_ = std::make_unique<State>(path, display, ',');
  s_->feet = layout.feet;
  s_->with_weight = layout.weight.size() != 0;
  std::vector<std::string> cols{"t"};
  for (const auto& f : layout.feet) {
    cols.push_back(f + ".alpha");
    cols.push_back(f + ".force");
    if (s_->with_weight) cols.push_back(f + ".weight");
  }
  s_->w.header(cols);
}

template <>
void OutputFileStream<ContactEstimates>::put(CsvWriter& w, const ContactEstimates& c, std::size_t begin,
                                             std::size_t end) const {
  checkContacts(c, s_->path);
  if (begin == end) return;
  if (c.feet != s_->feet || (c.weight.size() != 0) != s_->with_weight)
    throw std::invalid_argument(s_->path.string() + ": a chunk's feet or weights differ from the first chunk's");
  const auto nf = static_cast<Eigen::Index>(c.feet.size());
  for (auto k = static_cast<Eigen::Index>(begin); k < static_cast<Eigen::Index>(end); ++k) {
    w.fieldTime(c.t[static_cast<std::size_t>(k)]);
    for (Eigen::Index f = 0; f < nf; ++f) {
      w.field(static_cast<long long>(c.alpha(f, k) != 0 ? 1 : 0));
      w.fieldFixed(c.force_norm(f, k), kForceDecimals);
      if (s_->with_weight) w.fieldFixed(c.weight(f, k), kWeightDecimals);
    }
    w.endRow();
  }
}

void writeContactsCsv(const ContactEstimates& c, const std::filesystem::path& path) {
  OutputFileStream<ContactEstimates> out(path, c);
  out.append(c, 0, c.size());
  out.commit();
}

ContactEstimates readContactsCsv(const std::filesystem::path& path) {
  CsvFile csv = CsvFile::open(path);
  detail::HeaderSchema schema(csv);
  const int t_col = schema.require("t");
  // Feet in the order of their first column; suffixes .alpha, .force and the optional .weight.
  struct FootCols {
    std::string name;
    int first = -1;
    int alpha = -1, force = -1, weight = -1;
  };
  std::vector<FootCols> feet;
  for (int c = 0; c < csv.numColumns(); ++c) {
    if (c == t_col) continue;
    const std::string& col = csv.columns()[static_cast<std::size_t>(c)];
    const auto dot = col.rfind('.');
    const std::string foot = dot == std::string::npos ? std::string() : col.substr(0, dot);
    const std::string suffix = dot == std::string::npos ? std::string() : col.substr(dot + 1);
    if (foot.empty() || (suffix != "alpha" && suffix != "force" && suffix != "weight"))
      throw csv.headerError(ErrorKind::kUnknownColumn, c,
                            "unknown column '" + col + "' (expected <foot>.alpha, <foot>.force or <foot>.weight)");
    auto it = std::find_if(feet.begin(), feet.end(), [&](const FootCols& f) { return f.name == foot; });
    if (it == feet.end()) {
      feet.push_back({foot, c});
      it = feet.end() - 1;
    }
    (suffix == "alpha" ? it->alpha : suffix == "force" ? it->force : it->weight) = c;
    schema.markUsed(c);
  }
  schema.check("");  // a missing 't'
  if (feet.empty()) throw csv.missingColumn("no foot columns: expected <foot>.alpha,<foot>.force per foot");
  const bool with_weight = feet.front().weight >= 0;
  for (const auto& f : feet) {
    if (f.alpha < 0) throw csv.headerError(ErrorKind::kMissingColumn, f.first, "foot '" + f.name + "' has no '" + f.name + ".alpha' column");
    if (f.force < 0) throw csv.headerError(ErrorKind::kMissingColumn, f.first, "foot '" + f.name + "' has no '" + f.name + ".force' column");
    if ((f.weight >= 0) != with_weight)
      throw csv.headerError(ErrorKind::kMissingColumn, f.first,
                            "'.weight' columns must be given for every foot or for none (foot '" + f.name + "')");
  }
  csv.parseRows(t_col);

  ContactEstimates out;
  const auto nf = static_cast<Eigen::Index>(feet.size());
  const auto nn = static_cast<Eigen::Index>(csv.rows());
  for (const auto& f : feet) out.feet.push_back(f.name);
  out.t = detail::timeColumn(csv, t_col);
  out.alpha.resize(nf, nn);
  out.force_norm.resize(nf, nn);
  if (with_weight) out.weight.resize(nf, nn);
  for (Eigen::Index k = 0; k < nn; ++k) {
    const auto r = static_cast<std::size_t>(k);
    for (Eigen::Index i = 0; i < nf; ++i) {
      const FootCols& f = feet[static_cast<std::size_t>(i)];
      out.alpha(i, k) = detail::flagAt(csv, r, f.alpha);
      out.force_norm(i, k) = csv.value(r, f.force);
      if (with_weight) {
        const double wv = csv.value(r, f.weight);
        if (wv < 0.0 || wv > 1.0)
          throw csv.errorAt(ErrorKind::kBadValue, r, f.weight, "'" + f.name + ".weight' is a probability: expected a value in [0, 1]");
        out.weight(i, k) = wv;
      }
    }
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// legodom.csv
// ------------------------------------------------------------------------------------------------
namespace {

void checkLegOdometry(const LegOdometryLog& lo, const std::filesystem::path& path) {
  const std::size_t n = lo.size();
  requireSize(lo.v_b.size(), n, "v_b", path);
  requireSize(lo.v_w.size(), n, "v_w", path);
  requireSize(lo.n_stance.size(), n, "n_stance", path);
}

}  // namespace

template <>
OutputFileStream<LegOdometryLog>::OutputFileStream(const std::filesystem::path& path, const LegOdometryLog& layout,
                                                   bool /*tum*/, const std::filesystem::path& display) {
  checkLegOdometry(layout, display.empty() ? path : display);
  s_ = std::make_unique<State>(path, display, ',');
  s_->w.header({"t", "vx_b", "vy_b", "vz_b", "vx_w", "vy_w", "vz_w", "n_stance"});
}

template <>
void OutputFileStream<LegOdometryLog>::put(CsvWriter& w, const LegOdometryLog& lo, std::size_t begin,
                                           std::size_t end) const {
  checkLegOdometry(lo, s_->path);
  for (std::size_t k = begin; k < end; ++k) {
    w.fieldTime(lo.t[k]);
    putFixed(w, lo.v_b[k], kMetreDecimals);
    putFixed(w, lo.v_w[k], kMetreDecimals);
    w.field(static_cast<long long>(lo.n_stance[k]));
    w.endRow();
  }
}

void writeLegOdometryCsv(const LegOdometryLog& lo, const std::filesystem::path& path) {
  OutputFileStream<LegOdometryLog> out(path, lo);
  out.append(lo, 0, lo.size());
  out.commit();
}

template class OutputFileStream<Trajectory>;
template class OutputFileStream<ContactEstimates>;
template class OutputFileStream<LegOdometryLog>;

LegOdometryLog readLegOdometryCsv(const std::filesystem::path& path) {
  CsvFile csv = CsvFile::open(path);
  detail::HeaderSchema schema(csv);
  const int t_col = schema.require("t");
  const auto vb = schema.requireBlock({"vx_b", "vy_b", "vz_b"});
  const auto vw = schema.requireBlock({"vx_w", "vy_w", "vz_w"});
  const int ns = schema.require("n_stance");
  schema.check("t,vx_b,vy_b,vz_b,vx_w,vy_w,vz_w,n_stance");
  csv.parseRows(t_col);
  LegOdometryLog lo;
  const std::size_t n = csv.rows();
  lo.t = detail::timeColumn(csv, t_col);
  lo.v_b.resize(n);
  lo.v_w.resize(n);
  lo.n_stance.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    lo.v_b[r] = detail::vec3At(csv, r, vb);
    lo.v_w[r] = detail::vec3At(csv, r, vw);
    const double s = csv.value(r, ns);
    if (!(s >= 0.0) || s != std::floor(s) || s > 1e6)
      throw csv.errorAt(ErrorKind::kBadValue, r, ns, "'n_stance' is a count: expected a non-negative integer");
    lo.n_stance[r] = static_cast<int>(s);
  }
  return lo;
}

}  // namespace proprio::data
