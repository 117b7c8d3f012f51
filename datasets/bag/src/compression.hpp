// Chunk decompression: "none", "bz2" (libbz2) and "lz4" (liblz4's frame API: roslz4 writes LZ4
// frames, magic 0x184D2204).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace proprio::bag::detail {

/// True for the compressions decompress() reads.
bool knownCompression(std::string_view compression);

/// Decompresses `in` into `out`, which must come out exactly full. Returns an empty string on
/// success, else what went wrong (the caller adds the position).
std::string decompress(std::string_view compression, std::span<const uint8_t> in, std::span<uint8_t> out);

}  // namespace proprio::bag::detail
