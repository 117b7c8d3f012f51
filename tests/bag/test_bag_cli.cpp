// `proprio bag-info` on bags written by make_bags.py: the summary, per-topic counts and rates,
// and exit code 2 with the error's position on a bad bag.
#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <sstream>

#include "bag_files.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace {

using proprio::test::bagPath;
using proprio::test::runCommand;

// The row of `topic` in bag-info's table, split on blanks.
std::vector<std::string> topicRow(const std::string& out, const std::string& topic) {
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    if (!w.empty() && w[0] == topic) return w;
  }
  return {};
}

TEST(BagInfoCommand, PrintsTopicsCountsRatesAndSpans) {
  int code = -1;
  const std::string path = bagPath("basic_lz4.bag");
  const std::string out = runCommand(std::string(PROPRIO_CLI) + " bag-info " + path, code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("path:         " + path), std::string::npos) << out;
  EXPECT_NE(out.find("version:      2.0"), std::string::npos) << out;
  EXPECT_NE(out.find("duration:     0.990 s"), std::string::npos) << out;
  EXPECT_NE(out.find("start:        2023-11-14 22:13:20.000 UTC (1700000000.000000500)"), std::string::npos) << out;
  EXPECT_NE(out.find("end:          2023-11-14 22:13:20.990 UTC (1700000000.990001000)"), std::string::npos) << out;
  EXPECT_NE(out.find("messages:     205"), std::string::npos) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("compression:  lz4 \\[([0-9]+)/\\1 chunks; [0-9.]+% of 0\\.1 MB\\]"))) << out;
  // topic, type, messages, rate [Hz], span [s], first [s], last [s]
  const std::map<std::string, std::vector<std::string>> want = {
      {"/imu", {"/imu", "sensor_msgs/Imu", "100", "100.0", "0.990", "1700000000.000", "1700000000.990"}},
      {"/joint_states", {"/joint_states", "sensor_msgs/JointState", "50", "50.0", "0.980", "1700000000.000", "1700000000.980"}},
      {"/low_state", {"/low_state", "unitree_legged_msgs/LowState", "25", "25.0", "0.960", "1700000000.000", "1700000000.960"}},
      {"/odom", {"/odom", "nav_msgs/Odometry", "20", "20.0", "0.950", "1700000000.000", "1700000000.950"}},
      {"/pose", {"/pose", "geometry_msgs/PoseStamped", "10", "10.0", "0.900", "1700000000.000", "1700000000.900"}}};
  for (const auto& [topic, row] : want) EXPECT_EQ(topicRow(out, topic), row) << out;
}

TEST(BagInfoCommand, UncompressedBag) {
  int code = -1;
  const std::string out = runCommand(std::string(PROPRIO_CLI) + " bag-info " + bagPath("basic_none.bag"), code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("compression:  none \\[([0-9]+)/\\1 chunks\\]"))) << out;
}

TEST(BagInfoCommand, BadBagExitsWithTwo) {
  const proprio::test::TempDir dir;
  const std::string bytes = proprio::test::readBytes(bagPath("basic_bz2.bag"));
  const auto cut = dir.write("cut.bag", bytes.substr(0, bytes.size() - 100));
  int code = -1;
  std::string out = runCommand(std::string(PROPRIO_CLI) + " bag-info " + cut.string(), code);
  EXPECT_EQ(code, 2) << out;
  // The position is the byte offset of the record the file ends in (a chunk info of the index).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(":([0-9]+): error \\[truncated\\]: at byte offset ([0-9]+): (.*)"))) << out;
  EXPECT_EQ(m[1], m[2]);
  EXPECT_GT(std::stoull(m[1]), bytes.size() - 200);
  EXPECT_NE(m[3].str().find("truncated bag"), std::string::npos) << out;
  EXPECT_EQ(out.rfind(cut.string(), 0), 0u) << out;
  EXPECT_EQ(out.find("topics:"), std::string::npos) << out;  // nothing printed but the error

  const auto text = dir.write("notes.txt", "not a bag\n");
  out = runCommand(std::string(PROPRIO_CLI) + " bag-info " + text.string(), code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("error [not-a-bag]"), std::string::npos) << out;

  out = runCommand(std::string(PROPRIO_CLI) + " bag-info " + (dir.path() / "missing.bag").string(), code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("error [io]: cannot open the bag"), std::string::npos) << out;
}

}  // namespace
