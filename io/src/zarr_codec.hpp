#pragma once
// The chunk compressors of Zarr v2 stores as numcodecs writes them: none, zlib, gzip (zlib), zstd
// (libzstd) and blosc (c-blosc 1.x, whose frame names its own inner codec — lz4, lz4hc, blosclz,
// zlib, zstd — and shuffle; the `.zarray`'s cname only says which was asked for).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <interfero/core/error.hpp>
#include <nlohmann/json_fwd.hpp>

namespace interfero::io::detail {

enum class ZarrCodec { None, Zlib, Gzip, Zstd, Blosc };

struct ZarrCompressor {
  ZarrCodec codec = ZarrCodec::None;
  std::string label = "none";  // for the log: "blosc (lz4, byte shuffle)"
};

// The `.zarray`'s "compressor" (null or {"id": ...}); `name` prefixes the error.
Result<ZarrCompressor> parse_zarr_compressor(const nlohmann::json& c, const std::string& name);

// Decodes one chunk's stored bytes into exactly out.size() bytes; anything else (a short, long or
// corrupt stream, a blosc frame whose sizes disagree with the bytes it came in) is an error naming
// `what` (the store and the chunk's key).
Status decode_zarr_chunk(const ZarrCompressor& c, std::span<const std::byte> in, std::span<std::byte> out,
                         const std::string& what);

}  // namespace interfero::io::detail
