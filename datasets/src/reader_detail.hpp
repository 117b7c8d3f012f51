// Per-file readers of dataset format v1 (private to proprio::datasets; used by readDataset and
// validateDataset). Each throws InputError at the first problem in its file; `threads` parse
// blocks of the file's lines concurrently (the result and the first error do not depend on it).
#pragma once

#include <filesystem>

#include "proprio/datasets/dataset.hpp"

namespace proprio::data::detail {

DatasetMeta readMeta(const std::filesystem::path& meta_path);
ImuStream readImu(const std::filesystem::path& path, int threads = 1);
JointStream readJoints(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);
GroundTruthStream readGroundTruth(const std::filesystem::path& path, int threads = 1);
ContactStream readContacts(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);

}  // namespace proprio::data::detail
