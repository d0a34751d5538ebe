#pragma once
// The renderer's state between frames and the helpers its steps share (renderer.cpp plans and
// assembles a frame; passes/ declares and executes its graph passes; readback.cpp runs the graph and
// brings back what was asked for). Private to the engine.

#include <interfero/render/renderer.hpp>

#include "pipeline_cache.hpp"

#include <interfero/core/paths.hpp>
#include <interfero/render/cast_plan.hpp>
#include <interfero/render/plan_host.hpp>
#include <interfero/render/channel_program.hpp>
#include <interfero/render/occupancy.hpp>
#include <interfero/render/resource_pool.hpp>
#include <interfero/render/split_reduce.hpp>
#include <interfero/gpu/commands.hpp>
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
#include <functional>
#include <fstream>
#include <optional>
#include <set>

namespace interfero::render {

namespace detail {


// std140 mirror of RayParams in ray_head.glsl.
struct RayParamsGpu {
  double o64[4], o_dx64[4], o_dy64[4], d64[4], d_dx64[4], d_dy64[4], shear64[4], slab64[4];
  float o[4], o_dx[4], o_dy[4];
  float d[4], d_dx[4], d_dy[4];
  float extent[4];
  float inv_extent[4];
  float norm[4];
  int32_t region[4];
  float shear[4];
  float slab[4];
  float slab_half[4];
  float circle[4];
  float brick[4];
  float brick_sweep[4];
  float cells[4];
  int32_t cell_dims[4];
};
// std140 mirror of IfoFrame in ifo_frame.glsl.
struct FrameUniformGpu {
  float o[4], o_dx[4], o_dy[4], d[4], d_dx[4], d_dy[4];
  float extent[4], inv_extent[4], norm[4], background[4];
  int32_t size[4];
};


inline void put3d(double* dst, const glm::dvec3& v) {
  dst[0] = v.x;
  dst[1] = v.y;
  dst[2] = v.z;
  dst[3] = 0;
}

inline void put3(float* dst, const glm::dvec3& v, float w = 0) {
  dst[0] = float(v.x);
  dst[1] = float(v.y);
  dst[2] = float(v.z);
  dst[3] = w;
}

// One voxel of the scene's voxel-relative parameters, length units (FrameSettings::reference_length).
inline double reference_length(const FrameSettings& s, double min_spacing) {
  return s.reference_length > 0 ? s.reference_length : min_spacing;
}

// The fields the ray-cast block and the frame block share: the ray basis, the box, the opacity
// reference and the normalisation (both structs name them alike).
template <class Block>
inline void put_frame_common(Block& p, const scene::RayBasis& basis, const std::array<double, 3>& extent, double step,
                      double ref_length, const VolumeNormalisation& norm) {
  put3(p.o, basis.o);
  put3(p.o_dx, basis.o_dx);
  put3(p.o_dy, basis.o_dy);
  put3(p.d, basis.d);
  put3(p.d_dx, basis.d_dx);
  put3(p.d_dy, basis.d_dy);
  put3(p.extent, glm::dvec3(extent[0], extent[1], extent[2]), float(step));
  put3(p.inv_extent, glm::dvec3(1.0 / extent[0], 1.0 / extent[1], 1.0 / extent[2]), float(1.0 / ref_length));
  p.norm[0] = float(norm.scale);
  p.norm[1] = float(norm.offset);
}

// Below this share of empty cells, skipping's lookups cost more than they save (measured on the
// default cell scene, which has none: the lookups alone cost ~10-20 % of a frame).
constexpr double kMinEmptyFraction = 0.05;

// A frame-graph image's shape: what the pool reuses an image by.
struct ImageShape {
  VkFormat format = VK_FORMAT_UNDEFINED;
  int width = 0, height = 0;
  bool operator==(const ImageShape&) const = default;
};


inline VkFormat pass_format(uint32_t f) { return f == IFO_FORMAT_R32F ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R32G32B32A32_SFLOAT; }

}  // namespace detail

using namespace detail;

struct Renderer::Impl {
  gpu::Context& ctx;
  // The compiled pipelines, the shader compiler and the hot reload's folder (render/pipeline_cache.hpp).
  PipelineCache pipelines{ctx};
  bool force_float_float = false;  // passes take the float-float path even with float64 (tests)
  uint64_t frames = 0;             // frames run (the pipelines' last use is counted in them)
  gpu::DescriptorArena arena;
  gpu::Sampler linear, nearest;  // (made by Renderer::create)
  std::optional<VolumeTexture> volume;
  BrickBudget budget;
  UploadProgress upload_progress;
  // For each cast's mask of empty maps, its cells' distance to the nearest occupied cell
  // (empty_distance), a byte a cell, four to a word, one section a mask.
  gpu::Buffer occupancy;
  std::map<uint8_t, uint32_t> distance_offset;          // a mask's section, in bytes
  std::array<uint64_t, 2> occupancy_for{~0ull, ~0ull};  // the volume version and the maps' and masks' hash it holds
  std::vector<uint8_t> occupancy_bytes;                 // a byte a cell, bit k for the frame's k-th empty map (host)
  std::map<uint8_t, double> empty_fraction;             // by mask: the share of cells a cast could skip
  scene::Volume volume_info;  // dims, spacing, unit (no data)
  // A split render (scene::Volume::share): the processes the ray casts' partial states reduce over,
  // and the bytes this process has sent doing so.
  const Collective* processes = nullptr;
  uint64_t bytes_sent = 0;
  RenderCounters::SplitTimes split_times;
  uint64_t volume_version = 0;
  // The scene's shared optics, handed to the modes in the frame info; a change reaches the graph
  // through the channels that carry them in their parameters (no external version to bump).
  scene::TransferFunction tf = scene::TransferFunction::default_tf();
  scene::IndexMap index_map;
  // Frame-graph images and read-back buffers, bound to resource names and pooled by shape. A
  // read-back buffer's tag is the graph version of the image it holds a copy of.
  ResourcePool<gpu::Image, ImageShape> images;
  ResourcePool<gpu::Buffer, VkDeviceSize> readback;
  gpu::Buffer uniforms;
  VkDeviceSize uniform_cursor = 0, uniform_align = 256;
  VkCommandBuffer cb = VK_NULL_HANDLE;
  IfoHostApi host{};

