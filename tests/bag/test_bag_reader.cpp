// proprio::bag::BagReader on bags written by Debian's python3-rosbag (make_bags.py): the index,
// every compression decoding to the written values, time order across overlapping chunks, and
// malformed bags.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "bag_files.hpp"
#include "proprio/bag/bag_reader.hpp"
#include "proprio/bag/message_value.hpp"
#include "proprio/core/error.hpp"
#include "temp_dir.hpp"

namespace proprio::bag {
namespace {

using test::bagPath;
using test::readBytes;

constexpr uint64_t kT0Ns = 1700000000ull * 1000000000ull;

TEST(BagReader, IndexGivesConnectionsCountsAndSpan) {
  const BagReader bag(bagPath("basic_none.bag"));
  EXPECT_EQ(bag.version(), "2.0");
  EXPECT_EQ(bag.topics(), (std::vector<std::string>{"/imu", "/joint_states", "/low_state", "/odom", "/pose"}));
  const std::map<std::string, std::pair<std::string, uint64_t>> want = {
      {"/imu", {"sensor_msgs/Imu", 100}},           {"/joint_states", {"sensor_msgs/JointState", 50}},
      {"/low_state", {"unitree_legged_msgs/LowState", 25}}, {"/odom", {"nav_msgs/Odometry", 20}},
      {"/pose", {"geometry_msgs/PoseStamped", 10}}};
  ASSERT_EQ(bag.connections().size(), 5u);
  for (const auto& c : bag.connections()) {
    ASSERT_TRUE(want.count(c.topic)) << c.topic;
    EXPECT_EQ(c.type, want.at(c.topic).first);
    EXPECT_EQ(c.message_count, want.at(c.topic).second) << c.topic;
    EXPECT_EQ(c.md5sum.size(), 32u);
    EXPECT_NE(c.message_definition.find("MSG: std_msgs/Header"), std::string::npos) << c.topic;
    EXPECT_FALSE(c.latching);
  }
  EXPECT_EQ(bag.connectionsOnTopic("/imu").at(0)->md5sum, "6a62c6daae103f4ff57a132d6f95cec2");
  EXPECT_EQ(bag.messageCount(), 205u);
  EXPECT_EQ(bag.startTime().toNs(), kT0Ns + 500);              // the first /pose message
  EXPECT_EQ(bag.endTime().toNs(), kT0Ns + 990000000ull + 1000);  // last IMU
  EXPECT_GT(bag.chunks().size(), 5u);  // 4 KiB chunk threshold
  for (const auto& c : bag.chunks()) {
    EXPECT_EQ(c.compression, "none");
    EXPECT_EQ(c.compressed_size, c.uncompressed_size);
  }
}

TEST(BagReader, CompressedChunksAreDescribed) {
  for (const std::string comp : {"bz2", "lz4"}) {
    const BagReader bag(bagPath("basic_" + comp + ".bag"));
    ASSERT_FALSE(bag.chunks().empty());
    for (const auto& c : bag.chunks()) {
      EXPECT_EQ(c.compression, comp);
      EXPECT_LT(c.compressed_size, c.uncompressed_size) << comp;
    }
    EXPECT_EQ(bag.messageCount(), 205u);
  }
}

// Compares one decoded message with make_bags.py's dump of the written message (every leaf).
void expectFieldsEqual(const Value& v, const nlohmann::json& fields, const std::string& context) {
  size_t seen = 0;
  v.forEachLeaf([&](const std::string& path, const Value& leaf) {
    ++seen;
    ASSERT_TRUE(fields.contains(path)) << context << ": decoded leaf " << path << " not written";
    const nlohmann::json& want = fields.at(path);
    switch (leaf.kind()) {
      case Value::Kind::kTime:
      case Value::Kind::kDuration:
        ASSERT_TRUE(want.is_array()) << context << " " << path;
        EXPECT_EQ(leaf.stampValue().sec, want[0].get<int64_t>()) << context << " " << path;
        EXPECT_EQ(leaf.stampValue().nsec, want[1].get<int64_t>()) << context << " " << path;
        break;
      case Value::Kind::kString: EXPECT_EQ(leaf.str(), want.get<std::string>()) << context << " " << path; break;
      case Value::Kind::kFloat: EXPECT_EQ(leaf.toDouble(), want.get<double>()) << context << " " << path; break;
      case Value::Kind::kUInt: EXPECT_EQ(leaf.toUInt(), want.get<uint64_t>()) << context << " " << path; break;
      default: EXPECT_EQ(leaf.toInt(), want.get<int64_t>()) << context << " " << path; break;
    }
  });
  EXPECT_EQ(seen, fields.size()) << context << ": leaf count";
}

TEST(BagReader, EveryCompressionDecodesEveryFieldAsWritten) {
  std::ifstream in(test::bagDir() / "expected.json");
  const nlohmann::json expected = nlohmann::json::parse(in);
  ASSERT_EQ(expected.size(), 205u);
  for (const std::string comp : {"none", "bz2", "lz4"}) {
    const BagReader bag(bagPath("basic_" + comp + ".bag"));
    std::map<uint32_t, MessageSchema> schemas;
    for (const auto& c : bag.connections()) schemas.emplace(c.id, MessageSchema::parse(c.type, c.message_definition));
    size_t k = 0;
    bag.forEachMessage({}, [&](const MessageRef& m) {
      ASSERT_LT(k, expected.size());
      const auto& e = expected[k];
      const std::string context = comp + " message " + std::to_string(k) + " " + m.connection->topic;
      EXPECT_EQ(m.connection->topic, e["topic"].get<std::string>()) << context;
      EXPECT_EQ(m.connection->type, e["type"].get<std::string>()) << context;
      EXPECT_EQ(m.time.sec, e["time"][0].get<uint32_t>()) << context;
      EXPECT_EQ(m.time.nsec, e["time"][1].get<uint32_t>()) << context;
      const Value v = decodeMessage(schemas.at(m.connection->id), m.data);
      expectFieldsEqual(v, e["fields"], context);
      ++k;
    });
    EXPECT_EQ(k, expected.size()) << comp;
  }
}

TEST(BagReader, MessagesComeInTimeOrderAcrossOverlappingChunks) {
  const BagReader bag(bagPath("basic_lz4.bag"));
  std::vector<std::string> topics;
  Time last;
  bag.forEachMessage({}, [&](const MessageRef& m) {
    EXPECT_GE(m.time, last);
    last = m.time;
    topics.push_back(m.connection->topic);
  });
  ASSERT_EQ(topics.size(), 205u);
  // /pose was written last but is stamped over the whole second: its first message (t0 + 500 ns)
  // comes before the first IMU message (t0 + 1000 ns), its last one before the last IMU message.
  EXPECT_EQ(topics.front(), "/pose");
  EXPECT_EQ(topics.back(), "/imu");
  int poses_in_first_half = 0;
  for (size_t k = 0; k < topics.size() / 2; ++k) poses_in_first_half += topics[k] == "/pose";
  EXPECT_EQ(poses_in_first_half, 5);
}

TEST(BagReader, StandardTypesByFieldPath) {
  const BagReader bag(bagPath("basic_bz2.bag"));
  std::map<std::string, MessageSchema> schemas;
  for (const auto& c : bag.connections()) schemas.emplace(c.topic, MessageSchema::parse(c.type, c.message_definition));
  std::map<std::string, int> n;
  bag.forEachMessage({"/imu", "/joint_states", "/odom", "/pose"}, [&](const MessageRef& m) {
    const std::string& topic = m.connection->topic;
    const Value v = decodeMessage(schemas.at(topic), m.data);
    const int i = n[topic]++;
    if (topic == "/imu") {
      const uint64_t t = kT0Ns + uint64_t(i) * 10000000ull;
      EXPECT_EQ(v.number("header.seq"), i);
      EXPECT_EQ(v.get("header.stamp").stampValue().sec, int64_t(t / 1000000000ull));
      EXPECT_EQ(v.number("header.stamp.nsec"), double(t % 1000000000ull));
      EXPECT_DOUBLE_EQ(v.number("header.stamp"), 1700000000.0 + 0.01 * i);
      EXPECT_EQ(v.text("header.frame_id"), "imu_link");
      EXPECT_EQ(v.number("angular_velocity.x"), 0.01 * i);
      EXPECT_EQ(v.number("angular_velocity.z"), 0.5 + i);
      EXPECT_EQ(v.number("linear_acceleration.z"), 9.81 + 0.001 * i);
      EXPECT_EQ(v.number("orientation.w"), std::cos(0.001 * i));
      EXPECT_EQ(v.number("orientation_covariance[8]"), 8e-3);
      EXPECT_EQ(v.number("linear_acceleration_covariance[0]"), -1.0);
      EXPECT_EQ(v.get("angular_velocity_covariance").size(), 9u);
    } else if (topic == "/joint_states") {
      EXPECT_EQ(v.text("name[3]"), "FL_hip_joint");
      EXPECT_EQ(v.text("name[11]"), "RL_calf_joint");
      EXPECT_EQ(v.get("position").size(), 12u);
      EXPECT_EQ(v.number("position[3]"), 0.1 * 3 + 0.001 * i);
      EXPECT_EQ(v.number("velocity[11]"), -0.2 * 11 + 0.01 * i);
      EXPECT_EQ(v.number("effort[5]"), 1.5 * 5 - 0.003 * i);
    } else if (topic == "/odom") {
      EXPECT_EQ(v.text("child_frame_id"), "base_link");
      EXPECT_EQ(v.number("pose.pose.position.x"), 0.25 * i);
      EXPECT_EQ(v.get("pose.covariance").size(), 36u);
      EXPECT_EQ(v.number("pose.covariance[35]"), 0.1 * i + 35);
      EXPECT_EQ(v.number("twist.covariance[7]"), -(0.2 * i + 7));
      EXPECT_EQ(v.number("twist.twist.angular.z"), -0.01 * i);
    } else {
      EXPECT_EQ(v.number("pose.position.x"), 1.0 + i);
      EXPECT_EQ(v.number("pose.position.z"), -0.5 * i);
      EXPECT_EQ(v.text("header.frame_id"), "map");
    }
  });
  EXPECT_EQ(n["/imu"], 100);
  EXPECT_EQ(n["/joint_states"], 50);
  EXPECT_EQ(n["/odom"], 20);
  EXPECT_EQ(n["/pose"], 10);
}

TEST(BagReader, CustomTypeWithNestedArrays) {
  const BagReader bag(bagPath("basic_lz4.bag"));
  const Connection& c = *bag.connectionsOnTopic("/low_state").at(0);
  const MessageSchema schema = MessageSchema::parse(c.type, c.message_definition);
  int i = 0;
  bag.forEachMessage({"/low_state"}, [&](const MessageRef& m) {
    const Value v = decodeMessage(schema, m.data);
    EXPECT_EQ(v.get("motorState").size(), 20u);
    for (int k = 0; k < 20; ++k) {
      const std::string p = "motorState[" + std::to_string(k) + "]";
      EXPECT_EQ(v.number(p + ".q"), double(float(0.05 * k + 0.001 * i)));
      EXPECT_EQ(v.number(p + ".dq"), double(float(-0.5 * k)));
      EXPECT_EQ(v.number(p + ".tauEst"), double(float(0.25 * k - i)));
      EXPECT_EQ(v.number(p + ".reserve[1]"), 1000000 + i);
    }
    EXPECT_EQ(v.number("footForce[0]"), 100 * i);
    EXPECT_EQ(v.number("footForce[1]"), -100 * i);
    EXPECT_EQ(v.number("footForce[3]"), -32768);
    EXPECT_EQ(v.get("footForceEst").size(), size_t(i % 5));
    EXPECT_EQ(v.get("feet").size(), size_t(i % 4));
    if (i % 4 == 3) {
      EXPECT_EQ(v.number("feet[2].y"), double(float(-0.2)));
    }
    EXPECT_EQ(v.get("tags").size(), size_t(i % 3));
    EXPECT_EQ(v.get("raw").size(), size_t(i % 7));
    EXPECT_EQ(v.number("levelFlag"), 255);
    EXPECT_EQ(v.number("mode"), -100 + i);  // byte: int8
    EXPECT_EQ(v.number("flag"), 200 + i);   // char: uint8
    EXPECT_EQ(v.number("ok"), i % 2 == 0 ? 1 : 0);
    EXPECT_EQ(v.get("tick").toInt(), -(int64_t(1) << 40) - i);
    EXPECT_EQ(v.get("big").toUInt(), (uint64_t(1) << 63) + 12345 + uint64_t(i));
    EXPECT_EQ(v.number("ratio"), 1.0 / (i + 3));
    EXPECT_EQ(v.get("lag").stampValue().sec, -2);
    EXPECT_DOUBLE_EQ(v.number("lag"), -2 + 1e-9 * (500000000 + i));
    EXPECT_EQ(v.text("note"), "msg " + std::to_string(i) + " \xc3\xa9");
    EXPECT_EQ(v.number("imu.temperature"), -5 + i);
    EXPECT_EQ(v.number("imu.gyroscope[0]"), double(float(0.1 * i)));
    EXPECT_EQ(v.number("crc"), 0xdeadbeef);
    ++i;
  });
  EXPECT_EQ(i, 25);
}

TEST(BagReader, TopicSelectionAndUnknownTopic) {
  const BagReader bag(bagPath("basic_none.bag"));
  int n = 0;
  bag.forEachMessage({"/odom"}, [&](const MessageRef& m) {
    EXPECT_EQ(m.connection->topic, "/odom");
    ++n;
  });
  EXPECT_EQ(n, 20);
  try {
    bag.forEachMessage({"/mocap"}, [](const MessageRef&) {});
    FAIL() << "no error for a topic the bag lacks";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadValue);
    EXPECT_NE(e.message().find("'/mocap' is not in the bag (topics: /imu, /joint_states, /low_state, /odom, /pose)"),
              std::string::npos)
        << e.what();
  }
}

// --- malformed bags -----------------------------------------------------------------------------

InputError openError(const std::string& path) {
  try {
    const BagReader bag(path);
    bag.forEachMessage({}, [](const MessageRef&) {});
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << path << " opened and read without an error";
  return InputError(ErrorKind::kIo, "", 0, 0, "");
}

void replaceOnce(std::string& bytes, const std::string& from, const std::string& to) {
  const size_t at = bytes.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  bytes.replace(at, from.size(), to);
}

TEST(BagErrors, TruncatedBag) {
  const test::TempDir dir;
  const std::string bytes = readBytes(bagPath("basic_lz4.bag"));
  const auto p = dir.write("cut.bag", bytes.substr(0, bytes.size() / 2));
  const InputError e = openError(p.string());
  EXPECT_EQ(e.kind(), ErrorKind::kTruncated);
  EXPECT_NE(e.message().find("truncated bag"), std::string::npos) << e.what();
  EXPECT_NE(e.message().find("byte offset"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 13);  // the bag header's offset, given as the line
}

TEST(BagErrors, EveryTruncationIsAnInputError) {
  const test::TempDir dir;
  const std::string bytes = readBytes(bagPath("basic_bz2.bag"));
  int count = 0;
  for (size_t n = 0; n < bytes.size(); n += n < 200 ? 1 : 97) {
    const auto p = dir.write("cut.bag", bytes.substr(0, n));
    EXPECT_THROW(BagReader{p.string()}, InputError) << n;
    ++count;
  }
  // The last bytes (the end of the index) too.
  for (size_t n = bytes.size() - 40; n < bytes.size(); ++n) {
    const auto p = dir.write("cut.bag", bytes.substr(0, n));
    EXPECT_THROW(BagReader{p.string()}, InputError) << n;
  }
  EXPECT_GT(count, 300);
}

TEST(BagErrors, UnknownCompressionIsNamed) {
  const test::TempDir dir;
  std::string bytes = readBytes(bagPath("basic_none.bag"));
  replaceOnce(bytes, "compression=none", "compression=zzzz");
  const auto p = dir.write("zzzz.bag", bytes);
  const InputError e = openError(p.string());
  EXPECT_EQ(e.kind(), ErrorKind::kUnsupportedCompression);
  EXPECT_NE(e.message().find("chunk compressed with 'zzzz': only none, bz2 and lz4 are read"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 4117);  // the first chunk: after the 13-byte magic and the 4104-byte bag header record
}

TEST(BagErrors, CompressionFieldSwappedGivesADecompressionError) {
  const test::TempDir dir;
  std::string bytes = readBytes(bagPath("basic_lz4.bag"));
  replaceOnce(bytes, "compression=lz4", "compression=bz2");
  const auto p = dir.write("swapped.bag", bytes);
  const InputError e = openError(p.string());
  EXPECT_EQ(e.kind(), ErrorKind::kBadRecord);
  EXPECT_NE(e.message().find("bz2 chunk: bz2 data without the bz2 magic"), std::string::npos) << e.what();
}

TEST(BagErrors, NotABagAndOtherVersions) {
  const test::TempDir dir;
  InputError e = openError(dir.write("text.bag", "t,a\n0,1\n").string());
  EXPECT_EQ(e.kind(), ErrorKind::kNotABag);
  EXPECT_NE(e.message().find("not a ROS bag"), std::string::npos) << e.what();
  e = openError(dir.write("v12.bag", "#ROSBAG V1.2\nxxxxxxxxxxxxxxxxxxx").string());
  EXPECT_EQ(e.kind(), ErrorKind::kUnsupportedVersion);
  EXPECT_NE(e.message().find("version 1.2"), std::string::npos) << e.what();
  e = openError(dir.write("empty.bag", "").string());
  EXPECT_EQ(e.kind(), ErrorKind::kTruncated);
  e = openError((dir.path() / "missing.bag").string());
  EXPECT_EQ(e.kind(), ErrorKind::kIo);
}

TEST(BagErrors, MissingRecordHeaderField) {
  const test::TempDir dir;
  std::string bytes = readBytes(bagPath("basic_none.bag"));
  replaceOnce(bytes, "index_pos=", "index_xxx=");
  InputError e = openError(dir.write("noindexpos.bag", bytes).string());
  EXPECT_EQ(e.kind(), ErrorKind::kBadRecord);
  EXPECT_NE(e.message().find("bag header record without the header field 'index_pos'"), std::string::npos) << e.what();

  // In the index's connection record (found when opening) and in the copy inside the first
  // chunk (found when reading).
  for (const bool in_index : {true, false}) {
    bytes = readBytes(bagPath("basic_none.bag"));
    const size_t at = in_index ? bytes.rfind("md5sum=") : bytes.find("md5sum=");
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, 7, "md5xxx=");
    const auto p = dir.write("nomd5.bag", bytes);
    if (in_index) {
      EXPECT_THROW(BagReader{p.string()}, InputError);
    } else {
      EXPECT_NO_THROW(BagReader{p.string()});
    }
    e = openError(p.string());
    EXPECT_EQ(e.kind(), ErrorKind::kBadRecord);
    EXPECT_NE(e.message().find("without the header field 'md5sum'"), std::string::npos) << e.what();
  }
}

// Random byte changes anywhere in compressed and uncompressed bags: an InputError or a clean
// read, never a crash (run under ASan/UBSan with PROPRIO_SANITIZE=address).
TEST(BagErrors, CorruptedBytesNeverCrash) {
  const test::TempDir dir;
  std::mt19937 rng(14);
  int errors = 0, reads = 0;
  for (const std::string comp : {"none", "bz2", "lz4"}) {
    const std::string clean = readBytes(bagPath("basic_" + comp + ".bag"));
    for (int trial = 0; trial < 40; ++trial) {
      std::string bytes = clean;
      std::uniform_int_distribution<size_t> at(13, bytes.size() - 1);
      for (int k = 0; k < 1 + trial % 4; ++k) bytes[at(rng)] = static_cast<char>(rng());
      const auto p = dir.write("bad.bag", bytes);
      try {
        const BagReader bag(p.string());
        std::map<uint32_t, MessageSchema> schemas;
        for (const auto& c : bag.connections()) schemas.emplace(c.id, MessageSchema::parse(c.type, c.message_definition));
        bag.forEachMessage({}, [&](const MessageRef& m) { (void)decodeMessage(schemas.at(m.connection->id), m.data); });
        ++reads;
      } catch (const InputError&) {
        ++errors;
      }
    }
  }
  EXPECT_EQ(errors + reads, 120);
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace proprio::bag
