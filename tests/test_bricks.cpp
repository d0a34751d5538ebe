// Bricked volumes: a volume cut into pieces along one axis (forced here by a small brick budget,
// so small volumes take the path a 2.7 GB tomogram takes) renders the same DVR colour, OPD and
// sheared-pair dOPD as one image, resident or streamed through fewer slots than bricks, from
// views that sweep the bricks one way, both ways, or along the cuts.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/io/volume_io.hpp>
#include <interfero/render/volume_texture.hpp>
#include <interfero/scene/brick_layout.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <fstream>
#include <limits>

using namespace interfero;

namespace {

using Outputs = test::ThreeChannels;

Outputs render_modes(const test::RenderCase& c, const render::BrickBudget& budget) {
  return test::render_dvr_pcvr_dicvr(c, budget);
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

void require_same(const Outputs& one, const Outputs& bricked, const std::string& what) {
  test::ImageError d = test::compare_rgba(bricked.dvr, test::to_double(one.dvr));
  const auto eo = test::compare_field(bricked.opd, one.opd);
  const auto ed = test::compare_field(bricked.dopd, one.dopd);
  const double opd_scale = max_abs(one.opd), dopd_scale = max_abs(one.dopd);
  INFO(what << ": " << bricked.bricks << " bricks" << (bricked.streamed ? " (streamed)" : "") << "; DVR max |diff| "
            << d.max_abs << "; OPD max |diff| " << eo.max_abs << " of max |OPD| " << opd_scale << "; dOPD max |diff| "
            << ed.max_abs << " of max |dOPD| " << dopd_scale);
  REQUIRE(bricked.bricks > 1);
  REQUIRE(opd_scale > 0);
  REQUIRE(dopd_scale > 0);
  // Float tolerance: the brick's texture coordinate is formed differently (offset, then scale),
  // which moves filter weights by ~1 ulp; OPD and dOPD sums then differ in the last digits only.
  CHECK(d.max_abs <= 2e-5);
  CHECK(eo.max_abs <= 5e-6 * opd_scale);
  CHECK(ed.max_abs <= 5e-5 * dopd_scale);
}

}  // namespace

TEST_CASE("brick layout: cuts in whole cells, one voxel of halo, one axis only", "[bricks]") {
  constexpr int64_t C = scene::BrickLayout::kCell;
  auto L = scene::plan_bricks({100, 90, 70}, 4, 4096, 100ull * 90 * 4 * 30).take();
  REQUIRE(L.axis == 2);
  // 28 owned + 2 halo slices fit 30: pieces of 28 rounded down to whole cells.
  const int64_t t = 28 - 28 % C;
  REQUIRE(L.pieces() == size_t((70 + t - 1) / t));
  for (size_t k = 0; k + 1 < L.pieces(); ++k) CHECK(L.cuts[k + 1] - L.cuts[k] == t);
  CHECK(L.cuts.back() == 70);
  CHECK(L.texture_lo(0) == 0);
  CHECK(L.texture_hi(0) == t + 1);
  CHECK(L.texture_lo(1) == t - 1);
  CHECK(L.texture_hi(L.pieces() - 1) == 70);
  // A side beyond the image limit is the cut axis.
  auto X = scene::plan_bricks({5000, 10, 10}, 2, 4096, 1ull << 40).take();
  CHECK(X.axis == 0);
  CHECK(X.texture_dims(0)[0] <= 4096);
  CHECK_FALSE(scene::plan_bricks({5000, 5000, 10}, 2, 4096, 1ull << 40).ok());
  auto one = scene::plan_bricks({10, 10, 10}, 4, 4096, 4000).take();
  CHECK(one.pieces() == 1);
  // The method's tomogram on lavapipe's 2 GiB allocation: float32 in two pieces.
  auto tomo = scene::plan_bricks({1747, 1742, 221}, 4, 4096, 1ull << 31).take();
  CHECK(tomo.pieces() == 2);
}

TEST_CASE("device plan: the method's tomogram on lavapipe's limits is streamed in two bricks", "[bricks]") {
  scene::Volume v;  // (the plan needs only the dimensions and the type)
  v.dims = {1747, 1742, 221};
  v.type = scene::VoxelType::F32;
  const gpu::DeviceLimits lavapipe{4096, 1ull << 31, 1ull << 31};
  auto p = render::plan_device_volume(lavapipe, v, {}).take();
  CHECK(p.texel_bytes == 1747ull * 1742 * 221 * 4);
  CHECK(p.layout.pieces() == 2);
  CHECK(p.streamed);  // 2.7 GB of texels against a resident budget of 1.5 GiB
  CHECK(p.slots == 1);
  CHECK(p.resident_bytes <= (1ull << 31) / 4 * 3);
  v.dims = {512, 512, 192};
  auto q = render::plan_device_volume(lavapipe, v, {}).take();
  CHECK(q.layout.pieces() == 1);
  CHECK_FALSE(q.streamed);
}

TEST_CASE("bricked volumes render DVR, OPD and dOPD as one image does", "[bricks][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 56).take(), 96, 72);
  c.frame.termination_alpha = 0.99;  // termination across a cut must happen where one image's does
  const uint64_t texels = c.volume.voxel_count() * 2;
  const Outputs one = render_modes(c, {});
  REQUIRE(one.bricks == 1);
  render::BrickBudget resident{texels / 3, 0};
  render::BrickBudget streamed{texels / 3, texels / 2};  // one slot for four bricks
  for (const auto& [label, azimuth, elevation] :
       {std::tuple{"three-quarter view (one sweep)", 45.0, 30.0}, std::tuple{"eye level (both sweeps)", 20.0, 0.0},
        std::tuple{"from below", 200.0, -50.0}}) {
    c.frame.camera = scene::orbit_camera(c.volume.extent(), azimuth, elevation, 30);
    const Outputs ref = render_modes(c, {});
    require_same(ref, render_modes(c, resident), std::string(label) + ", resident");
    const Outputs s = render_modes(c, streamed);
    CHECK(s.streamed);
    CHECK(s.uploads >= s.bricks);
    require_same(ref, s, std::string(label) + ", streamed");
  }
  // Orthographic along the cuts (+x: every ray stays in one brick) and across them (+z).
  for (const char* view : {"+x", "+z", "-z"}) {
    c.frame.camera = scene::axis_view(c.volume.extent(), view).take();
    const Outputs ref = render_modes(c, {});
    require_same(ref, render_modes(c, resident), std::string("view ") + view);
  }
}

TEST_CASE("bricked float volumes along a non-cell-multiple axis, slab clipped", "[bricks][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 50).take(), 80, 64);
  c.frame.slab = scene::Slab{glm::normalize(glm::dvec3(0.3, 0.2, 1.0)), 25.0, 12.0};
  const uint64_t texels = c.volume.voxel_count() * 4;
  const Outputs ref = render_modes(c, {});
  require_same(ref, render_modes(c, {texels / 4, 0}), "float, slab");
}

TEST_CASE("bricked volumes with the exact integrator: the OPD and dOPD of one image, slab clipped", "[bricks][exact][gpu]") {
  // The exact integrator reads every cell a segment crosses, up to half a step beyond the sample
  // that decides the brick: with a step of one voxel that stays inside the half voxel of halo.
  auto c = test::make_case(app::make_phantom("cell", 56).take(), 96, 72);
  c.frame.integrator = render::Integrator::Exact;
  const uint64_t texels = c.volume.voxel_count() * 2;
  for (const auto& [label, azimuth, elevation] :
       {std::tuple{"three-quarter view", 45.0, 30.0}, std::tuple{"from below", 200.0, -50.0}}) {
    c.frame.camera = scene::orbit_camera(c.volume.extent(), azimuth, elevation, 30);
    c.frame.slab.reset();
    const Outputs ref = render_modes(c, {});
    require_same(ref, render_modes(c, {texels / 3, 0}), std::string(label) + ", exact");
    c.frame.slab = scene::Slab{glm::normalize(glm::dvec3(0.3, 0.2, 1.0)), 28.0, 14.0};
    const Outputs slab_ref = render_modes(c, {});
    require_same(slab_ref, render_modes(c, {texels / 3, 0}), std::string(label) + ", exact, slab");
  }
}

TEST_CASE("a streamed volume given by its owner is shared, not copied, and renders as a copied one", "[bricks][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 64, 48);
  auto loaded = test::test_registry().load("dvr");
  REQUIRE(loaded.ok());
  const uint64_t texels = c.volume.voxel_count() * 2;
  const render::BrickBudget streamed{texels / 4, texels / 2};
  auto render_with = [&](auto&& set) {
    auto r = render::Renderer::create(test::gpu_context()).take();
    r->set_brick_budget(streamed);
    REQUIRE(set(*r).ok());
    REQUIRE(r->device_plan()->streamed);
    r->set_transfer_function(c.tf);
    REQUIRE(r->add_mode(*loaded.value(), "{}").ok());
    auto images = r->render(c.frame);
    REQUIRE(images.ok());
    return std::pair{std::move(images->front().rgba), r->volume_own_bytes()};
  };
  auto owned = std::make_shared<const scene::Volume>(c.volume);
  const auto [shared_rgba, shared_own] = render_with([&](render::Renderer& r) { return r.set_volume(owned, c.stats); });
  CHECK(shared_own == 0);
  const auto [copied_rgba, copied_own] = render_with([&](render::Renderer& r) { return r.set_volume(c.volume, c.stats); });
  CHECK(copied_own == c.volume.data.size());
  CHECK(shared_rgba == copied_rgba);
  // While a renderer streams from it, the volume is held by both; the renderer lets go with it.
  {
    auto r = render::Renderer::create(test::gpu_context()).take();
    r->set_brick_budget(streamed);
    REQUIRE(r->set_volume(owned, c.stats).ok());
    CHECK(owned.use_count() == 2);
  }
  CHECK(owned.use_count() == 1);
  // A resident volume is not kept at all.
  {
    auto r = render::Renderer::create(test::gpu_context()).take();
    REQUIRE(r->set_volume(owned, c.stats).ok());
    CHECK_FALSE(r->device_plan()->streamed);
    CHECK(owned.use_count() == 1);
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("the empty-space grid from the voxels through the texel map equals the grid from the texels", "[bricks][occupancy][gpu]") {
  // Every conversion the device storage uses (render/volume_texture.hpp, TexelMap), on data whose
  // cells hold steps, noise and flat runs.
  for (auto type : {scene::VoxelType::U8, scene::VoxelType::U16, scene::VoxelType::F32}) {
    auto v = scene::make_volume({37, 21, 19}, type);
    uint32_t h = 12345;
    for (uint64_t i = 0; i < v.voxel_count(); ++i) {
      h = h * 1664525u + 1013904223u;
      const double x = (i % 37) > 20 ? double(h >> 24) : 7.0;
      if (type == scene::VoxelType::U8) reinterpret_cast<uint8_t*>(v.data.data())[i] = uint8_t(x);
      if (type == scene::VoxelType::U16) reinterpret_cast<uint16_t*>(v.data.data())[i] = uint16_t(x * 200);
      if (type == scene::VoxelType::F32) reinterpret_cast<float*>(v.data.data())[i] = float(3000.0 + x / 7.0);
    }
    const auto stats = scene::compute_stats(v);
    for (int b = 0; b < 3; ++b) {
      render::BrickBudget budget;
      budget.quantise_float_to_r16 = b == 1;
      budget.integers_as_float = b == 2;
      auto norm = render::normalisation(v, stats);
      const auto map = render::TexelMap::choose(v, norm, budget);
      INFO("type " << int(type) << ", budget " << b << ", map kind " << int(map.kind));
      std::vector<std::byte> texels(v.voxel_count() * map.texel_size);
      map.convert(v.data.data(), v.voxel_count(), texels.data());
      if (map.kind == render::TexelMap::Kind::QuantiseF32 || map.kind == render::TexelMap::Kind::NormaliseF32) norm = {1.0, 0.0};
      const double scale = map.texel_size == 4 ? norm.scale : norm.scale / 65535.0;
      const auto from_texels =
          map.texel_size == 4
              ? render::value_ranges_f32({reinterpret_cast<const float*>(texels.data()), v.voxel_count()}, v.dims, scale, norm.offset)
              : render::value_ranges_u16({reinterpret_cast<const uint16_t*>(texels.data()), v.voxel_count()}, v.dims, scale, norm.offset);
      const auto from_voxels = render::value_ranges_voxels(
          v, [&](double x) { return float(std::clamp(map.texel(x) * scale + norm.offset, 0.0, 1.0)); });
      CHECK(from_voxels.lo == from_texels.lo);
      CHECK(from_voxels.hi == from_texels.hi);
      // The texture's own grid (what the renderer skips with) is that grid too.
      auto tex = render::VolumeTexture::create(test::gpu_context(), v, stats, budget);
      REQUIRE(tex.ok());
      CHECK(tex->ranges().lo == from_texels.lo);
      CHECK(tex->ranges().hi == from_texels.hi);
      // (and the texels are what the scalar rule says voxel by voxel)
      for (uint64_t i = 0; i < v.voxel_count(); i += 97) {
        const double want = map.texel(v.value(i));
        const double got = map.texel_size == 4 ? double(reinterpret_cast<const float*>(texels.data())[i])
                                               : double(reinterpret_cast<const uint16_t*>(texels.data())[i]);
        REQUIRE(got == want);
      }
    }
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("a mapped raw file is used where it lies, renders as the read one, and is never written", "[bricks][raw][gpu]") {
  // The cell phantom (uint16) and a float copy of it, as raw files with sidecars; opened mapped
  // (any size above 1 byte) and read.
  auto dir = test::scratch_dir("mapped_raw");
  auto cell = app::make_phantom("cell", 40).take();
  auto as_float = scene::make_volume(cell.dims, scene::VoxelType::F32);
  for (uint64_t i = 0; i < cell.voxel_count(); ++i) reinterpret_cast<float*>(as_float.data.data())[i] = float(cell.value(i) / 7.0);
  for (const auto& [label, v] : {std::pair<std::string, const scene::Volume*>{"uint16", &cell}, {"float32", &as_float}}) {
    INFO(label);
    const auto raw = dir / (label + ".raw");
    {
      std::ofstream f(raw, std::ios::binary);
      f.write("HEAD", 4);  // a header the sidecar skips
      f.write(reinterpret_cast<const char*>(v->data.data()), std::streamsize(v->data.size()));
    }
    { std::ofstream(raw.string() + ".json") << R"({"dims": [40, 40, 40], "type": ")" << label << R"(", "header_bytes": 4})"; }
    io::VolumeFileInfo fm, fr;
    io::VolumeReadOptions map, read;
    map.map_above = 1;
    read.map_above = 0;
    auto m = io::open_volume(raw, &fm, nullptr, map);
    auto r = io::open_volume(raw, &fr, nullptr, read);
    REQUIRE(m.ok());
    REQUIRE(r.ok());
    CHECK(m->mapped);
    CHECK(m->data.empty());
    CHECK_FALSE(r->mapped);
    REQUIRE(!fm.notes.empty());
    CHECK_THAT(fm.notes.back(), Catch::Contains("mapped, not read"));
    CHECK(std::equal(m->voxels().begin(), m->voxels().end(), r->voxels().begin(), r->voxels().end()));
    // Rendered resident and streamed, mapped or read: the same images.
    auto cm = test::make_case(std::move(m).value(), 64, 48), cr = test::make_case(std::move(r).value(), 64, 48);
    const uint64_t texels = cm.volume.voxel_count() * 4;
    for (const render::BrickBudget& budget : {render::BrickBudget{}, render::BrickBudget{texels / 4, texels / 2}}) {
      const auto a = test::render_dvr_pcvr_dicvr(cm, budget), b = test::render_dvr_pcvr_dicvr(cr, budget);
      CHECK(a.dvr == b.dvr);
      CHECK(a.opd == b.opd);
      CHECK(a.dopd == b.dopd);
    }
  }
  // The other byte order is decoded (through the cache), not mapped in place; a repair of a mapped volume is a copy, and the
  // file stays as it was.
  {
    std::vector<float> f(8, 1.0f);
    f[3] = std::numeric_limits<float>::quiet_NaN();
    { std::ofstream(dir / "nan.raw", std::ios::binary).write(reinterpret_cast<const char*>(f.data()), 32); }
    { std::ofstream(dir / "nan.raw.json") << R"({"dims": [2, 2, 2], "type": "float32"})"; }
    io::VolumeReadOptions map;
    map.map_above = 1;
    auto v = io::open_volume(dir / "nan.raw", nullptr, nullptr, map);
    REQUIRE(v.ok());
    REQUIRE(v->mapped);
    auto st = scene::sanitize_volume(*v, scene::NonFinitePolicy::Zero, "nan.raw");
    REQUIRE(st.ok());
    CHECK_FALSE(v->mapped);
    CHECK(v->value(3) == 0.0);
    std::vector<float> back(8);
    std::ifstream(dir / "nan.raw", std::ios::binary).read(reinterpret_cast<char*>(back.data()), 32);
    CHECK(std::isnan(back[3]));
    { std::ofstream(dir / "big.raw.json") << R"({"dims": [2, 2, 2], "type": "float32", "endian": "big"})"; }
    std::filesystem::copy_file(dir / "nan.raw", dir / "big.raw", std::filesystem::copy_options::overwrite_existing);
    // (decoded a slice at a time into the decode cache and mapped from there: the source is not it)
    map.cache_dir = dir / "cache";
    auto big = io::open_volume(dir / "big.raw", nullptr, nullptr, map);
    REQUIRE(big.ok());
    REQUIRE(big->mapped);
    CHECK(big->mapped->path().parent_path() == dir / "cache");
    CHECK(big->data.empty());
  }
  REQUIRE_VALIDATION_CLEAN();
}
