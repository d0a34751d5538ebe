// The ray-cast pass declared: the ray parameters (std140, RayParamsGpu), the cast's channel program
// and pipeline, its outputs, the hash that says when it must run again, and (a bricked volume) the
// sweep's dispatches. What it records when it runs: RayCastPass::execute, below.
#include "ray_cast_pass.hpp"

#include <interfero/render/cast_plan.hpp>
#include <interfero/render/channel_program.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::render {

std::array<int, 4> projected_box(const FrameSettings& s, const glm::dvec3& lo, const glm::dvec3& hi, const glm::dvec3& shift) {
  const std::array<int, 4> full = {0, 0, s.width, s.height};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  const auto& c = s.camera;
  const double ty = std::tan(0.5 * c.fov_y_deg * 3.14159265358979323846 / 180.0), tx = ty * s.width / s.height;
  for (int k = 0; k < 16; ++k) {
    glm::dvec3 p((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
    if (k & 8) p += shift;
    const glm::dvec3 v = p - c.position;
    double u, w;
    if (c.projection == scene::Projection::Perspective) {
      const double z = glm::dot(v, c.forward);
      if (!(z > 1e-9)) return full;
      u = (glm::dot(v, c.right) / (z * tx) + 1.0) * 0.5 * s.width;
      w = (glm::dot(v, c.down) / (z * ty) + 1.0) * 0.5 * s.height;
    } else {
      u = (glm::dot(v, c.right) / c.ortho_width + 0.5) * s.width;
      w = (glm::dot(v, c.down) / c.ortho_height + 0.5) * s.height;
    }
    x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, w), y1 = std::max(y1, w);
  }
  auto clampi = [](double v, int a, int b) { return int(std::clamp(v, double(a), double(b))); };
  return {clampi(std::floor(x0) - 1, 0, s.width), clampi(std::floor(y0) - 1, 0, s.height),
          clampi(std::ceil(x1) + 1, 0, s.width), clampi(std::ceil(y1) + 1, 0, s.height)};
}

Status Renderer::Impl::add_ray_cast(graph::FrameGraph& graph_, const FrameSettings& s, const FrameGeometry& geo,
                                    const std::string& key, CastRequest& rc, const EmptyMaps& empty, bool skip) {
  Impl& I = *this;
  const auto& extent = geo.extent;
  const double min_spacing = geo.min_spacing;
  const scene::RayBasis& basis = geo.basis;
  RayParamsGpu p{};
  put_frame_common(p, basis, extent, s.step_voxels * min_spacing, reference_length(s, min_spacing), I.volume->norm());
  put3d(p.o64, basis.o);
  put3d(p.o_dx64, basis.o_dx);
  put3d(p.o_dy64, basis.o_dy);
  put3d(p.d64, basis.d);
  put3d(p.d_dx64, basis.d_dx);
  put3d(p.d_dy64, basis.d_dy);
  p.norm[2] = float(s.termination_alpha);
  const glm::dvec3 shear = double(rc.shear_right) * s.camera.right + double(rc.shear_down) * s.camera.down;
  put3(p.shear, shear);
  put3d(p.shear64, shear);
  if (s.slab) {
    put3d(p.slab64, s.slab->normal);
    p.slab64[3] = s.slab->plane;
    put3(p.slab, s.slab->normal, float(s.slab->plane));
    p.slab_half[0] = float(s.slab->half);
  }
  // Only the pixels whose rays can meet the box (or the twin's box) are cast; the rest get what a
  // missing ray leaves (each channel's stored value of its empty state: the background for DVR).
  const glm::dvec3 box_hi(extent[0], extent[1], extent[2]);
  const std::array<int, 4> region_px = rc.rect;
  rc.rect = intersect_rects(rc.rect, projected_box(s, glm::dvec3(0.0), box_hi, shear));
  for (int i = 0; i < 4; ++i) p.region[i] = rc.rect[i];
  if (rc.region.kind == IFO_REGION_CIRCLE) {
    // Centre and radius in pixels, plus a margin of two pixels for the fringe filter's neighbours.
    p.circle[0] = 0.5f * (rc.region.x0 + rc.region.x1) * float(s.width);
    p.circle[1] = 0.5f * (rc.region.y0 + rc.region.y1) * float(s.height);
    p.circle[2] = 0.5f * (rc.region.y1 - rc.region.y0) * float(s.height) + 2.0f;
    p.circle[3] = 1.0f;
  }
  const bool step_is_ref = s.step_voxels == 1.0;
  const ChannelProgram prog = channel_program(rc.channels, s.integrator == Integrator::Exact);
  // An exact channel reads the cells its whole segment crosses, half a step either side of the
  // sample point: bricks and empty-space cells cover half a voxel beyond their faces.
  if (prog.pl_exact && s.step_voxels > 1.0) {
    if (I.volume->bricked())
      return input_error(fmt::format("the exact integrator on a bricked volume needs a step of at most one voxel (--step {})",
                                     s.step_voxels));
    skip = false;
  }
  const std::vector<std::array<float, 4>> channel_params = prog.params;

  graph::PassDesc pass;
  pass.name = "raycast:" + key;
  pass.inputs = {"volume"};
  pass.outputs = rc.names;
  uint64_t h = graph::hash_bytes(&p, sizeof p);
  h = graph::hash_bytes(prog.glsl.data(), prog.glsl.size(), h);
  h = graph::hash_bytes(channel_params.data(), channel_params.size() * sizeof(channel_params[0]), h);
  h = graph::hash_bytes(&s.width, sizeof s.width, h);
  h = graph::hash_bytes(&s.height, sizeof s.height, h);
  h = graph::hash_bytes(&s.bare_sampling, sizeof s.bare_sampling, h);
  h = graph::hash_bytes(&skip, sizeof skip, h);
  const bool has_slab = s.slab.has_value();
  h = graph::hash_bytes(&has_slab, sizeof has_slab, h);
  pass.param_hash = h;
  const bool bricked = I.volume->bricked();
  const int brick_axis = bricked ? I.volume->plan().layout.axis : -1;
  // Skipping costs a lookup a cell: a cast uses it only where some cells are empty for its channels.
  const int mask = empty.mask.at(key);
  const bool skip_cast = skip && mask > 0 && I.empty_share(uint8_t(mask)) >= kMinEmptyFraction;
  if (skip_cast) {
    const auto& g = I.volume->ranges();
    for (int a = 0; a < 3; ++a) {
      p.cells[a] = float(1.0 / (double(ValueRangeGrid::kCell) * I.volume_info.spacing[a]));
      p.cell_dims[a] = int32_t(g.cells[a]);
    }
    const auto section = I.distance_offset.find(uint8_t(mask));
    IFO_CHECK(section != I.distance_offset.end(), "a skipping cast's mask has its distance field");
    p.cell_dims[3] = int32_t(section->second);
  }
  RayCastVariant variant;
  variant.step_is_ref = step_is_ref;
  variant.bare = s.bare_sampling;
  variant.slab = s.slab.has_value();
  variant.skip = skip_cast;
  variant.brick_axis = brick_axis;
  auto pipe = I.pipelines.ray_cast(prog, rc.channels.size(), variant, I.frames);
  if (!pipe) return pipe.error();
  gpu::ComputePipeline* pipeline = pipe.value();
  std::vector<RayCastPass::OutputImage> outputs;
  for (size_t i = 0; i < rc.channels.size(); ++i)
    outputs.push_back({rc.names[i], pass_format(rc.channels[i].format), combine_identity(rc.channels[i].combine)});
  const std::array<int, 4> rect = rc.rect;
  const int W = s.width, H = s.height;
  // A bricked volume: one dispatch a brick a sweep (ray_loop.glsl, BRICK_AXIS), each over the
  // pixels its brick (and the twin's) projects to; the sweep's last dispatch covers the cast's
  // whole region, for the background.
  std::vector<BrickDispatch> brick_passes;
  if (bricked) {
    const auto& L = I.volume->plan().layout;
    brick_passes = brick_sweep(L, I.volume_info.spacing[L.axis], I.volume->slot_length(), {basis.d, basis.d_dx, basis.d_dy},
                               rect, region_px, box_hi,
                               [&](const glm::dvec3& lo, const glm::dvec3& hi) { return projected_box(s, lo, hi, shear); });
  }
  pass.bind_outputs = [&I, outputs, W, H]() -> Result<uint64_t> {
    uint64_t token = 0;
    for (const auto& o : outputs) {
      IFO_TRY(g, I.bind_image(o.name, o.format, W, H));
      token = graph::hash_bytes(&g, sizeof g, token);
    }
    return token;
  };
  std::vector<PartialChannel> partials;  // a split render's channels, as the reduction sees them
  for (const auto& c : rc.channels)
    partials.push_back({c.combine, c.state_size, c.compensated(), c.format == IFO_FORMAT_R32F ? 1u : 4u, nullptr});
  const std::array<glm::dvec3, 3> dirs = {basis.d, basis.d_dx, basis.d_dy};
  auto cast = std::make_shared<RayCastPass>(RayCastPass{I, p, pipeline, outputs, rect, region_px, W, H, brick_passes,
                                                        skip_cast, channel_params, partials, dirs});
  pass.execute = [cast]() { return cast->execute(); };
  graph_.add_pass(std::move(pass));
  return Ok{};
}

std::vector<gpu::BindingValue> RayCastPass::bindings() {
  std::vector<gpu::BindingValue> v;
  v.push_back({0, gpu::BindingKind::SampledImage, VK_NULL_HANDLE, I.linear.handle(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL});
  gpu::BindingValue ubo{2, gpu::BindingKind::UniformBuffer};
  ubo.buffer = I.uniforms.handle();
  ubo.range = sizeof p;
  v.push_back(ubo);
  gpu::BindingValue cp{7, gpu::BindingKind::UniformBuffer};
  cp.buffer = I.uniforms.handle();
  cp.range = channel_params.size() * sizeof(channel_params[0]);
  cp.offset = I.push_uniform(channel_params.data(), size_t(cp.range));
  v.push_back(cp);
  // Bricks accumulate into the outputs: they start at each combine's identity everywhere. A
  // lens's image outside its region is never shown; it is cleared so that it holds no old frame.
  const bool partial = region_px != std::array<int, 4>{0, 0, W, H};
  std::vector<std::pair<gpu::Image*, std::array<float, 4>>> clears;  // (one barrier after them all)
  for (size_t i = 0; i < outputs.size(); ++i) {
    gpu::Image& out = I.image(outputs[i].name, outputs[i].format, W, H);
    I.ready(out);
    if (!brick_passes.empty()) clears.emplace_back(&out, outputs[i].identity);
    else if (partial) clears.emplace_back(&out, std::array<float, 4>{0, 0, 0, 0});
    v.push_back({uint32_t(kFirstOutputBinding + i), gpu::BindingKind::StorageImage, out.view(), VK_NULL_HANDLE,
                 VK_IMAGE_LAYOUT_GENERAL});
  }
  gpu::clear_for_compute(I.cb, clears);
  if (skip_cast) {
    gpu::BindingValue occ{6, gpu::BindingKind::StorageBuffer};
    occ.buffer = I.occupancy.handle();
    occ.range = I.occupancy.size();
    v.push_back(occ);
  }
  return v;
}

Status RayCastPass::dispatch(std::vector<gpu::BindingValue>& b, const RayParamsGpu& params, const std::array<int, 4>& r,
                             VkImageView view) {
  b[0].view = view;
  b[1].offset = I.push_uniform(&params, sizeof params);
  const uint32_t gx = uint32_t(r[2] - r[0] + 7) / 8, gy = uint32_t(r[3] - r[1] + 7) / 8;
  // (a brick adds to what the previous brick's dispatch wrote: ordered after it)
  if (pending) I.barrier();
  if (gx > 0 && gy > 0) IFO_TRY_STATUS(pipeline->dispatch(I.cb, I.arena, b, gx, gy, 1));
  pending = true;
  I.wrote();
  return Ok{};
}

Status RayCastPass::execute() {
  pending = false;
  std::vector<gpu::BindingValue> v = bindings();
  if (!brick_passes.empty()) return sweep_bricks(v);
  if (rect != region_px) IFO_TRY_STATUS(fill_outside(v));
  return dispatch(v, p, rect, I.volume->image().view());
}

}  // namespace interfero::render
