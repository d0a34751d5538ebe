// libFuzzer target: the NIfTI-1/2 reader on arbitrary bytes (header checks, then niftilib's
// header conversion, then decoding).
#include <interfero/io/nifti.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto bytes = std::as_bytes(std::span(data, size));
  auto v = interfero::io::read_nifti(bytes, "fuzz.nii");
  (void)v;
  return 0;
}