  // The frame's box and rays, what every step of a frame reads.
  struct FrameGeometry {
    std::array<double, 3> extent;
    double min_spacing;
    scene::RayBasis basis;
  };
  // The steps of Renderer::render (defined below, beside the helpers they use).
  Result<std::vector<IfoPlanBuilder>> plan_modes(const FrameSettings& s, const FrameGeometry& g);
  // A split render's cast, after this process's bricks were recorded (`recorded`: how that went;
  // every process reaches the reduction, its own failure included): its partial states reduced over the
  // processes (split_reduce.hpp), then stored by one dispatch over the region (split_cast.cpp).
  using Dispatch = std::function<Status(const RayParamsGpu&, const std::array<int, 4>&, VkImageView)>;
  Status reduce_split(const Status& recorded, const RayParamsGpu& p, const std::vector<std::pair<std::string, VkFormat>>& named,
                      std::vector<PartialChannel> partials, const std::array<glm::dvec3, 3>& dirs,
                      const std::array<int, 4>& rect, const std::array<int, 4>& region, int W, int H,
                      const Dispatch& dispatch);
  Status add_ray_cast(graph::FrameGraph& graph, const FrameSettings& s, const FrameGeometry& geo, const std::string& key,
                      CastRequest& rc, const EmptyMaps& empty, bool skip);
  Status add_mode_passes(graph::FrameGraph& graph, const FrameSettings& s, const FrameGeometry& geo,
                         std::vector<IfoPlanBuilder>& plans);
  // The lens compositor (passes/composite.cpp): outputs kCompositeImage and kCompositeDisplay.
  Status add_composite(graph::FrameGraph& graph, const FrameSettings& s, const std::vector<IfoPlanBuilder>& plans,
                       const FrameOutputs& out);
  static constexpr const char* kCompositePass = "ifo.composite";
  static constexpr const char* kCompositeImage = "ifo.composite.linear";
  static constexpr const char* kCompositeDisplay = "ifo.composite.display";
  // The automatic display ranges (FrameOutputs::auto_display_range): one RG32F texel an image.
  static constexpr const char* kDisplayRangesPass = "ifo.display_ranges";
  static constexpr const char* kDisplayRanges = "ifo.display_ranges.values";
  Status add_display_ranges(graph::FrameGraph& graph_, const std::vector<std::string>& shown,
                            const std::vector<IfoRegion>& regions, const std::vector<std::array<float, 2>>& own,
                            std::array<float, 2> percentiles);
  gpu::Buffer composite_params;  // the compositor's parameters (passes/composite.cpp says why not uniforms)
  gpu::Buffer display_range_params;
  bool composited = false;  // the last frame ran the compositor (composite_display)
  // Runs the stale passes that reach `sinks`, then copies `read` (a subset) to read-back buffers.
  // A device refusal part-way (memory, a lost device) is the frame's error; nothing is submitted.
  Status run(graph::FrameGraph& graph, const std::vector<std::string>& read);
  // Each image's metadata and scalars, and its colour and extra channels where `out` asks for them.
  Result<std::vector<ModeImage>> read_back(const FrameSettings& s, std::vector<IfoPlanBuilder>& plans,
                                           const FrameOutputs& out);
  bool read_pixels(const FrameOutputs& out, size_t mode) const {
    return out.images == FrameOutputs::Images::All ||
           (out.images == FrameOutputs::Images::FullFrame && modes[mode].region.kind == IFO_REGION_FULL);
  }

