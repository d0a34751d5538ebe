#pragma once
// Rendering one mode on the test context and comparing images against references.

#include <interfero/optics/reference_dvr.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/render/renderer.hpp>

#include <string>
#include <vector>

namespace interfero::test {

// Registry over the built modes and the test plugins.
plugin::ModeRegistry& test_registry();

struct RenderCase {
  scene::Volume volume;
  scene::VolumeStats stats;
  scene::TransferFunction tf = scene::TransferFunction::default_tf();
  render::FrameSettings frame;
};

render::ModeImage render_one(const RenderCase& c, const std::string& mode, const std::string& params = "{}");
optics::ReferenceSettings reference_settings(const render::FrameSettings& f);

struct ImageError {
  double max_abs = 0, rms = 0;
  size_t worst_index = 0;
};
ImageError compare_rgba(const std::vector<float>& gpu, const std::vector<double>& ref);

}  // namespace interfero::test
