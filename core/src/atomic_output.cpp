#include "proprio/core/atomic_output.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio {

namespace fs = std::filesystem;

namespace {
std::string uniqueSuffix() {
  static std::atomic<unsigned> counter{0};
  return ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

fs::path parentOrDot(const fs::path& p) {
  const fs::path parent = p.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}
}  // namespace

void writeFileAtomic(const fs::path& path, std::string_view content) {
  std::error_code ec;
  fs::create_directories(parentOrDot(path), ec);
  if (ec) throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot create folder: " + ec.message());
  const fs::path tmp = path.string() + uniqueSuffix();
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot open for writing");
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      throw InputError(ErrorKind::kIo, path.string(), 0, 0, "write failed (disk full?)");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot rename into place: " + ec.message());
  }
}

StagedDirectory::StagedDirectory(fs::path target) : target_(std::move(target)) {
  if (target_.filename().empty()) target_ = target_.parent_path();
  std::error_code ec;
  fs::create_directories(parentOrDot(target_), ec);
  if (ec) throw InputError(ErrorKind::kIo, target_.string(), 0, 0, "cannot create parent folder: " + ec.message());
  staging_ = parentOrDot(target_) / ("." + target_.filename().string() + uniqueSuffix());
  fs::create_directories(staging_, ec);
  // The error names the target: the staging folder is an implementation detail.
  if (ec) throw InputError(ErrorKind::kIo, target_.string(), 0, 0, "cannot create a staging folder beside it: " + ec.message());
}

StagedDirectory::~StagedDirectory() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagedDirectory::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_)) {
    old = parentOrDot(target_) / ("." + target_.filename().string() + ".old" + uniqueSuffix());
    fs::rename(target_, old, ec);
    if (ec) throw InputError(ErrorKind::kIo, target_.string(), 0, 0, "cannot move the old output aside: " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ec2;
    if (!old.empty()) fs::rename(old, target_, ec2);
    throw InputError(ErrorKind::kIo, target_.string(), 0, 0, "cannot rename into place: " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace proprio
