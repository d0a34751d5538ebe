// The renderer's planning steps on the CPU, without a device: the plan host (the ABI adapter),
// channel merging into casts, the occupancy bits, the brick sweep.
#include "test_support.hpp"

#include <interfero/render/cast_plan.hpp>
#include <interfero/render/plan_host.hpp>

#include <cmath>
#include <cstring>
#include <list>

using namespace interfero;
using namespace interfero::render;

namespace {

// The descriptor borrows its map: keep every map the tests make alive until the end.
IfoChannelDesc pl_channel(const char* id, const std::vector<IfoMapPoint>& points, uint32_t flags = 0) {
  static std::list<std::vector<IfoMapPoint>> kept;
  const auto& map = kept.emplace_back(points);
  IfoChannelDesc d{};
  d.struct_size = sizeof d;
  d.identity = id;
  d.integrand = IFO_INTEGRAND_PIECEWISE_LINEAR;
  d.combine = IFO_COMBINE_SUM;
  d.state_size = 1;
  d.flags = flags;
  d.output_format = IFO_FORMAT_R32F;
  d.map = map.data();
  d.map_count = uint32_t(map.size());
  return d;
}

struct Builder {
  IfoPlanBuilder b;
  IfoHostApi host = plan_host();
  explicit Builder(uint32_t index = 0) {
    b.mode = "m" + std::to_string(index);
    b.index = index;
    b.width = 64;
    b.height = 48;
  }
  IfoStatus cast(const std::vector<IfoChannelDesc>& chans, IfoRegion region, std::vector<IfoResource>& out,
                 IfoMessage& why, float sr = 0, float sd = 0) {
    IfoCastRequest r{};
    r.struct_size = sizeof r;
    r.region = region;
    r.shear_right = sr;
    r.shear_down = sd;
    r.channels = chans.data();
    r.channel_count = uint32_t(chans.size());
    out.assign(chans.size(), 0);
    return host.request_cast(&b, &r, out.data(), &why);
  }
};

const IfoRegion kFull{IFO_REGION_FULL, 0, 0, 1, 1, 0};
const std::vector<IfoMapPoint> kMap = {{0.1f, 0.0f}, {1.0f, 0.03f}};

}  // namespace

