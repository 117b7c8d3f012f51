// Output files: trajectory.csv / .tum, contacts.csv (estimates), legodom.csv. Round trips are
// exact for time stamps, flags and counts and within the documented output precision for the
// rest (datasets/FORMAT.md, "Output precision"), not bit-identical; writing what was read gives
// the same bytes again. The readers are strict.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "proprio/core/error.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/outputs.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace proprio;
using namespace proprio::data;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path d = proprio::test::tempDir("outputs_" + name);
  fs::create_directories(d);
  return d;
}

using test::slurp;
using test::spit;

bool bitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

Trajectory randomTrajectory(std::size_t n, bool full, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(1e-9, 1e-2);
  auto rv = [&] { return Vec3(N(rng), N(rng), N(rng)); };
  Trajectory tr;
  tr.estimator = "filter";
  double t = 12.3456789;
  for (std::size_t k = 0; k < n; ++k) {
    t += 0.001 + 1e-7 * U(rng);
    tr.t.push_back(t);
    tr.p_w_b.push_back(rv() * 10.0);
    tr.q_w_b.push_back(Quat(N(rng), N(rng), N(rng), N(rng)).normalized());
    tr.v_w_b.push_back(rv());
    if (full) {
      tr.gyro_bias.push_back(rv() * 1e-3);
      tr.acc_bias.push_back(rv() * 1e-2);
      tr.var_p.push_back(Vec3(U(rng), U(rng), U(rng)));
      tr.var_v.push_back(Vec3(U(rng), U(rng), U(rng)));
      tr.var_theta.push_back(Vec3(U(rng), U(rng), U(rng)));
      tr.var_gyro_bias.push_back(Vec3(U(rng), U(rng), U(rng)));
      tr.var_acc_bias.push_back(Vec3(U(rng), U(rng), U(rng)));
    }
  }
  return tr;
}

// The documented output precision (datasets/FORMAT.md): decimals, or significant digits.
constexpr double kMetre = 0.5e-9;   // positions, velocities: 9 decimals
constexpr double kQuat = 0.5e-12;   // quaternion components: 12 decimals
constexpr double kBias = 0.5e-12;   // biases: 12 decimals
constexpr double kVarRel = 0.5e-6;  // variances: 7 significant digits
constexpr double kForce = 0.5e-6;   // contact force norms: 6 decimals
constexpr double kWeight = 0.5e-9;  // contact weights: 9 decimals
// Reading the decimal back rounds once more (half an ulp of the value).
double slack(double v) { return 1.2e-16 * std::abs(v); }

void expectWithin(const Vec3& written, const Vec3& read, double abs_tol, double rel_tol = 0.0) {
  for (int i = 0; i < 3; ++i)
    EXPECT_LE(std::abs(read[i] - written[i]), abs_tol + rel_tol * std::abs(written[i]) + slack(written[i]))
        << written[i] << " read back as " << read[i];
}

void expectSameTrajectory(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  auto within = [](const std::vector<Vec3>& x, const std::vector<Vec3>& y, double abs_tol, double rel_tol) {
    ASSERT_EQ(x.size(), y.size());
    for (std::size_t k = 0; k < x.size(); ++k) expectWithin(x[k], y[k], abs_tol, rel_tol);
  };
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(bitEqual(a.t[k], b.t[k]));  // time stamps are exact
    // Rounded components, then normalised on reading: within the rounding plus the norm's change.
    EXPECT_LE((a.q_w_b[k].coeffs() - b.q_w_b[k].coeffs()).cwiseAbs().maxCoeff(), 3 * kQuat);
  }
  within(a.p_w_b, b.p_w_b, kMetre, 0.0);
  within(a.v_w_b, b.v_w_b, kMetre, 0.0);
  within(a.gyro_bias, b.gyro_bias, kBias, 0.0);
  within(a.acc_bias, b.acc_bias, kBias, 0.0);
  within(a.var_p, b.var_p, 0.0, kVarRel);
  within(a.var_v, b.var_v, 0.0, kVarRel);
  within(a.var_theta, b.var_theta, 0.0, kVarRel);
  within(a.var_gyro_bias, b.var_gyro_bias, 0.0, kVarRel);
  within(a.var_acc_bias, b.var_acc_bias, 0.0, kVarRel);
}

template <typename F>
InputError expectInputError(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError thrown";
  return InputError(ErrorKind::kIo, "", 0, 0, "none");
}

}  // namespace

