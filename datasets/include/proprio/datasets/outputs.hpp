// Estimator outputs and their files (datasets/FORMAT.md, "Outputs"): trajectory.csv (every state
// and covariance diagonal), trajectory.tum (for evo), legodom.csv and contacts.csv. The writers
// are atomic; the readers are as strict as the dataset reader.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::data {

class CsvWriter;

/// An estimator's trajectory at its output time stamps (the IMU rate for every proprio
/// estimator). Optional blocks are empty vectors when the estimator does not provide them;
/// otherwise they have size() entries.
struct Trajectory {
  std::string estimator;          ///< "filter", "smoother", "batch", ...
  std::vector<double> t;          ///< [s]
  std::vector<Vec3> p_w_b;        ///< [m]
  std::vector<Quat> q_w_b;        ///< R_w_b
  std::vector<Vec3> v_w_b;        ///< [m/s]
  std::vector<Vec3> gyro_bias;    ///< [rad/s], IMU frame (optional)
  std::vector<Vec3> acc_bias;     ///< [m/s^2], IMU frame (optional)
  std::vector<Vec3> var_p;        ///< diagonal of the position covariance [m^2] (optional)
  std::vector<Vec3> var_v;        ///< velocity covariance diagonal [m^2/s^2] (optional)
  std::vector<Vec3> var_theta;    ///< attitude (right perturbation) covariance diagonal [rad^2] (optional)
  std::vector<Vec3> var_gyro_bias;  ///< [rad^2/s^2] (optional)
  std::vector<Vec3> var_acc_bias;   ///< [m^2/s^4] (optional)
  std::size_t size() const { return t.size(); }
  /// Reserves every block that will be filled (call with the expected sample count).
  void reserve(std::size_t n, bool with_biases, bool with_covariance);
};

/// Per-foot contact estimates at the estimator's rate.
struct ContactEstimates {
  std::vector<std::string> feet;  ///< leg names in model order
  std::vector<double> t;
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> alpha;  ///< binary contact, feet x N
  Eigen::MatrixXd force_norm;  ///< |F| estimated from torques [N], feet x N
  Eigen::MatrixXd weight;      ///< soft-contact probability in [0, 1], feet x N (optional: 0 x 0)
  std::size_t size() const { return t.size(); }
};

/// Raw leg odometry (the paper's eq. 8) at the estimator's rate.
struct LegOdometryLog {
  std::vector<double> t;
  std::vector<Vec3> v_b;      ///< base velocity from the stance legs, base frame [m/s] (NaN-free; zero when n_stance = 0)
  std::vector<Vec3> v_w;      ///< the same rotated into the world with the estimated attitude [m/s]
  std::vector<int> n_stance;  ///< number of stance legs used (0 = no measurement)
  std::size_t size() const { return t.size(); }
};

/// Writes one output file in pieces, for outputs still being computed (`proprio run` writes the
/// rows an estimator has finished while it computes the next): append() consecutive row ranges
/// [begin, end) of `rows` (the object whose blocks fix the header at construction, or one with
/// the same blocks), then commit(). Reads only rows [begin, end) and the blocks' sizes, so another
/// thread may write later rows of the same object meanwhile if it does not resize it. The file
/// appears at `path` only on commit() (atomic); destroyed without commit() it leaves nothing.
/// The write* functions below are one append() of every row. `Rows` is Trajectory
/// (trajectory.csv, or trajectory.tum with `tum`), ContactEstimates or LegOdometryLog. Errors name
/// `display` (the file's final path when `path` is in a folder to be renamed; default: `path`),
/// never the temporary file. OutputWriter (output_writer.hpp) writes an estimator's four files
/// with these, in pieces, on several threads.
template <class Rows>
class OutputFileStream {
 public:
  OutputFileStream(const std::filesystem::path& path, const Rows& layout, bool tum = false,
                   const std::filesystem::path& display = {});
  ~OutputFileStream();
  OutputFileStream(const OutputFileStream&) = delete;
  OutputFileStream& operator=(const OutputFileStream&) = delete;
  void append(const Rows& rows, std::size_t begin, std::size_t end);
  void commit();

  /// For formatting pieces of the file on several threads: a writer for pieces, the text of rows
  /// [begin, end) into `piece` as append() would write it (const: the file is not touched; errors
  /// name the rows' lines), and write(piece) to add the pieces' texts to the file in row order.
  std::unique_ptr<CsvWriter> pieceWriter() const;
  void format(CsvWriter& piece, const Rows& rows, std::size_t begin, std::size_t end) const;
  void write(const CsvWriter& piece);

 private:
  /// Checks rows [begin, end) against the layout and formats them into w.
  void put(CsvWriter& w, const Rows& rows, std::size_t begin, std::size_t end) const;
  struct State;
  std::unique_ptr<State> s_;
};

void writeTrajectoryCsv(const Trajectory& traj, const std::filesystem::path& path);
/// TUM: `t tx ty tz qx qy qz qw`, space separated, no header.
void writeTrajectoryTum(const Trajectory& traj, const std::filesystem::path& path);
void writeContactsCsv(const ContactEstimates& contacts, const std::filesystem::path& path);
void writeLegOdometryCsv(const LegOdometryLog& legodom, const std::filesystem::path& path);

Trajectory readTrajectoryCsv(const std::filesystem::path& path);
ContactEstimates readContactsCsv(const std::filesystem::path& path);
LegOdometryLog readLegOdometryCsv(const std::filesystem::path& path);

}  // namespace proprio::data
