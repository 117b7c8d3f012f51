// Runs a shell command line for the tests that drive the `proprio` binary: its exit status and
// its standard output and error, together.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace proprio::test {

/// Output (stdout and stderr) of `cmd`; `code` is its exit status (-1 if it did not exit).
inline std::string runCommand(const std::string& cmd, int& code) {
  std::string out;
  code = -1;
  FILE* pipe = ::popen((cmd + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  const int status = ::pclose(pipe);
  code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

}  // namespace proprio::test
