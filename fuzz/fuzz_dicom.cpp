// libFuzzer target: the DICOM reader (GDCM over memory) on arbitrary bytes.
#include <interfero/io/dicom.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto bytes = std::as_bytes(std::span(data, size));
  auto v = interfero::io::read_dicom_series({{"fuzz.dcm", bytes}}, "fuzz.dcm");
  (void)v;
  return 0;
}
