// libFuzzer target: the raw reader; the input's first line is the JSON sidecar, the rest the data.
#include <interfero/io/raw_sidecar.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  size_t nl = 0;
  while (nl < size && data[nl] != '\n') ++nl;
  const std::string sidecar(reinterpret_cast<const char*>(data), nl);
  auto rest = std::as_bytes(std::span(data, size)).subspan(nl < size ? nl + 1 : size);
  auto v = interfero::io::read_raw(sidecar, rest, "fuzz.raw");
  (void)v;
  return 0;
}