  struct ModeInstance {
    const plugin::LoadedMode* loaded;
    IfoMode* mode;
    IfoRegion region;
    std::string instance;
  };
  std::vector<ModeInstance> modes;

  explicit Impl(gpu::Context& c)
      : ctx(c),
        arena(c),
        images([&c](const ImageShape& shape) { return make_graph_image(c, shape); },
               [](const ImageShape& shape) {
                 return uint64_t(shape.width) * uint64_t(shape.height) * gpu::Image::texel_size(shape.format);
               }),
        readback([&c](VkDeviceSize bytes) { return gpu::Buffer::create(c, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true); },
                 [](VkDeviceSize bytes) { return uint64_t(bytes); }) {
    // (the uniform ring is made by Renderer::create, which can report its failure)
    uniform_align = std::max<VkDeviceSize>(c.limits().min_uniform_offset_alignment, 16);
  }

  ~Impl() {
    for (auto& m : modes) m.loaded->table().destroy(m.mode);
  }

  VkDeviceSize push_uniform(const void* data, size_t size) {
    VkDeviceSize off = (uniform_cursor + uniform_align - 1) / uniform_align * uniform_align;
    IFO_CHECK(off + size <= uniforms.size(), "uniform ring overflow ({} bytes)", off + size);
    std::memcpy(static_cast<char*>(uniforms.mapped()) + off, data, size);
    uniform_cursor = off + size;
    return off;
  }

  static constexpr VkImageUsageFlags kGraphImageUsage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_SAMPLED_BIT |
                                                        VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  static Result<gpu::Image> make_graph_image(gpu::Context& c, const ImageShape& shape) {
    gpu::ImageDesc d;
    d.format = shape.format;
    d.width = uint32_t(shape.width);
    d.height = uint32_t(shape.height);
    d.usage = kGraphImageUsage;
    return gpu::Image::create(c, d);
  }

  // A pass's bind_outputs: binds a graph resource name to an image of its shape for this frame
  // (the pool's, render/resource_pool.hpp) and says where it lives, or why it cannot be made.
  Result<uint64_t> bind_image(const std::string& name, VkFormat format, int w, int h) {
    IFO_TRY(bound, images.bind(name, {format, w, h}));
    return bound.generation;
  }
  // The image bind_image bound to `name` this frame (a pass's execute runs after its bind_outputs).
  gpu::Image& image(const std::string& name, VkFormat format, int w, int h) {
    gpu::Image* im = images.find(name);
    IFO_CHECK(im && im->desc().format == format && im->desc().width == uint32_t(w) && im->desc().height == uint32_t(h),
              "graph image {} was not bound for this frame at {}x{}", name, w, h);
    return *im;
  }

  // 1x1 images a cast's fill computes its channels' empty-ray values into (channel i of a cast uses
  // the i-th of its format: at most kMaxChannelsPerCast each, whatever the frames do).
  std::map<VkFormat, std::deque<gpu::Image>> miss_images;  // (a deque: references stay valid as it grows)
  Result<gpu::Image*> miss_image(VkFormat f, size_t i) {
    auto& v = miss_images[f];
    while (v.size() <= i) {
      IFO_TRY(made, make_graph_image(ctx, {f, 1, 1}));
      v.push_back(std::move(made));
    }
    return &v[i];
  }

  // Whether images of this format can be blitted (the fill of a cast's pixels outside the box).
  std::map<VkFormat, bool> blit_ok;
  bool can_blit(VkFormat f) {
    if (auto it = blit_ok.find(f); it != blit_ok.end()) return it->second;
    return blit_ok[f] = gpu::can_blit(ctx, f);
  }

  // Every graph image lives in GENERAL: storage writes, sampled reads and copies all accept it.
  void ready(gpu::Image& im) {
    if (im.layout() != VK_IMAGE_LAYOUT_GENERAL) im.transition(cb, VK_IMAGE_LAYOUT_GENERAL);
  }


