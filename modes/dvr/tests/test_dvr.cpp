// DVR on lavapipe against the double-precision CPU reference of the same discrete model
// (reference/src/reference_dvr). The only differences are float arithmetic on the device and the
// device's trilinear filter; tolerance: max |error| <= 1e-4 and RMS <= 2e-5 per RGBA channel
// (linear units, colour in [0, 1]). Measured on lavapipe: max 1.7e-5, RMS below 1e-6. lavapipe
// filters R16 and R32F in full float; a GPU with 8-bit filter weights needs about 1 % of the local
// corner spread instead (docs/numerics.md, "Which claim holds on which device").
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/app/phantom.hpp>

#include <cmath>
#include <cstring>

using namespace interfero;

namespace {

constexpr double kMaxTol = 1e-4, kRmsTol = 2e-5;

using test::make_case;

void check_against_reference(const test::RenderCase& c, const char* what) {
  auto img = test::render_one(c, "dvr");
  auto ref = optics::reference_dvr(c.volume, c.stats, c.tf, test::reference_settings(c.frame));
  auto err = test::compare_rgba(img.rgba, ref);
  double sum_alpha = 0;
  for (size_t i = 3; i < ref.size(); i += 4) sum_alpha += ref[i];
  INFO(what << ": max |error| " << err.max_abs << " (tolerance " << kMaxTol << ") at pixel " << err.worst_index / 4
            << " channel " << err.worst_index % 4 << ", RMS " << err.rms << " (tolerance " << kRmsTol
            << "), mean reference alpha " << sum_alpha / (ref.size() / 4));
  CHECK(err.max_abs <= kMaxTol);
  CHECK(err.rms <= kRmsTol);
  CHECK(sum_alpha > 0.01 * double(ref.size() / 4));  // the image is not empty: the test can fail
  REQUIRE_VALIDATION_CLEAN();
}

scene::TransferFunction vivid_tf() {
  return scene::TransferFunction::create({{0.0, {0, 0, 0, 0}},
                                          {0.15, {0.2, 0.4, 1.0, 0.0}},
                                          {0.5, {0.9, 0.3, 0.2, 0.35}},
                                          {0.8, {1.0, 1.0, 0.6, 0.8}},
                                          {1.0, {1.0, 1.0, 1.0, 1.0}}})
      .take();
}

}  // namespace

TEST_CASE("DVR matches the CPU reference: cell specimen, perspective three-quarter view", "[dvr][gpu]") {
  auto c = make_case(app::make_phantom("cell", 48).take(), 96, 72);
  check_against_reference(c, "cell 48^3 uint16 perspective");
  c.tf = vivid_tf();
  c.frame.background = {0.2, 0.3, 0.4};
  check_against_reference(c, "cell, vivid TF, background");
}

TEST_CASE("DVR matches the CPU reference at fractional steps (partial last segment)", "[dvr][gpu]") {
  auto c = make_case(app::make_phantom("blobs", 40).take(), 80, 60);
  c.tf = vivid_tf();
  for (double step : {0.5, 1.0, 1.7, 3.0}) {
    c.frame.step_voxels = step;
    check_against_reference(c, ("blobs float32, step " + std::to_string(step)).c_str());
  }
}

TEST_CASE("DVR matches the CPU reference along every axis view, anisotropic spacing", "[dvr][gpu]") {
  auto v = app::make_phantom("blobs", 32).take();
  v.spacing = {1.0, 0.5, 2.0};
  auto c = make_case(std::move(v), 1, 1);
  c.tf = vivid_tf();
  for (const char* view : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    c.frame.camera = scene::axis_view(c.volume.extent(), view).take();
    auto size = scene::axis_view_size(c.volume.dims, view);
    c.frame.width = int(size[0]);
    c.frame.height = int(size[1]);
    check_against_reference(c, view);
  }
}

TEST_CASE("DVR with the camera inside the volume and with uint8 data", "[dvr][gpu]") {
  auto cell = app::make_phantom("cell", 40).take();
  // Convert to uint8: the device widens it to R16 losslessly.
  auto v8 = scene::make_volume(cell.dims, scene::VoxelType::U8);
  for (uint64_t i = 0; i < cell.voxel_count(); ++i) v8.data[i] = std::byte(uint8_t(cell.value(i) / 257.0));
  auto c = make_case(std::move(v8), 64, 48);
  c.tf = vivid_tf();
  check_against_reference(c, "uint8 outside");
  const auto e = c.volume.extent();
  c.frame.camera = scene::look_at({e[0] * 0.3, e[1] * 0.4, e[2] * 0.5}, {e[0], e[1], e[2] * 0.6}, {0, 0, 1}, 60);
  check_against_reference(c, "camera inside the volume");
}

TEST_CASE("a one-slice volume is one voxel thick", "[dvr][gpu]") {
  // Uniform slab, one voxel thick along z, looked at along +z: every pixel composites exactly one
  // segment of length 1 voxel, so alpha = the transfer function's opacity at the slab's value.
  auto v = scene::make_volume({8, 6, 1}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int i = 0; i < 48; ++i) p[i] = i == 0 ? 0.0f : 1.0f;  // one dark voxel keeps the range non-zero
  auto c = make_case(std::move(v), 8, 6);
  c.tf = scene::TransferFunction::create({{0.0, {0, 0, 0, 0}}, {1.0, {1, 0.5, 0.25, 0.6}}}).take();
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();
  auto img = test::render_one(c, "dvr");
  // Pixel (4, 3) sits on a voxel centre far from the dark voxel: alpha is exactly 0.6.
  const size_t px = 4 * (3 * 8 + 4);
  INFO("alpha " << img.rgba[px + 3] << ", red " << img.rgba[px]);
  CHECK(std::abs(img.rgba[px + 3] - 0.6) < 1e-6);
  CHECK(std::abs(img.rgba[px] - 0.6) < 1e-6);
  check_against_reference(c, "one slice");
}

TEST_CASE("a constant volume renders: normalised value 0 everywhere", "[dvr][gpu]") {
  auto v = scene::make_volume({6, 6, 6}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int i = 0; i < 216; ++i) p[i] = 3.5f;
  auto c = make_case(std::move(v), 16, 12);
  c.tf = scene::TransferFunction::create({{0.0, {0.5, 0.5, 0.5, 0.1}}, {1.0, {1, 1, 1, 1}}}).take();
  auto img = test::render_one(c, "dvr");
  bool finite = true;
  for (float x : img.rgba) finite = finite && std::isfinite(x);
  CHECK(finite);
  check_against_reference(c, "constant");
}

TEST_CASE("rays parallel to the faces are neither lost nor NaN", "[dvr][gpu]") {
  auto c = make_case(app::make_phantom("blobs", 16).take(), 16, 16);
  c.tf = vivid_tf();
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();
  // Pixel centres land exactly on the x = 0 .. 16 voxel faces when the image is 17 wide and shifted.
  c.frame.camera.ortho_width = 17.0;
  c.frame.camera.position.x = 8.0;
  c.frame.width = 17;
  auto img = test::render_one(c, "dvr");
  bool finite = true;
  for (float x : img.rgba) finite = finite && std::isfinite(x);
  CHECK(finite);
  check_against_reference(c, "face-parallel rays");
}
