// Shared by the libFuzzer harnesses of tests/fuzz: the current input as a file (for the readers
// that take a path), and the rule of every harness: an InputError is the expected outcome of a
// malformed input; anything else (another exception, a sanitizer report, a failed check) crashes.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

#include "proprio/core/error.hpp"

namespace proprio::fuzz {

/// A file of this process (in /dev/shm when there is one), rewritten with each input; removed at
/// exit. `name` is its file name (the readers see it in their errors).
class InputFile {
 public:
  explicit InputFile(const std::string& name) {
    const std::filesystem::path shm = "/dev/shm";
    std::error_code ec;
    const std::filesystem::path base = std::filesystem::is_directory(shm, ec) ? shm : std::filesystem::temp_directory_path();
    dir_ = base / ("proprio_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / name).string();
  }
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }
  const std::filesystem::path& dir() const { return dir_; }

  /// Replaces the file's content with `size` bytes at `data`.
  const std::string& write(const uint8_t* data, size_t size) const {
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) die("cannot create the input file");
    size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd, data + done, size - done);
      if (n <= 0) die("cannot write the input file");
      done += static_cast<size_t>(n);
    }
    ::close(fd);
    return path_;
  }

  [[noreturn]] void die(const char* what) const {
    std::fprintf(stderr, "fuzz harness: %s (%s)\n", what, path_.c_str());
    std::abort();
  }

 private:
  std::filesystem::path dir_;
  std::string path_;
};

/// Runs `f`; an InputError is expected (returns false), anything else propagates and crashes.
template <typename F>
bool acceptsOrRejects(F&& f) {
  try {
    f();
    return true;
  } catch (const InputError&) {
    return false;
  }
}

/// A check of the harness itself: a failure is a bug in the code under test.
inline void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz check failed: %s\n", what);
    std::abort();
  }
}

inline std::string_view text(const uint8_t* data, size_t size) { return {reinterpret_cast<const char*>(data), size}; }

}  // namespace proprio::fuzz
