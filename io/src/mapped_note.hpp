#pragma once
// What a reader says when it maps a file instead of reading it: a note for `info` and the log, and
// the progress bar full at once (nothing is read now; pages are read as they are used).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include <interfero/io/read_progress.hpp>

namespace interfero::io {

inline void note_mapped(const std::filesystem::path& file, uint64_t bytes, std::vector<std::string>* notes,
                        ReadProgress* progress) {
  if (notes)
    notes->push_back(fmt::format("{} is mapped, not read ({:.0f} MiB): its pages are read as they are used",
                                 file.filename().string(), double(bytes) / (1 << 20)));
  if (progress) {
    progress->total += bytes;
    progress->done += bytes;
  }
}

}  // namespace interfero::io
