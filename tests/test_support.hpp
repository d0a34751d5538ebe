#pragma once
// Shared by the tests: one validated Vulkan context per test process, and helpers.

#include <catch2/catch.hpp>

#include <interfero/gpu/context.hpp>

#include <filesystem>
#include <string>

namespace interfero::test {

// The context every GPU test uses: lavapipe (or whatever `INTERFERO_TEST_DEVICE` names), with the
// Khronos validation layer on.
gpu::Context& gpu_context();

// A fresh, empty folder under the build tree for one test's files.
std::filesystem::path scratch_dir(const std::string& name);

// The source tree (for golden images and assets).
std::filesystem::path source_dir();

// A whole text file ("" when it cannot be read): a log, a scene.
std::string slurp(const std::filesystem::path& file);

// A float32 NRRD of n^3 voxels: a ball of radius n / 3 about the centre, 1 inside and 0 outside with
// a two-voxel ramp (the CLI's and the viewer's storage tests).
void write_ball_nrrd(const std::filesystem::path& file, int n);

}  // namespace interfero::test

// Every GPU test ends with this: a validation message is a bug.
#define REQUIRE_VALIDATION_CLEAN()                                                          \
  do {                                                                                      \
    auto& ifo_ctx_ = ::interfero::test::gpu_context();                                      \
    auto ifo_msgs_ = ifo_ctx_.validation_messages();                                        \
    ifo_ctx_.clear_validation_messages();                                                   \
    INFO("validation messages: " << ifo_msgs_.size() << (ifo_msgs_.empty() ? "" : "; first: " + ifo_msgs_.front())); \
    REQUIRE(ifo_msgs_.empty());                                                             \
  } while (0)
