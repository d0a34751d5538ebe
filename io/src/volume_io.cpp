#include <interfero/io/volume_io.hpp>

#include <interfero/io/nrrd.hpp>

#include <fstream>

namespace interfero::io {

Result<scene::Volume> open_volume(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return input_error(fmt::format("{}: no such file", file.string()));
  if (std::filesystem::is_directory(file, ec))
    return input_error(fmt::format("{}: is a directory, not a volume file", file.string()));
  std::ifstream f(file, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot be opened (permission?)", file.string()));
  char magic[8] = {};
  f.read(magic, sizeof magic);
  if (f.gcount() == 0) return input_error(fmt::format("{}: the file is empty", file.string()));
  if (std::string(magic, 4) == "NRRD") return read_nrrd(file);
  return input_error(fmt::format("{}: not a volume format Interfero reads (NRRD)", file.string()));
}

}  // namespace interfero::io
