// The bags make_bags.py writes (the BagFiles.Generate CTest fixture; generated here when a test
// binary runs alone).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace proprio::test {

inline std::filesystem::path bagDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = PROPRIO_TEST_BAG_DIR;
    if (!std::filesystem::exists(d / "expected.json")) {
      std::filesystem::create_directories(d);
      const std::string cmd = std::string("/usr/bin/python3 ") + PROPRIO_MAKE_BAGS + " suite " + d.string();
      if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "failed: " << cmd;
    }
    return d;
  }();
  return dir;
}

inline std::string bagPath(const std::string& name) { return (bagDir() / name).string(); }

inline std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace proprio::test
