#pragma once
// The ray-cast graph pass (one a cast: every channel its modes asked for over one region, fused
// into one ray loop): add_ray_cast declares it (parameters, pipeline, outputs: ray_cast.cpp), and
// the graph runs RayCastPass::execute when an input or a parameter changed. Its two ways to run
// beside the one dispatch over the region: the pixels no ray of the box reaches filled with the
// empty ray's values (fill_outside.cpp), and a bricked volume's sweep, brick by brick, through a
// split render's reduction when processes share the volume (brick_sweep.cpp).
#include "../renderer_impl.hpp"

namespace interfero::render {

// The pixel rectangle the box [lo, hi] (and its copy moved by `shift`, the sheared twin's) projects
// into, with a pixel's margin; the whole image when a corner lies behind a perspective camera.
std::array<int, 4> projected_box(const FrameSettings& s, const glm::dvec3& lo, const glm::dvec3& hi, const glm::dvec3& shift);

struct RayCastPass {
  struct OutputImage {
    std::string name;
    VkFormat format;
    std::array<float, 4> identity;  // the combine's identity: where bricks start accumulating
  };
  Renderer::Impl& I;
  RayParamsGpu p{};
  gpu::ComputePipeline* pipeline = nullptr;
  std::vector<OutputImage> outputs;
  std::array<int, 4> rect{}, region_px{};  // the pixels the box reaches; the cast's whole region
  int W = 0, H = 0;
  std::vector<BrickDispatch> brick_passes;  // empty: the volume is one image
  bool skip_cast = false;
  std::vector<std::array<float, 4>> channel_params;
  std::vector<PartialChannel> partials;  // a split render's channels, as the reduction sees them
  std::array<glm::dvec3, 3> dirs{};
  bool pending = false;  // a dispatch of this pass is recorded and not yet ordered before the next

  Status execute();
  // The bindings every dispatch of the cast shares: the volume (its view set per dispatch), the
  // ray parameters (their offset set per dispatch), the channels' parameters, the outputs (cleared
  // to what they start from) and the occupancy grid.
  std::vector<gpu::BindingValue> bindings();
  // One dispatch over `r` with `params` (pushed into the uniform ring) and the volume `view`.
  Status dispatch(std::vector<gpu::BindingValue>& b, const RayParamsGpu& params, const std::array<int, 4>& r,
                  VkImageView view);
  Status fill_outside(const std::vector<gpu::BindingValue>& b);
  Status sweep_bricks(std::vector<gpu::BindingValue>& b);
};

}  // namespace interfero::render
