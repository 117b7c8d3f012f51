// The CSV layer on its own: header checks, field errors and their positions, line endings, the
// parse on several threads (same values, same first error), the writer's shortest round-trip
// numbers and its rounded forms (fieldFixed, fieldSignificant).
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <random>

#include "proprio/core/error.hpp"
#include "proprio/datasets/csv.hpp"
#include "test_util.hpp"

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

/// Parses `text` through parseRowsInto with `threads` threads and blocks of >= `block` bytes:
/// the values (row-major), or the error.
struct Parsed {
  std::vector<double> values;
  std::optional<InputError> error;
};
Parsed parseWith(const std::string& text, int time_column, int threads, std::size_t block) {
  Parsed out;
  try {
    CsvFile f = CsvFile::fromString(text, "x.csv");
    const auto nc = static_cast<std::size_t>(f.numColumns());
    out.values.assign(f.countLines() * nc, -7.0);
    std::vector<CsvFile::ColumnSink> sinks(nc);
    for (std::size_t c = 0; c < nc; ++c) sinks[c] = {out.values.data() + c, nc};
    f.parseRowsInto(time_column, sinks, threads, block);
    EXPECT_EQ(f.rows(), f.countLines());
  } catch (const InputError& e) {
    out.error = e;
  }
  return out;
}

void expectSameParse(const Parsed& a, const Parsed& b) {
  ASSERT_EQ(a.error.has_value(), b.error.has_value()) << (a.error ? a.error->what() : b.error->what());
  if (a.error) {
    EXPECT_EQ(a.error->kind(), b.error->kind());
    EXPECT_EQ(a.error->line(), b.error->line());
    EXPECT_EQ(a.error->column(), b.error->column());
    EXPECT_STREQ(a.error->what(), b.error->what());
  } else {
    ASSERT_EQ(a.values.size(), b.values.size());
    EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)), 0);
  }
}

std::string fixedText(double v, int decimals) {
  CsvWriter w("f.csv");
  w.fieldFixed(v, decimals);
  return std::string(w.str());
}

std::string significantText(double v, int digits) {
  CsvWriter w("s.csv");
  w.fieldSignificant(v, digits);
  return std::string(w.str());
}

double parse(const std::string& s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_TRUE(r.ec == std::errc() && r.ptr == s.data() + s.size()) << s;
  return v;
}

/// printf-style reference: to_chars with a precision, trailing zeros of the fraction removed.
std::string referenceFixed(double v, int decimals) {
  char buf[400];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string s(buf, r.ptr);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

/// Valid files and files with one defect each (every kind of error, at every place of a line).
std::vector<std::string> corpusTexts() {
  std::vector<std::string> texts = {"t,a,b\n0,1.5,-2\n1,2e-3,7\n2,3,4\n3,5,6\n", "t,a,b\r\n0,1.5,-2\r\n1,2e-3,7\r\n2,1,1",
                                    "t,a\n0,1\n1,zz\n", "t,a\n0,1\n1,12 \n", "t,a,b\n0,1\n", "t,a,b\n0,1,\n",
                                    "t,a\n0,1,2\n", "t,a\n0,1\n\n1,2\n", "t,a\n0,1\n\n", "t,a\n0.5,1\n0.25,2\n",
                                    "t,a\n0.5,1\n0.5,2\n", "t,a\r\n0,1\r\n1,x\r\n", "t,a\n0,1\n1,2\n2,3\n1,4\n",
                                    "t,a\n0,1\n1,2\n1,x\n", "t,a\n0,1\n1,2\n1,2,3\n", "t,a\n0,1\n1,2\nx,2\n",
                                    "a,t\n1,0\n2,1\n3,1\n", "a,t\n1,0\n2,1\n3,1,\n", "a,t\n1,0\n2,1\nq,1\n",
                                    "a,t\n1,0\n2,1\n3,0.5 x\n"};
  // Random larger files with one defect each.
  std::mt19937 rng(5);
  for (int i = 0; i < 60; ++i) {
    std::string t = "t,a,b,c\n";
    const int rows = 40;
    const int bad = static_cast<int>(rng() % rows);
    const int kind = static_cast<int>(rng() % 6);
    for (int r = 0; r < rows; ++r) {
      const double tr = r == bad && kind == 0 ? r - 1.5 : r;
      t += std::to_string(tr) + "," + std::to_string(rng() % 1000) + "." + std::to_string(rng() % 100);
      if (r == bad && kind == 1) t += ",x";
      if (r == bad && kind == 2) t += ",1,2,3";
      if (r == bad && kind == 3) t += "\n";
      if (r != bad || kind > 3) t += ",1e-3,-2";
      if (r == bad && kind == 4) t += " ";
      t += r + 1 == rows && kind == 5 ? "" : "\n";
    }
    texts.push_back(t);
  }
  return texts;
}

}  // namespace