TEST(Outputs, TrajectoryRoundTripIsWithinTheDocumentedPrecision) {
  const fs::path d = tempDir("traj");
  for (bool full : {false, true}) {
    const Trajectory tr = randomTrajectory(500, full, full ? 7u : 3u);
    writeTrajectoryCsv(tr, d / "trajectory.csv");
    const Trajectory back = readTrajectoryCsv(d / "trajectory.csv");
    expectSameTrajectory(tr, back);
    EXPECT_EQ(back.estimator, "trajectory");
    // Writing what was read gives the same numbers, except that the reader normalises each
    // quaternion, which may move a component by a unit of its last (12th) decimal.
    const std::string first = slurp(d / "trajectory.csv");
    writeTrajectoryCsv(back, d / "trajectory.csv");
    CsvFile a = CsvFile::fromString(first, "first");
    CsvFile b = CsvFile::fromString(slurp(d / "trajectory.csv"), "second");
    a.parseRows(0);
    b.parseRows(0);
    ASSERT_EQ(a.columns(), b.columns());
    ASSERT_EQ(a.rows(), b.rows());
    for (int c = 0; c < a.numColumns(); ++c) {
      const bool quat = a.columns()[static_cast<std::size_t>(c)][0] == 'q';
      for (std::size_t r = 0; r < a.rows(); ++r) {
        if (quat)
          EXPECT_LE(std::abs(a.value(r, c) - b.value(r, c)), 1.0001e-12);
        else
          EXPECT_TRUE(bitEqual(a.value(r, c), b.value(r, c))) << a.columns()[static_cast<std::size_t>(c)];
      }
    }
  }
}

TEST(Outputs, TrajectoryFieldsHaveTheDocumentedForm) {
  const fs::path d = tempDir("traj_form");
  Trajectory tr;
  tr.t = {0.001, 2.5};
  tr.p_w_b = {Vec3(1.0, -0.0000000004, 123.4567890126), Vec3(0.1, 0.2, 0.3)};
  tr.q_w_b = {Quat(1, 0, 0, 0), Quat(0.5, -0.5, 0.5, -0.5)};
  tr.v_w_b = {Vec3(0.25, 0, -2), Vec3::Zero()};
  tr.gyro_bias = {Vec3(1.25e-5, 0, 0), Vec3::Zero()};
  tr.var_p = {Vec3(1e-6, 0.010000000000000002, 1.0047370521696705e-06), Vec3(2.5e-20, 1e30, 7)};
  writeTrajectoryCsv(tr, d / "trajectory.csv");
  EXPECT_EQ(slurp(d / "trajectory.csv"),
            "t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy,bgz,var_px,var_py,var_pz\n"
            "0.001,1,0,123.456789013,1,0,0,0,0.25,0,-2,0.0000125,0,0,1e-06,0.01,1.004737e-06\n"
            "2.5,0.1,0.2,0.3,0.5,-0.5,0.5,-0.5,0,0,0,0,0,0,2.5e-20,1e+30,7\n");
}

