// Per-file readers of dataset format v1 (private to proprio::datasets; used by readDataset and
// validateDataset). Each throws InputError at the first problem in its file; `threads` parse
// blocks of the file's lines concurrently (the result and the first error do not depend on it).
#pragma once

#include <filesystem>
#include <vector>

#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/dataset.hpp"

namespace proprio::data::detail {

DatasetMeta readMeta(const std::filesystem::path& meta_path);
/// Every foot named in meta.foot_segments is a leg of the robot (InputError kBadValue at its key).
void checkFootSegments(const DatasetMeta& meta, const RobotModel& robot, const std::filesystem::path& meta_path);
ImuStream readImu(const std::filesystem::path& path, int threads = 1);
JointStream readJoints(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);
/// joints.csv opened, its header checked against the robot, its lines counted (on `threads`),
/// `js` allocated for its rows, and where each column goes: readJoints without the parse of the
/// rows.
struct JointsFile {
  CsvFile csv;
  int t_col = 0;
  std::vector<CsvFile::ColumnSink> sinks;
};
JointsFile openJoints(const std::filesystem::path& path, const RobotModel& robot, JointStream& js, int threads = 1);
GroundTruthStream readGroundTruth(const std::filesystem::path& path, int threads = 1);
ContactStream readContacts(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);

}  // namespace proprio::data::detail
