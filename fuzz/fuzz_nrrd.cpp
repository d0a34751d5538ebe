// libFuzzer target: the NRRD reader (attached headers; raw and gzip data). The reader takes a path,
// so each input is written to a file in a private temporary folder first.
#include <interfero/io/nrrd.hpp>
#include <interfero/io/volume_io.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = [] {
    auto dir = std::filesystem::temp_directory_path() / ("ifo-fuzz-nrrd-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    return (dir / "input.nrrd").string();
  }();
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  auto v = interfero::io::open_volume(path);  // content sniffing too: NRRD, MRC, gzip
  (void)v;
  return 0;
}
