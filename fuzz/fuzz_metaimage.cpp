// libFuzzer target: the MetaImage reader on arbitrary bytes (a .mha with LOCAL data; every data file
// the header names beside it is refused, as a missing file would be).
#include <interfero/io/metaimage.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto bytes = std::as_bytes(std::span(data, size));
  if (!interfero::io::looks_like_metaimage(bytes)) return 0;
  const interfero::io::MetaFileReader none = [](const std::string& name) -> interfero::Result<interfero::ByteBuffer> {
    return interfero::input_error("no file " + name + " beside a fuzz input");
  };
  interfero::io::MetaImageInfo info;
  for (int channel : {-1, 1}) {
    auto v = interfero::io::read_metaimage(bytes, "fuzz.mha", none, channel, &info);
    (void)v;
  }
  return 0;
}