TEST(Csv, ParsesRowsAndLineEndings) {
  // The last text starts with a UTF-8 byte-order mark: it is not part of the first column's name.
  for (const std::string text : {"t,a,b\n0,1.5,-2\n1,2e-3,7\n", "t,a,b\r\n0,1.5,-2\r\n1,2e-3,7\r\n", "t,a,b\n0,1.5,-2\n1,2e-3,7",
                                 "\xEF\xBB\xBFt,a,b\r\n0,1.5,-2\r\n1,2e-3,7\r\n"}) {
    CsvFile f = CsvFile::fromString(text, "x.csv");
    ASSERT_EQ(f.numColumns(), 3);
    EXPECT_EQ(f.columns()[0], "t");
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

TEST(Csv, ThreadedParseEqualsSingleThreaded) {
  // Every error case above and valid files, split into blocks at every line: the same values and
  // the same first error (kind, line, column, message) as one pass.
  const std::vector<std::string> texts = corpusTexts();
  for (const auto& text : texts) {
    SCOPED_TRACE(text);
    const int tc = text[0] == 't' ? 0 : 1;
    const Parsed one = parseWith(text, tc, 1, 1);
    for (int threads : {2, 3, 4, 7})
      for (std::size_t block : {std::size_t{1}, std::size_t{5}, std::size_t{13}}) expectSameParse(one, parseWith(text, tc, threads, block));
  }
}

TEST(Csv, StreamedReadEqualsTheWholeFileParse) {
  // A file opened with openStream and read a few rows at a time, with a buffer smaller than a
  // line or larger than the file: the same values and the same first error as the whole-file
  // parse, whatever the rows per call.
  std::vector<std::string> texts = corpusTexts();
  texts.push_back("");       // empty
  texts.push_back("\n");     // no header
  texts.push_back("t,a\n");  // header only
  texts.push_back("t,a\n0," + std::string(300, '1') + "\n1,2\n");  // a line longer than the buffer
  texts.push_back("\xEF\xBB\xBFt,a\n0,1\n1,2\n");                       // a byte-order mark
  const auto dir = test::tempDir("csv_stream");
  std::filesystem::create_directories(dir);
  for (const auto& text : texts) {
    SCOPED_TRACE(text);
    const int tc = text[0] == 't' ? 0 : 1;
    const Parsed whole = parseWith(text, tc, 1, 1);
    test::spit(dir / "x.csv", text);
    for (std::size_t buffer : {std::size_t{8}, std::size_t{64}, std::size_t{1} << 20})
      for (std::size_t max_rows : {std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{1000}}) {
        SCOPED_TRACE(std::to_string(buffer) + " bytes, " + std::to_string(max_rows) + " rows");
        Parsed streamed;
        try {
          CsvFile f = CsvFile::openStream(dir / "x.csv", "x.csv", buffer);
          ASSERT_TRUE(f.isStream());
          const auto nc = static_cast<std::size_t>(f.numColumns());
          std::vector<double> chunk(max_rows * nc, -7.0);
          std::vector<CsvFile::ColumnSink> sinks(nc);
          for (std::size_t c = 0; c < nc; ++c) sinks[c] = {chunk.data() + c, nc};
          while (const std::size_t n = f.readRows(tc, sinks, max_rows)) {
            ASSERT_LE(n, max_rows);
            streamed.values.insert(streamed.values.end(), chunk.begin(), chunk.begin() + static_cast<long>(n * nc));
          }
          EXPECT_EQ(f.rows() * nc, streamed.values.size());
          EXPECT_EQ(f.bytesRead(), text.size());
          EXPECT_EQ(f.fileBytes(), text.size());
          EXPECT_THROW(f.countLines(), std::logic_error);  // not for a stream
        } catch (const InputError& e) {
          streamed.error = e;
        }
        expectSameParse(whole, streamed);
      }
  }
}

TEST(Csv, StreamedErrorAtNamesTheRowOfTheLastChunk) {
  const auto dir = test::tempDir("csv_stream_error_at");
  std::filesystem::create_directories(dir);
  test::spit(dir / "y.csv", "t,a,b\n0,1,2\n1,333,44\n2,5,6\n");
  CsvFile f = CsvFile::openStream(dir / "y.csv", "y.csv");
  std::vector<double> v(6);
  const std::vector<CsvFile::ColumnSink> sinks{{v.data(), 3}, {v.data() + 1, 3}, {v.data() + 2, 3}};
  ASSERT_EQ(f.readRows(0, sinks, 1), 1u);
  ASSERT_EQ(f.readRows(0, sinks, 2), 2u);  // rows 1 and 2
  const InputError e = f.errorAt(ErrorKind::kBadValue, 1, 2, "msg");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.column(), 7);
  EXPECT_EQ(f.errorAt(ErrorKind::kBadValue, 2, 1, "msg").line(), 4);
  EXPECT_THROW(f.errorAt(ErrorKind::kBadValue, 0, 0, "msg"), std::logic_error);  // an earlier chunk
}

TEST(Csv, CountLinesIsTheRowCountOfAValidFile) {
  for (const std::string text : {"t\n1\n2\n", "t\n1\n2", "t\r\n1\r\n2\r\n", "t\n1"}) {
    CsvFile f = CsvFile::fromString(text, "x.csv");
    EXPECT_EQ(f.countLines(), 2u - (text == "t\n1" ? 1u : 0u)) << text;
    f.parseRows(0);
    EXPECT_EQ(f.rows(), f.countLines());
  }
}

TEST(Csv, FieldFixedRoundsToTheDecimals) {
  EXPECT_EQ(fixedText(1.25, 9), "1.25");
  EXPECT_EQ(fixedText(-0.0000123456789, 9), "-0.000012346");
  EXPECT_EQ(fixedText(-1.2e-12, 9), "0");
  EXPECT_EQ(fixedText(-0.0, 9), "0");
  EXPECT_EQ(fixedText(3.0, 12), "3");
  EXPECT_EQ(fixedText(0.9999999999996, 12), "1");
  EXPECT_EQ(fixedText(123457.5, 0), "123458");
  EXPECT_EQ(fixedText(2e7, 9), "2e+07");  // 2e16 units of 1e-9: shortest round trip, exact
  EXPECT_EQ(fixedText(0.5, 0), "0");  // ties to even, as printf
  EXPECT_EQ(fixedText(1.5, 0), "2");
  EXPECT_EQ(fixedText(0.125, 2), "0.12");
  // The same text as printf's %.<d>f (to_chars fixed with a precision, trailing zeros dropped) on
  // random values of many scales and on halves; read back within 0.5e-d; rewriting is stable.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int d : {0, 3, 6, 9, 12, 15}) {
    for (int i = 0; i < 4000; ++i) {
      double v = U(rng) * std::pow(10.0, static_cast<int>(rng() % 14) - 6);
      if (i % 8 == 0) v = (std::floor(v * std::pow(10.0, d)) + 0.5) / std::pow(10.0, d);  // near or at a half
      const std::string s = fixedText(v, d);
      if (std::abs(v) * std::pow(10.0, d) < 1e15) {
        EXPECT_EQ(s, referenceFixed(v, d)) << v;
        EXPECT_LE(std::abs(parse(s) - v), 0.5 * std::pow(10.0, -d) + 2.3e-16 * std::abs(v)) << v << " " << s;
      } else {
        EXPECT_EQ(parse(s), v) << s;  // shortest round trip
      }
      EXPECT_EQ(fixedText(parse(s), d), s) << "rewriting what was read changes " << s;
    }
  }
}