  // The occupancy grid for the current volume and the frame's empty maps (classified on the host,
  // a byte a cell, bit k for map k) and, on the device, each cast mask's distance field; made when
  // the volume, a map or the set of masks changed.
  Status update_occupancy(const std::vector<std::vector<IfoMapPoint>>& maps, const std::set<uint8_t>& masks) {
    uint64_t h = 0;
    for (const auto& m : maps) h = graph::hash_bytes(m.data(), m.size() * sizeof(IfoMapPoint), h ^ m.size());
    for (uint8_t m : masks) h = graph::hash_bytes(&m, 1, h);
    const std::array<uint64_t, 2> key = {volume_version, h};
    if (key == occupancy_for && occupancy) return Ok{};
    const auto& g = volume->ranges();
    const auto t0 = std::chrono::steady_clock::now();
    occupancy_bytes = classify_cells(g, maps);
    std::vector<uint8_t> bytes;
    distance_offset.clear();
    for (uint8_t m : masks) {
      distance_offset[m] = uint32_t(bytes.size());
      const auto d = empty_distance(occupancy_bytes, g.cells, m);
      bytes.insert(bytes.end(), d.begin(), d.end());
      bytes.resize((bytes.size() + 3) / 4 * 4, 0);
    }
    const VkDeviceSize size = std::max<VkDeviceSize>(4, bytes.size());
    if (!occupancy || occupancy.size() != size) {
      occupancy = {};  // (the old grid's memory goes first)
      IFO_TRY(made, gpu::Buffer::create(ctx, size, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true));
      occupancy = std::move(made);
    }
    // Host-visible: written before the frame's commands are submitted, read by them.
    std::memset(occupancy.mapped(), 0, size_t(size));
    if (!bytes.empty()) std::memcpy(occupancy.mapped(), bytes.data(), bytes.size());
    occupancy_for = key;
    empty_fraction.clear();
    std::string shares;
    for (size_t k = 0; k < maps.size(); ++k) shares += fmt::format("{}map {}: {:.1f} % empty", k ? ", " : "", k, 100 * empty_share(uint8_t(1u << k)));
    spdlog::debug("empty-space grid: {} cells classified, {} distance fields, uploaded in {:.2f} ms; {}", occupancy_bytes.size(),
                  masks.size(), std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
                  shares);
    return Ok{};
  }
  // The share of cells empty for every map in `mask`.
  double empty_share(uint8_t mask) {
    if (auto it = empty_fraction.find(mask); it != empty_fraction.end()) return it->second;
    const auto n = std::count_if(occupancy_bytes.begin(), occupancy_bytes.end(), [&](uint8_t b) { return !(b & mask); });
    return empty_fraction[mask] = occupancy_bytes.empty() ? 0.0 : double(n) / double(occupancy_bytes.size());
  }

  // Submits what was recorded and goes on in a new command buffer (a streamed brick's upload
  // must not overwrite a slot that recorded passes still read).
  Status flush() {
    const VkCommandBuffer done = cb;
    cb = VK_NULL_HANDLE;  // (submitted or released: no longer the frame's)
    IFO_TRY_STATUS(ctx.submit_and_wait(done));
    unsynced = false;  // (the wait ordered everything recorded)
    IFO_TRY(next, ctx.begin_commands());
    cb = next;
    return Ok{};
  }

  // Compute writes recorded since the last barrier. The frame graph orders the passes by what they
  // declare they read and write (graph::FrameGraph::set_barrier: sync()); a pass orders its own
  // steps (barrier()) and says what it wrote (wrote()); the read-back syncs what is left.
  bool unsynced = false;
  gpu::RecordedCounts counts_last_frame;  // RenderCounters::barriers_last_frame ...
  void barrier() {
    gpu::compute_barrier(cb);
    unsynced = false;
  }
  void sync() {
    if (unsynced) barrier();
  }
  void wrote() { unsynced = true; }

  // Bindings 0..kMaxCompositeLenses sampled from the first `n` of the images `names` (the slots past
  // them take the first: a layout needs every slot filled), each made ready. (The compositor's and
  // the display ranges' inputs: the context and its lenses.)
  void bind_images(std::vector<gpu::BindingValue>& v, const std::vector<std::string>& names, size_t n) {
    for (uint32_t b = 0; b <= kMaxCompositeLenses; ++b) {
      const std::string& name = b < n ? names[b] : names[0];
      gpu::Image* im = images.find(name);
      IFO_CHECK(im, "input {} has no image", name);
      ready(*im);
      v.push_back({b, gpu::BindingKind::SampledImage, im->view(), nearest.handle(), VK_IMAGE_LAYOUT_GENERAL});
    }
  }
  // `p` written into the host-visible buffer `buf` (the frame before has finished: run() waits for
  // it), bound as the storage buffer at binding 15.
  template <class T>
  static gpu::BindingValue host_params(const gpu::Buffer& buf, const T& p) {
    std::memcpy(buf.mapped(), &p, sizeof p);
    gpu::BindingValue params{15, gpu::BindingKind::StorageBuffer};
    params.buffer = buf.handle();
    params.range = sizeof p;
    return params;
  }


};

}  // namespace interfero::render
