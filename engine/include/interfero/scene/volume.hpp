#pragma once
// The engine's one in-memory volume. Geometry convention: voxel (i,j,k) covers
// [i,i+1)x[j,j+1)x[k,k+1) in index units, its centre at (i+1/2, j+1/2, k+1/2); the box runs along
// the voxels' outer faces, so a one-slice volume is one voxel thick. World (length) coordinates are
// index coordinates times the spacing, the box starting at 0.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/byte_buffer.hpp>
#include <interfero/core/collective.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/core/error.hpp>

namespace interfero::scene {

enum class VoxelType { U8, U16, F32 };

const char* voxel_type_name(VoxelType t);
size_t voxel_type_size(VoxelType t);

struct VolumeStats {
  double min = 0, max = 0, mean = 0, std = 0;
  uint64_t nonfinite = 0;  // NaN or Inf voxels (F32 only)
};

struct Volume {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1, 1, 1};  // length units per voxel along x, y, z
  std::string unit = "voxel";              // the length unit of spacing, OPD and wavelength
  std::array<double, 3> origin{0, 0, 0};   // informational; rendering puts the box at 0
  VoxelType type = VoxelType::F32;
  ByteBuffer data;  // x fastest, then y, then z; native endianness (huge pages: core/byte_buffer.hpp)
  // Or the voxels in place in a mapped file (a reader leaves `data` empty then): a volume read
  // without a copy, larger than memory if need be (core/mapped_file.hpp).
  std::shared_ptr<const MappedFile> mapped;
  size_t mapped_offset = 0;
  // A render split over processes (core/collective.hpp): the slices [z0, z1) this process owns.
  // The whole-volume passes (statistics, the medium, the empty-space grid) read only these (and a
  // slice either side where a cell's footprint reaches) and reduce over the processes, so that each
  // gets the whole volume's numbers; the other voxels are never read (a mapped file's pages there
  // are never touched). None: one process owns everything.
  struct Share {
    int64_t z0 = 0, z1 = 0;
    const Collective* processes = nullptr;
  };
  std::optional<Share> share;
  // The owned voxels as [first, first + count) in the x-fastest order.
  std::pair<uint64_t, uint64_t> owned_voxels() const {
    if (!share) return {0, voxel_count()};
    const uint64_t slice = uint64_t(dims[0]) * uint64_t(dims[1]);
    return {uint64_t(share->z0) * slice, uint64_t(share->z1 - share->z0) * slice};
  }

  // After a pass over voxels [first, first + count) that will not come back to them soon: a mapped
  // volume lets their pages go from memory (the file still has them); nothing otherwise. Passes over
  // the whole volume call it behind themselves, so a mapped volume larger than memory is walked
  // with a bounded footprint.
  void release_voxels(uint64_t first, uint64_t count) const {
    if (mapped) mapped->release(mapped_offset + first * voxel_type_size(type), count * voxel_type_size(type));
  }
  // A pass's helper for release_voxels: `upto(i)` says voxels before i are done with, and lets them
  // go 16 Mi voxels at a time (and the rest at the end of the owned voxels).
  class Releaser {
   public:
    explicit Releaser(const Volume& v, uint64_t first = 0) : v_(v), done_(first) {}
    void upto(uint64_t i) {
      if (v_.mapped && i > done_ && (i - done_ >= (uint64_t(1) << 24) || i == v_.owned_voxels().first + v_.owned_voxels().second)) {
        v_.release_voxels(done_, i - done_);
        done_ = i;
      }
    }

   private:
    const Volume& v_;
    uint64_t done_;
  };
  // The voxels, wherever they are: what every reader of them reads.
  std::span<const std::byte> voxels() const {
    return mapped ? mapped->bytes().subspan(mapped_offset, size_t(voxel_count() * voxel_type_size(type))) : std::span<const std::byte>(data);
  }

  uint64_t voxel_count() const { return uint64_t(dims[0]) * uint64_t(dims[1]) * uint64_t(dims[2]); }
  double value(uint64_t index) const;
  std::array<double, 3> extent() const {
    return {dims[0] * spacing[0], dims[1] * spacing[1], dims[2] * spacing[2]};
  }
  double min_spacing() const;
};

Volume make_volume(std::array<int64_t, 3> dims, VoxelType type);

VolumeStats compute_stats(const Volume& v);

// Counts of the normalised value t = (v - min)/(max - min) in `bins` equal bins over [0, 1] (what the
// transfer-function editor draws behind its curve). Every voxel when there are at most
// `max_samples`, else an even stride through them (the shape, not exact counts, is the purpose);
// non-finite voxels are left out. A constant volume puts everything in bin 0.
std::vector<uint64_t> value_histogram(const Volume& v, const VolumeStats& s, int bins, uint64_t max_samples = 1u << 22);

enum class NonFinitePolicy { Error, Zero };

// The spacings a volume may have, in its own length unit: within them every length the device
// computes from them (the box, dims x spacing up to 1e6 x 1e9 = 1e15, its square, a ray's step and
// its reciprocal) stays far inside float's 1e-38 .. 3e38; outside them a render goes non-finite
// and gives an empty image (a sidecar's spacing of 1e38 did, with exit 0).
constexpr double kMinSpacing = 1e-9, kMaxSpacing = 1e9;
// Every axis's spacing positive, finite and within [kMinSpacing, kMaxSpacing], or an input error
// naming `what` (the file), the axis, the value and the range. Every volume a session renders is
// checked where it enters (from any reader, a numpy array or a phantom), before anything reads
// its voxels.
Status check_spacing(const Volume& v, const std::string& what);

// Volume sanity, decided once for every mode: empty/zero-sized volumes and non-positive or
// non-finite spacing are errors; NaN/Inf voxels are an error naming their count unless the policy
// replaces them by 0 (with a warning); a constant volume renders (normalised value 0) with a warning.
// Returns the statistics of the (possibly repaired) data.
Result<VolumeStats> sanitize_volume(Volume& v, NonFinitePolicy policy, const std::string& what);

}  // namespace interfero::scene