TEST(Csv, FieldSignificantRoundsToTheDigits) {
  EXPECT_EQ(significantText(0.0, 7), "0");
  EXPECT_EQ(significantText(1e-6, 7), "1e-06");
  EXPECT_EQ(significantText(0.010000000000000002, 7), "0.01");
  EXPECT_EQ(significantText(1.0047370521696705e-06, 7), "1.004737e-06");
  EXPECT_EQ(significantText(-123456.75, 7), "-123456.8");
  EXPECT_EQ(significantText(12345678.0, 7), "1.234568e+07");
  EXPECT_EQ(significantText(9.99999996, 7), "10");
  EXPECT_EQ(significantText(0.00012345678, 7), "0.0001234568");
  EXPECT_EQ(significantText(1e-30, 7), "1e-30");  // outside 1e-22..1e22: to_chars' %g
  EXPECT_EQ(significantText(0.125, 2), "0.12");  // ties to even, as printf
  // The same text as printf's %.<digits>g (to_chars general with a precision) on random values
  // over 44 decades and on values with few digits (ties); read back within half a unit of the
  // last digit; rewriting is stable.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(0.1, 1.0);
  for (int digits : {1, 6, 7, 9, 15}) {
    for (int i = 0; i < 4000; ++i) {
      double v = (rng() % 2 ? -1.0 : 1.0) * U(rng) * std::pow(10.0, static_cast<int>(rng() % 44) - 22);
      if (i % 8 == 0) v = static_cast<double>(rng() % 100000) * std::pow(2.0, static_cast<int>(rng() % 20) - 10);
      const std::string s = significantText(v, digits);
      char buf[64];
      const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
      EXPECT_EQ(s, std::string(buf, r.ptr)) << v;
      EXPECT_LE(std::abs(parse(s) - v), std::abs(v) * (0.5 * std::pow(10.0, 1 - digits) + 2.3e-16)) << v << " " << s;
      EXPECT_EQ(significantText(parse(s), digits), s) << "rewriting what was read changes " << s;
    }
  }
}

