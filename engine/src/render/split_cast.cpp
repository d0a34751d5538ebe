// A split render's ray cast, after each process has cast its own slab's bricks into partial states:
// the states come back to the host, reduce over the processes in each ray's order through the slabs
// (split_reduce.hpp), go back to the images, and one dispatch turns them into the stored values
// (ray_loop.glsl: brick_sweep.w, the store-only pass).
#include "renderer_impl.hpp"

#include <chrono>
#include <ctime>

namespace interfero::render {

Status Renderer::Impl::reduce_split(const Status& recorded, const RayParamsGpu& p, const std::vector<std::pair<std::string, VkFormat>>& named,
                                    std::vector<PartialChannel> partials, const std::array<glm::dvec3, 3>& dirs,
                                    const std::array<int, 4>& rect, const std::array<int, 4>& region, int W, int H,
                                    const Dispatch& dispatch) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  // Processor time as well: the work, whatever else shares the machine's cores (the benchmark's model).
  auto cpu_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
  };
  const auto t0 = Clock::now();
  const double c0 = cpu_ms();
  Status cast = recorded.ok() ? flush() : recorded;
  const auto t_cast = Clock::now();
  split_times.cast_cpu += cpu_ms() - c0;
  // (core/collective.hpp: a process's own failure reaches the others here, not as a hang)
  IFO_TRY_STATUS(processes->agree(cast));
  const auto t1 = Clock::now();
  split_times.cast += ms(t0, t_cast);
  split_times.wait += ms(t_cast, t1);
  std::vector<std::vector<float>> texels(named.size());
  for (size_t i = 0; i < named.size(); ++i) {
    gpu::Image& img = image(named[i].first, named[i].second, W, H);
    texels[i].resize(size_t(W) * size_t(H) * partials[i].texel_floats);
    IFO_TRY_STATUS(img.readback(ctx, std::as_writable_bytes(std::span(texels[i]))));
    partials[i].texels = &texels[i];
  }
  // Each pixel's direction along the cut axis, as the ray loop decides its sweep (ray.dir there is
  // the normalised d + (i + 1/2) d_dx + (j + 1/2) d_dy: the same sign).
  const int axis = volume->plan().layout.axis;
  std::vector<int8_t> dir;
  dir.reserve(size_t(std::max(0, rect[2] - rect[0])) * size_t(std::max(0, rect[3] - rect[1])));
  for (int y = rect[1]; y < rect[3]; ++y)
    for (int x = rect[0]; x < rect[2]; ++x) {
      const double d = dirs[0][axis] + (x + 0.5) * dirs[1][axis] + (y + 0.5) * dirs[2][axis];
      dir.push_back(d >= 0.0 ? int8_t(1) : int8_t(-1));
    }
  const auto t2 = Clock::now();
  const double c2 = cpu_ms();
  bytes_sent += reduce_partial_states(*processes, partials, W, rect, dir, p.norm[2]);
  const auto t3 = Clock::now();
  split_times.reduce_cpu += cpu_ms() - c2;
  for (size_t i = 0; i < named.size(); ++i) {
    gpu::Image& img = image(named[i].first, named[i].second, W, H);
    IFO_TRY_STATUS(img.upload(ctx, std::as_bytes(std::span(texels[i])), VK_IMAGE_LAYOUT_GENERAL));
  }
  split_times.exchange += ms(t1, t2) + ms(t3, Clock::now());
  split_times.reduce += ms(t2, t3);
  // The store-only pass samples nothing; it binds a brick of this slab, or a placeholder when the
  // slab holds none.
  VkImageView view = VK_NULL_HANDLE;
  for (size_t k = volume->plan().owned_lo; k < volume->plan().owned_hi && !view; ++k)
    if (volume->resident(k)) view = volume->image(k).view();
  if (!view) {
    IFO_TRY(ph, volume->placeholder(ctx));
    view = ph->view();
  }
  RayParamsGpu q = p;
  q.brick_sweep[0] = 0.0f;
  q.brick_sweep[1] = 1.0f;
  q.brick_sweep[2] = 0.0f;
  q.brick_sweep[3] = 1.0f;
  for (int i = 0; i < 4; ++i) q.region[i] = region[i];
  return dispatch(q, region, view);
}

}  // namespace interfero::render
