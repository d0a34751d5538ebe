#pragma once
// A render split over processes (core/collective.hpp): each process ray-casts only the bricks of its
// own slab into partial channel states, and those combine over the processes, per pixel in the
// ray's order through the slabs, by each channel's declared operator (IfoCombine). What the engine
// keeps of the combine rules lives here, apart from the device code, so it is tested on the CPU
// (tests/test_split_reduce.cpp).
//
// A pixel's record: its direction along the cut axis (+1: slabs of increasing z, lower ranks first;
// -1: higher ranks first), then each channel's state as doubles:
//   SUM with IFO_CHANNEL_COMPENSATED_OUTPUT  one double, the sum (the state's s - c, exact in double)
//   SUM                                     state_size doubles
//   OVER                                    4: premultiplied (rgb a); a front that reached the
//                                           termination alpha hides what is behind it, as the single
//                                           process stops compositing there
//   MAX, MIN                                state_size doubles
//
// Against one process, SUM, MAX and MIN agree to rounding (the sums are added in another order,
// in double); OVER agrees to rounding when no ray reaches the termination alpha inside a slab
// behind another, and otherwise to within 1 - the termination alpha (a slab behind composites the
// samples the single process would have stopped before: each weighted by at most that).
#include <array>
#include <cstdint>
#include <vector>

#include <interfero/core/collective.hpp>
#include <interfero/plugin/mode_abi.h>

namespace interfero::render {

struct PartialChannel {
  uint32_t combine = IFO_COMBINE_SUM;
  uint32_t state_size = 1;
  bool compensated = false;
  uint32_t texel_floats = 1;   // the image's floats a texel: 1 (R32F) or 4 (RGBA32F)
  std::vector<float>* texels;  // the whole image, rows going down; the reduced states written back
};

// Doubles a pixel's record takes (its direction included).
size_t partial_record_size(const std::vector<PartialChannel>& channels);
// op(lower, higher) of Collective::reduce_ordered for these channels' records.
void combine_partial_records(const std::vector<PartialChannel>& channels, float termination_alpha, const double* lower,
                             double* higher, size_t n);
// Packs the states over `rect` ([x0, x1) x [y0, y1) of a `width`-wide image; `dir` one sign a
// rect pixel, rows going down), reduces them over the processes and writes the result back (on rank
// 0; the other ranks' states are left unspecified). Returns the bytes this process sent.
uint64_t reduce_partial_states(const Collective& processes, std::vector<PartialChannel>& channels, int width,
                               const std::array<int, 4>& rect, const std::vector<int8_t>& dir, float termination_alpha);

}  // namespace interfero::render
