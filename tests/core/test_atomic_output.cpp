// Atomic output (writeFileAtomic, StagedDirectory) and the InputError message format.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "temp_dir.hpp"

namespace proprio {
namespace {

namespace fs = std::filesystem;

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::set<std::string> entries(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

TEST(AtomicOutput, WriteFileAtomicLeavesNoTemporaryFiles) {
  test::TempDir dir;
  const fs::path target = dir.path() / "sub" / "deeper" / "out.csv";  // parents are created
  writeFileAtomic(target, "t,x\n0,1\n");
  EXPECT_EQ(readAll(target), "t,x\n0,1\n");
  // Overwrite with a larger and then a smaller content: no trace of the old bytes, no temp files.
  writeFileAtomic(target, std::string(100000, 'a'));
  writeFileAtomic(target, "short");
  EXPECT_EQ(readAll(target), "short");
  EXPECT_EQ(entries(target.parent_path()), (std::set<std::string>{"out.csv"}));
  // Empty content is a valid (empty) file.
  writeFileAtomic(dir.path() / "empty.txt", "");
  EXPECT_EQ(fs::file_size(dir.path() / "empty.txt"), 0u);
  EXPECT_EQ(entries(dir.path()), (std::set<std::string>{"empty.txt", "sub"}));
}

TEST(AtomicOutput, WriteFileAtomicFailureKeepsOldFileAndThrowsIo) {
  test::TempDir dir;
  // The target is an existing non-empty folder: rename fails; the folder stays, no temp file remains.
  const fs::path target = dir.path() / "taken";
  fs::create_directories(target / "inner");
  try {
    writeFileAtomic(target, "data");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
    EXPECT_EQ(e.file(), target.string());
  }
  EXPECT_TRUE(fs::is_directory(target / "inner"));
  EXPECT_EQ(entries(dir.path()), (std::set<std::string>{"taken"}));
}

TEST(AtomicOutput, StagedDirectoryIsRemovedWhenNotCommitted) {
  test::TempDir dir;
  const fs::path target = dir.path() / "result";
  fs::path staging;
  try {
    StagedDirectory out(target);
    staging = out.path();
    EXPECT_EQ(out.target(), target);
    EXPECT_TRUE(fs::is_directory(staging));
    EXPECT_EQ(staging.parent_path(), dir.path());  // beside the target: rename stays on one filesystem
    writeFileAtomic(out.path() / "a.csv", "1\n");
    writeFileAtomic(out.path() / "nested" / "b.csv", "2\n");
    throw std::runtime_error("failure half-way");
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "failure half-way");
  }
  EXPECT_FALSE(fs::exists(staging));
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(AtomicOutput, StagedDirectoryUncommittedKeepsAnOldTarget) {
  test::TempDir dir;
  const fs::path target = dir.path() / "result";
  writeFileAtomic(target / "old.csv", "old\n");
  {
    StagedDirectory out(target);
    writeFileAtomic(out.path() / "new.csv", "new\n");
  }  // not committed
  EXPECT_EQ(entries(target), (std::set<std::string>{"old.csv"}));
  EXPECT_EQ(entries(dir.path()), (std::set<std::string>{"result"}));
}

TEST(AtomicOutput, StagedDirectoryCommitReplacesTheTarget) {
  test::TempDir dir;
  const fs::path target = dir.path() / "result";
  writeFileAtomic(target / "old.csv", "old\n");
  writeFileAtomic(target / "stale" / "x.csv", "x\n");
  {
    StagedDirectory out(target);
    writeFileAtomic(out.path() / "new.csv", "new\n");
    out.commit();
    EXPECT_FALSE(fs::exists(out.path()));
  }
  EXPECT_EQ(entries(target), (std::set<std::string>{"new.csv"}));
  EXPECT_EQ(readAll(target / "new.csv"), "new\n");
  // No staging or ".old" folders are left beside the target.
  EXPECT_EQ(entries(dir.path()), (std::set<std::string>{"result"}));
  // A commit without an old target; a trailing slash names the same target.
  const fs::path fresh = dir.path() / "fresh";
  {
    StagedDirectory out(fresh.string() + "/");
    EXPECT_EQ(out.target(), fresh);
    writeFileAtomic(out.path() / "f.txt", "f");
    out.commit();
  }
  EXPECT_EQ(readAll(fresh / "f.txt"), "f");
  EXPECT_EQ(entries(dir.path()), (std::set<std::string>{"fresh", "result"}));
}

// ----------------------------------------------------------------------------------------------
// InputError
// ----------------------------------------------------------------------------------------------
TEST(InputErrorFormat, FileLineColumnKindMessage) {
  const InputError e(ErrorKind::kBadNumber, "data/imu.csv", 17, 4, "expected a number, got 'x1'");
  EXPECT_STREQ(e.what(), "data/imu.csv:17:4: error [bad-number]: expected a number, got 'x1'");
  EXPECT_EQ(e.kind(), ErrorKind::kBadNumber);
  EXPECT_EQ(e.file(), "data/imu.csv");
  EXPECT_EQ(e.line(), 17);
  EXPECT_EQ(e.column(), 4);
  EXPECT_EQ(e.message(), "expected a number, got 'x1'");
  // Position parts that do not apply are left out.
  EXPECT_STREQ(InputError(ErrorKind::kIo, "meta.yaml", 0, 0, "cannot open").what(), "meta.yaml: error [io]: cannot open");
  EXPECT_STREQ(InputError(ErrorKind::kFieldCount, "j.csv", 3, 0, "too few").what(), "j.csv:3: error [field-count]: too few");
  // Caught as a std::runtime_error, the message keeps the format.
  try {
    throw InputError(ErrorKind::kMissingKey, "robot.yaml", 2, 1, "missing key 'legs'");
  } catch (const std::runtime_error& r) {
    EXPECT_STREQ(r.what(), "robot.yaml:2:1: error [missing-key]: missing key 'legs'");
  }
}

TEST(InputErrorFormat, EveryKindHasADistinctName) {
  const ErrorKind kinds[] = {ErrorKind::kIo,           ErrorKind::kEmptyFile,          ErrorKind::kBadNumber,
                             ErrorKind::kNonFinite,    ErrorKind::kTimeNotIncreasing,  ErrorKind::kMissingColumn,
                             ErrorKind::kUnknownColumn, ErrorKind::kDuplicateColumn,   ErrorKind::kFieldCount,
                             ErrorKind::kMissingKey,   ErrorKind::kBadValue,           ErrorKind::kBadYaml,
                             ErrorKind::kUnsupportedVersion, ErrorKind::kUnknownJoint, ErrorKind::kMissingJoint,
                             ErrorKind::kBadRobot,     ErrorKind::kBadOption,          ErrorKind::kNotABag,
                             ErrorKind::kTruncated,    ErrorKind::kBadRecord,  ErrorKind::kUnsupportedCompression,
                             ErrorKind::kBadDefinition, ErrorKind::kBadFieldPath};
  std::set<std::string> names;
  for (ErrorKind k : kinds) {
    const std::string n(errorKindName(k));
    EXPECT_NE(n, "unknown");
    EXPECT_EQ(n.find(' '), std::string::npos) << n;
    names.insert(n);
  }
  EXPECT_EQ(names.size(), std::size(kinds));
  EXPECT_EQ(errorKindName(ErrorKind::kTimeNotIncreasing), "time-not-increasing");
  EXPECT_EQ(errorKindName(ErrorKind::kBadOption), "bad-option");
}

}  // namespace
}  // namespace proprio
