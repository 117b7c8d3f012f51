// Content hashes of `proprio sweep` (docs/sweep.md, "Hashes"): 64-bit FNV-1a, printed as 16
// lower-case hex digits.
//
//   file hash     FNV-1a 64 of the file's bytes
//   dataset hash  FNV-1a 64 of, for every regular file under the folder in byte order of its
//                 relative path (names starting with '.' and temporaries "*.tmp.*" left out):
//                 "<relative path>\0<file hash as 16 hex digits>\n"
//
// File hashes may be cached by (absolute path, size, modification time in ns): HashCache, a JSON
// file the sweep keeps in its output folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

namespace proprio::sweep {

/// 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
class Fnv1a64 {
 public:
  void update(const void* data, std::size_t size);
  void update(std::string_view s) { update(s.data(), s.size()); }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

/// 16 lower-case hex digits.
std::string hex64(std::uint64_t v);

/// FNV-1a 64 of a file's bytes. Throws InputError(kIo) when it cannot be read.
std::uint64_t hashFile(const std::filesystem::path& file);

/// File hashes cached by (absolute path, size, mtime); load() and save() a JSON file.
class HashCache {
 public:
  HashCache() = default;
  explicit HashCache(std::filesystem::path file);
  /// The file's hash, from the cache when its size and mtime are unchanged.
  std::uint64_t fileHash(const std::filesystem::path& file);
  /// Writes the cache file (atomically) when it changed and has a file.
  void save() const;
  std::size_t hits() const { return hits_; }
  std::size_t misses() const { return misses_; }

 private:
  struct Entry {
    std::uintmax_t size = 0;
    std::int64_t mtime_ns = 0;
    std::uint64_t hash = 0;
  };
  std::filesystem::path file_;
  std::map<std::string, Entry> entries_;
  bool dirty_ = false;
  std::size_t hits_ = 0, misses_ = 0;
};

/// The dataset hash of a folder (see above). Throws InputError(kIo) when it is not a folder.
std::uint64_t hashDataset(const std::filesystem::path& dir, HashCache* cache = nullptr);

}  // namespace proprio::sweep
