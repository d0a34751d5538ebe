#include <interfero/render/volume_texture.hpp>

#include <interfero/gpu/context.hpp>

#include <cstring>

namespace interfero::render {

VkFormat storage_format(scene::VoxelType t) {
  return t == scene::VoxelType::F32 ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R16_UNORM;
}

double stored_texel(const scene::Volume& v, uint64_t i) {
  switch (v.type) {
    case scene::VoxelType::U8: return double(float(v.value(i) * 257.0 / 65535.0));
    case scene::VoxelType::U16: return double(float(v.value(i) / 65535.0));
    case scene::VoxelType::F32: return v.value(i);
  }
  return 0;
}

VolumeNormalisation normalisation(const scene::Volume& v, const scene::VolumeStats& s) {
  VolumeNormalisation n;
  const double range = s.max - s.min;
  if (!(range > 0)) return n;  // constant volume: t = 0 everywhere
  const double texel_unit = v.type == scene::VoxelType::U8 ? 255.0 : v.type == scene::VoxelType::U16 ? 65535.0 : 1.0;
  n.scale = texel_unit / range;
  n.offset = -s.min / range;
  return n;
}

Result<VolumeTexture> VolumeTexture::create(gpu::Context& ctx, const scene::Volume& v, const scene::VolumeStats& stats) {
  const uint32_t lim = ctx.limits().max_image_dimension_3d;
  for (int a = 0; a < 3; ++a)
    if (uint64_t(v.dims[a]) > lim)
      return input_error(fmt::format("the volume is {} voxels along {}, beyond this device's 3D image limit of {}; "
                                     "bricked volumes are not supported yet",
                                     v.dims[a], "xyz"[a], lim));
  const uint64_t bytes = v.voxel_count() * (v.type == scene::VoxelType::F32 ? 4 : 2);
  if (bytes > ctx.limits().max_memory_allocation && ctx.limits().max_memory_allocation > 0)
    return input_error(fmt::format("the volume needs {} MiB on the device, beyond its largest allocation of {} MiB; "
                                   "bricked volumes are not supported yet",
                                   bytes >> 20, ctx.limits().max_memory_allocation >> 20));
  VolumeTexture t;
  t.norm_ = normalisation(v, stats);
  gpu::ImageDesc d;
  d.type = VK_IMAGE_TYPE_3D;
  d.format = storage_format(v.type);
  d.width = uint32_t(v.dims[0]);
  d.height = uint32_t(v.dims[1]);
  d.depth = uint32_t(v.dims[2]);
  d.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  t.image_ = gpu::Image::create(ctx, d);
  if (v.type == scene::VoxelType::U8) {
    std::vector<uint16_t> wide(v.voxel_count());
    const auto* src = reinterpret_cast<const uint8_t*>(v.data.data());
    for (uint64_t i = 0; i < wide.size(); ++i) wide[i] = uint16_t(src[i] * 257u);
    t.image_.upload(ctx, std::as_bytes(std::span(wide)), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  } else {
    t.image_.upload(ctx, v.data, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  }
  return t;
}

}  // namespace interfero::render
