// Record-level parsing shared by the bag reader: record headers (`len name=value` fields), field
// look-up with size checks, records in a memory buffer (a decompressed chunk), and errors that
// carry the byte offset.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/bag/bag_reader.hpp"
#include "proprio/core/error.hpp"

namespace proprio::bag::detail {

/// The offset as an InputError line (0 when it does not fit an int).
int positionLine(uint64_t offset);
/// Throws InputError(kind, file, offset as the line) with "at byte offset N: msg".
[[noreturn]] void failAt(ErrorKind kind, const std::string& file, uint64_t offset, const std::string& msg);

/// Where a piece of bytes comes from, for errors. Outside chunks the position is base + the
/// relative offset; inside a chunk it is the chunk's file offset, and the message gives the
/// offset in the uncompressed chunk (inner + relative).
struct Where {
  std::string file;
  uint64_t base = 0;
  const char* what = "record";
  bool in_chunk = false;
  uint64_t inner = 0;

  [[noreturn]] void fail(ErrorKind kind, uint64_t relative, const std::string& msg) const {
    if (in_chunk)
      failAt(kind, file, base, std::string("in the ") + what + ", uncompressed byte " + std::to_string(inner + relative) + ": " + msg);
    failAt(kind, file, base + relative, std::string(what) + ": " + msg);
  }
};

struct HeaderField {
  std::string_view name;
  std::span<const uint8_t> value;
};

/// The fields of a record header (or of a connection record's data, which has the same layout).
std::vector<HeaderField> parseHeader(std::span<const uint8_t> bytes, const Where& where);
const HeaderField* findField(const std::vector<HeaderField>& fields, std::string_view name);
/// The value of field `name`, of exactly `size` bytes unless size is 0; throws naming the record.
std::span<const uint8_t> requireField(const std::vector<HeaderField>& fields, std::string_view name, size_t size,
                                      const Where& where, std::string_view record);
/// The `op` field (one byte).
uint8_t fieldOp(const std::vector<HeaderField>& fields, const Where& where);

uint32_t u32(std::span<const uint8_t> b);
uint64_t u64(std::span<const uint8_t> b);
Time time(std::span<const uint8_t> b);
std::string str(std::span<const uint8_t> b);

/// A record inside a memory buffer.
struct MemoryRecord {
  size_t offset = 0;  ///< of its header length
  std::span<const uint8_t> header;
  std::span<const uint8_t> data;
  size_t end = 0;     ///< one past its data
};
/// The record at `pos` (nullopt at the end of the buffer); a record that overruns the buffer
/// throws kBadRecord.
std::optional<MemoryRecord> nextRecord(std::span<const uint8_t> bytes, size_t pos, const Where& where);

}  // namespace proprio::bag::detail
