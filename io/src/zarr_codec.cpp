#include "zarr_codec.hpp"

#include <interfero/io/volume_io.hpp>

#include <blosc.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <zstd.h>

#include <cstring>

namespace interfero::io::detail {

Result<ZarrCompressor> parse_zarr_compressor(const nlohmann::json& c, const std::string& name) {
  ZarrCompressor z;
  if (c.is_null()) return z;
  if (!c.is_object() || !c.contains("id") || !c["id"].is_string())
    return input_error(fmt::format("{}: the compressor {} has no 'id'", name, c.dump()));
  const std::string id = c["id"].get<std::string>();
  if (id == "zlib" || id == "gzip") {
    z.codec = id == "zlib" ? ZarrCodec::Zlib : ZarrCodec::Gzip;
    z.label = id;
  } else if (id == "zstd") {
    z.codec = ZarrCodec::Zstd;
    z.label = "zstd";
  } else if (id == "blosc") {
    z.codec = ZarrCodec::Blosc;
    const std::string cname = c.contains("cname") && c["cname"].is_string() ? c["cname"].get<std::string>() : "?";
    const int shuffle = c.contains("shuffle") && c["shuffle"].is_number_integer() ? c["shuffle"].get<int>() : -2;
    const char* how = shuffle == 0 ? "no shuffle" : shuffle == 1 ? "byte shuffle" : shuffle == 2 ? "bit shuffle" : "shuffle";
    z.label = fmt::format("blosc ({}, {})", cname, how);
  } else {
    return input_error(fmt::format("{}: the compressor '{}' is not one Interfero decodes (none, zlib, gzip, zstd, blosc)", name, id));
  }
  return z;
}

Status decode_zarr_chunk(const ZarrCompressor& c, std::span<const std::byte> in, std::span<std::byte> out,
                         const std::string& what) {
  auto wrong_size = [&](uint64_t n) {
    return input_error(fmt::format("{} decodes to {} bytes where {} are needed", what, n, out.size()));
  };
  switch (c.codec) {
    case ZarrCodec::None:
      if (in.size() != out.size())
        return input_error(fmt::format("{} holds {} bytes where {} are needed", what, in.size(), out.size()));
      std::memcpy(out.data(), in.data(), out.size());
      return Ok{};
    case ZarrCodec::Zlib:
    case ZarrCodec::Gzip: {
      IFO_TRY(plain, inflate_bounded(in, out.size() + 1, what, false));
      if (plain.size() != out.size()) return wrong_size(plain.size());
      std::memcpy(out.data(), plain.data(), out.size());
      return Ok{};
    }
    case ZarrCodec::Zstd: {
      // (numcodecs writes one frame holding its size; one that does not is decoded into the
      // chunk's size and must fill it)
      const unsigned long long said = ZSTD_getFrameContentSize(in.data(), in.size());
      if (said == ZSTD_CONTENTSIZE_ERROR) return input_error(fmt::format("{} is not a zstd frame", what));
      if (said != ZSTD_CONTENTSIZE_UNKNOWN && said != out.size()) return wrong_size(said);
      const size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
      if (ZSTD_isError(n)) return input_error(fmt::format("{}: zstd: {}", what, ZSTD_getErrorName(n)));
      if (n != out.size()) return wrong_size(n);
      return Ok{};
    }
    case ZarrCodec::Blosc: {
      // The frame's header says its own sizes: checked against the bytes it came in (the decoder
      // trusts them) and the chunk's size before anything is decoded.
      size_t nbytes = 0;
      if (in.size() < BLOSC_MIN_HEADER_LENGTH || blosc_cbuffer_validate(in.data(), in.size(), &nbytes) != 0)
        return input_error(fmt::format("{} is not a whole blosc frame ({} bytes)", what, in.size()));
      if (nbytes != out.size()) return wrong_size(nbytes);
      if (out.empty()) return Ok{};
      // (the context call: no global state, safe from several threads; one thread of its own)
      const int n = blosc_decompress_ctx(in.data(), out.data(), out.size(), 1);
      if (n < 0 || size_t(n) != out.size())
        return input_error(fmt::format("{}: blosc cannot decode it ({}{})", what, n < 0 ? "error " : "", n));
      return Ok{};
    }
  }
  return input_error(fmt::format("{}: unknown compressor", what));
}

}  // namespace interfero::io::detail
