#pragma once
// What a renderer has done so far, for the benchmark and the tests (Renderer::counters): counts and
// times summed over every frame since it was made. Not part of drawing a frame.
#include <cstdint>

namespace interfero::render {

struct RenderCounters {
  uint64_t brick_uploads = 0;  // bricks made resident (a streamed volume's uploads)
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
