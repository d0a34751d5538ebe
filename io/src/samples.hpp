#pragma once
// Decoding stored samples into the engine's voxel types, shared by every reader: 8- and 16-bit
// unsigned data stay as they are (the device stores them losslessly as R16); everything else, and
// any data with a rescale (slope/intercept), becomes float32. Private to io/.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include <interfero/scene/volume.hpp>

namespace interfero::io::detail {

enum class Sample { U8, I8, U16, I16, U32, I32, U64, I64, F32, F64 };

inline int sample_bytes(Sample s) {
  switch (s) {
    case Sample::U8: case Sample::I8: return 1;
    case Sample::U16: case Sample::I16: return 2;
    case Sample::U32: case Sample::I32: case Sample::F32: return 4;
    case Sample::U64: case Sample::I64: case Sample::F64: return 8;
  }
  return 1;
}

// value = stored * slope + intercept (identity: 1, 0).
struct Rescale {
  double slope = 1, intercept = 0;
  bool identity() const { return slope == 1.0 && intercept == 0.0; }
};

inline scene::VoxelType voxel_type_for(Sample s, const Rescale& r) {
  if (r.identity() && s == Sample::U8) return scene::VoxelType::U8;
  if (r.identity() && s == Sample::U16) return scene::VoxelType::U16;
  return scene::VoxelType::F32;
}

// Stored as the engine keeps it (uint8, uint16 or float32, native order, no rescale): one copy, or
// none from a mapped file.
inline bool lies_as_kept(Sample s, bool swap, const Rescale& r) {
  return !swap && r.identity() && (s == Sample::U8 || s == Sample::U16 || s == Sample::F32);
}
// ... and at `offset` in a mapped file usable in place: a voxel at a multiple of its size (the
// mapping starts on a page; a misaligned load is undefined behaviour).
inline bool usable_in_place(Sample s, bool swap, const Rescale& r, uint64_t offset) {
  return lies_as_kept(s, swap, r) && offset % uint64_t(sample_bytes(s)) == 0;
}

// Decodes `count` samples from `src` to `out`, voxels of `type` (which must be voxel_type_for(s, r)).
inline void decode_samples_to(std::byte* out_bytes, scene::VoxelType type, const std::byte* src, uint64_t count, Sample s,
                              bool swap, const Rescale& r) {
  const int n = sample_bytes(s);
  if (lies_as_kept(s, swap, r)) {
    std::memcpy(out_bytes, src, count * uint64_t(n));
    return;
  }
  auto load = [&](uint64_t i, void* out) {
    std::byte tmp[8];
    std::memcpy(tmp, src + i * uint64_t(n), size_t(n));
    if (swap) std::reverse(tmp, tmp + n);
    std::memcpy(out, tmp, size_t(n));
  };
  if (type != scene::VoxelType::F32) {
    for (uint64_t i = 0; i < count; ++i) load(i, out_bytes + i * uint64_t(n));
    return;
  }
  auto* out = reinterpret_cast<float*>(out_bytes);
  for (uint64_t i = 0; i < count; ++i) {
    double val = 0;
    switch (s) {
      case Sample::U8: { uint8_t x; load(i, &x); val = x; break; }
      case Sample::I8: { int8_t x; load(i, &x); val = x; break; }
      case Sample::U16: { uint16_t x; load(i, &x); val = x; break; }
      case Sample::I16: { int16_t x; load(i, &x); val = x; break; }
      case Sample::U32: { uint32_t x; load(i, &x); val = x; break; }
      case Sample::I32: { int32_t x; load(i, &x); val = x; break; }
      case Sample::U64: { uint64_t x; load(i, &x); val = double(x); break; }
      case Sample::I64: { int64_t x; load(i, &x); val = double(x); break; }
      case Sample::F32: { float x; load(i, &x); val = x; break; }
      case Sample::F64: { double x; load(i, &x); val = x; break; }
    }
    out[i] = float(val * r.slope + r.intercept);
  }
}

// The same into voxels [first, first + count) of `v`, whose data is already sized.
inline void decode_samples(scene::Volume& v, uint64_t first, const std::byte* src, uint64_t count, Sample s, bool swap,
                           const Rescale& r) {
  decode_samples_to(v.data.data() + first * scene::voxel_type_size(v.type), v.type, src, count, s, swap, r);
}

}  // namespace interfero::io::detail
