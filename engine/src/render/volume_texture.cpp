#include <interfero/render/volume_texture.hpp>

#include <interfero/gpu/context.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace interfero::render {

namespace {
// Whether the device holds the volume as R32F texels (else R16_UNORM): float data unless quantised,
// integer data when asked.
bool float_texels(const scene::Volume& v, const BrickBudget& budget) {
  return v.type == scene::VoxelType::F32 ? !budget.quantise_float_to_r16 : budget.integers_as_float;
}
}  // namespace

Result<DevicePlan> plan_device_volume(const gpu::DeviceLimits& lim, const scene::Volume& v, const BrickBudget& budget) {
  DevicePlan p;
  const uint64_t tex = float_texels(v, budget) ? 4 : 2;
  p.texel_bytes = v.voxel_count() * tex;
  uint64_t max_brick = budget.max_brick_bytes ? budget.max_brick_bytes : lim.max_memory_allocation;
  if (max_brick == 0) max_brick = 1ull << 31;
  uint64_t resident = budget.resident_bytes ? budget.resident_bytes : lim.largest_heap / 4 * 3;
  if (resident == 0) resident = 1ull << 31;
  max_brick = std::min(max_brick, resident);
  IFO_TRY(layout, scene::plan_bricks(v.dims, tex, lim.max_image_dimension_3d, max_brick));
  p.layout = layout;
  auto d = layout.dims;
  d[layout.axis] = layout.max_texture_length();
  const uint64_t largest = uint64_t(d[0]) * uint64_t(d[1]) * uint64_t(d[2]) * tex;
  // Every slot holds the largest brick (volume_texture.cpp, make_resident).
  if (largest * layout.pieces() <= resident) {
    p.slots = layout.pieces();
    p.resident_bytes = largest * layout.pieces();
  } else {
    p.streamed = true;
    p.slots = size_t(std::max<uint64_t>(1, resident / largest));
    p.resident_bytes = p.slots * largest;
  }
  return p;
}

