#include <interfero/render/volume_texture.hpp>

#include <interfero/gpu/context.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <type_traits>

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
  std::vector<int64_t> z_cuts;
  if (v.share) z_cuts = {v.share->z0, v.share->z1};
  IFO_TRY(layout, scene::plan_bricks(v.dims, tex, lim.max_image_dimension_3d, max_brick, z_cuts));
  p.layout = layout;
  p.owned_hi = layout.pieces();
  if (v.share) {
    // A split render: this process's slab is a range of whole bricks (maybe none).
    p.split = true;
    p.owned_lo = p.owned_hi = 0;
    for (size_t k = 0; k < layout.pieces(); ++k) {
      if (layout.cuts[k + 1] <= v.share->z0) p.owned_lo = k + 1;
      if (layout.cuts[k + 1] <= v.share->z1) p.owned_hi = k + 1;
    }
    p.owned_hi = std::max(p.owned_lo, p.owned_hi);
  }
  const size_t owned = p.owned_hi - p.owned_lo;
  auto d = layout.dims;
  d[layout.axis] = layout.max_texture_length();
  const uint64_t largest = uint64_t(d[0]) * uint64_t(d[1]) * uint64_t(d[2]) * tex;
  // Every slot holds the largest brick (volume_texture.cpp, make_resident).
  if (largest * owned <= resident) {
    p.slots = owned;
    p.resident_bytes = largest * owned;
  } else {
    p.streamed = true;
    p.slots = size_t(std::max<uint64_t>(1, resident / largest));
    p.resident_bytes = p.slots * largest;
  }
  return p;
}

// How a voxel's value becomes its texel: uint8 widened to uint16 (R16_UNORM: v * 257 / 65535 =
// v / 255 exactly), float quantised when asked (to t itself, so the map becomes the identity) or
// normalised when far from zero, integers as R32F holding what R16 would read; else as read. Applied
// a row at a time, so a bricked volume never has all its texels on the host at once.
TexelMap TexelMap::choose(const scene::Volume& v, const VolumeNormalisation& norm, const BrickBudget& budget) {
  TexelMap m;
  m.source = v.type;
  m.scale = norm.scale;
  m.offset = norm.offset;
  const bool as_float = float_texels(v, budget);
  m.texel_size = as_float ? 4 : 2;
  if (v.type == scene::VoxelType::F32 && budget.quantise_float_to_r16) m.kind = Kind::QuantiseF32;
  // Float data far from zero against its range (a density on a large baseline, 1000 + x): the
  // texels are stored already normalised, t = (v - min) / range formed in double, so the shader's
  // texel * scale + offset does not cancel (at an offset of 1e4 ranges it would keep only ~1e-3 of
  // the range, and a tiny-shear difference less).
  else if (v.type == scene::VoxelType::F32 && std::abs(norm.offset) > 1.0) m.kind = Kind::NormaliseF32;
  else if (v.type != scene::VoxelType::F32 && budget.integers_as_float) m.kind = Kind::IntAsFloat;
  else if (v.type == scene::VoxelType::U8) m.kind = Kind::WidenU8;
  return m;
}

double TexelMap::texel(double v) const {
  switch (kind) {
    case Kind::AsRead: return v;
    case Kind::WidenU8: return v * 257.0;
    case Kind::QuantiseF32: return double(std::lround(std::clamp(v * scale + offset, 0.0, 1.0) * 65535.0));
    case Kind::NormaliseF32: return double(float(v * scale + offset));
    case Kind::IntAsFloat: return scene::stored_texel_value(source, v);
  }
  return v;
}

