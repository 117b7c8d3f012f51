#include "compression.hpp"

#include <bzlib.h>
#include <lz4frame.h>

#include <limits>
#include <memory>

namespace proprio::bag::detail {

bool knownCompression(std::string_view compression) {
  return compression == "none" || compression == "bz2" || compression == "lz4";
}

namespace {

std::string bz2(std::span<const uint8_t> in, std::span<uint8_t> out) {
  constexpr size_t kMax = std::numeric_limits<unsigned int>::max();
  if (in.size() > kMax || out.size() > kMax) return "bz2 chunk larger than 4 GiB";
  unsigned int produced = static_cast<unsigned int>(out.size());
  // libbz2's API takes non-const char pointers; it does not write to the source.
  const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &produced,
                                            const_cast<char*>(reinterpret_cast<const char*>(in.data())),
                                            static_cast<unsigned int>(in.size()), 0, 0);
  switch (rc) {
    case BZ_OK: break;
    case BZ_OUTBUFF_FULL: return "bz2 data decompress to more than the chunk's size field says (" + std::to_string(out.size()) + " bytes)";
    case BZ_DATA_ERROR: return "bz2 data corrupt (checksum or stream error)";
    case BZ_DATA_ERROR_MAGIC: return "bz2 data without the bz2 magic";
    case BZ_UNEXPECTED_EOF: return "bz2 data truncated";
    case BZ_MEM_ERROR: return "out of memory decompressing bz2 data";
    default: return "bz2 decompression failed (libbz2 code " + std::to_string(rc) + ")";
  }
  if (produced != out.size())
    return "bz2 data decompress to " + std::to_string(produced) + " bytes, the chunk's size field says " + std::to_string(out.size());
  return {};
}

struct Lz4Context {
  LZ4F_dctx* ctx = nullptr;
  ~Lz4Context() {
    if (ctx != nullptr) LZ4F_freeDecompressionContext(ctx);
  }
};

std::string lz4(std::span<const uint8_t> in, std::span<uint8_t> out) {
  Lz4Context c;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&c.ctx, LZ4F_VERSION))) return "cannot create an lz4 decompression context";
  size_t in_pos = 0, out_pos = 0;
  for (;;) {
    size_t in_n = in.size() - in_pos, out_n = out.size() - out_pos;
    const size_t r = LZ4F_decompress(c.ctx, out.data() + out_pos, &out_n, in.data() + in_pos, &in_n, nullptr);
    if (LZ4F_isError(r)) return std::string("lz4 frame corrupt: ") + LZ4F_getErrorName(r);
    in_pos += in_n;
    out_pos += out_n;
    if (r == 0) break;  // end of the frame
    if (in_n == 0 && out_n == 0) {
      if (in_pos == in.size()) return "lz4 frame truncated";
      return "lz4 data decompress to more than the chunk's size field says (" + std::to_string(out.size()) + " bytes)";
    }
  }
  if (out_pos != out.size())
    return "lz4 data decompress to " + std::to_string(out_pos) + " bytes, the chunk's size field says " + std::to_string(out.size());
  if (in_pos != in.size()) return std::to_string(in.size() - in_pos) + " bytes after the end of the lz4 frame";
  return {};
}

}  // namespace

std::string decompress(std::string_view compression, std::span<const uint8_t> in, std::span<uint8_t> out) {
  if (compression == "bz2") return bz2(in, out);
  if (compression == "lz4") return lz4(in, out);
  if (compression == "none") {
    if (in.size() != out.size())
      return "uncompressed chunk of " + std::to_string(in.size()) + " bytes, its size field says " + std::to_string(out.size());
    std::copy(in.begin(), in.end(), out.begin());
    return {};
  }
  return "unknown compression '" + std::string(compression) + "'";
}

}  // namespace proprio::bag::detail