TEST(Csv, FieldTimeIsFieldsShortestText) {
  // The fast path for time stamps writes exactly what field() (std::to_chars) writes.
  std::vector<double> values = {0.0, -0.0, 1e-3, 0.001, 1e-4, 0.0005, 1.0, 10.0, 100.0, 1000.0, 10000.0, 1e5, 1e6, 123456.0,
                                300.0, 299.999, 0.1 + 0.2, 1.0 / 3.0, 5e-324, 1e300, 999999999.999999, 1e9, 0.5, 2.5, -12.345};
  double acc = 0.0;
  for (int k = 0; k < 300000; k += 7) {
    values.push_back(0.001 * k);            // a millisecond grid, as products
    values.push_back(k / 1000.0);           // ... as quotients
    values.push_back(12.3456789 + 0.004 * k);  // with an offset
    values.push_back(k * 1e-6);             // micro-seconds
  }
  for (int k = 0; k < 20000; ++k) values.push_back(acc += 0.001);  // accumulated: long decimals
  std::mt19937_64 rng(8);
  for (int i = 0; i < 20000; ++i) {
    double v;
    std::uint64_t bits = rng();
    std::memcpy(&v, &bits, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
    values.push_back(std::ldexp(static_cast<double>(rng() % 1000000), -static_cast<int>(rng() % 30)));
  }
  for (const double v : values) {
    CsvWriter a("a.csv"), b("b.csv");
    a.field(v);
    b.fieldTime(v);
    ASSERT_EQ(a.str(), b.str()) << v;
  }
}