TEST(Outputs, TrajectoryHeaderListsOnlyPresentBlocks) {
  const fs::path d = tempDir("traj_header");
  Trajectory tr = randomTrajectory(3, false, 1);
  tr.var_p = {Vec3(1, 2, 3), Vec3(1, 2, 3), Vec3(1, 2, 3)};
  writeTrajectoryCsv(tr, d / "trajectory.csv");
  const std::string text = slurp(d / "trajectory.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')), "t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,var_px,var_py,var_pz");
  const Trajectory back = readTrajectoryCsv(d / "trajectory.csv");
  EXPECT_TRUE(back.gyro_bias.empty());
  EXPECT_TRUE(back.var_v.empty());
  ASSERT_EQ(back.var_p.size(), 3u);
  EXPECT_EQ(back.var_p[2], Vec3(1, 2, 3));
}

TEST(Outputs, TumLayout) {
  const fs::path d = tempDir("tum");
  Trajectory tr;
  tr.t = {1.5, 2.0};
  tr.p_w_b = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  tr.q_w_b = {Quat(1, 0, 0, 0), Quat(0.5, 0.5, 0.5, 0.5)};
  tr.v_w_b = {Vec3::Zero(), Vec3::Zero()};
  writeTrajectoryTum(tr, d / "trajectory.tum");
  EXPECT_EQ(slurp(d / "trajectory.tum"), "1.5 1 2 3 0 0 0 1\n2 4 5 6 0.5 0.5 0.5 0.5\n");
  // The same precision as trajectory.csv: the same numbers in both files.
  tr.t = {1.0 / 3.0, 2.0};
  tr.p_w_b[0] = Vec3(1.0 / 3.0, -2.0 / 3.0, 1e-10);
  tr.q_w_b[0] = Quat(std::sqrt(0.5), std::sqrt(0.5), 0, 0);
  writeTrajectoryTum(tr, d / "trajectory.tum");
  EXPECT_EQ(slurp(d / "trajectory.tum"),
            "0.3333333333333333 0.333333333 -0.666666667 0 0.707106781187 0 0 0.707106781187\n2 4 5 6 0.5 0.5 0.5 0.5\n");
}

TEST(Outputs, ContactsRoundTrip) {
  const fs::path d = tempDir("contacts");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (bool with_weight : {false, true}) {
    ContactEstimates c;
    c.feet = {"LF", "RF", "LH", "RH"};
    const int n = 200;
    c.alpha.resize(4, n);
    c.force_norm.resize(4, n);
    if (with_weight) c.weight.resize(4, n);
    for (int k = 0; k < n; ++k) {
      c.t.push_back(0.002 * k + 1.0 / 3.0);
      for (int f = 0; f < 4; ++f) {
        c.alpha(f, k) = U(rng) > 0.5 ? 1 : 0;
        c.force_norm(f, k) = 400.0 * U(rng);
        if (with_weight) c.weight(f, k) = U(rng);
      }
    }
    writeContactsCsv(c, d / "contacts.csv");
    const std::string text = slurp(d / "contacts.csv");
    EXPECT_EQ(text.substr(0, text.find('\n')),
              with_weight ? "t,LF.alpha,LF.force,LF.weight,RF.alpha,RF.force,RF.weight,LH.alpha,LH.force,LH.weight,"
                            "RH.alpha,RH.force,RH.weight"
                          : "t,LF.alpha,LF.force,RF.alpha,RF.force,LH.alpha,LH.force,RH.alpha,RH.force");
    const ContactEstimates b = readContactsCsv(d / "contacts.csv");
    EXPECT_EQ(b.feet, c.feet);
    EXPECT_EQ(b.t, c.t);
    EXPECT_TRUE(b.alpha == c.alpha);
    ASSERT_EQ(b.force_norm.size(), c.force_norm.size());
    EXPECT_LE((b.force_norm - c.force_norm).cwiseAbs().maxCoeff(), kForce + slack(400.0));
    EXPECT_EQ(b.weight.size(), c.weight.size());
    if (with_weight) {
      EXPECT_LE((b.weight - c.weight).cwiseAbs().maxCoeff(), kWeight + slack(1.0));
    }
    const std::string first = slurp(d / "contacts.csv");
    writeContactsCsv(b, d / "contacts.csv");
    EXPECT_EQ(first, slurp(d / "contacts.csv"));
  }
}

TEST(Outputs, LegOdometryRoundTrip) {
  const fs::path d = tempDir("legodom");
  LegOdometryLog lo;
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 0.3);
  for (int k = 0; k < 300; ++k) {
    lo.t.push_back(100.0 + 0.001 * k);
    lo.v_b.emplace_back(N(rng), N(rng), N(rng));
    lo.v_w.emplace_back(N(rng), N(rng), N(rng));
    lo.n_stance.push_back(k % 5);
  }
  writeLegOdometryCsv(lo, d / "legodom.csv");
  const LegOdometryLog b = readLegOdometryCsv(d / "legodom.csv");
  EXPECT_EQ(b.t, lo.t);
  EXPECT_EQ(b.n_stance, lo.n_stance);
  ASSERT_EQ(b.v_b.size(), lo.v_b.size());
  for (std::size_t k = 0; k < lo.size(); ++k) {
    expectWithin(lo.v_b[k], b.v_b[k], kMetre);
    expectWithin(lo.v_w[k], b.v_w[k], kMetre);
  }
  const std::string first = slurp(d / "legodom.csv");
  writeLegOdometryCsv(b, d / "legodom.csv");
  EXPECT_EQ(first, slurp(d / "legodom.csv"));
}

