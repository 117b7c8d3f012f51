// The CSV layer on its own: header checks, field errors and their positions, line endings, and
// the writer's shortest round-trip numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "proprio/core/error.hpp"
#include "proprio/datasets/csv.hpp"

using namespace proprio;
using namespace proprio::data;

namespace {

InputError parseError(const std::string& text) {
  try {
    CsvFile f = CsvFile::fromString(text, "x.csv");
    f.parseRows(0);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return InputError(ErrorKind::kIo, "", 0, 0, "none");
}

}  // namespace

TEST(Csv, ParsesRowsAndLineEndings) {
  for (const std::string text : {"t,a,b\n0,1.5,-2\n1,2e-3,7\n", "t,a,b\r\n0,1.5,-2\r\n1,2e-3,7\r\n", "t,a,b\n0,1.5,-2\n1,2e-3,7"}) {
    CsvFile f = CsvFile::fromString(text, "x.csv");
    ASSERT_EQ(f.numColumns(), 3);
    EXPECT_EQ(f.columns()[2], "b");
    EXPECT_EQ(f.columnIndex("a"), 1);
    EXPECT_EQ(f.columnIndex("z"), -1);
    f.parseRows(0);
    ASSERT_EQ(f.rows(), 2u);
    EXPECT_EQ(f.value(0, 1), 1.5);
    EXPECT_EQ(f.value(0, 2), -2.0);
    EXPECT_EQ(f.value(1, 1), 2e-3);
    EXPECT_EQ(f.value(1, 2), 7.0);
  }
}

TEST(Csv, ErrorPositions) {
  struct C {
    std::string text;
    ErrorKind kind;
    int line, column;
  };
  const std::vector<C> cases = {
      {"", ErrorKind::kEmptyFile, 1, 1},
      {"\n", ErrorKind::kEmptyFile, 1, 1},
      {"t,a\n", ErrorKind::kEmptyFile, 2, 1},
      {"t,,a\n", ErrorKind::kUnknownColumn, 1, 3},
      {"t,a,b,a\n", ErrorKind::kDuplicateColumn, 1, 7},
      {"t,a\n0,1\n1,zz\n", ErrorKind::kBadNumber, 3, 3},
      {"t,a\n0,1\n1,12 \n", ErrorKind::kBadNumber, 3, 3},
      {"t,a\n0,-\n", ErrorKind::kBadNumber, 2, 3},
      {"t,a\n0,INF\n", ErrorKind::kNonFinite, 2, 3},
      {"t,a\n0,-nan\n", ErrorKind::kNonFinite, 2, 3},
      {"t,a\n0,1e-400\n", ErrorKind::kBadNumber, 2, 3},
      {"t,a\n0,0x10\n", ErrorKind::kBadNumber, 2, 3},
      {"t,a,b\n0,1\n", ErrorKind::kFieldCount, 2, 4},
      {"t,a,b\n0,1,\n", ErrorKind::kBadNumber, 2, 5},
      {"t,a\n0,1,2\n", ErrorKind::kFieldCount, 2, 5},
      {"t,a\n0,1\n\n1,2\n", ErrorKind::kFieldCount, 3, 1},
      {"t,a\n0,1\n\n", ErrorKind::kFieldCount, 3, 1},
      {"t,a\n0.5,1\n0.25,2\n", ErrorKind::kTimeNotIncreasing, 3, 1},
      {"t,a\n0.5,1\n0.5,2\n", ErrorKind::kTimeNotIncreasing, 3, 1},
      {"t,a\r\n0,1\r\n1,x\r\n", ErrorKind::kBadNumber, 3, 3},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const InputError e = parseError(c.text);
    EXPECT_EQ(e.kind(), c.kind) << e.what();
    EXPECT_EQ(e.file(), "x.csv");
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.column(), c.column) << e.what();
  }
}

TEST(Csv, ErrorAtFindsTheFieldColumn) {
  CsvFile f = CsvFile::fromString("t,a,b\n0,1,2\n1,333,44\n", "x.csv");
  f.parseRows(0);
  const InputError e = f.errorAt(ErrorKind::kBadValue, 1, 2, "msg");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.column(), 7);
}

TEST(Csv, WriterShortestRoundTrip) {
  std::mt19937_64 rng(99);
  std::vector<double> values = {0.1, 1.0 / 3.0, -0.0, 5e-324, 1.7976931348623157e308, 1e21, 123.0};
  for (int i = 0; i < 2000; ++i) {
    double v;
    std::uint64_t bits = rng();
    std::memcpy(&v, &bits, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
  }
  CsvWriter w("y.csv");
  w.header({"t", "v"});
  for (std::size_t i = 0; i < values.size(); ++i) {
    w.field(static_cast<double>(i));
    w.field(values[i]);
    w.endRow();
  }
  CsvFile f = CsvFile::fromString(w.take(), "y.csv");
  f.parseRows(0);
  ASSERT_EQ(f.rows(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double back = f.value(i, 1);
    EXPECT_EQ(std::memcmp(&back, &values[i], sizeof back), 0) << values[i];
  }
  CsvWriter w2("z.csv");
  w2.field(0.1);
  w2.field(static_cast<long long>(-3));
  w2.endRow();
  EXPECT_EQ(w2.str(), "0.1,-3\n");
}

TEST(Csv, WriterRefusesNonFinite) {
  CsvWriter w("z.csv");
  w.header({"t", "a"});
  w.field(0.0);
  w.field(1.0);
  w.endRow();
  w.field(1.0);
  try {
    w.field(std::numeric_limits<double>::quiet_NaN());
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kNonFinite);
    EXPECT_EQ(e.file(), "z.csv");
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), 3);
  }
}
