// A corpus of malformed datasets, each made from a valid one written by writeDataset with one
// thing broken. Every case asserts the error kind and the exact file, line and column, both from
// readDataset, from the streaming readers of `proprio run` and from validateDataset (what
// `proprio validate` prints).
#include <gtest/gtest.h>

#include <functional>

#include "proprio/core/error.hpp"
#include "proprio/datasets/io.hpp"
#include "test_util.hpp"

using namespace proprio;
using namespace proprio::data;
using namespace proprio::test;

namespace {

struct Pos {
  int line = 0;
  int column = 0;
};

struct Case {
  std::string name;
  std::string file;  ///< file the error must name (relative to the dataset folder)
  ErrorKind kind;
  /// Breaks the dataset in `dir` and returns where the error must point.
  std::function<Pos(const fs::path& dir)> corrupt;
};

// --- text editing helpers -------------------------------------------------------------------

std::vector<std::string> readLines(const fs::path& p) { return splitLines(slurp(p)); }
void writeLines(const fs::path& p, const std::vector<std::string>& l) { spit(p, joinLines(l)); }

/// Sets field `index` of 1-based line `line` to `text`; returns the field's position.
Pos setField(const fs::path& p, int line, std::size_t index, const std::string& text) {
  auto lines = readLines(p);
  auto& l = lines.at(static_cast<std::size_t>(line - 1));
  const int col = fieldColumn(l, index);
  auto f = splitFields(l);
  f.at(index) = text;
  l = joinFields(f);
  writeLines(p, lines);
  return {line, col};
}

std::size_t headerIndex(const fs::path& p, const std::string& column) {
  const auto f = splitFields(readLines(p).at(0));
  const auto it = std::find(f.begin(), f.end(), column);
  if (it == f.end()) throw std::runtime_error("test setup: no column " + column);
  return static_cast<std::size_t>(it - f.begin());
}

/// Position of header column `column`.
Pos headerPos(const fs::path& p, const std::string& column) {
  return {1, fieldColumn(readLines(p).at(0), headerIndex(p, column))};
}

Pos renameColumn(const fs::path& p, const std::string& from, const std::string& to) {
  const Pos pos = headerPos(p, from);
  setField(p, 1, headerIndex(p, from), to);
  return pos;
}

void removeColumn(const fs::path& p, const std::string& column) {
  const std::size_t idx = headerIndex(p, column);
  auto lines = readLines(p);
  for (auto& l : lines) {
    auto f = splitFields(l);
    f.erase(f.begin() + static_cast<std::ptrdiff_t>(idx));
    l = joinFields(f);
  }
  writeLines(p, lines);
}

/// Replaces the first occurrence of `from` in the file by `to`; returns the position where `to`
/// starts.
Pos replaceText(const fs::path& p, const std::string& from, const std::string& to) {
  std::string text = slurp(p);
  const std::size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("test setup: no '" + from + "' in " + p.string());
  text.replace(at, from.size(), to);
  spit(p, text);
  const std::size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  const int col = static_cast<int>(at - (line_start == std::string::npos ? 0 : line_start + 1)) + 1;
  return {line, col};
}

/// Position of the first occurrence of `needle` in the file.
Pos find(const fs::path& p, const std::string& needle) { return replaceText(p, needle, needle); }

/// A valid feet.csv for the small dataset: t and, per leg, .force (sensor units) and .contact.
void writeValidFeet(const fs::path& d) {
  std::string text = "t,LF.force,LF.contact,RF.force,RF.contact,LH.force,LH.contact,RH.force,RH.contact\n";
  for (int k = 0; k < 12; ++k) {
    text += std::to_string(0.0123 + 0.001 * k).substr(0, 6);
    for (int l = 0; l < 4; ++l) text += "," + std::to_string(20 + 10 * k + l) + "," + std::to_string((k + l) % 2);
    text += "\n";
  }
  spit(d / "feet.csv", text);
}

std::vector<Case> corpus() {
  std::vector<Case> c;
  // ---- meta.yaml ----
  c.push_back({"meta_unsupported_version", "meta.yaml", ErrorKind::kUnsupportedVersion, [](const fs::path& d) {
                 const Pos p = replaceText(d / "meta.yaml", "format_version: 1", "format_version: 2");
                 return Pos{p.line, p.column + 16};  // the value after "format_version: "
               }});
  c.push_back({"meta_missing_terrain", "meta.yaml", ErrorKind::kMissingKey, [](const fs::path& d) {
                 replaceText(d / "meta.yaml", "terrain: mixed\n", "");
                 return find(d / "meta.yaml", "format_version");  // the top-level map starts here (line 2)
               }});
  c.push_back({"meta_non_unit_imu_quaternion", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 const std::string t = slurp(d / "meta.yaml");
                 const std::size_t b = t.find('[', t.find("rotation_wxyz:"));
                 return replaceText(d / "meta.yaml", t.substr(b, t.find(']', b) + 1 - b), "[0.9, 0, 0, 0]");
               }});
  c.push_back({"meta_unknown_segment_label", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 const Pos p = replaceText(d / "meta.yaml", "label: rigid", "label: gravel");
                 return Pos{p.line, p.column + 7};
               }});
  c.push_back({"meta_segment_ends_before_begin", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 const Pos p = replaceText(d / "meta.yaml", "t_end: 0.03,", "t_end: -0.5,");
                 return Pos{p.line, p.column + 7};
               }});
  c.push_back({"meta_segments_overlap", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 const Pos p = replaceText(d / "meta.yaml", "t_begin: 0.03,", "t_begin: 0.02,");
                 return Pos{p.line, p.column + 9};
               }});
  c.push_back({"meta_unknown_terrain", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 const Pos p = replaceText(d / "meta.yaml", "terrain: mixed", "terrain: sand");
                 return Pos{p.line, p.column + 9};
               }});
  c.push_back({"meta_unknown_robot", "meta.yaml", ErrorKind::kBadValue,
               [](const fs::path& d) { return replaceText(d / "meta.yaml", "\"hyq\"", "\"nao\""); }});
  c.push_back({"meta_robot_name_and_config", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 return replaceText(d / "meta.yaml", "{name: \"hyq\"}", "{name: hyq, config: robot.yaml}");
               }});
  c.push_back({"meta_unknown_key", "meta.yaml", ErrorKind::kBadValue, [](const fs::path& d) {
                 const Pos p = replaceText(d / "meta.yaml", "terrain: mixed\n", "terrain: mixed\nspeed: 3\n");
                 return Pos{p.line + 1, 1};  // the key on the inserted line
               }});
  c.push_back({"meta_position_two_numbers", "meta.yaml", ErrorKind::kBadValue,
               [](const fs::path& d) { return replaceText(d / "meta.yaml", "[0.316, 0, 0.089]", "[0.316, 0]"); }});
  c.push_back({"meta_missing_imu_position", "meta.yaml", ErrorKind::kMissingKey, [](const fs::path& d) {
                 std::string t = slurp(d / "meta.yaml");
                 const std::size_t a = t.find("  position:");
                 t.erase(a, t.find('\n', a) + 1 - a);
                 spit(d / "meta.yaml", t);
                 return find(d / "meta.yaml", "name: \"kvh1775\"");  // the imu map starts at its first key
               }});
  c.push_back({"meta_empty", "meta.yaml", ErrorKind::kEmptyFile, [](const fs::path& d) {
                 spit(d / "meta.yaml", "");
                 return Pos{1, 1};
               }});
  c.push_back({"meta_not_yaml", "meta.yaml", ErrorKind::kBadYaml, [](const fs::path& d) {
                 // An unterminated flow map: the parser reports the end of the document.
                 spit(d / "meta.yaml", "format_version: 1\nrobot: {name: hyq\n");
                 return Pos{3, 1};
               }});
  // ---- imu.csv ----
  c.push_back({"imu_empty_file", "imu.csv", ErrorKind::kEmptyFile, [](const fs::path& d) {
                 spit(d / "imu.csv", "");
                 return Pos{1, 1};
               }});
  c.push_back({"imu_header_only", "imu.csv", ErrorKind::kEmptyFile, [](const fs::path& d) {
                 spit(d / "imu.csv", "t,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z\n");
                 return Pos{2, 1};
               }});
  c.push_back({"imu_not_a_number", "imu.csv", ErrorKind::kBadNumber,
               [](const fs::path& d) { return setField(d / "imu.csv", 5, 3, "abc"); }});
  c.push_back({"imu_trailing_garbage", "imu.csv", ErrorKind::kBadNumber,
               [](const fs::path& d) { return setField(d / "imu.csv", 9, 6, "1.5x"); }});
  c.push_back({"imu_empty_field", "imu.csv", ErrorKind::kBadNumber,
               [](const fs::path& d) { return setField(d / "imu.csv", 12, 2, ""); }});
  c.push_back({"imu_out_of_range", "imu.csv", ErrorKind::kBadNumber,
               [](const fs::path& d) { return setField(d / "imu.csv", 3, 4, "1e999"); }});
  c.push_back({"imu_plus_sign", "imu.csv", ErrorKind::kBadNumber,
               [](const fs::path& d) { return setField(d / "imu.csv", 2, 1, "+1"); }});
  c.push_back({"imu_nan", "imu.csv", ErrorKind::kNonFinite, [](const fs::path& d) { return setField(d / "imu.csv", 4, 2, "nan"); }});
  c.push_back({"imu_time_repeated", "imu.csv", ErrorKind::kTimeNotIncreasing, [](const fs::path& d) {
                 const auto lines = readLines(d / "imu.csv");
                 return setField(d / "imu.csv", 6, 0, splitFields(lines[4])[0]);
               }});
  c.push_back({"imu_truncated_line", "imu.csv", ErrorKind::kFieldCount, [](const fs::path& d) {
                 auto lines = readLines(d / "imu.csv");
                 auto f = splitFields(lines[6]);
                 f.pop_back();
                 lines[6] = joinFields(f);
                 writeLines(d / "imu.csv", lines);
                 return Pos{7, static_cast<int>(lines[6].size()) + 1};
               }});
  c.push_back({"imu_too_many_fields", "imu.csv", ErrorKind::kFieldCount, [](const fs::path& d) {
                 auto lines = readLines(d / "imu.csv");
                 const int col = static_cast<int>(lines[2].size()) + 2;
                 lines[2] += ",1";
                 writeLines(d / "imu.csv", lines);
                 return Pos{3, col};
               }});
  c.push_back({"imu_missing_column", "imu.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 removeColumn(d / "imu.csv", "acc_z");
                 return Pos{1, 1};
               }});
  c.push_back({"imu_missing_t", "imu.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 removeColumn(d / "imu.csv", "t");
                 return Pos{1, 1};
               }});
  c.push_back({"imu_unknown_column", "imu.csv", ErrorKind::kUnknownColumn,
               [](const fs::path& d) { return renameColumn(d / "imu.csv", "gyro_x", "gyro_q"); }});
  c.push_back({"imu_duplicate_column", "imu.csv", ErrorKind::kDuplicateColumn,
               [](const fs::path& d) { return renameColumn(d / "imu.csv", "acc_z", "acc_y"); }});
  c.push_back({"imu_file_missing", "imu.csv", ErrorKind::kIo, [](const fs::path& d) {
                 fs::remove(d / "imu.csv");
                 return Pos{0, 0};
               }});
  // ---- joints.csv ----
  c.push_back({"joints_inf", "joints.csv", ErrorKind::kNonFinite,
               [](const fs::path& d) { return setField(d / "joints.csv", 3, 10, "-inf"); }});
  c.push_back({"joints_time_backwards", "joints.csv", ErrorKind::kTimeNotIncreasing,
               [](const fs::path& d) { return setField(d / "joints.csv", 8, 0, "0.001"); }});
  c.push_back({"joints_unknown_joint", "joints.csv", ErrorKind::kUnknownJoint,
               [](const fs::path& d) { return renameColumn(d / "joints.csv", "lf_haa_joint.q", "lf_hip_joint.q"); }});
  c.push_back({"joints_urdf_joint_without_columns", "joints.csv", ErrorKind::kMissingJoint, [](const fs::path& d) {
                 for (const char* s : {".q", ".qd", ".tau"}) removeColumn(d / "joints.csv", std::string("rh_kfe_joint") + s);
                 return Pos{1, 1};
               }});
  c.push_back({"joints_missing_tau", "joints.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 removeColumn(d / "joints.csv", "lf_hfe_joint.tau");
                 return headerPos(d / "joints.csv", "lf_hfe_joint.q");
               }});
  c.push_back({"joints_bad_suffix", "joints.csv", ErrorKind::kUnknownColumn,
               [](const fs::path& d) { return renameColumn(d / "joints.csv", "rf_kfe_joint.tau", "rf_kfe_joint.torque"); }});
  c.push_back({"joints_blank_line", "joints.csv", ErrorKind::kFieldCount, [](const fs::path& d) {
                 auto lines = readLines(d / "joints.csv");
                 lines.insert(lines.begin() + 4, "");
                 writeLines(d / "joints.csv", lines);
                 return Pos{5, 1};
               }});
  c.push_back({"joints_cut_mid_line", "joints.csv", ErrorKind::kFieldCount, [](const fs::path& d) {
                 // A write that stopped in the middle of the last line (no final newline).
                 auto lines = readLines(d / "joints.csv");
                 std::string& last = lines.back();
                 const int line = static_cast<int>(lines.size());
                 last = last.substr(0, static_cast<std::size_t>(fieldColumn(last, 5)) + 3);
                 std::string text = joinLines(lines);
                 text.pop_back();
                 spit(d / "joints.csv", text);
                 return Pos{line, static_cast<int>(last.size()) + 1};
               }});
  // ---- groundtruth.csv ----
  c.push_back({"groundtruth_non_unit_quaternion", "groundtruth.csv", ErrorKind::kBadValue, [](const fs::path& d) {
                 const fs::path p = d / "groundtruth.csv";
                 const Pos pos = setField(p, 4, 4, "0.5");
                 setField(p, 4, 5, "0.5");
                 setField(p, 4, 6, "0.5");
                 setField(p, 4, 7, "0.6");
                 return pos;
               }});
  c.push_back({"groundtruth_partial_velocity", "groundtruth.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 removeColumn(d / "groundtruth.csv", "vz");
                 return headerPos(d / "groundtruth.csv", "vx");
               }});
  // ---- contacts.csv ----
  c.push_back({"contacts_flag_not_binary", "contacts.csv", ErrorKind::kBadValue,
               [](const fs::path& d) { return setField(d / "contacts.csv", 3, headerIndex(d / "contacts.csv", "LF.contact"), "2"); }});
  c.push_back({"contacts_unknown_foot", "contacts.csv", ErrorKind::kUnknownColumn,
               [](const fs::path& d) { return renameColumn(d / "contacts.csv", "LF.fx", "XF.fx"); }});
  c.push_back({"contacts_leg_without_columns", "contacts.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 for (const char* s : {".contact", ".fx", ".fy", ".fz"}) removeColumn(d / "contacts.csv", std::string("RH") + s);
                 return Pos{1, 1};
               }});
  // ---- feet.csv (optional foot sensors; each case writes a valid one, then breaks it) ----
  c.push_back({"feet_force_not_a_number", "feet.csv", ErrorKind::kBadNumber, [](const fs::path& d) {
                 writeValidFeet(d);
                 return setField(d / "feet.csv", 4, headerIndex(d / "feet.csv", "RF.force"), "12x");
               }});
  c.push_back({"feet_contact_not_binary", "feet.csv", ErrorKind::kBadValue, [](const fs::path& d) {
                 writeValidFeet(d);
                 return setField(d / "feet.csv", 5, headerIndex(d / "feet.csv", "LH.contact"), "0.5");
               }});
  c.push_back({"feet_unknown_column", "feet.csv", ErrorKind::kUnknownColumn, [](const fs::path& d) {
                 writeValidFeet(d);
                 return renameColumn(d / "feet.csv", "LF.force", "LF.pressure");
               }});
  c.push_back({"feet_leg_without_force", "feet.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 writeValidFeet(d);
                 removeColumn(d / "feet.csv", "RH.force");
                 return headerPos(d / "feet.csv", "LF.force");  // the set's first column
               }});
  c.push_back({"feet_no_foot_columns", "feet.csv", ErrorKind::kMissingColumn, [](const fs::path& d) {
                 spit(d / "feet.csv", "t\n0.01\n0.02\n");
                 return Pos{1, 1};
               }});
  c.push_back({"feet_time_repeated", "feet.csv", ErrorKind::kTimeNotIncreasing, [](const fs::path& d) {
                 writeValidFeet(d);
                 return setField(d / "feet.csv", 6, 0, "0.0153");  // row 5's time again
               }});
  return c;
}

}  // namespace

