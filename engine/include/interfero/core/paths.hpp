#pragma once
#include <filesystem>

namespace interfero {

// The folder holding the running binary (its shaders/ and modes/ sit beside it).
std::filesystem::path executable_dir();
// INTERFERO_SHADER_DIR, else <executable_dir>/shaders.
std::filesystem::path shader_dir();

}  // namespace interfero
