#pragma once
// The plan host: the ABI adapter between a mode's plan call and the renderer. The host callbacks
// (IfoHostApi) check each request, write a refusal's reason back to the mode (and log it), copy what
// was accepted into the builder, and hand out resource handles. Pure: no device, unit-tested on the
// CPU (tests/test_cast_plan.cpp).
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <interfero/plugin/mode_abi.h>
#include <interfero/render/cast_plan.hpp>

// The opaque builder a mode plans into. Resources are handed to the mode as handles: this
// builder's index in the high word, the resource's in the low one (so a handle from another mode,
// or from an earlier frame's builder of another mode, is refused instead of read).
struct IfoPlanBuilder {
  std::string mode;
  uint32_t index = 0;
  int width = 0, height = 0;
  bool bricked = false, slab = false;
  std::vector<std::string> resources;  // graph names, by handle
  IfoResource add_resource(std::string name) {
    resources.push_back(std::move(name));
    return (IfoResource(index + 1) << 32) | IfoResource(resources.size());
  }
  const std::string* name_of(IfoResource h) const {
    if (h == IFO_RESOURCE_VOLUME) return &kVolume;
    if ((h >> 32) != IfoResource(index + 1)) return nullptr;
    const uint64_t k = h & 0xffffffffull;
    return k >= 1 && k <= resources.size() ? &resources[size_t(k - 1)] : nullptr;
  }
  static inline const std::string kVolume = "volume";
  std::vector<interfero::render::CastRequest> casts;
  struct Pass {
    std::string name, source, source_name;
    std::vector<std::string> inputs, outputs;
    std::vector<uint32_t> formats;
    std::vector<std::byte> params;
    uint32_t out_w = 0, out_h = 0;  // 0 = frame size
  };
  std::vector<Pass> passes;
  struct Output {
    std::string color;
    float lo = 0, hi = 1;
    std::vector<std::string> extra_resources, extra_names, extra_units;
    std::vector<std::string> scalar_resources, scalar_names;
  };
  std::optional<Output> output;
};

namespace interfero::render {

// The callbacks a mode plans through (abi_version IFO_MODE_ABI_VERSION).
IfoHostApi plan_host();

// A region's pixel rectangle [x0, x1) x [y0, y1) in a w x h frame.
std::array<int, 4> region_rect(const IfoRegion& r, int w, int h);

}  // namespace interfero::render