void TexelMap::convert(const std::byte* src, uint64_t n, std::byte* out) const {
  if (kind == Kind::AsRead) {
    std::memcpy(out, src, n * texel_size);
    return;
  }
  auto each = [&](auto* dst, auto read) {
    for (uint64_t i = 0; i < n; ++i) dst[i] = static_cast<std::remove_reference_t<decltype(dst[0])>>(texel(read(i)));
  };
  auto u8 = [&](uint64_t i) { return double(reinterpret_cast<const uint8_t*>(src)[i]); };
  auto u16 = [&](uint64_t i) { return double(reinterpret_cast<const uint16_t*>(src)[i]); };
  auto f32 = [&](uint64_t i) { return double(reinterpret_cast<const float*>(src)[i]); };
  auto* as_u16 = reinterpret_cast<uint16_t*>(out);
  auto* as_f32 = reinterpret_cast<float*>(out);
  switch (kind) {
    case Kind::WidenU8: each(as_u16, u8); break;
    case Kind::QuantiseF32: each(as_u16, f32); break;
    case Kind::NormaliseF32: each(as_f32, f32); break;
    case Kind::IntAsFloat:
      if (source == scene::VoxelType::U8) each(as_f32, u8);
      else each(as_f32, u16);
      break;
    case Kind::AsRead: break;
  }
}

Result<BrickBudget> host_limited_budget(const BrickBudget& given, const gpu::DeviceLimits& limits, bool cpu_device,
                                        uint64_t host_budget, uint64_t held) {
  if (!cpu_device) return given;
  if (held >= host_budget)
    return input_error(fmt::format("--host-memory {:.0f} MB: the volume alone holds {:.0f} MB in memory, and this CPU "
                                   "device's bricks need host memory beside it",
                                   double(host_budget) / 1e6, double(held) / 1e6));
  BrickBudget b = given;
  const uint64_t left = host_budget - held;
  const uint64_t resident = b.resident_bytes ? b.resident_bytes : limits.largest_heap / 4 * 3;
  const uint64_t brick = b.max_brick_bytes ? b.max_brick_bytes : limits.max_memory_allocation;
  b.resident_bytes = std::min(resident ? resident : left, left / 4 * 3);
  b.max_brick_bytes = std::min(brick ? brick : left, left / 4);
  return b;
}

