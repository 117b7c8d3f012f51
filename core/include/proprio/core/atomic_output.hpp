// Output that is never left half-written: everything goes to a temporary sibling path first and
// is renamed into place only when complete. A failure (or an exception) leaves the old output, or
// nothing, but never a partial file or folder.
#pragma once

#include <filesystem>
#include <string_view>

namespace proprio {

/// Writes `content` to `path` atomically (temporary file in the same folder, then rename).
/// Creates missing parent folders. Throws InputError(kIo) on failure.
void writeFileAtomic(const std::filesystem::path& path, std::string_view content);

/// Removes the temporary files and folders in `dir` ("<name>.tmp.<pid>.<n>", what
/// writeFileAtomic and StagedDirectory write) whose process no longer runs: what a killed writer
/// left. Returns how many were removed.
std::size_t removeStaleTemporaries(const std::filesystem::path& dir);

/// A folder built under a temporary name beside `target` and renamed to `target` by commit().
/// An existing `target` is replaced only at commit. The destructor removes an uncommitted folder.
/// The constructor first removes what killed writers left beside `target`
/// (removeStaleTemporaries).
class StagedDirectory {
 public:
  explicit StagedDirectory(std::filesystem::path target);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Where to write the folder's files until commit().
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  /// Moves the staging folder to the target (replacing an older target). Throws InputError(kIo).
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace proprio
