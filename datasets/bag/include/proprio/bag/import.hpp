// Importing a ROS1 bag into a proprio dataset (datasets/FORMAT.md) by an ImportMap
// (import_map.hpp): `proprio import bag BAG --map MAP.yaml --out DIR`.
//
// importBag reads the mapped topics in one pass (BagReader::forEachMessage), takes each sample's
// time stamp from `header.stamp` or the receive time, sorts every stream by stamp (counting the
// messages that arrived out of stamp order), drops samples whose stamp equals the previous one
// (counted), subtracts a common time origin, and reports per stream the counts, rate, span and
// gaps. writeImport writes the dataset folder, feet.csv and import.json atomically.
//
// Errors are InputErrors: a map problem that needs the bag or the robot to be seen (a topic the
// bag lacks, with the bag's topics and types; a field path the message type lacks, with the type
// and its fields; a joint name absent from the message's name list; a robot joint or leg not
// mapped or unknown; a type without a default for a field the map leaves out, such as a torque)
// is reported at the map's line and column; a problem of the data (a non-finite value, a zero
// header stamp, a quaternion that is not unit) names the bag, the topic and the message number.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "proprio/bag/bag_reader.hpp"
#include "proprio/bag/import_map.hpp"
#include "proprio/datasets/dataset.hpp"

namespace proprio::bag {

/// A step longer than ImportMap::gap_factor times the median step.
struct GapReport {
  double t = 0.0;         ///< [s] the last sample before the gap (dataset time)
  double length_s = 0.0;  ///< [s] the step
};

struct StreamReport {
  std::string file;   ///< "imu.csv", "joints.csv", "groundtruth.csv", "feet.csv"
  std::string topic;
  std::string type;   ///< the message type ("a|b" when the topic has several)
  TimeSource time = TimeSource::kHeader;
  std::size_t messages = 0;      ///< read from the bag
  std::size_t rows = 0;          ///< written
  std::size_t duplicates = 0;    ///< dropped: the same time stamp as the sample before (the first received is kept)
  std::size_t out_of_order = 0;  ///< messages stamped earlier than the message received before them (sorted)
  double t_first = 0.0, t_last = 0.0;  ///< [s] dataset time
  double median_step_s = 0.0;
  double rate_hz = 0.0;  ///< 1 / median step (0 with one row)
  std::vector<GapReport> gaps;
};

struct ImportReport {
  std::string bag;  ///< the bag's path as given
  std::string map;  ///< the map's file
  std::string robot;  ///< the robot's name (shipped) or config path
  /// Subtracted from every stamp: dataset t = stamp - t_origin [s]. Given as whole seconds and
  /// nanoseconds so that it is exact.
  int64_t t_origin_ns = 0;
  std::vector<StreamReport> streams;
  std::vector<std::string> notes;  ///< e.g. a robot config referenced by its absolute path
};

/// feet.csv: per robot leg (model order) the foot sensor's value times the map's scale; column k
/// of `force` is sample k, row l is leg l.
struct FootForceStream {
  std::vector<std::string> legs;
  std::vector<double> t;
  Eigen::MatrixXd force;
  std::size_t size() const { return t.size(); }
};

struct ImportResult {
  /// The dataset (meta, robot, imu, joints, optional ground truth). For a robot given by config,
  /// `dataset.dir` is the folder from which writeDataset copies it (the config's parent folder's
  /// parent), and `meta.robot_config` the config relative to it.
  data::Dataset dataset;
  std::optional<FootForceStream> feet;
  ImportReport report;
};

/// Applies `map` to `bag` (see above). `map` is validated first. Nothing is written.
ImportResult importBag(const BagReader& bag, const ImportMap& map);

/// import.json: the report as JSON (bag, map, robot, t_origin_s, t_origin_ns, streams with their
/// counts, rates, spans and gaps, notes).
std::string importReportJson(const ImportReport& report);

/// Writes the dataset of `result` to `out` with feet.csv (when mapped) and import.json, all in one
/// atomic step (data::writeDataset with extra files): nothing appears at `out` unless every file
/// is complete; an older folder is replaced only then. `out` must not be an existing file.
void writeImport(const ImportResult& result, const std::filesystem::path& out);

}  // namespace proprio::bag
