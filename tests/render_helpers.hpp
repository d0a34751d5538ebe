#pragma once
// Rendering one mode on the test context and comparing images against references.

#include <interfero/reference/reference_dvr.hpp>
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
  scene::IndexMap index_map;
  render::FrameSettings frame;
};

render::ModeImage render_one(const RenderCase& c, const std::string& mode, const std::string& params = "{}");
// With INTERFERO_PIXEL_DUMP=DIR: the image as an EXR (colour and extra channels) at
// DIR/<test name>/<n>-<mode>.exr, the n-th of the test; tools/pixel-identity compares two such
// folders, before and after a change that must leave every image as it was. Else nothing.
void dump_for_identity(const render::ModeImage& img);

// DVR, PCVR and DICVR (shear 0.7 voxel) in one frame on a renderer of its own, with a brick budget:
// the DVR colour, the OPD and the dOPD, and how the volume sat on the device.
struct ThreeChannels {
  std::vector<float> dvr;
  std::vector<double> opd, dopd;
  size_t bricks = 0;
  bool streamed = false;
  uint64_t uploads = 0;
};
ThreeChannels render_dvr_pcvr_dicvr(const RenderCase& c, const render::BrickBudget& budget = {});
// A case over `v` with the default linear index map (delta_n) and the three-quarter camera.
RenderCase make_case(scene::Volume v, int width, int height, double delta_n = 0.03);
// The named extra channel (e.g. "opd") of a mode image, as doubles.
std::vector<double> channel(const render::ModeImage& img, const std::string& name);
std::vector<double> to_double(const std::vector<float>& v);

struct FieldError {
  double max_abs = 0, rms = 0, ref_rms = 0;
  double rel_rms() const { return ref_rms > 0 ? rms / ref_rms : rms; }
};
FieldError compare_field(const std::vector<double>& got, const std::vector<double>& ref);
optics::ReferenceSettings reference_settings(const render::FrameSettings& f);

struct ImageError {
  double max_abs = 0, rms = 0;
  size_t worst_index = 0;
};
ImageError compare_rgba(const std::vector<float>& gpu, const std::vector<double>& ref);

// A multi-wavelength mode against its single-wavelength sibling (the same mode class): with one
// control point at (0.5, 0.5, λ) every pixel equals `single` at λ within 1e-6 (λ 0.7 and 2; phase 1
// rad, modulation 0.8); with points at λ 0.7 and 2 far apart the image is neither's (> 1e-3 from
// both).
void check_multi_wavelength(const RenderCase& c, const std::string& multi, const std::string& single);

}  // namespace interfero::test
