// A folder of slices: a DICOM series, or TIFF slices in natural name order.
#include <interfero/io/dicom.hpp>
#include <interfero/io/tiff.hpp>

#include "builtin_readers.hpp"

#include <algorithm>
#include <cctype>

namespace interfero::io {

namespace fs = std::filesystem;

namespace {

// Natural order: "slice2" before "slice10".
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2, j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// Hidden files and files of other kinds (a DICOMDIR, notes) are left out; mixing DICOM and TIFF is
// an error.
Result<scene::Volume> read_folder(Source& s) {
  const std::string& name = s.name();
  std::vector<fs::path> paths;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(s.path(), ec))
    if (e.is_regular_file(ec) && e.path().filename().string().front() != '.') paths.push_back(e.path());
  if (ec) return input_error(fmt::format("{}: the folder cannot be listed ({})", name, ec.message()));
  std::sort(paths.begin(), paths.end(),
            [](const fs::path& a, const fs::path& b) { return natural_less(a.filename().string(), b.filename().string()); });
  std::erase_if(paths, [](const fs::path& p) { return p.filename() == "DICOMDIR"; });
  if (s.progress())
    for (const auto& p : paths) s.progress()->total += uint64_t(fs::file_size(p, ec));
  std::vector<ByteBuffer> contents;
  std::vector<std::string> names;
  int dicom = 0, tiff = 0;
  for (const auto& p : paths) {
    IFO_TRY(bytes, s.read_file(p, false, true));
    if (looks_like_dicom(bytes)) ++dicom;
    else if (looks_like_tiff(bytes)) ++tiff;
    else if (looks_like_dicom_without_preamble(bytes) || looks_like_dicom_dataset(bytes)) ++dicom;
    else continue;
    contents.push_back(std::move(bytes));
    names.push_back(p.string());
  }
  if (dicom && tiff) return input_error(fmt::format("{}: the folder mixes DICOM and TIFF files", name));
  if (dicom) {
    s.info().format = "DICOM";
    std::vector<DicomFile> files;
    for (size_t i = 0; i < contents.size(); ++i) files.push_back({names[i], contents[i]});
    return read_dicom_series(files, name, s.options().channel);
  }
  if (tiff) {
    // (TIFF slices hold one sample per pixel: tiff.cpp refuses others)
    if (s.options().channel >= 0)
      return input_error(fmt::format("{}: TIFF slices hold no channels to choose from (channel {} asked)", name,
                                     s.options().channel));
    s.info().format = "TIFF";
    std::vector<TiffFile> files;
    for (size_t i = 0; i < contents.size(); ++i) files.push_back({names[i], contents[i]});
    return read_tiff_stack(files, name);
  }
  return input_error(fmt::format("{}: is a directory without DICOM or TIFF slices", name));
}

}  // namespace

Reader slice_folder_reader() {
  return {"slice folder", "a folder of DICOM or TIFF slices", kChannel,
          [](const Source& s) { return s.is_folder() ? Match::strong : Match::none; }, read_folder};
}

}  // namespace interfero::io
