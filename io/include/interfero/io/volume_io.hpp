#pragma once
// One door for every volume the tools read: picks the reader from the content, not only the suffix.

#include <filesystem>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

Result<scene::Volume> open_volume(const std::filesystem::path& file);

}  // namespace interfero::io
