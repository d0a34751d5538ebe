#pragma once
// What a renderer has done so far, for the benchmark and the tests (Renderer::counters): counts and
// times summed over every frame since it was made. Not part of drawing a frame.
#include <cstdint>

namespace interfero::render {

struct RenderCounters {
  uint64_t brick_uploads = 0;  // bricks made resident (a streamed volume's uploads)
  // The last frame's pipeline barriers (gpu::barriers_recorded): the frame graph's, between passes
  // that share a resource, and the passes' own (a brick after a brick, clears, layout transitions).
  uint64_t barriers_last_frame = 0;
  uint64_t compute_barriers_last_frame = 0;  // of them the compute-to-what-follows ones
  uint64_t dispatches_last_frame = 0;
  // A split render (scene::Volume::share): the bytes this process has sent reducing its partial
  // states (render/split_reduce.hpp).
  uint64_t bytes_sent = 0;
  // And where a split render's time went, milliseconds (the benchmark's model).
  struct SplitTimes {
    double cast = 0;      // this process's own bricks' dispatches, run
    double wait = 0;      // then waiting for the slowest process's
    double exchange = 0;  // the states to the host and back (readback, upload)
    double reduce = 0;    // packing, the reduction over the processes, unpacking
    // The processor time (all of the process's threads) of the cast and of the reduction: their
    // work, however many processes share the cores.
    double cast_cpu = 0, reduce_cpu = 0;
  };
  SplitTimes split;
};

}  // namespace interfero::render
