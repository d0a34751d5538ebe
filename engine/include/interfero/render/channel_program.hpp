#pragma once
// Ray-cast channels as the engine holds them (copied out of a mode's IfoChannelDesc), their checks,
// what makes two of them the same channel, and the GLSL glue that splices a cast's channels into
// one fused ray loop (engine/shaders/ray_head.glsl + hooks + glue + ray_loop.glsl). Pure: no device.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <interfero/plugin/mode_abi.h>

namespace interfero::render {

struct ChannelSpec {
  std::string identity, source, source_name;
  uint32_t integrand = IFO_INTEGRAND_GLSL, combine = IFO_COMBINE_SUM, state_size = 1, flags = 0,
           format = IFO_FORMAT_R32F;
  std::vector<std::array<float, 4>> params;  // vec4s
  std::vector<IfoMapPoint> map, empty_map;   // empty_map: resolved (a PL channel's own map by default)
  bool never_empty = false;                  // no empty map was given
  float neighbourhood_voxels = 0;

  bool twin() const { return (flags & IFO_CHANNEL_TWIN) != 0; }
  bool compensated() const { return (flags & IFO_CHANNEL_COMPENSATED_OUTPUT) != 0; }
  // OVER without IFO_CHANNEL_WHOLE_RAY: the ray may stop on this channel's account.
  bool terminates() const { return combine == IFO_COMBINE_OVER && !(flags & IFO_CHANNEL_WHOLE_RAY); }
  // What makes two requests the same channel (everything but the region and the shear).
  uint64_t key() const;
};

// The channel as the engine will hold it, or the one-line reason it is refused (`error` set).
struct ChannelCheck {
  ChannelSpec spec;
  std::string error;
};
ChannelCheck check_channel(const IfoChannelDesc& desc);

// The GLSL between ray_head.glsl and ray_loop.glsl for a cast's channels, in binding order
// (channel i writes binding kFirstOutputBinding + i), and the parameter block they read.
struct ChannelProgram {
  std::string glsl;
  std::vector<std::array<float, 4>> params;  // binding 7, every channel's IFO_PARAM(k) at its offset
  bool twin = false, can_terminate = false;
  bool pl_exact = false;  // some piecewise-linear channel is integrated exactly (IFO_PL_EXACT)
};
constexpr uint32_t kFirstOutputBinding = 8;
constexpr uint32_t kMaxChannelsPerCast = 8;
// `exact`: piecewise-linear channels integrate their map exactly along each segment
// (engine/shaders/pl_exact.glsl) instead of at its midpoint.
ChannelProgram channel_program(const std::vector<ChannelSpec>& channels, bool exact = false);

// The whole ray-cast shader for a cast: #version, the variant's defines, ray_head.glsl, the glue,
// ray_loop.glsl (the includes resolve from the engine's shader folder).
struct RayCastVariant {
  bool step_is_ref = false, bare = false, slab = false, skip = false, float64 = false;
  int brick_axis = -1;
};
std::string ray_cast_source(const ChannelProgram& prog, size_t channels, const RayCastVariant& v);

// The value an output image starts from in a bricked sweep (each combine's identity element).
std::array<float, 4> combine_identity(uint32_t combine);

}  // namespace interfero::render
