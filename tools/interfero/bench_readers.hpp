#pragma once
// `interfero bench --readers`: opening a volume file against reading its bytes.
#include <string>

#include <interfero/core/error.hpp>

namespace interfero::tool {

// Writes a 512x512x192 float32 specimen as NRRD, MRC, NIfTI and raw+sidecar into `dir`, then
// times, interleaved and with a warm page cache, reading each file's bytes sequentially and
// open_volume + the statistics (sanitize_volume). Medians of `runs`, and their ratio.
Status cmd_bench_readers(const std::string& dir, int runs, bool json);

}  // namespace interfero::tool
