#include "proprio/core/atomic_output.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>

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

/// The pid in a temporary name "<...>.tmp.<pid>.<n>", or 0 when the name is not one.
long tempNamePid(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0) return 0;
  const std::size_t tmp = name.rfind(".tmp.", dot - 1);
  if (tmp == std::string::npos) return 0;
  const char* b = name.data() + tmp + 5;
  const char* e = name.data() + dot;
  long pid = 0;
  const auto r = std::from_chars(b, e, pid);
  if (r.ec != std::errc() || r.ptr != e || pid <= 0) return 0;
  for (const char c : name.substr(dot + 1))
    if (c < '0' || c > '9') return 0;
  return pid;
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

std::size_t removeStaleTemporaries(const fs::path& dir) {
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const long pid = tempNamePid(it->path().filename().string());
    if (pid == 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // its writer may still run
    std::error_code ec2;
    if (fs::remove_all(it->path(), ec2) > 0 && !ec2) ++removed;
  }
  return removed;
}

StagedDirectory::StagedDirectory(fs::path target) : target_(std::move(target)) {
  if (target_.filename().empty()) target_ = target_.parent_path();
  std::error_code ec;
  fs::create_directories(parentOrDot(target_), ec);
  if (ec) throw InputError(ErrorKind::kIo, target_.string(), 0, 0, "cannot create parent folder: " + ec.message());
  removeStaleTemporaries(parentOrDot(target_));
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