Result<VolumeTexture> VolumeTexture::create(gpu::Context& ctx, const scene::Volume& v, const scene::VolumeStats& stats,
                                            const BrickBudget& budget, std::shared_ptr<const scene::Volume> owner,
                                            const UploadProgress& progress) {
  IFO_CHECK(!owner || owner.get() == &v, "the volume's owner holds another volume");
  VolumeTexture t;
  IFO_TRY(plan, plan_device_volume(ctx.limits(), v, budget));
  t.plan_ = plan;
  t.norm_ = normalisation(v, stats);
  t.map_ = TexelMap::choose(v, t.norm_, budget);
  const bool as_float = t.map_.texel_size == 4;
  t.format_ = as_float ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R16_UNORM;
  t.texel_size_ = t.map_.texel_size;
  if (t.map_.kind == TexelMap::Kind::QuantiseF32) {
    const double range = stats.max - stats.min;
    spdlog::info("float32 data stored as R16: values quantised to steps of {:.3g} (range / 65535), error "
                 "at most {:.3g} in the data's units ({:.2g} of its range)",
                 range / 65535.0, 0.5 * range / 65535.0, 0.5 / 65535.0);
  } else if (t.map_.kind == TexelMap::Kind::NormaliseF32) {
    spdlog::info("float32 data {:.3g} of its ranges from zero: stored normalised to its range on the device",
                 std::abs(t.norm_.offset));
  }
  if (t.map_.kind == TexelMap::Kind::QuantiseF32 || t.map_.kind == TexelMap::Kind::NormaliseF32) {
    t.norm_.scale = 1.0;  // the texel is t itself (R16_UNORM reads q / 65535)
    t.norm_.offset = 0.0;
  }
  // The empty-space grid from the voxels through the same map (it does not decrease): what the
  // texels would give. (R16_UNORM reads q / 65535: the map t = texel * scale + offset is applied to that.)
  const double tex_scale = as_float ? t.norm_.scale : t.norm_.scale / 65535.0, tex_offset = t.norm_.offset;
  t.ranges_ = value_ranges_voxels(v, [&](double x) {
    return float(std::clamp(t.map_.texel(x) * tex_scale + tex_offset, 0.0, 1.0));
  });
  if (!t.bricked()) {
    IFO_CHECK(!t.plan_.split, "a split render's volume goes by bricks");
    gpu::ImageDesc d;
    d.type = VK_IMAGE_TYPE_3D;
    d.format = t.format_;
    d.width = uint32_t(v.dims[0]);
    d.height = uint32_t(v.dims[1]);
    d.depth = uint32_t(v.dims[2]);
    d.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    IFO_TRY(image, gpu::Image::create(ctx, d));
    const uint64_t slice = uint64_t(v.dims[0]) * uint64_t(v.dims[1]), total = v.voxel_count() * t.texel_size_;
    if (!progress) {
      if (t.map_.kind == TexelMap::Kind::AsRead) {
        IFO_TRY_STATUS(image.upload(ctx, v.voxels(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL));
      } else {
        ByteBuffer texels(v.voxel_count() * t.texel_size_);
        t.map_.convert(v.voxels().data(), v.voxel_count(), texels.data());
        IFO_TRY_STATUS(image.upload(ctx, texels, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL));
      }
    } else {
      // Someone is shown the upload (the viewer's progress bar): slabs of about 16 MiB of texels,
      // each converted and copied, then reported. The texels are the same as one upload's.
      const uint64_t slab = std::max<uint64_t>(1, (uint64_t(16) << 20) / std::max<uint64_t>(1, slice * t.texel_size_));
      const uint64_t vs = scene::voxel_type_size(v.type);
      ByteBuffer texels(t.map_.kind == TexelMap::Kind::AsRead ? 0 : std::min<uint64_t>(uint64_t(v.dims[2]), slab) * slice * t.texel_size_);
      for (uint64_t z0 = 0; z0 < uint64_t(v.dims[2]); z0 += slab) {
        const uint64_t nz = std::min<uint64_t>(slab, uint64_t(v.dims[2]) - z0), n = nz * slice;
        std::span<const std::byte> bytes = v.voxels().subspan(z0 * slice * vs, n * vs);
        if (t.map_.kind != TexelMap::Kind::AsRead) {
          t.map_.convert(bytes.data(), n, texels.data());
          bytes = std::span<const std::byte>(texels.data(), n * t.texel_size_);
        }
        IFO_TRY_STATUS(image.upload_slices(ctx, bytes, uint32_t(z0), uint32_t(nz), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL));
        if (!progress((z0 + nz) * slice * t.texel_size_, total)) return input_error("the upload was cancelled");
      }
    }
    t.slots_.push_back(std::move(image));
    t.slot_brick_ = {0};
    t.slot_used_ = {0};
    return t;
  }
  const auto& L = t.plan_.layout;
  spdlog::info("volume {}x{}x{}: {} bricks along {} ({} MiB of texels){}, {}", v.dims[0], v.dims[1], v.dims[2],
               L.pieces(), "xyz"[L.axis], t.plan_.texel_bytes >> 20,
               t.plan_.split ? fmt::format(", this process's slab bricks {} to {}", t.plan_.owned_lo, t.plan_.owned_hi)
                             : std::string(),
               t.plan_.streamed ? fmt::format("streamed through {} resident slot(s)", t.plan_.slots)
                                : std::string("all resident"));
  // Bricks read the voxels through the map as they are uploaded: resident ones now, streamed ones
  // whenever a pass needs them, so a streamed texture keeps the volume (the caller's, shared when it
  // gives its owner; else a copy of the voxels).
  if (t.plan_.streamed && !owner) {
    owner = std::make_shared<const scene::Volume>(v);
    t.own_bytes_ = owner->data.size();
  }
  // (resident bricks read the caller's volume during this call only)
  t.source_ = owner ? std::move(owner) : std::shared_ptr<const scene::Volume>(&v, [](const scene::Volume*) {});
  t.slot_brick_.assign(t.plan_.slots, -1);
  t.slot_used_.assign(t.plan_.slots, 0);
  t.slots_.resize(t.plan_.slots);
  if (!t.plan_.streamed) {
    for (size_t k = t.plan_.owned_lo; k < t.plan_.owned_hi; ++k) {
      IFO_TRY_STATUS(t.make_resident(ctx, k));
      // (bytes: this process's share of the texels, a brick's worth at a time)
      const uint64_t n = t.plan_.owned_hi - t.plan_.owned_lo, share = t.plan_.texel_bytes / std::max<uint64_t>(1, L.pieces()) * n;
      if (progress && !progress(share * (k + 1 - t.plan_.owned_lo) / n, share)) return input_error("the upload was cancelled");
    }
    t.source_.reset();
    t.staging_ = gpu::Buffer();
  }
  return t;
}

// Brick k's texels into an image of `slot_dims` (at least the brick's), converted from the source's
// voxels a row at a time: slices beyond the brick repeat its last one, which is what clamp-to-edge
// at the volume's face reads.
void VolumeTexture::fill_brick_texels(size_t k, std::byte* out, const std::array<int64_t, 3>& slot) const {
  const auto& L = plan_.layout;
  const auto td = L.texture_dims(k);
  const int64_t lo = L.texture_lo(k);
  const auto& d = L.dims;
  const uint64_t ts = texel_size_, vs = scene::voxel_type_size(source_->type);
  const std::byte* voxels = source_->voxels().data();
  uint64_t o = 0;
  for (int64_t z = 0; z < slot[2]; ++z)
    for (int64_t y = 0; y < slot[1]; ++y) {
      int64_t sy = std::min(y, td[1] - 1), sz = std::min(z, td[2] - 1);
      int64_t sx = 0;
      if (L.axis == 0) sx = lo;
      if (L.axis == 1) sy += lo;
      if (L.axis == 2) sz += lo;
      const uint64_t src = (uint64_t(sz) * uint64_t(d[1]) + uint64_t(sy)) * uint64_t(d[0]) + uint64_t(sx);
      map_.convert(voxels + src * vs, uint64_t(td[0]), out + o);
      // (a mapped volume lets each slice it read go: a brick's slices are read once an upload)
      if (y + 1 == slot[1] && z < td[2]) source_->release_voxels(uint64_t(sz) * uint64_t(d[1]) * uint64_t(d[0]), uint64_t(d[1]) * uint64_t(d[0]));
      const std::byte* last = out + o + (uint64_t(td[0]) - 1) * ts;
      for (int64_t x = td[0]; x < slot[0]; ++x) std::memcpy(out + o + uint64_t(x) * ts, last, ts);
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

Result<gpu::Image*> VolumeTexture::placeholder(gpu::Context& ctx) {
  if (!placeholder_) {
    gpu::ImageDesc d;
    d.type = VK_IMAGE_TYPE_3D;
    d.format = format_;
    d.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    IFO_TRY(made, gpu::Image::create(ctx, d));
    const std::vector<std::byte> zero(texel_size_);
    IFO_TRY_STATUS(made.upload(ctx, zero, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL));
    placeholder_ = std::move(made);
  }
  return &placeholder_;
}

int64_t VolumeTexture::slot_length() const { return plan_.layout.max_texture_length(); }

bool VolumeTexture::resident(size_t k) const {
  return std::find(slot_brick_.begin(), slot_brick_.end(), int64_t(k)) != slot_brick_.end();
}

Status VolumeTexture::make_resident(gpu::Context& ctx, size_t k) {
  if (resident(k)) return Ok{};
  IFO_CHECK(owned(k), "brick {} belongs to another process's slab", k);
  IFO_CHECK(source_, "brick {} was released from the host", k);
  // An empty slot first; else the most recently used one. A frame sweeps the bricks in the same
  // order as the one before (or its reverse), so least-recently-used would evict every brick just
  // before it is needed again (5 bricks through 3 slots: 5 uploads a frame); evicting the newest
  // keeps the sweep's first slots - 1 bricks resident across frames.
  size_t s = 0;
  const auto empty = std::find(slot_brick_.begin(), slot_brick_.end(), int64_t(-1));
  if (empty != slot_brick_.end()) s = size_t(empty - slot_brick_.begin());
  else s = size_t(std::max_element(slot_used_.begin(), slot_used_.end()) - slot_used_.begin());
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
