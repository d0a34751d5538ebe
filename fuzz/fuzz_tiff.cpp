// libFuzzer target: the TIFF stack reader (libtiff over memory) on arbitrary bytes.
#include <interfero/io/tiff.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto bytes = std::as_bytes(std::span(data, size));
  auto v = interfero::io::read_tiff_stack({{"fuzz.tif", bytes}}, "fuzz.tif");
  (void)v;
  return 0;
}