Result<VolumeTexture> VolumeTexture::create(gpu::Context& ctx, const scene::Volume& v, const scene::VolumeStats& stats,
                                            const BrickBudget& budget) {
  VolumeTexture t;
  IFO_TRY(plan, plan_device_volume(ctx.limits(), v, budget));
  t.plan_ = plan;
  t.norm_ = normalisation(v, stats);
  const bool quantise = v.type == scene::VoxelType::F32 && budget.quantise_float_to_r16;
  const bool ints_as_float = v.type != scene::VoxelType::F32 && budget.integers_as_float;
  const bool as_float = float_texels(v, budget);
  t.format_ = as_float ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R16_UNORM;
  t.texel_size_ = as_float ? 4 : 2;
  // Texels: uint8 widened to uint16 (R16_UNORM: v * 257 / 65535 = v / 255 exactly), float
  // quantised when asked (to t itself, so the map becomes the identity), others as read.
  ByteBuffer widened;
  if (quantise) {
    widened.resize(v.voxel_count() * 2);
    const auto* src = reinterpret_cast<const float*>(v.data.data());
    auto* dst = reinterpret_cast<uint16_t*>(widened.data());
    for (uint64_t i = 0; i < v.voxel_count(); ++i) {
      const double tt = std::clamp(double(src[i]) * t.norm_.scale + t.norm_.offset, 0.0, 1.0);
      dst[i] = uint16_t(std::lround(tt * 65535.0));
    }
    const double range = stats.max - stats.min;
    spdlog::info("float32 data stored as R16: values quantised to steps of {:.3g} (range / 65535), error "
                 "at most {:.3g} in the data's units ({:.2g} of its range)",
                 range / 65535.0, 0.5 * range / 65535.0, 0.5 / 65535.0);
    t.norm_.scale = 1.0;  // texel (R16_UNORM reads q / 65535) is t
    t.norm_.offset = 0.0;
  } else if (v.type == scene::VoxelType::F32 && std::abs(t.norm_.offset) > 1.0) {
    // Float data far from zero against its range (a density on a large baseline, 1000 + x): the
    // texels are stored already normalised, t = (v - min) / range formed in double, so the
    // shader's texel * scale + offset does not cancel (at an offset of 1e4 ranges it would keep
    // only ~1e-3 of the range, and a tiny-shear difference less).
    widened.resize(v.voxel_count() * 4);
    const auto* src = reinterpret_cast<const float*>(v.data.data());
    auto* dst = reinterpret_cast<float*>(widened.data());
    for (uint64_t i = 0; i < v.voxel_count(); ++i) dst[i] = float(double(src[i]) * t.norm_.scale + t.norm_.offset);
    spdlog::info("float32 data {:.3g} of its ranges from zero: stored normalised to its range on the device",
                 std::abs(t.norm_.offset));
    t.norm_.scale = 1.0;
    t.norm_.offset = 0.0;
  } else if (ints_as_float) {
    // The texel R16_UNORM would read, as a float: the map t = texel * scale + offset stays.
    widened.resize(v.voxel_count() * 4);
    auto* dst = reinterpret_cast<float*>(widened.data());
    for (uint64_t i = 0; i < v.voxel_count(); ++i) dst[i] = float(stored_texel(v, i));
  } else if (v.type == scene::VoxelType::U8) {
    widened.resize(v.voxel_count() * 2);
    const auto* src = reinterpret_cast<const uint8_t*>(v.data.data());
    auto* dst = reinterpret_cast<uint16_t*>(widened.data());
    for (uint64_t i = 0; i < v.voxel_count(); ++i) dst[i] = uint16_t(src[i] * 257u);
  }
  const bool widened_texels = !widened.empty();
  const std::span<const std::byte> texels = widened_texels ? std::span<const std::byte>(widened)
                                                           : std::span<const std::byte>(v.data);
  if (as_float)
    t.ranges_ = value_ranges_f32({reinterpret_cast<const float*>(texels.data()), v.voxel_count()}, v.dims,
                                 t.norm_.scale, t.norm_.offset);
  else
    // (R16_UNORM reads q / 65535: the map t = texel * scale + offset is applied to that)
    t.ranges_ = value_ranges_u16({reinterpret_cast<const uint16_t*>(texels.data()), v.voxel_count()}, v.dims,
                                 t.norm_.scale / 65535.0, t.norm_.offset);
  if (!t.bricked()) {
    gpu::ImageDesc d;
    d.type = VK_IMAGE_TYPE_3D;
    d.format = t.format_;
    d.width = uint32_t(v.dims[0]);
    d.height = uint32_t(v.dims[1]);
    d.depth = uint32_t(v.dims[2]);
    d.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    IFO_TRY(image, gpu::Image::create(ctx, d));
    IFO_TRY_STATUS(image.upload(ctx, texels, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL));
    t.slots_.push_back(std::move(image));
    t.slot_brick_ = {0};
    t.slot_used_ = {0};
    return t;
  }
  const auto& L = t.plan_.layout;
  spdlog::info("volume {}x{}x{}: {} bricks along {} ({} MiB of texels), {}", v.dims[0], v.dims[1], v.dims[2],
               L.pieces(), "xyz"[L.axis], t.plan_.texel_bytes >> 20,
               t.plan_.streamed ? fmt::format("streamed through {} resident slot(s)", t.plan_.slots)
                                : std::string("all resident"));
  t.host_.assign(texels.begin(), texels.end());
  t.slot_brick_.assign(t.plan_.slots, -1);
  t.slot_used_.assign(t.plan_.slots, 0);
  // Resident bricks are uploaded now; streamed slots are created at their first use.
  t.slots_.resize(t.plan_.slots);
  if (!t.plan_.streamed) {
    for (size_t k = 0; k < L.pieces(); ++k) IFO_TRY_STATUS(t.make_resident(ctx, k));
    t.host_.clear();
    t.host_.shrink_to_fit();
    t.staging_ = gpu::Buffer();
  }
  return t;
}

