#include "proprio/sweep/hash.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"

namespace fs = std::filesystem;

namespace proprio::sweep {

void Fnv1a64::update(const void* data, std::size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = h_;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  h_ = h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::uint64_t hashFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(ErrorKind::kIo, file.string(), 0, 0, "cannot open file for reading");
  Fnv1a64 h;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(ErrorKind::kIo, file.string(), 0, 0, "read error");
  return h.value();
}

HashCache::HashCache(fs::path file) : file_(std::move(file)) {
  std::ifstream in(file_);
  if (!in) return;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const auto& [path, e] : j.at("files").items())
      entries_[path] = Entry{e.at("size").get<std::uintmax_t>(), e.at("mtime_ns").get<std::int64_t>(),
                             std::stoull(e.at("hash").get<std::string>(), nullptr, 16)};
  } catch (const std::exception&) {
    entries_.clear();  // a damaged cache is only a slower start
  }
}

std::uint64_t HashCache::fileHash(const fs::path& file) {
  const std::string key = fs::absolute(file).lexically_normal().string();
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) throw InputError(ErrorKind::kIo, file.string(), 0, 0, "cannot read the file size: " + ec.message());
  const auto mtime = fs::last_write_time(file, ec);
  if (ec) throw InputError(ErrorKind::kIo, file.string(), 0, 0, "cannot read the modification time: " + ec.message());
  const std::int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(mtime.time_since_epoch()).count();
  const auto it = entries_.find(key);
  if (it != entries_.end() && it->second.size == size && it->second.mtime_ns == ns) {
    ++hits_;
    return it->second.hash;
  }
  ++misses_;
  const std::uint64_t h = hashFile(file);
  entries_[key] = Entry{size, ns, h};
  dirty_ = true;
  return h;
}

void HashCache::save() const {
  if (!dirty_ || file_.empty()) return;
  nlohmann::json files = nlohmann::json::object();
  for (const auto& [path, e] : entries_) files[path] = {{"size", e.size}, {"mtime_ns", e.mtime_ns}, {"hash", hex64(e.hash)}};
  writeFileAtomic(file_, nlohmann::json{{"what", "proprio sweep file-hash cache: FNV-1a 64 by (path, size, mtime)"},
                                        {"files", files}}
                             .dump(1) +
                             "\n");
}

std::uint64_t hashDataset(const fs::path& dir, HashCache* cache) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "not a dataset folder");
  std::vector<std::pair<std::string, fs::path>> files;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!name.empty() && name[0] == '.') {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (name.find(".tmp.") != std::string::npos) {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) files.emplace_back(fs::relative(it->path(), dir).generic_string(), it->path());
  }
  if (ec) throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());
  Fnv1a64 h;
  for (const auto& [rel, path] : files) {
    const std::uint64_t fh = cache ? cache->fileHash(path) : hashFile(path);
    h.update(rel);
    h.update(std::string_view("\0", 1));
    h.update(hex64(fh));
    h.update("\n");
  }
  return h.value();
}

}  // namespace proprio::sweep