TEST(Outputs, WriterRefusesNonFinite) {
  const fs::path d = tempDir("nonfinite");
  Trajectory tr = randomTrajectory(4, false, 2);
  tr.v_w_b[2].y() = std::numeric_limits<double>::quiet_NaN();
  const InputError e = expectInputError([&] { writeTrajectoryCsv(tr, d / "trajectory.csv"); });
  EXPECT_EQ(e.kind(), ErrorKind::kNonFinite);
  EXPECT_EQ(e.line(), 4);  // header, then rows 0, 1, 2
  EXPECT_FALSE(fs::exists(d / "trajectory.csv"));
}

// OutputFileStream in pieces, as `proprio run` writes while an estimator runs: pieces formatted
// in any order on their own writers and written in row order give the one-shot writer's bytes,
// and so do consecutive appends of row ranges.
template <class Rows>
std::string writtenInPieces(const fs::path& path, const Rows& rows, int header_lines, bool tum, std::size_t piece_rows) {
  OutputFileStream<Rows> out(path, rows, tum);
  std::vector<std::unique_ptr<CsvWriter>> pieces;
  const std::size_t n = rows.size();
  for (std::size_t b = 0; b < n; b += piece_rows) pieces.push_back(out.pieceWriter());
  for (std::size_t j = pieces.size(); j-- > 0;) {  // last piece first
    const std::size_t b = j * piece_rows;
    pieces[j]->restartAt(header_lines + static_cast<int>(b) + 1);
    out.format(*pieces[j], rows, b, std::min(n, b + piece_rows));
  }
  for (const auto& piece : pieces) out.write(*piece);
  out.commit();
  return slurp(path);
}

template <class Rows>
std::string writtenInRanges(const fs::path& path, const Rows& rows, bool tum, std::size_t range_rows) {
  OutputFileStream<Rows> out(path, rows, tum);
  for (std::size_t b = 0; b < rows.size(); b += range_rows) out.append(rows, b, std::min(rows.size(), b + range_rows));
  out.commit();
  return slurp(path);
}

TEST(Outputs, PiecesAndRangesGiveTheOneShotBytes) {
  const fs::path d = tempDir("pieces");
  for (bool full : {false, true}) {
    SCOPED_TRACE(full ? "all blocks" : "required blocks");
    const Trajectory tr = randomTrajectory(1000, full, 7);
    writeTrajectoryCsv(tr, d / "one.csv");
    writeTrajectoryTum(tr, d / "one.tum");
    const std::string csv = slurp(d / "one.csv"), tum = slurp(d / "one.tum");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1001);
    for (std::size_t rows : {1, 137, 999, 1000, 4096}) {
      SCOPED_TRACE(rows);
      EXPECT_EQ(writtenInPieces(d / "p.csv", tr, 1, false, rows), csv);
      EXPECT_EQ(writtenInPieces(d / "p.tum", tr, 0, true, rows), tum);
      EXPECT_EQ(writtenInRanges(d / "r.csv", tr, false, rows), csv);
      EXPECT_EQ(writtenInRanges(d / "r.tum", tr, true, rows), tum);
    }
  }
  ContactEstimates c;
  c.feet = {"LF", "RF"};
  c.alpha.resize(2, 500);
  c.force_norm.resize(2, 500);
  c.weight.resize(2, 500);
  LegOdometryLog lo;
  for (int k = 0; k < 500; ++k) {
    c.t.push_back(0.001 * k);
    lo.t.push_back(0.001 * k);
    for (int f = 0; f < 2; ++f) {
      c.alpha(f, k) = (k / 7 + f) % 2;
      c.force_norm(f, k) = 0.37 * k + f;
      c.weight(f, k) = 1.0 / (1.0 + k + f);
    }
    lo.v_b.emplace_back(0.01 * k, -0.02 * k, 1.0 / (k + 1));
    lo.v_w.emplace_back(-0.01 * k, 0.5, 2.0 / (k + 1));
    lo.n_stance.push_back(k % 5);
  }
  writeContactsCsv(c, d / "one_contacts.csv");
  writeLegOdometryCsv(lo, d / "one_legodom.csv");
  for (std::size_t rows : {1, 64, 499, 500}) {
    SCOPED_TRACE(rows);
    EXPECT_EQ(writtenInPieces(d / "p_contacts.csv", c, 1, false, rows), slurp(d / "one_contacts.csv"));
    EXPECT_EQ(writtenInRanges(d / "r_contacts.csv", c, false, rows), slurp(d / "one_contacts.csv"));
    EXPECT_EQ(writtenInPieces(d / "p_legodom.csv", lo, 1, false, rows), slurp(d / "one_legodom.csv"));
    EXPECT_EQ(writtenInRanges(d / "r_legodom.csv", lo, false, rows), slurp(d / "one_legodom.csv"));
  }
}

