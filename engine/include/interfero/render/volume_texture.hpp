#pragma once
// A volume on the device: one 3D image, or bricks (scene/brick_layout.hpp) when it exceeds the
// device's 3D image side, its largest allocation or the brick budget; plus the affine map from
// texel values to the normalised data value t = (v - lo)/(hi - lo) that the transfer function and
// index map read. uint8 and uint16 data go to R16_UNORM (lossless, and on lavapipe as fast as R8
// while R8's filter rounds to 8 bits: docs/numerics.md); float data to R32_SFLOAT.
//
// Bricks stay resident while they fit the resident budget (3/4 of the device's largest heap by
// default); beyond it they are streamed: a brick is converted from the volume's voxels and uploaded
// into one of the resident slots when a pass needs it (the renderer submits its work first). No
// texel copy of the whole volume is made on the host when it is bricked.

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <interfero/gpu/context.hpp>
#include <interfero/gpu/resources.hpp>
#include <interfero/render/occupancy.hpp>
#include <interfero/scene/brick_layout.hpp>
#include <interfero/scene/texels.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::render {

// (the texel values and their normalisation are the scene's: CPU code computes them too)
using scene::VolumeNormalisation;
using scene::normalisation;
using scene::stored_texel;

struct BrickBudget {
  uint64_t max_brick_bytes = 0;  // largest image; 0: the device's largest allocation
  uint64_t resident_bytes = 0;   // all images together; 0: 3/4 of the device's largest heap
  // Float data as R16_UNORM, quantised over the data range (the error, half a step of range/65535,
  // is logged; ui/include/interfero/app/storage_choice.hpp decides when a scene can take it). Halves the
  // bytes (on lavapipe R16 filtering measured about 17 % slower: docs/numerics.md, "Storage").
  bool quantise_float_to_r16 = false;
  // Integer data as R32F holding the very texel values R16_UNORM would read (q / 65535, or
  // q * 257 / 65535 for uint8), so every result is the same up to the filter's float arithmetic:
  // twice the bytes, and on lavapipe 12-20 % faster to filter (docs/numerics.md, "Storage").
  bool integers_as_float = false;
};

// The bricks' budget under a host budget (--host-memory) on a CPU device, whose bricks' slots and
// upload buffer are host memory beside the `held` bytes the volume keeps in memory: three quarters
// of what is left for the resident slots, a quarter for the largest brick (the upload buffer holds
// one), each also within what `given` asks (0: the device's defaults from `limits`). On another
// device, `given` as it is. An input error when the volume alone takes the host budget.
Result<BrickBudget> host_limited_budget(const BrickBudget& given, const gpu::DeviceLimits& limits, bool cpu_device,
                                        uint64_t host_budget, uint64_t held);

// What a volume will take on a device, before anything is allocated (for `info`).
struct DevicePlan {
  scene::BrickLayout layout;
  uint64_t texel_bytes = 0;     // the whole volume as texels
  uint64_t resident_bytes = 0;  // what stays on the device
  bool streamed = false;
  size_t slots = 0;             // resident brick images
  // A split render (scene::Volume::share): bricks [owned_lo, owned_hi) are this process's slab,
  // the only ones it uploads and casts. Otherwise every brick.
  bool split = false;
  size_t owned_lo = 0, owned_hi = 0;
};
Result<DevicePlan> plan_device_volume(const gpu::DeviceLimits& limits, const scene::Volume& v, const BrickBudget& budget);

// How a voxel's value becomes the texel the device stores (volume_texture.cpp says which when).
struct TexelMap {
  enum class Kind { AsRead, WidenU8, QuantiseF32, NormaliseF32, IntAsFloat };
  Kind kind = Kind::AsRead;
  scene::VoxelType source = scene::VoxelType::F32;
  double scale = 1, offset = 0;  // the data's normalisation (QuantiseF32, NormaliseF32 apply it)
  uint32_t texel_size = 4;       // bytes: 2 for R16_UNORM, 4 for R32F
  static TexelMap choose(const scene::Volume& v, const VolumeNormalisation& norm, const BrickBudget& budget);
  // A voxel value's texel: the R16 integer or the R32F value. Does not decrease with v.
  double texel(double v) const;
  // `n` voxels of the source type at `src` into texels at `out`.
  void convert(const std::byte* src, uint64_t n, std::byte* out) const;
};

// Called as a volume's texels reach the device (bytes of texels done, of the total); false stops the upload (the
// texture is then not made: "the upload was cancelled").
using UploadProgress = std::function<bool(uint64_t done, uint64_t total)>;

class VolumeTexture {
 public:
  // A streamed volume's bricks are read from `v` whenever they are uploaded: with `owner` (which
  // holds `v`) the texture shares it, else it keeps a copy of the voxels (own_bytes()).
  static Result<VolumeTexture> create(gpu::Context& ctx, const scene::Volume& v, const scene::VolumeStats& stats,
                                      const BrickBudget& budget = {}, std::shared_ptr<const scene::Volume> owner = {},
                                      const UploadProgress& progress = {});
  // Host bytes the texture holds of its own (a streamed volume's copy; 0 when it shares the caller's).
  uint64_t own_bytes() const { return own_bytes_; }
  const VolumeNormalisation& norm() const { return norm_; }
  const DevicePlan& plan() const { return plan_; }
  // (a split render's volume always goes by bricks: even one brick is a slab of the whole)
  bool bricked() const { return plan_.layout.pieces() > 1 || plan_.split; }
  bool owned(size_t k) const { return k >= plan_.owned_lo && k < plan_.owned_hi; }
  // A 1x1x1 image of the volume's format, for a dispatch that samples nothing (a split render's
  // last pass, on a process whose slab holds no brick).
  Result<gpu::Image*> placeholder(gpu::Context& ctx);
  size_t bricks() const { return plan_.layout.pieces(); }
  // The single image (not bricked), or brick k's image when it is resident.
  gpu::Image& image(size_t k = 0);
  bool resident(size_t k) const;
  // Voxels along the cut axis of every brick image (the largest brick's; smaller bricks repeat
  // their last slice beyond their end).
  int64_t slot_length() const;
  // Uploads brick k into a slot (an empty one, else the most recently used: volume_texture.cpp says
  // why). Submits and waits: the caller must have
  // submitted every command that still reads the slot. On an error the slot holds no brick.
  Status make_resident(gpu::Context& ctx, size_t k);
  uint64_t uploads() const { return uploads_; }
  // The empty-space grid's value ranges (cells of the brick layout).
  const ValueRangeGrid& ranges() const { return ranges_; }

 private:
  VolumeNormalisation norm_;
  DevicePlan plan_;
  ValueRangeGrid ranges_;
  std::vector<gpu::Image> slots_;
  gpu::Image placeholder_;
  std::vector<int64_t> slot_brick_;   // the brick each slot holds, -1 none
  std::vector<uint64_t> slot_used_;   // last use (the eviction order)
  uint64_t clock_ = 0, uploads_ = 0;
  std::shared_ptr<const scene::Volume> source_;  // streamed: where bricks are read from
  uint64_t own_bytes_ = 0;
  TexelMap map_;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  uint32_t texel_size_ = 0;
  gpu::Buffer staging_;               // streamed: one brick's texels, kept (a fresh 1 GB buffer a
                                      // brick cost seconds of page faults a frame)
  void fill_brick_texels(size_t k, std::byte* out, const std::array<int64_t, 3>& slot_dims) const;
};

}  // namespace interfero::render
