#include <interfero/render/plan_host.hpp>

#include <interfero/plugin/region_pixels.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace interfero::render {

std::array<int, 4> region_rect(const IfoRegion& r, int w, int h) { return mode::region_pixels(r, w, h); }

namespace {

// One ray-cast pass per region (and per shear, when a channel casts the sheared twin).
std::string cast_key(const std::array<int, 4>& rect, int w, int h, bool twin, float sr, float sd) {
  std::string k = rect == std::array<int, 4>{0, 0, w, h} ? "ray.full"
                                                         : fmt::format("ray.{}_{}_{}_{}", rect[0], rect[1], rect[2], rect[3]);
  if (twin) k += fmt::format("+shear{:a},{:a}", sr, sd);
  return k;
}

// A channel's graph resource: its cast's name, its identity and what makes it this channel.
std::string channel_name(const std::string& cast, const ChannelSpec& c) {
  return fmt::format("{}:{}#{:016x}", cast, c.identity, c.key());
}

// Every refusal is logged with its reason on the host side and written back to the mode. A
// mistake in what a mode asks for on behalf of its parameters (a non-finite shear) is an input
// error; a malformed request is internal.
IfoStatus refuse(IfoStatus status, const IfoPlanBuilder* b, const char* call, IfoMessage* why, const std::string& text) {
  spdlog::error("mode {}: {} refused: {}", b ? b->mode : std::string("(no builder)"), call, text);
  if (why) std::snprintf(why->text, sizeof why->text, "%s", text.c_str());
  return status;
}

IfoStatus host_request_cast(IfoPlanBuilder* b, const IfoCastRequest* req, IfoResource* out, IfoMessage* why) {
  constexpr const char* call = "request_cast";
  if (!b || !req || !out) return refuse(IFO_ERROR_INTERNAL, b, call, why, "a null builder, request or handle array");
  if (req->struct_size < sizeof(IfoCastRequest))
    return refuse(IFO_ERROR_INTERNAL, b, call, why,
                  fmt::format("the request's struct_size {} is below {}", req->struct_size, sizeof(IfoCastRequest)));
  if (req->channel_count == 0 || req->channel_count > kMaxChannelsPerCast || !req->channels)
    return refuse(IFO_ERROR_INTERNAL, b, call, why,
                  fmt::format("a cast of {} channels (1 to {})", req->channel_count, kMaxChannelsPerCast));
  CastRequest cast;
  cast.rect = region_rect(req->region, b->width, b->height);
  cast.region = req->region;
  bool twin = false;
  for (uint32_t i = 0; i < req->channel_count; ++i) {
    auto checked = check_channel(req->channels[i]);
    if (!checked.error.empty()) return refuse(IFO_ERROR_INTERNAL, b, call, why, checked.error);
    if (b->bricked && checked.spec.neighbourhood_voxels > 0.5f)
      return refuse(IFO_ERROR_INPUT, b, call, why,
                    fmt::format("channel {} reads the volume {} voxels around its samples, and this volume is bricked: "
                                "bricks hold half a voxel beyond each cut",
                                checked.spec.identity, checked.spec.neighbourhood_voxels));
    twin = twin || checked.spec.twin();
    cast.channels.push_back(std::move(checked.spec));
  }
  if (twin) {
    cast.shear_right = req->shear_right;
    cast.shear_down = req->shear_down;
    if (!(std::isfinite(cast.shear_right) && std::isfinite(cast.shear_down)))
      return refuse(IFO_ERROR_INPUT, b, call, why, "a non-finite shear");
  }
  cast.key = cast_key(cast.rect, b->width, b->height, twin, cast.shear_right, cast.shear_down);
  for (size_t i = 0; i < cast.channels.size(); ++i) {
    cast.names.push_back(channel_name(cast.key, cast.channels[i]));
    out[i] = b->add_resource(cast.names.back());
  }
  b->casts.push_back(std::move(cast));
  return IFO_OK;
}

IfoStatus host_add_pass(IfoPlanBuilder* b, const IfoPassDesc* p, IfoResource* out, IfoMessage* why) {
  constexpr const char* call = "add_pass";
  if (!b || !p) return refuse(IFO_ERROR_INTERNAL, b, call, why, "a null builder or pass pointer");
  if (p->struct_size < sizeof(IfoPassDesc) || !p->name || !p->glsl_source)
    return refuse(IFO_ERROR_INTERNAL, b, call, why,
                  fmt::format("a pass descriptor without {}", p->struct_size < sizeof(IfoPassDesc) ? "a full struct_size"
                                                              : !p->name                           ? "a name"
                                                                                                   : "GLSL source"));
  if (p->output_count == 0 || p->input_count > 8 || p->output_count > 6 || (p->input_count && !p->inputs) ||
      !p->output_names || !out)
    return refuse(IFO_ERROR_INTERNAL, b, call, why,
                  fmt::format("pass {} has {} inputs and {} outputs (1 to 6 outputs with names and a handle array, at "
                              "most 8 inputs)",
                              p->name, p->input_count, p->output_count));
  IfoPlanBuilder::Pass pass;
  pass.name = b->mode + "." + p->name;
  pass.source = p->glsl_source;
  pass.source_name = p->source_name ? p->source_name : pass.name;
  for (uint32_t i = 0; i < p->input_count; ++i) {
    const std::string* name = b->name_of(p->inputs[i]);
    if (!name)
      return refuse(IFO_ERROR_INTERNAL, b, call, why,
                    fmt::format("pass {} input {} is handle 0x{:x}, which this mode was not given this frame", p->name, i,
                                p->inputs[i]));
    if (p->inputs[i] == IFO_RESOURCE_VOLUME && (b->bricked || b->slab))
      return refuse(IFO_ERROR_INPUT, b, call, why,
                    fmt::format("pass {} samples the volume in its own loop, and {}; only ray-cast channels see bricks "
                                "and the slicer (docs/writing-a-mode.md)",
                                p->name, b->bricked ? "this volume is bricked" : "the slicer's slab is on"));
    pass.inputs.push_back(*name);
  }
  for (uint32_t i = 0; i < p->output_count; ++i) {
    if (!p->output_names[i] || !*p->output_names[i])
      return refuse(IFO_ERROR_INTERNAL, b, call, why, fmt::format("pass {} output {} has no name", p->name, i));
    pass.outputs.push_back(b->mode + "." + p->output_names[i]);
    const uint32_t f = p->output_formats ? p->output_formats[i] : uint32_t(IFO_FORMAT_RGBA32F);
    if (f != IFO_FORMAT_RGBA32F && f != IFO_FORMAT_R32F)
      return refuse(IFO_ERROR_INTERNAL, b, call, why,
                    fmt::format("pass {} output {} has format {}, not IFO_FORMAT_RGBA32F or IFO_FORMAT_R32F", p->name,
                                p->output_names[i], f));
    pass.formats.push_back(f);
  }
  if (p->params_size) {
    if (p->params_size > 4096 || !p->params)
      return refuse(IFO_ERROR_INTERNAL, b, call, why,
                    fmt::format("pass {} has a {}-byte parameter block (at most 4096)", p->name, p->params_size));
    const auto* bytes = static_cast<const std::byte*>(p->params);
    pass.params.assign(bytes, bytes + p->params_size);
  }
  pass.out_w = p->output_width;
  pass.out_h = p->output_height;
  if (pass.out_w > 16384 || pass.out_h > 16384)
    return refuse(IFO_ERROR_INTERNAL, b, call, why,
                  fmt::format("pass {} asks for a {}x{} output (at most 16384 a side)", p->name, pass.out_w, pass.out_h));
  for (size_t i = 0; i < pass.outputs.size(); ++i) out[i] = b->add_resource(pass.outputs[i]);
  b->passes.push_back(std::move(pass));
  return IFO_OK;
}

IfoStatus host_set_output(IfoPlanBuilder* b, const IfoOutputDesc* o, IfoMessage* why) {
  constexpr const char* call = "set_output";
  if (!b || !o) return refuse(IFO_ERROR_INTERNAL, b, call, why, "a null builder or output pointer");
  if (o->struct_size < sizeof(IfoOutputDesc))
    return refuse(IFO_ERROR_INTERNAL, b, call, why,
                  fmt::format("the output's struct_size {} is below {}", o->struct_size, sizeof(IfoOutputDesc)));
  auto resolve = [&](IfoResource h, const char* what, std::string& into) {
    const std::string* name = h == IFO_RESOURCE_VOLUME ? nullptr : b->name_of(h);
    if (!name) {
      refuse(IFO_ERROR_INTERNAL, b, call, why,
             fmt::format("its {} is handle 0x{:x}, which this mode was not given this frame", what, h));
      return false;
    }
    into = *name;
    return true;
  };
  IfoPlanBuilder::Output out;
  if (!resolve(o->color, "colour resource", out.color)) return IFO_ERROR_INTERNAL;
  out.lo = o->display_lo;
  out.hi = o->display_hi;
  for (uint32_t i = 0; i < o->extra_count; ++i) {
    if (!o->extra || !o->extra_channel_names || !o->extra_channel_names[i])
      return refuse(IFO_ERROR_INTERNAL, b, call, why, fmt::format("extra channel {} without a resource or a name", i));
    std::string name;
    if (!resolve(o->extra[i], "extra channel", name)) return IFO_ERROR_INTERNAL;
    out.extra_resources.push_back(name);
    out.extra_names.emplace_back(o->extra_channel_names[i]);
    out.extra_units.emplace_back(o->extra_channel_units && o->extra_channel_units[i] ? o->extra_channel_units[i] : "");
  }
  for (uint32_t i = 0; i < o->scalar_count; ++i) {
    if (!o->scalars || !o->scalar_names || !o->scalar_names[i])
      return refuse(IFO_ERROR_INTERNAL, b, call, why, fmt::format("scalar {} without a resource or a name", i));
    std::string name;
    if (!resolve(o->scalars[i], "scalar", name)) return IFO_ERROR_INTERNAL;
    out.scalar_resources.push_back(name);
    out.scalar_names.emplace_back(o->scalar_names[i]);
  }
  b->output = std::move(out);
  return IFO_OK;
}

void host_log(int level, const char* message) {
  const char* m = message ? message : "";
  switch (level) {
    case 0: spdlog::debug("{}", m); break;
    case 1: spdlog::info("{}", m); break;
    case 2: spdlog::warn("{}", m); break;
    default: spdlog::error("{}", m); break;
  }
}

}  // namespace

IfoHostApi plan_host() {
  return {IFO_MODE_ABI_VERSION, sizeof(IfoHostApi), &host_request_cast, &host_add_pass, &host_set_output, &host_log};
}

}  // namespace interfero::render
