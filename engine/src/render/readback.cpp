// What a frame brings back: run() runs the graph's stale passes and copies every sink that changed
// into its read-back buffer (then the frame's unused resources go, render/resource_pool.hpp, and
// the least used pipelines), and read_back() turns those buffers into each mode's image.
#include "renderer_impl.hpp"

#include <interfero/gpu/commands.hpp>

#include <cstring>

namespace interfero::render {

// 4a. Runs what is stale and copies every sink that changed into its read-back buffer; then the
// frame's unused resources go (render/resource_pool.hpp).
Status Renderer::Impl::run(graph::FrameGraph& graph_, const std::vector<std::string>& sinks) {
  // (`sinks`: what is read back; the graph was compiled for these and any shown on the device)
  Impl& I = *this;
  const gpu::RecordedCounts before = gpu::recorded_counts();
  I.arena.reset();
  I.uniform_cursor = 0;
  {
    IFO_TRY(begun, ctx.begin_commands());
    I.cb = begun;
    // A refusal part-way: what was recorded is dropped unsubmitted (a pass that failed runs again
    // next frame, graph/frame_graph.hpp); the pools and pipelines keep what they hold.
    auto abandon = [&](const Error& e) {
      if (I.cb) ctx.free_commands(I.cb);
      I.cb = VK_NULL_HANDLE;
      return e;
    };
    if (Status st = graph_.execute(); !st.ok()) return abandon(st.error());
    I.sync();  // (the copies below read what the passes wrote)
    VkCommandBuffer out_cb = I.cb;  // (a streamed volume's passes may have moved on to a new one)
    // The sinks that changed, moved to TRANSFER_SRC in one barrier, then copied.
    std::vector<std::pair<gpu::Image*, gpu::Buffer*>> copies;
    for (const auto& sink : sinks) {
      gpu::Image* found = I.images.find(sink);
      IFO_CHECK(found, "output {} was never produced", sink);
      gpu::Image& im = *found;
      const VkDeviceSize bytes = VkDeviceSize(im.desc().width) * im.desc().height * gpu::Image::texel_size(im.desc().format);
      auto made = I.readback.bind(sink, bytes);
      if (!made.ok()) return abandon(made.error());
      auto& bound = made.value();
      // A sink whose producer did not run still sits in its staging buffer: copy only what changed.
      const uint64_t version = graph_.version(sink);
      if (*bound.tag == version) continue;
      *bound.tag = version;
      copies.emplace_back(&im, bound.resource);
    }
    std::vector<gpu::Image*> sources;
    for (const auto& c : copies) sources.push_back(c.first);
    gpu::Image::transition_all(out_cb, sources, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    for (const auto& [im, buf] : copies) gpu::copy_to_buffer(out_cb, *im, *buf);
    // Back to GENERAL for the next frame's passes, in one barrier, in the commands that are
    // submitted (a frame dropped unsubmitted later must not have moved them only on paper).
    gpu::Image::transition_all(out_cb, sources, VK_IMAGE_LAYOUT_GENERAL);
    gpu::host_read_barrier(out_cb);
    const gpu::RecordedCounts after = gpu::recorded_counts();
    I.counts_last_frame = {after.barriers - before.barriers, after.compute_barriers - before.compute_barriers,
                           after.dispatches - before.dispatches};
    I.cb = VK_NULL_HANDLE;
    IFO_TRY_STATUS(ctx.submit_and_wait(out_cb));
  }
  // The frame's work is done: what it did not use can go (render/resource_pool.hpp).
  I.images.end_frame();
  I.readback.end_frame();
  I.pipelines.trim(I.frames);
  ++I.frames;
  return Ok{};
}

// 4b. What each mode names as its image, read back into host memory.
Result<std::vector<ModeImage>> Renderer::Impl::read_back(const FrameSettings& s, std::vector<IfoPlanBuilder>& plans,
                                                         const FrameOutputs& outputs) {
  Impl& I = *this;
  std::vector<ModeImage> out;
  for (size_t m = 0; m < plans.size(); ++m) {
    auto& b = plans[m];
    ModeImage img;
    img.mode = I.modes[m].loaded->table().name;
    img.instance = I.modes[m].instance;
    img.region = I.modes[m].region;
    img.width = s.width;
    img.height = s.height;
    img.display_lo = b.output->lo;
    img.display_hi = b.output->hi;
    img.params_json = I.modes[m].loaded->table().describe(I.modes[m].mode);
    for (size_t e = 0; e < b.output->scalar_resources.size(); ++e) {
      const auto& res = b.output->scalar_resources[e];
      float value = 0;
      std::memcpy(&value, I.readback.find(res)->mapped(), sizeof value);
      img.scalars[b.output->scalar_names[e]] = value;
    }
    if (!I.read_pixels(outputs, m)) {
      out.push_back(std::move(img));
      continue;
    }
    const gpu::Buffer& cbuf = *I.readback.find(b.output->color);
    const size_t n = size_t(s.width) * s.height;
    if (I.images.find(b.output->color)->desc().format != VK_FORMAT_R32G32B32A32_SFLOAT)
      return internal_error(fmt::format("mode {}: its colour output {} is not RGBA32F", b.mode, b.output->color));
    img.rgba.resize(4 * n);
    std::memcpy(img.rgba.data(), cbuf.mapped(), 4 * n * sizeof(float));
    for (size_t e = 0; e < b.output->extra_resources.size(); ++e) {
      const auto& ex = I.images.find(b.output->extra_resources[e])->desc();
      // R32F, or a compensated channel's RGBA32F two words (x the value, y its remainder).
      const bool two_words = ex.format == VK_FORMAT_R32G32B32A32_SFLOAT;
      if ((ex.format != VK_FORMAT_R32_SFLOAT && !two_words) || int(ex.width) != s.width || int(ex.height) != s.height)
        return internal_error(fmt::format("mode {}: extra channel {} is not an R32F (or two-word RGBA32F) image of the "
                                          "frame's size",
                                          b.mode, b.output->extra_resources[e]));
      ExtraChannel ch;
      ch.name = b.output->extra_names[e];
      ch.unit = b.output->extra_units[e];
      ch.values.resize(n);
      const auto* mapped = static_cast<const float*>(I.readback.find(b.output->extra_resources[e])->mapped());
      if (two_words) {
        ch.low.resize(n);
        for (size_t i = 0; i < n; ++i) {
          ch.values[i] = mapped[4 * i];
          ch.low[i] = mapped[4 * i + 1];
        }
      } else {
        std::memcpy(ch.values.data(), mapped, n * sizeof(float));
      }
      img.extra.push_back(std::move(ch));
    }
    out.push_back(std::move(img));
  }
  return out;
}

}  // namespace interfero::render
