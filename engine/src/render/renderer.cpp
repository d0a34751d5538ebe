#include <interfero/render/renderer.hpp>

#include <interfero/render/frame_limits.hpp>

#include "renderer_impl.hpp"

#include <interfero/core/paths.hpp>
#include <interfero/render/cast_plan.hpp>
#include <interfero/render/plan_host.hpp>
#include <interfero/render/channel_program.hpp>
#include <interfero/render/occupancy.hpp>
#include <interfero/render/resource_pool.hpp>
#include <interfero/gpu/vk_check.hpp>
#include <interfero/plugin/mode_abi.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>

namespace interfero::render {


Renderer::Renderer(gpu::Context& ctx) : ctx_(ctx) {}
Renderer::~Renderer() = default;

Result<std::unique_ptr<Renderer>> Renderer::create(gpu::Context& ctx) {
  std::unique_ptr<Renderer> r(new Renderer(ctx));
  r->impl_ = std::make_unique<Impl>(ctx);
  IFO_TRY(linear, gpu::Sampler::create(ctx, VK_FILTER_LINEAR));
  IFO_TRY(nearest, gpu::Sampler::create(ctx, VK_FILTER_NEAREST));
  r->impl_->linear = std::move(linear);
  r->impl_->nearest = std::move(nearest);
  // A frame's uniform blocks: a few dozen passes, or (bricks) a pass a brick a sweep.
  IFO_TRY(uniforms, gpu::Buffer::create(ctx, 1 << 20, VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true));
  r->impl_->uniforms = std::move(uniforms);
  r->impl_->host = plan_host();
  r->graph_.set_barrier([impl = r->impl_.get()] { impl->sync(); });
  r->set_transfer_function(scene::TransferFunction::default_tf());
  r->set_index_map(scene::IndexMap());
  return r;
}

void Renderer::set_brick_budget(const BrickBudget& budget) { impl_->budget = budget; }
void Renderer::set_upload_progress(UploadProgress progress) { impl_->upload_progress = std::move(progress); }
void Renderer::force_float_float(bool on) { impl_->force_float_float = on; }

ResourceStats Renderer::resource_stats() const {
  ResourceStats st;
  st.images = impl_->images.allocated();
  st.image_bytes = impl_->images.bytes();
  st.buffers = impl_->readback.allocated();
  st.buffer_bytes = impl_->readback.bytes();
  st.pipelines = impl_->pipelines.size();
  st.graph_records = graph_.records();
  return st;
}

void Renderer::set_shader_override_dir(const std::filesystem::path& dir) {
  impl_->pipelines.set_override_dir(dir);
}

const DevicePlan* Renderer::device_plan() const { return impl_->volume ? &impl_->volume->plan() : nullptr; }

RenderCounters Renderer::counters() const {
  RenderCounters c;
  c.brick_uploads = impl_->volume ? impl_->volume->uploads() : 0;
  c.barriers_last_frame = impl_->counts_last_frame.barriers;
  c.compute_barriers_last_frame = impl_->counts_last_frame.compute_barriers;
  c.dispatches_last_frame = impl_->counts_last_frame.dispatches;
  c.bytes_sent = impl_->bytes_sent;
  c.split = impl_->split_times;
  return c;
}



Status Renderer::set_volume(const scene::Volume& volume, const scene::VolumeStats& stats) {
  return set_volume(volume, stats, nullptr);
}

Status Renderer::set_volume(std::shared_ptr<const scene::Volume> volume, const scene::VolumeStats& stats) {
  IFO_CHECK(volume, "set_volume: no volume");
  const scene::Volume& v = *volume;
  return set_volume(v, stats, std::move(volume));
}

uint64_t Renderer::volume_own_bytes() const { return impl_->volume ? impl_->volume->own_bytes() : 0; }

Status Renderer::set_volume(const scene::Volume& volume, const scene::VolumeStats& stats,
                            std::shared_ptr<const scene::Volume> owner) {
  impl_->volume.reset();  // (before the new one is allocated: the budget holds one volume)
  auto tex = VolumeTexture::create(ctx_, volume, stats, impl_->budget, std::move(owner), impl_->upload_progress);
  if (!tex) return tex.error();
  impl_->volume.emplace(std::move(tex).value());
  impl_->volume_info.dims = volume.dims;
  impl_->volume_info.spacing = volume.spacing;
  impl_->volume_info.unit = volume.unit;
  impl_->volume_info.type = volume.type;
  impl_->processes = volume.share ? volume.share->processes : nullptr;
  graph_.set_external("volume", ++impl_->volume_version);
  return Ok{};
}

void Renderer::set_index_map(const scene::IndexMap& map) {
  impl_->index_map = map;
}

void Renderer::set_transfer_function(const scene::TransferFunction& tf) {
  impl_->tf = tf;
}

namespace {
// A mode's refusal as the user's one line: a message about a parameter ("$.wavelength: …") placed
// under the scene's path of that mode ("$.modes.pcvr.wavelength: …"), any other named after the mode.
Error mode_error(IfoStatus st, const std::string& mode, std::string msg, const char* fallback) {
  if (msg.rfind("$", 0) == 0) msg = "$.modes." + mode + msg.substr(1);
  else msg = fmt::format("mode {}: {}", mode, msg.empty() ? fallback : msg);
  return st == IFO_ERROR_INPUT ? input_error(msg) : internal_error(msg);
}
}  // namespace

Status Renderer::add_mode(const plugin::LoadedMode& mode, const std::string& params_json) {
  return add_mode(mode, params_json, IfoRegion{IFO_REGION_FULL, 0, 0, 1, 1, 0});
}

Status Renderer::add_mode(const plugin::LoadedMode& mode, const std::string& params_json, const IfoRegion& region) {
  IfoMode* instance = nullptr;
  IfoMessage err{};
  IfoStatus st = mode.table().create(&impl_->host, params_json.c_str(), &instance, &err);
  const std::string name = mode.table().name;
  if (st != IFO_OK || !instance) {
    return mode_error(st, name, err.text, "could not be created");
  }
  // A lens is "<mode>@lens<k>", k counting the lenses from 1; a full-image instance is the mode's
  // name (a second one of the same mode "<mode>@2").
  auto taken = [&](const std::string& n) {
    return std::any_of(impl_->modes.begin(), impl_->modes.end(), [&](const auto& m) { return m.instance == n; });
  };
  std::string inst = name;
  if (region.kind != IFO_REGION_FULL) {
    const auto lenses = std::count_if(impl_->modes.begin(), impl_->modes.end(),
                                      [](const auto& m) { return m.region.kind != IFO_REGION_FULL; });
    inst = fmt::format("{}@lens{}", name, lenses + 1);
  }
  for (int k = 2; taken(inst); ++k) inst = fmt::format("{}@{}", name, k);
  impl_->modes.push_back({&mode, instance, region, inst});
  return Ok{};
}

void Renderer::clear_modes() {
  for (auto& m : impl_->modes) m.loaded->table().destroy(m.mode);
  impl_->modes.clear();
}

namespace {
// Length units per pixel in the plane through the box centre, across the image height.
double pixel_size(const FrameSettings& s, const std::array<double, 3>& extent) {
  if (s.camera.projection == scene::Projection::Orthographic) return s.camera.ortho_height / s.height;
  const glm::dvec3 c(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  const double depth = glm::dot(c - s.camera.position, s.camera.forward);
  return 2.0 * std::tan(0.5 * s.camera.fov_y_deg * 3.14159265358979323846 / 180.0) * std::max(depth, 1e-9) / s.height;
}
}  // namespace

// 1. Every mode plans its frame through the plan host, with the scene's shared optics in the frame info.
Result<std::vector<IfoPlanBuilder>> Renderer::Impl::plan_modes(const FrameSettings& s, const FrameGeometry& geo) {
  Impl& I = *this;
  const auto& extent = geo.extent;
  const double min_spacing = geo.min_spacing;
  std::vector<IfoTfPoint> tf_points;
  for (const auto& p : I.tf.points())
    tf_points.push_back({float(p.t), float(p.rgba[0]), float(p.rgba[1]), float(p.rgba[2]), float(p.rgba[3])});
  std::vector<IfoMapPoint> index_points;
  for (const auto& p : I.index_map.points()) index_points.push_back({float(p.t), float(p.f)});
  std::vector<IfoPlanBuilder> plans(I.modes.size());
  for (size_t m = 0; m < I.modes.size(); ++m) {
    auto& b = plans[m];
    b.mode = I.modes[m].instance;
    b.index = uint32_t(m);
    b.width = s.width;
    b.height = s.height;
    b.bricked = I.volume->bricked();
    b.slab = s.slab.has_value();
    IfoFrameInfo info{};
    info.struct_size = sizeof(info);
    info.width = uint32_t(s.width);
    info.height = uint32_t(s.height);
    info.region = I.modes[m].region;
    info.instance = I.modes[m].instance.c_str();
    for (int a = 0; a < 3; ++a) info.volume_extent[a] = float(extent[a]);
    info.min_spacing = float(reference_length(s, min_spacing));
    info.length_unit = I.volume_info.unit.c_str();
    info.pixel_size = float(pixel_size(s, extent));
    info.transfer_function = tf_points.data();
    info.transfer_function_count = uint32_t(tf_points.size());
    info.index_map = index_points.data();
    info.index_map_count = uint32_t(index_points.size());
    for (int c = 0; c < 3; ++c) info.background[c] = float(s.background[c]);
    info.step = float(s.step_voxels * min_spacing);
    info.termination_alpha = float(s.termination_alpha);
    info.bricked = b.bricked ? 1u : 0u;
    info.slab = b.slab ? 1u : 0u;
    info.orthographic = s.camera.projection == scene::Projection::Orthographic ? 1u : 0u;
    info.pixel_step[0] = info.orthographic ? s.camera.ortho_width / s.width : 0.0;
    info.pixel_step[1] = info.orthographic ? s.camera.ortho_height / s.height : 0.0;
    for (int a = 0; a < 3; ++a) {
      info.camera_right[a] = float(s.camera.right[a]);
      info.camera_down[a] = float(s.camera.down[a]);
      info.camera_forward[a] = float(s.camera.forward[a]);
    }
    IfoMessage err{};
    IfoStatus st = I.modes[m].loaded->table().plan(I.modes[m].mode, &info, &b, &err);
    if (st != IFO_OK) {
      return mode_error(st, b.mode, err.text, "planning failed");
    }
    if (!b.output) return internal_error(fmt::format("mode {} named no output image", b.mode));
  }
  return plans;
}

Result<Renderer::OccupiedCells> Renderer::occupied_cells(const FrameSettings& s) {
  Impl& I = *impl_;
  if (!I.volume) return internal_error("occupied_cells: no volume was set");
  const auto& dims = I.volume_info.dims;
  const auto& sp = I.volume_info.spacing;
  const std::array<double, 3> extent{double(dims[0]) * sp[0], double(dims[1]) * sp[1], double(dims[2]) * sp[2]};
  const Impl::FrameGeometry g{extent, I.volume_info.min_spacing(), s.camera.ray_basis(s.width, s.height)};
  IFO_TRY(plans, I.plan_modes(s, g));
  std::vector<std::vector<IfoMapPoint>> maps;
  bool whole = false;
  for (const auto& b : plans) {
    if (I.modes[b.index].region.kind != IFO_REGION_FULL) continue;
    for (const auto& rc : b.casts)
      for (const auto& c : rc.channels) {
        if (c.never_empty) whole = true;
        else if (std::none_of(maps.begin(), maps.end(), [&](const auto& m) { return same_map(m, c.empty_map); }))
          maps.push_back(c.empty_map);
      }
  }
  const auto& grid = I.volume->ranges();
  // Occupied for any map: classify_cells takes 8 maps a pass (a bit each).
  OccupiedCells o{grid.cells, dims, sp, ValueRangeGrid::kCell, std::vector<uint8_t>(grid.count(), whole ? 1 : 0)};
  for (size_t m0 = 0; !whole && m0 < maps.size(); m0 += 8) {
    const std::vector<std::vector<IfoMapPoint>> some(maps.begin() + std::ptrdiff_t(m0),
                                                     maps.begin() + std::ptrdiff_t(std::min(maps.size(), m0 + 8)));
    const auto bits = classify_cells(grid, some);
    for (size_t c = 0; c < bits.size(); ++c) o.occupied[c] |= bits[c] ? 1 : 0;
  }
  return o;
}

Result<std::vector<ModeImage>> Renderer::render(const FrameSettings& s) {
  IFO_TRY(frame, render(s, FrameOutputs{}));
  return std::move(frame.images);
}

gpu::Image* Renderer::composite_display() {
  return impl_->composited ? impl_->images.find(Impl::kCompositeDisplay) : nullptr;
}

Result<Frame> Renderer::render(const FrameSettings& s, const FrameOutputs& out) {
  Impl& I = *impl_;
  I.composited = false;
  if (!I.volume) return internal_error("render: no volume was set");
  if (s.width <= 0 || s.height <= 0 || s.width > 16384 || s.height > 16384)
    return input_error(fmt::format("image size {}x{} is out of range (1 to 16384 pixels a side)", s.width, s.height));
  {
    // What the device can hold, before anything of the frame is allocated. The pools' images and
    // buffers count as available: this frame reuses them or frees them.
    const gpu::MemoryBudget budget = I.ctx.memory_budget();
    const gpu::ImageFormatLimits rgba = I.ctx.image_format_limits(VK_FORMAT_R32G32B32A32_SFLOAT, Impl::kGraphImageUsage);
    FrameDeviceLimits device{I.ctx.device_name(), I.ctx.limits().max_image_dimension_2d, rgba.max_bytes,
                             I.ctx.limits().max_memory_allocation,
                             budget.available + I.images.bytes() + I.readback.bytes(), budget.source};
    if (rgba.supported)
      device.max_image_dimension_2d = std::min({device.max_image_dimension_2d, rgba.max_width, rgba.max_height});
    // (the image's own requirement only where the device may create it at all: past its limits
    // even a trial image is a validation error; there the pixels' bytes are refused anyway)
    uint64_t image_memory = frame_image_bytes(s.width, s.height);
    if (uint32_t(std::max(s.width, s.height)) <= device.max_image_dimension_2d &&
        (device.max_image_bytes == 0 || image_memory <= device.max_image_bytes))
      image_memory = I.ctx.image_memory_bytes(VK_FORMAT_R32G32B32A32_SFLOAT, Impl::kGraphImageUsage, uint32_t(s.width),
                                              uint32_t(s.height));
    IFO_TRY_STATUS(check_frame_fits(s.width, s.height, image_memory, device));
  }
  const auto extent = [&] {
    std::array<double, 3> e;
    for (int a = 0; a < 3; ++a) e[a] = double(I.volume_info.dims[a]) * I.volume_info.spacing[a];
    return e;
  }();
  I.pipelines.scan();

  const Impl::FrameGeometry g{extent, I.volume_info.min_spacing(), s.camera.ray_basis(s.width, s.height)};
  IFO_TRY(plans, I.plan_modes(s, g));

  // 2. One ray-cast pass per region (and shear), computing every channel asked for there once.
  std::vector<CastRequest> requests;
  for (auto& b : plans) requests.insert(requests.end(), b.casts.begin(), b.casts.end());
  CastPlan cast_plan = merge_casts(requests);
  auto& casts = cast_plan.casts;
  const auto& alias = cast_plan.alias;
  for (auto& [key, rc] : casts)
    if (rc.channels.size() > kMaxChannelsPerCast)
      return input_error(fmt::format("the modes ask for {} different channels over one region ({}); one fused ray loop "
                                     "holds at most {}",
                                     rc.channels.size(), key, kMaxChannelsPerCast));
  auto resolve = [&](std::string& name) {
    if (auto it = alias.find(name); it != alias.end()) name = it->second;
  };
  for (auto& b : plans) {
    for (auto& mp : b.passes)
      for (auto& in : mp.inputs) resolve(in);
    resolve(b.output->color);
    for (auto& e : b.output->extra_resources) resolve(e);
    for (auto& e : b.output->scalar_resources) resolve(e);
  }

  graph_.begin_frame();
  const bool skip = s.skip_empty && !s.bare_sampling;
  // Each distinct empty map of the frame's channels gets a bit of the occupancy grid (8 at most;
  // a channel beyond them, or without an empty map, keeps its cast from skipping).
  const EmptyMaps empty = assign_empty_maps(casts);
  if (skip && !empty.maps.empty()) {
    std::set<uint8_t> masks;
    for (const auto& [key, mask] : empty.mask)
      if (mask > 0) masks.insert(uint8_t(mask));
    IFO_TRY_STATUS(I.update_occupancy(empty.maps, masks));
  }
  for (auto& [cast_name, rc] : casts) IFO_TRY_STATUS(I.add_ray_cast(graph_, s, g, cast_name, rc, empty, skip));
  IFO_TRY_STATUS(I.add_mode_passes(graph_, s, g, plans));

  // 4. Cull what no output reads, run what is stale, read back what was asked for.
  std::vector<std::string> read;
  for (auto& b : plans) {
    if (I.read_pixels(out, b.index)) {
      read.push_back(b.output->color);
      for (auto& e : b.output->extra_resources) read.push_back(e);
    }
    for (auto& e : b.output->scalar_resources) read.push_back(e);
  }
  std::vector<std::string> sinks = read;
  if (out.composite) {
    IFO_TRY_STATUS(I.add_composite(graph_, s, plans, out));
    sinks.push_back(Impl::kCompositeDisplay);
    sinks.push_back(Impl::kCompositeImage);
    if (out.read_composite) read.push_back(Impl::kCompositeImage);
    // (a few bytes: the viewer shows the ranges in use)
    if (out.auto_display_range) read.push_back(Impl::kDisplayRanges);
  }
  for (auto* v : {&read, &sinks}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  IFO_TRY_STATUS(graph_.compile(sinks));

  I.composited = false;
  IFO_TRY_STATUS(I.run(graph_, read));
  I.composited = out.composite;

  Frame frame;
  IFO_TRY(images, I.read_back(s, plans, out));
  frame.images = std::move(images);
  if (out.composite && out.read_composite) {
    const size_t n = size_t(4) * size_t(s.width) * size_t(s.height);
    frame.composite.resize(n);
    std::memcpy(frame.composite.data(), I.readback.find(Impl::kCompositeImage)->mapped(), n * sizeof(float));
  }
  if (out.composite && out.auto_display_range) {
    const gpu::Image* ranges = I.images.find(Impl::kDisplayRanges);
    IFO_CHECK(ranges, "the display ranges were not made");
    frame.display_ranges.resize(ranges->desc().width);
    std::memcpy(frame.display_ranges.data(), I.readback.find(Impl::kDisplayRanges)->mapped(),
                frame.display_ranges.size() * sizeof(std::array<float, 2>));
  }
  return frame;
}

}  // namespace interfero::render
