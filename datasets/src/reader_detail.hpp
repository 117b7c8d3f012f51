// Per-file readers of dataset format v1 (private to proprio::datasets; used by readDataset and
// validateDataset). Each throws InputError at the first problem in its file; `threads` parse
// blocks of the file's lines concurrently (the result and the first error do not depend on it).
#pragma once

#include <array>
#include <filesystem>
#include <vector>

#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/dataset.hpp"

namespace proprio::data::detail {

DatasetMeta readMeta(const std::filesystem::path& meta_path);
/// Every foot named in meta.foot_segments is a leg of the robot (InputError kBadValue at its key).
void checkFootSegments(const DatasetMeta& meta, const RobotModel& robot, const std::filesystem::path& meta_path);
/// meta.yaml, the robot and the existence of the required files (imu.csv, joints.csv): what
/// comes before the CSV files, into ds (dir, meta, robot).
void readHead(Dataset& ds, const std::filesystem::path& dir);

// Each file's header checked (throwing its errors) and where its columns are, and the sinks that
// store a row's values: shared by the whole-file readers below and the streaming readers
// (stream.cpp), so that both check and report the same things.
struct ImuColumns {
  int t = -1;
  std::array<int, 3> gyro{}, acc{};
};
ImuColumns imuColumns(const CsvFile& csv);
/// Row r at t[r], gyro[r], acc[r].
std::vector<CsvFile::ColumnSink> imuSinks(const CsvFile& csv, const ImuColumns& c, double* t, Vec3* gyro, Vec3* acc);

struct JointColumns {
  int t = -1;
  std::vector<std::array<int, 3>> cols;  ///< per model joint: the columns of .q, .qd, .tau (-1: no .tau)
  bool has_tau = true;  ///< every joint has .tau (false: none has)
};
JointColumns jointColumns(const CsvFile& csv, const RobotModel& robot);
/// Row r at t[r] and column r of the column-major joints x rows arrays q, qd, tau (tau is not
/// written without .tau columns).
std::vector<CsvFile::ColumnSink> jointSinks(const CsvFile& csv, const JointColumns& c, double* t, double* q, double* qd,
                                            double* tau);

struct FeetColumns {
  int t = -1;
  std::vector<int> force, contact;  ///< per model leg the column of .force / .contact; empty when the set is absent
  bool hasForce() const { return !force.empty(); }
  bool hasContact() const { return !contact.empty(); }
};
/// t, then for every leg <leg>.force, or <leg>.contact, or both (each set complete).
FeetColumns feetColumns(const CsvFile& csv, const RobotModel& robot);
/// Row r at t[r], force[r * legs + l], contact[r * legs + l] (flags as numbers, to be checked
/// with flagValue).
std::vector<CsvFile::ColumnSink> feetSinks(const CsvFile& csv, const FeetColumns& c, double* t, double* force,
                                           double* contact);

struct GroundTruthColumns {
  int t = -1;
  std::array<int, 3> p{};
  std::array<int, 4> q{};  ///< qw, qx, qy, qz
  std::array<int, 3> v{-1, -1, -1};  ///< all -1 without velocity columns
  bool hasVelocity() const { return v[0] >= 0; }
};
GroundTruthColumns groundTruthColumns(const CsvFile& csv);
/// Row r at t[r], p[r], q[r] (then to be checked with checkQuaternion), v[r] (with velocity).
std::vector<CsvFile::ColumnSink> groundTruthSinks(const CsvFile& csv, const GroundTruthColumns& c, double* t, Vec3* p,
                                                  Quat* q, Vec3* v);

struct ContactColumns {
  int t = -1;
  std::vector<std::array<int, 4>> cols;  ///< per model leg: .contact, .fx, .fy, .fz
};
ContactColumns contactColumns(const CsvFile& csv, const RobotModel& robot);
/// Row r at t[r], the legs' flags (as numbers, then to be checked with flagValue) at
/// flags[r * legs + l] and force_w[(3 legs) r + 3 l + i].
std::vector<CsvFile::ColumnSink> contactSinks(const CsvFile& csv, const ContactColumns& c, double* t, double* flags,
                                              double* force_w);

/// The time stamps of a sensor stream are seconds: the median step of its first rows (t[0..n),
/// up to 1001 used) must give a rate within 1 Hz .. 100 kHz. Otherwise InputError(kBadValue) at
/// the second row's time field, naming the unit the stamps look like (nanoseconds, microseconds,
/// milliseconds). Fewer than two rows: nothing to check.
void checkTimeUnit(const double* t, std::size_t n, const CsvFile& csv, int time_column);

ImuStream readImu(const std::filesystem::path& path, int threads = 1);
JointStream readJoints(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);
GroundTruthStream readGroundTruth(const std::filesystem::path& path, int threads = 1);
ContactStream readContacts(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);
FeetStream readFeet(const std::filesystem::path& path, const RobotModel& robot, int threads = 1);

}  // namespace proprio::data::detail
