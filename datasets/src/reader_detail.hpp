// Per-file readers of dataset format v1 (private to proprio::datasets; used by readDataset and
// validateDataset). Each throws InputError at the first problem in its file.
#pragma once

#include <filesystem>

#include "proprio/datasets/dataset.hpp"

namespace proprio::data::detail {

DatasetMeta readMeta(const std::filesystem::path& meta_path);
ImuStream readImu(const std::filesystem::path& path);
JointStream readJoints(const std::filesystem::path& path, const RobotModel& robot);
GroundTruthStream readGroundTruth(const std::filesystem::path& path);
ContactStream readContacts(const std::filesystem::path& path, const RobotModel& robot);

}  // namespace proprio::data::detail