TEST(Outputs, PieceErrorNamesTheLineOfTheWholeFile) {
  const fs::path d = tempDir("piece_error");
  Trajectory tr = randomTrajectory(600, true, 3);
  tr.var_v[300].z() = std::numeric_limits<double>::infinity();
  const InputError whole = expectInputError([&] { writeTrajectoryCsv(tr, d / "t.csv"); });
  EXPECT_EQ(whole.line(), 302);  // header, then rows 0..300
  OutputFileStream<Trajectory> out(d / "p.csv", tr);
  auto piece = out.pieceWriter();
  piece->restartAt(1 + 256 + 1);  // rows [256, 384)
  const InputError e = expectInputError([&] { out.format(*piece, tr, 256, 384); });
  EXPECT_EQ(e.kind(), whole.kind());
  EXPECT_EQ(e.line(), whole.line());
  EXPECT_EQ(e.column(), whole.column());
  EXPECT_EQ(e.message(), whole.message());
  EXPECT_THROW(out.append(tr, 500, 601), std::invalid_argument);  // past the rows
}

TEST(Outputs, StrictReaders) {
  const fs::path d = tempDir("strict");
  struct Case {
    std::string name;
    std::string text;
    int which;  // 0 trajectory, 1 contacts, 2 legodom
    ErrorKind kind;
    int line, column;
  };
  const std::string th = "t,px,py,pz,qw,qx,qy,qz,vx,vy,vz\n";
  const std::vector<Case> cases = {
      {"traj_bad_quat", th + "0,0,0,0,1,0,0,0,0,0,0\n1,0,0,0,0.9,0,0,0,0,0,0\n", 0, ErrorKind::kBadValue, 3, 9},
      {"traj_partial_block", "t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,bgx,bgy\n", 0, ErrorKind::kMissingColumn, 1, 33},
      {"traj_unknown", "t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,foo\n", 0, ErrorKind::kUnknownColumn, 1, 33},
      {"traj_missing_v", "t,px,py,pz,qw,qx,qy,qz\n", 0, ErrorKind::kMissingColumn, 1, 1},
      {"traj_neg_var", "t,px,py,pz,qw,qx,qy,qz,vx,vy,vz,var_px,var_py,var_pz\n0,0,0,0,1,0,0,0,0,0,0,1,-2,3\n", 0,
       ErrorKind::kBadValue, 2, 25},
      {"traj_time", th + "0,0,0,0,1,0,0,0,0,0,0\n0,0,0,0,1,0,0,0,0,0,0\n", 0, ErrorKind::kTimeNotIncreasing, 3, 1},
      {"contacts_flag", "t,LF.alpha,LF.force\n0,1,10\n1,2,10\n", 1, ErrorKind::kBadValue, 3, 3},
      {"contacts_no_force", "t,LF.alpha,LF.force,RF.alpha\n", 1, ErrorKind::kMissingColumn, 1, 21},
      {"contacts_bad_suffix", "t,LF.alpha,LF.forces\n", 1, ErrorKind::kUnknownColumn, 1, 12},
      {"contacts_weight_range", "t,LF.alpha,LF.force,LF.weight\n0,1,10,1.5\n", 1, ErrorKind::kBadValue, 2, 8},
      {"legodom_nstance", "t,vx_b,vy_b,vz_b,vx_w,vy_w,vz_w,n_stance\n0,0,0,0,0,0,0,2.5\n", 2, ErrorKind::kBadValue, 2, 15},
      {"legodom_nan", "t,vx_b,vy_b,vz_b,vx_w,vy_w,vz_w,n_stance\n0,0,nan,0,0,0,0,2\n", 2, ErrorKind::kNonFinite, 2, 5},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = d / (c.name + ".csv");
    spit(p, c.text);
    const InputError e = expectInputError([&] {
      if (c.which == 0) readTrajectoryCsv(p);
      if (c.which == 1) readContactsCsv(p);
      if (c.which == 2) readLegOdometryCsv(p);
    });
    EXPECT_EQ(e.kind(), c.kind) << e.what();
    EXPECT_EQ(e.file(), p.string());
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.column(), c.column) << e.what();
  }
}
