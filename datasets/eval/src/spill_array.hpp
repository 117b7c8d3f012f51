// An array of fixed-size records too long to keep in memory: appended in order to an unnamed
// temporary file (it has no name, so nothing is ever left behind or shown), read back by index
// through a small cache of blocks. Memory: the cache, whatever the length. Private to
// proprio::eval (the evaluation of a long run keeps its ground-truth-rate samples here).
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <type_traits>
#include <vector>

#include "proprio/core/error.hpp"

namespace proprio::eval::detail {

template <class T>
class SpillArray {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  static constexpr std::size_t kBlock = 2048;  ///< records per block
  static constexpr std::size_t kCached = 8;    ///< blocks held for reading

  /// `dir`: where the temporary file is made; `label`: what I/O errors name (never the path).
  SpillArray(const std::filesystem::path& dir, std::string label) : label_(std::move(label)) {
    const std::string d = dir.empty() ? std::string(".") : dir.string();
#ifdef O_TMPFILE
    fd_ = ::open(d.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
    if (fd_ < 0) {  // no O_TMPFILE here: a named file, unlinked at once
      std::string name = (std::filesystem::path(d) / ".proprio-spill.XXXXXX").string();
      fd_ = ::mkstemp(name.data());
      if (fd_ >= 0) ::unlink(name.c_str());
    }
    if (fd_ < 0) fail("cannot create a temporary file");
    tail_.reserve(kBlock);
    for (auto& c : cache_) c.block = kNone;
  }
  ~SpillArray() {
    if (fd_ >= 0) ::close(fd_);
  }
  SpillArray(const SpillArray&) = delete;
  SpillArray& operator=(const SpillArray&) = delete;

  void push_back(const T& x) {
    tail_.push_back(x);
    if (tail_.size() == kBlock) flushTail();
  }
  std::size_t size() const { return flushed_ * kBlock + tail_.size(); }
  bool empty() const { return size() == 0; }

  /// Record i (i < size()); the reference is valid until the next call.
  const T& operator[](std::size_t i) const {
    const std::size_t b = i / kBlock;
    if (b == flushed_) return tail_[i - b * kBlock];
    if (last_ && last_->block == b) return last_->data[i - b * kBlock];
    // Least recently used of a few blocks: enough for the few cursors a pass moves at once.
    Cached* c = &cache_[0];
    for (auto& e : cache_) {
      if (e.block == b) {
        c = &e;
        break;
      }
      if (e.used < c->used) c = &e;
    }
    if (c->block != b) {
      c->data.resize(kBlock);
      readAt(c->data.data(), kBlock * sizeof(T), static_cast<off_t>(b * kBlock * sizeof(T)));
      c->block = b;
    }
    c->used = ++clock_;
    last_ = c;
    return c->data[i - b * kBlock];
  }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size() - 1]; }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  struct Cached {
    std::size_t block = kNone;
    std::size_t used = 0;
    std::vector<T> data;
  };

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(ErrorKind::kIo, label_, 0, 0, what + " for the evaluation's samples: " + std::strerror(errno));
  }
  void flushTail() {
    const char* p = reinterpret_cast<const char*>(tail_.data());
    std::size_t left = tail_.size() * sizeof(T);
    off_t at = static_cast<off_t>(flushed_ * kBlock * sizeof(T));
    while (left > 0) {
      const ssize_t n = ::pwrite(fd_, p, left, at);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail("cannot write a temporary file");
      }
      p += n;
      at += n;
      left -= static_cast<std::size_t>(n);
    }
    ++flushed_;
    tail_.clear();
  }
  void readAt(T* out, std::size_t bytes, off_t at) const {
    char* p = reinterpret_cast<char*>(out);
    while (bytes > 0) {
      const ssize_t n = ::pread(fd_, p, bytes, at);
      if (n <= 0) {
        if (n < 0 && errno == EINTR) continue;
        fail("cannot read back a temporary file");
      }
      p += n;
      at += n;
      bytes -= static_cast<std::size_t>(n);
    }
  }

  std::string label_;
  int fd_ = -1;
  std::vector<T> tail_;         ///< records after the last full block
  std::size_t flushed_ = 0;     ///< full blocks in the file
  mutable Cached cache_[kCached];
  mutable std::size_t clock_ = 0;
  mutable Cached* last_ = nullptr;
};

}  // namespace proprio::eval::detail
