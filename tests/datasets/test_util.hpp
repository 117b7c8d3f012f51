// Helpers for the dataset tests: a small valid HyQ dataset built in code, temporary folders,
// file text editing for the malformed corpus.
#pragma once

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <optional>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/dataset.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/datasets/stream.hpp"

namespace proprio::test {

namespace fs = std::filesystem;

/// This process's scratch folder, removed when the test binary exits.
inline const fs::path& scratchRoot() {
  struct Root {
    fs::path path = fs::temp_directory_path() / ("proprio_test_datasets_" + std::to_string(::getpid()));
    ~Root() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const Root root;
  return root.path;
}

inline fs::path tempDir(const std::string& name) {
  const fs::path d = scratchRoot() / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

inline std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    lines.push_back(text.substr(b, e - b));
    b = e + 1;
  }
  return lines;
}

inline std::string joinLines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

inline std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> f;
  std::size_t b = 0;
  while (true) {
    const std::size_t e = line.find(',', b);
    f.push_back(line.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return f;
}

inline std::string joinFields(const std::vector<std::string>& f) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s;
}

/// 1-based byte column where field `index` starts in a comma-separated line.
inline int fieldColumn(const std::string& line, std::size_t index) {
  std::size_t pos = 0;
  for (std::size_t i = 0; i < index; ++i) pos = line.find(',', pos) + 1;
  return static_cast<int>(pos) + 1;
}

inline bool bitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A small valid HyQ dataset: IMU at 1 kHz from t = 0.0123 s, joints at 500 Hz from 0.0150 s,
/// ground truth at 200 Hz with velocity, contacts at 500 Hz, two terrain segments. Values are
/// pseudo-random doubles with full precision (fixed seed), so round trips test every digit.
/// The IMU mount is the HyQ KVH one (rotated), so the meta's rotation goes through a quaternion.
inline data::Dataset smallDataset(std::size_t n_imu = 40, std::size_t n_joints = 18, unsigned seed = 42) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  data::Dataset ds;
  ds.robot = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  ds.meta.robot = "hyq";
  ds.meta.imu_name = "kvh1775";
  ds.meta.p_b_imu = Vec3(0.316, 0.0, 0.089);
  // The HyQ KVH mount (roll pi, yaw pi/4): a rotation whose quaternion is not exact in binary.
  ds.meta.R_b_imu = rotationFromRollPitchYaw(M_PI, 0.0, M_PI / 4.0);
  ds.meta.terrain = "mixed";
  ds.meta.segments = {{0.0, 0.03, "rigid"}, {0.03, 0.1, "soft"}};
  ds.meta.description = "unit-test dataset: \"quoted\" text, a colon: and a \\ backslash";
  ds.meta.source = {{"generator", "tests/datasets"}, {"seed", std::to_string(seed)}};
  for (std::size_t k = 0; k < n_imu; ++k) {
    ds.imu.t.push_back(0.0123 + 0.001 * static_cast<double>(k));
    ds.imu.gyro.emplace_back(N(rng), N(rng), N(rng));
    ds.imu.acc.emplace_back(N(rng), N(rng), 9.8 + N(rng));
  }
  const int nj = ds.robot->numJoints();
  const auto n = static_cast<Eigen::Index>(n_joints);
  ds.joints.q.resize(nj, n);
  ds.joints.qd.resize(nj, n);
  ds.joints.tau.resize(nj, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    ds.joints.t.push_back(0.0150 + 0.002 * static_cast<double>(k));
    for (int j = 0; j < nj; ++j) {
      ds.joints.q(j, k) = N(rng);
      ds.joints.qd(j, k) = 3.0 * N(rng);
      ds.joints.tau(j, k) = 40.0 * N(rng);
    }
  }
  data::GroundTruthStream gt;
  for (int k = 0; k < 8; ++k) {
    gt.t.push_back(0.0125 + 0.005 * k);
    gt.p_w_b.emplace_back(N(rng), N(rng), 0.6 + 0.01 * N(rng));
    gt.q_w_b.push_back(Quat(N(rng), N(rng), N(rng), N(rng)).normalized());
    gt.v_w_b.emplace_back(N(rng), N(rng), N(rng));
  }
  ds.groundtruth = gt;
  data::ContactStream cs;
  const int nl = ds.robot->numLegs();
  for (const auto& leg : ds.robot->legs()) cs.feet.push_back(leg.name);
  cs.contact.resize(nl, 10);
  cs.force_w.resize(3 * nl, 10);
  for (int k = 0; k < 10; ++k) {
    cs.t.push_back(0.014 + 0.002 * k);
    for (int l = 0; l < nl; ++l) {
      cs.contact(l, k) = static_cast<std::uint8_t>((k + l) % 3 != 0);
      for (int i = 0; i < 3; ++i) cs.force_w(3 * l + i, k) = 100.0 * N(rng);
    }
  }
  ds.contacts = cs;
  return ds;
}

/// Reads a dataset folder the way `proprio run` does (stream.hpp): the head, every sensor frame,
/// every ground-truth and contact row, then each reader's finish() in file order. Throws the
/// first error; returns the number of frames.
inline std::size_t streamWholeDataset(const fs::path& dir, const data::StreamOptions& options = {}) {
  const data::DatasetHead head = data::readDatasetHead(dir);
  data::SensorStream sensors(head, options);
  legged::LeggedSample s;
  std::size_t frames = 0;
  while (sensors.next(s)) ++frames;
  std::optional<data::GroundTruthReader> gt;
  std::optional<data::ContactTruthReader> contacts;
  if (head.has_groundtruth) gt.emplace(head, options.chunk_rows);
  if (head.has_contacts) contacts.emplace(head, options.chunk_rows);
  data::GroundTruthSample g;
  if (gt)
    while (gt->next(g)) {
    }
  data::ContactTruthSample c;
  if (contacts)
    while (contacts->next(c)) {
    }
  sensors.finish();
  if (gt) gt->finish();
  if (contacts) contacts->finish();
  return frames;
}

}  // namespace proprio::test
