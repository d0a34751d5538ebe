// libFuzzer target: the MRC/CCP4 reader on arbitrary bytes (what a corrupt or hostile file gives).
#include <interfero/io/mrc.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto bytes = std::as_bytes(std::span(data, size));
  interfero::io::MrcInfo info;
  auto v = interfero::io::read_mrc(bytes, "fuzz.mrc", &info);
  (void)v;
  return 0;
}