TEST(Malformed, CorpusIsLargeEnough) { EXPECT_GE(corpus().size(), 40u); }

TEST(Malformed, EveryCaseNamesKindFileLineAndColumn) {
  const Dataset valid = smallDataset();
  for (const Case& c : corpus()) {
    SCOPED_TRACE(c.name);
    const fs::path dir = tempDir("malformed_" + c.name);
    writeDataset(valid, dir);
    ASSERT_NO_THROW(readDataset(dir));  // valid before the corruption
    const Pos want = c.corrupt(dir);
    const std::string want_file = (dir / c.file).string();
    // The error names the case's kind, file, line and column.
    const auto expectAsWanted = [&](const InputError& e) {
      EXPECT_EQ(e.kind(), c.kind) << e.what();
      EXPECT_EQ(e.file(), want_file) << e.what();
      EXPECT_EQ(e.line(), want.line) << e.what();
      EXPECT_EQ(e.column(), want.column) << e.what();
    };
    try {
      readDataset(dir);
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      expectAsWanted(e);
      EXPECT_FALSE(e.message().empty());
    }
    // The streaming readers of `proprio run` report the same error, whatever their chunks and
    // threads.
    for (const StreamOptions& o : {StreamOptions{}, StreamOptions{3, 1, true}, StreamOptions{1, 2, false}}) {
      SCOPED_TRACE("chunks of " + std::to_string(o.chunk_rows) + (o.background ? " rows, background" : " rows"));
      try {
        streamWholeDataset(dir, o);
        ADD_FAILURE() << "no InputError from the streaming readers";
      } catch (const InputError& e) {
        expectAsWanted(e);
      }
    }
    const auto errors = validateDataset(dir);
    ASSERT_EQ(errors.size(), 1u);
    expectAsWanted(errors[0]);
  }
}

TEST(Malformed, ValidateListsOneErrorPerBrokenFile) {
  const fs::path dir = tempDir("malformed_several");
  writeDataset(smallDataset(), dir);
  setField(dir / "imu.csv", 3, 1, "x");
  setField(dir / "groundtruth.csv", 2, 2, "nan");
  const auto errors = validateDataset(dir);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].file(), (dir / "imu.csv").string());
  EXPECT_EQ(errors[0].kind(), ErrorKind::kBadNumber);
  EXPECT_EQ(errors[1].file(), (dir / "groundtruth.csv").string());
  EXPECT_EQ(errors[1].kind(), ErrorKind::kNonFinite);
}