TEST_CASE("plan host: channels get handles, refusals carry their reason back", "[plan]") {
  Builder m;
  std::vector<IfoResource> h;
  IfoMessage why{};
  REQUIRE(m.cast({pl_channel("org.test.opd", kMap)}, kFull, h, why) == IFO_OK);
  REQUIRE(h[0] != IFO_RESOURCE_NONE);
  REQUIRE(m.b.name_of(h[0]));
  CHECK_THAT(*m.b.name_of(h[0]), Catch::StartsWith("ray.full:org.test.opd#"));
  // A handle of another mode's builder is not this one's.
  Builder other(1);
  CHECK(other.b.name_of(h[0]) == nullptr);

  // Malformed: a map going back in v, over with one float, an unknown flag, a pair without room.
  auto back = pl_channel("org.test.back", {{0.5f, 0}, {0.2f, 1}});
  CHECK(m.cast({back}, kFull, h, why) == IFO_ERROR_INTERNAL);
  CHECK_THAT(std::string(why.text), Catch::Contains("goes back in v at point 1"));
  auto over = pl_channel("org.test.over", kMap);
  over.integrand = IFO_INTEGRAND_GLSL;
  over.glsl_source = "x";
  over.combine = IFO_COMBINE_OVER;
  CHECK(m.cast({over}, kFull, h, why) == IFO_ERROR_INTERNAL);
  CHECK_THAT(std::string(why.text), Catch::Contains("its state is 4 floats, not 1"));
  // The compensated pair needs room for its two words; given it, the channel is taken.
  auto pair = pl_channel("org.test.pair", kMap, IFO_CHANNEL_COMPENSATED_OUTPUT);
  CHECK(m.cast({pair}, kFull, h, why) == IFO_ERROR_INTERNAL);
  CHECK_THAT(std::string(why.text), Catch::Contains("needs a one-float \"sum\" channel with an RGBA32F output"));
  pair.output_format = IFO_FORMAT_RGBA32F;
  CHECK(m.cast({pair}, kFull, h, why) == IFO_OK);
  // The user's mistake stays an input error.
  CHECK(m.cast({pl_channel("org.test.dopd", kMap, IFO_CHANNEL_TWIN)}, kFull, h, why, std::nanf(""), 0) == IFO_ERROR_INPUT);
  CHECK_THAT(std::string(why.text), Catch::Contains("a non-finite shear"));
  // On a bricked volume, a neighbourhood wider than the bricks' halo is refused with the reason.
  m.b.bricked = true;
  auto wide = pl_channel("org.test.wide", kMap);
  wide.neighbourhood_voxels = 1.5f;
  CHECK(m.cast({wide}, kFull, h, why) == IFO_ERROR_INPUT);
  CHECK_THAT(std::string(why.text), Catch::Contains("half a voxel beyond each cut"));
  // An own-loop pass reading the volume is refused there too.
  const char* out_name = "color";
  const uint32_t fmt = IFO_FORMAT_RGBA32F;
  const IfoResource vol = IFO_RESOURCE_VOLUME;
  IfoPassDesc p{};
  p.struct_size = sizeof p;
  p.name = "own";
  p.glsl_source = "x";
  p.inputs = &vol;
  p.input_count = 1;
  p.output_names = &out_name;
  p.output_formats = &fmt;
  p.output_count = 1;
  IfoResource pass_out = 0;
  CHECK(m.host.add_pass(&m.b, &p, &pass_out, &why) == IFO_ERROR_INPUT);
  CHECK_THAT(std::string(why.text), Catch::Contains("this volume is bricked"));
  m.b.bricked = false;
  m.b.slab = true;
  CHECK(m.host.add_pass(&m.b, &p, &pass_out, &why) == IFO_ERROR_INPUT);
  CHECK_THAT(std::string(why.text), Catch::Contains("the slicer's slab is on"));
  m.b.slab = false;
  REQUIRE(m.host.add_pass(&m.b, &p, &pass_out, &why) == IFO_OK);
  CHECK(*m.b.name_of(pass_out) == "m0.color");
}

TEST_CASE("merging: one cast per region and shear, each channel once, shared channels from the full image", "[plan]") {
  Builder a(0), b(1);
  std::vector<IfoResource> h;
  IfoMessage why{};
  auto dvr = pl_channel("org.test.dvr", kMap);  // stands in for a channel without a twin
  auto opd = pl_channel("org.test.opd", {{0.0f, 0.0f}, {1.0f, 1.0f}});
  auto dopd = pl_channel("org.test.dopd", kMap, IFO_CHANNEL_TWIN);
  REQUIRE(a.cast({dvr}, kFull, h, why) == IFO_OK);                    // a DVR mode
  REQUIRE(a.cast({opd, dvr}, kFull, h, why) == IFO_OK);               // PCVR over the same region
  const IfoRegion lens{IFO_REGION_CIRCLE, 0.25f, 0.25f, 0.75f, 0.75f, 0};
  REQUIRE(b.cast({dopd, dvr}, lens, h, why, 0.5f, 0.0f) == IFO_OK);   // a DICVR lens
  std::vector<CastRequest> all = a.b.casts;
  all.insert(all.end(), b.b.casts.begin(), b.b.casts.end());
  const CastPlan plan = merge_casts(all);
  REQUIRE(plan.casts.size() == 2);
  const auto& full = plan.casts.at("ray.full");
  REQUIRE(full.channels.size() == 2);  // the DVR channel once
  CHECK(full.channels[0].identity == "org.test.dvr");
  CHECK(full.channels[1].identity == "org.test.opd");
  // The lens keeps its twin channel and takes the DVR colour from the full image's cast.
  const auto& lensed = plan.casts.begin()->first == "ray.full" ? std::next(plan.casts.begin())->second
                                                               : plan.casts.begin()->second;
  REQUIRE(lensed.channels.size() == 1);
  CHECK(lensed.channels[0].identity == "org.test.dopd");
  CHECK(lensed.key.find("+shear") != std::string::npos);
  REQUIRE(plan.alias.size() == 1);
  CHECK(plan.alias.begin()->second == full.names[0]);

  // Occupancy: two distinct maps, the twin's equal to the DVR stand-in's: two bits.
  const EmptyMaps e = assign_empty_maps(plan.casts);
  CHECK(e.maps.size() == 2);
  CHECK(e.mask.at("ray.full") == 3);
  CHECK(e.mask.at(lensed.key) == 1);
}