// Brick k's texels into an image of `slot_dims` (at least the brick's): slices beyond the brick
// repeat its last one, which is what clamp-to-edge at the volume's face reads.
void VolumeTexture::fill_brick_texels(size_t k, std::byte* out, const std::array<int64_t, 3>& slot) const {
  const auto& L = plan_.layout;
  const auto td = L.texture_dims(k);
  const int64_t lo = L.texture_lo(k);
  const auto& d = L.dims;
  const uint64_t ts = texel_size_;
  uint64_t o = 0;
  for (int64_t z = 0; z < slot[2]; ++z)
    for (int64_t y = 0; y < slot[1]; ++y) {
      int64_t sy = std::min(y, td[1] - 1), sz = std::min(z, td[2] - 1);
      int64_t sx = 0;
      if (L.axis == 0) sx = lo;
      if (L.axis == 1) sy += lo;
      if (L.axis == 2) sz += lo;
      const uint64_t src = ((uint64_t(sz) * uint64_t(d[1]) + uint64_t(sy)) * uint64_t(d[0]) + uint64_t(sx)) * ts;
      const uint64_t row = uint64_t(td[0]) * ts;
      std::memcpy(out + o, host_.data() + src, row);
      for (int64_t x = td[0]; x < slot[0]; ++x) std::memcpy(out + o + uint64_t(x) * ts, host_.data() + src + row - ts, ts);
      o += uint64_t(slot[0]) * ts;
    }
}

gpu::Image& VolumeTexture::image(size_t k) {
  for (size_t s = 0; s < slot_brick_.size(); ++s)
    if (slot_brick_[s] == int64_t(k)) {
      slot_used_[s] = ++clock_;
      return slots_[s];
    }
  IFO_CHECK(false, "brick {} is not resident", k);
  return slots_[0];
}

int64_t VolumeTexture::slot_length() const { return plan_.layout.max_texture_length(); }

bool VolumeTexture::resident(size_t k) const {
  return std::find(slot_brick_.begin(), slot_brick_.end(), int64_t(k)) != slot_brick_.end();
}

Status VolumeTexture::make_resident(gpu::Context& ctx, size_t k) {
  if (resident(k)) return Ok{};
  IFO_CHECK(!host_.empty(), "brick {} was released from the host", k);
  const size_t s = size_t(std::min_element(slot_used_.begin(), slot_used_.end()) - slot_used_.begin());
  // Every slot is as large as the largest brick, so a slot is allocated once and refilled.
  std::array<int64_t, 3> slot_dims = plan_.layout.dims;
  slot_dims[plan_.layout.axis] = slot_length();
  if (!slots_[s]) {
    gpu::ImageDesc d;
    d.type = VK_IMAGE_TYPE_3D;
    d.format = format_;
    d.width = uint32_t(slot_dims[0]);
    d.height = uint32_t(slot_dims[1]);
    d.depth = uint32_t(slot_dims[2]);
    d.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    IFO_TRY(made, gpu::Image::create(ctx, d));
    slots_[s] = std::move(made);
  }
  // (the slot's old brick is gone from here on, whatever happens next)
  slot_brick_[s] = -1;
  const uint64_t bytes = uint64_t(slot_dims[0]) * uint64_t(slot_dims[1]) * uint64_t(slot_dims[2]) * texel_size_;
  if (!staging_ || staging_.size() < bytes) {
    staging_ = {};
    IFO_TRY(made, gpu::Buffer::create(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true));
    staging_ = std::move(made);
  }
  fill_brick_texels(k, static_cast<std::byte*>(staging_.mapped()), slot_dims);
  if (Status st = slots_[s].upload_from(ctx, staging_, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL); !st.ok()) {
    // (its recorded layout is one the device never reached: the slot is made anew next time)
    slots_[s] = {};
    return st.error();
  }
  slot_brick_[s] = int64_t(k);
  slot_used_[s] = ++clock_;
  ++uploads_;
  return Ok{};
}

}  // namespace interfero::render
