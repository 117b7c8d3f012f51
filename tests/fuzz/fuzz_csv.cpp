// libFuzzer harness: proprio's CSV reader (datasets/include/proprio/datasets/csv.hpp). The input
// is a CSV file. It is parsed whole on one thread, whole on three threads in small blocks
// (parseRowsInto) and streamed a few rows at a time through a small buffer (openStream +
// readRows); the three must agree bit for bit on the values, or report the same first error
// (kind, line, column, message), as csv.hpp promises. Column `t`, when there is one, is the time.
#include <algorithm>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "proprio/datasets/csv.hpp"

namespace {

using proprio::InputError;
using proprio::data::CsvFile;

struct Parsed {
  std::vector<double> values;  // row-major
  std::optional<InputError> error;
};

std::vector<CsvFile::ColumnSink> rowMajorSinks(double* base, size_t columns) {
  std::vector<CsvFile::ColumnSink> sinks(columns);
  for (size_t c = 0; c < columns; ++c) sinks[c] = {base + c, columns};
  return sinks;
}

void expectSame(const Parsed& a, const Parsed& b, const char* what) {
  if (a.error || b.error) {
    proprio::fuzz::check(a.error.has_value() && b.error.has_value(), what);
    proprio::fuzz::check(a.error->kind() == b.error->kind() && a.error->line() == b.error->line() &&
                             a.error->column() == b.error->column() && a.error->message() == b.error->message(),
                         what);
    return;
  }
  proprio::fuzz::check(a.values.size() == b.values.size(), what);
  proprio::fuzz::check(a.values.empty() || std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)) == 0, what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const proprio::fuzz::InputFile file("fuzz.csv");
  const std::string text(proprio::fuzz::text(data, size));

  // Whole file, one thread.
  Parsed one;
  int time_column = -1;
  try {
    CsvFile f = CsvFile::fromString(text, "fuzz.csv");
    time_column = f.columnIndex("t");
    for (int c = 0; c < f.numColumns(); ++c) (void)f.lastLineValue(c);
    const size_t lines = f.countLines();
    f.parseRows(time_column);
    one.values = f.values();
    proprio::fuzz::check(f.rows() == lines, "countLines() is the row count of a valid file");
    proprio::fuzz::check(one.values.size() == f.rows() * static_cast<size_t>(f.numColumns()), "values() holds rows x columns");
  } catch (const InputError& e) {
    one.error = e;
  }

  // Whole file, three threads in blocks of a few bytes.
  Parsed threaded;
  try {
    CsvFile f = CsvFile::fromString(text, "fuzz.csv");
    const size_t nc = static_cast<size_t>(f.numColumns());
    std::vector<double> values(std::max<size_t>(f.countLines(), 1) * nc);  // room for a row: no sink at nullptr + c
    f.parseRowsInto(time_column, rowMajorSinks(values.data(), nc), 3, 8);
    values.resize(f.rows() * nc);
    threaded.values = std::move(values);
  } catch (const InputError& e) {
    threaded.error = e;
  }
  expectSame(one, threaded, "the threaded parse equals the single-threaded one");

  // Streamed from the file, three rows at a time through a 16-byte buffer.
  Parsed streamed;
  file.write(data, size);
  try {
    CsvFile f = CsvFile::openStream(file.path(), "fuzz.csv", 16);
    const size_t nc = static_cast<size_t>(f.numColumns());
    constexpr size_t kRows = 3;
    std::vector<double> chunk(kRows * nc);
    const auto sinks = rowMajorSinks(chunk.data(), nc);
    while (const size_t n = f.readRows(time_column, sinks, kRows)) {
      proprio::fuzz::check(n <= kRows, "readRows returns at most max_rows");
      streamed.values.insert(streamed.values.end(), chunk.begin(), chunk.begin() + static_cast<long>(n * nc));
    }
    proprio::fuzz::check(f.bytesRead() == size, "a stream read to its end has read the whole file");
  } catch (const InputError& e) {
    streamed.error = e;
  }
  expectSame(one, streamed, "the streamed parse equals the whole-file one");
  return 0;
}