TEST_CASE("a channel without an empty map keeps its cast from skipping, and more than 8 maps do too", "[plan]") {
  std::map<std::string, CastRequest> casts;
  ChannelSpec never;
  never.identity = "never";
  never.never_empty = true;
  casts["a"].channels = {never};
  for (int k = 0; k < 9; ++k) {
    ChannelSpec c;
    c.identity = "c" + std::to_string(k);
    c.empty_map = {{0, 0}, {1, float(k + 1)}};
    casts["b" + std::to_string(k)].channels = {c};
  }
  const EmptyMaps e = assign_empty_maps(casts);
  CHECK(e.mask.at("a") == -1);
  CHECK(e.maps.size() == 8);
  int refused = 0;
  for (int k = 0; k < 9; ++k) refused += e.mask.at("b" + std::to_string(k)) == -1;
  CHECK(refused == 1);
}

TEST_CASE("brick sweep: ray order along the cut axis, both sweeps when rays go both ways", "[plan]") {
  scene::BrickLayout L;
  L.axis = 2;
  L.dims = {32, 32, 32};
  L.cuts = {0, 8, 16, 32};
  auto project = [](const glm::dvec3&, const glm::dvec3&) { return std::array<int, 4>{0, 0, 64, 48}; };
  const std::array<int, 4> rect = {0, 0, 64, 48};
  // Every ray going +z: one sweep, bricks in index order, the last covers the region.
  auto up = brick_sweep(L, 1.0, 18, {glm::dvec3(0, 0, 1), glm::dvec3(1e-3, 0, 0), glm::dvec3(0, 1e-3, 0)}, rect, rect,
                        glm::dvec3(32), project);
  REQUIRE(up.size() == 3);
  CHECK(up[0].brick == 0);
  CHECK(up[2].brick == 2);
  CHECK(up[2].last);
  CHECK(up[0].owned_lo < -1e37f);
  CHECK(up[0].owned_hi == 8.0f);
  CHECK(up[2].owned_hi > 1e37f);
  // Going -z: the reverse.
  auto down = brick_sweep(L, 1.0, 18, {glm::dvec3(0, 0, -1), glm::dvec3(1e-3, 0, 0), glm::dvec3(0, 1e-3, 0)}, rect, rect,
                          glm::dvec3(32), project);
  REQUIRE(down.size() == 3);
  CHECK(down[0].brick == 2);
  CHECK(down[0].sweep == 0);
  // A perspective eye inside the slab range: rays both ways, two sweeps of their own sign.
  auto both = brick_sweep(L, 1.0, 18, {glm::dvec3(0, 0, -0.5), glm::dvec3(0, 0, 0.02), glm::dvec3(0, 0, 0)}, rect, rect,
                          glm::dvec3(32), project);
  REQUIRE(both.size() == 6);
  CHECK(both[0].sweep == 1);
  CHECK(both[3].sweep == -1);
  CHECK(both[3].brick == 2);
}
