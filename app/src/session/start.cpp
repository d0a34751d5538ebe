// start_session: the device, the renderer with its budgets, the medium's defaults, the volume
// uploaded, the scene's modes and lenses added, the camera framed.
#include <interfero/app/session.hpp>

#include "session_internal.hpp"

#include <interfero/app/framing.hpp>
#include <interfero/app/medium.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/render/plan_host.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>

namespace interfero::app {

namespace {

// The bricks' budgets: --device-mb and --brick-mb, then the host's (--host-memory): on a CPU device
// (`cpu`) the bricks' slots and their upload buffer are host memory too, beside what the volume
// holds in memory (a mapped volume: nothing of its own).
Result<render::BrickBudget> device_budget(const Session& s, const RenderOptions& r, bool cpu) {
  render::BrickBudget budget;
  if (r.device_mb) {
    if (!(*r.device_mb >= 0.001 && *r.device_mb <= 1e8))
      return input_error(fmt::format("--device-mb {}: expected a size in MB from 0.001 to 1e8", *r.device_mb));
    budget.resident_bytes = uint64_t(*r.device_mb * 1e6);
  }
  if (r.brick_mb) {
    if (!(*r.brick_mb >= 0.001 && *r.brick_mb <= 1e7))
      return input_error(fmt::format("--brick-mb {}: expected a size in MB from 0.001 to 1e7", *r.brick_mb));
    budget.max_brick_bytes = uint64_t(*r.brick_mb * 1e6);
  }
  IFO_TRY(host_budget, host_budget_bytes(r));
  const uint64_t held = s.volume->data.size();
  if (held > host_budget)
    spdlog::warn("{}: the volume holds {:.0f} MB in memory, over --host-memory {:.0f} MB (DICOM, MetaImage, gzip MRC "
                 "and folders of TIFF slices are read whole; the other formats are mapped or decoded into the decode "
                 "cache)",
                 s.volume_label, double(held) / 1e6, double(host_budget) / 1e6);
  IFO_TRY(limited, render::host_limited_budget(budget, s.ctx->limits(), cpu, host_budget, held));
  budget = limited;
  if (cpu)
    spdlog::debug("host memory: {:.0f} MB, of which the volume holds {:.0f} MB; this CPU device's bricks get {:.0f} MB "
                  "of resident slots, bricks of at most {:.0f} MB",
                  double(host_budget) / 1e6, double(held) / 1e6, double(budget.resident_bytes) / 1e6,
                  double(budget.max_brick_bytes) / 1e6);
  return budget;
}

// The default transfer function, tuned to the bundled cell whose medium sits at the data's minimum,
// starts its opacity at t = 0.18 of the data range. Another volume's medium (CT's air at -1000 HU of
// a range to 3000, a cryo-EM map's zero-mean noise in the middle of its range) would glow: its t axis
// goes onto [the medium's level, 1] instead.
void default_tf_from_medium(Session& s) {
  if (s.scene.transfer_function_given || s.scene.index_map.from != "medium" || !(s.stats.max > s.stats.min)) return;
  if (!s.medium.usable) return;
  const double t0 = std::clamp((s.medium.level - s.stats.min) / (s.stats.max - s.stats.min), 0.0, 0.9);
  std::vector<scene::TfPoint> pts = s.scene.transfer_function.points();
  for (auto& p : pts) p.t = t0 + p.t * (1.0 - t0);
  pts.insert(pts.begin(), scene::TfPoint{0.0, pts.front().rgba});
  if (auto tf = scene::TransferFunction::create(pts)) {
    s.scene.transfer_function = tf.value();
    s.scene.transfer_function_given = true;
    spdlog::info("transfer function: the default's, from the medium's level (t = {:.4g} of the data range) up", t0);
  }
}

// The device format of the volume's texels (float data: R16 or R32F, docs/numerics.md "Storage";
// integer data: R16 or R32F, the same texel values), into `budget`.
Status choose_texel_storage(const Session& s, render::BrickBudget& budget, const Collective& procs, bool cpu) {
  if (s.volume->type == scene::VoxelType::F32) {
    if (s.storage == "auto") {
      IFO_TRY(choice, auto_float_storage(s, budget));
      // (a split render's processes store alike: rank 0's choice, made for its own slab's bricks)
      choice.r16 = procs.broadcast(choice.r16 ? 1.0 : 0.0) > 0.5;
      budget.quantise_float_to_r16 = choice.r16;
      spdlog::info("storage: float32 data as {}: {}", choice.r16 ? "R16" : "R32F", choice.why);
    } else {
      budget.quantise_float_to_r16 = s.storage == "r16";
      spdlog::info("storage: float32 data as {}, as asked (--storage {})", s.storage == "r16" ? "R16" : "R32F", s.storage);
    }
  }
  if (s.volume->type != scene::VoxelType::F32) {
    // Integer data is exact either way: R32F holds the very texels R16 would read. On a CPU device
    // (lavapipe) R32F filters 12-20 % faster (docs/numerics.md, "Storage"), so take it there when
    // it stays resident; a GPU keeps R16 (half the bandwidth; not measured here).
    render::BrickBudget as_float = budget;
    as_float.integers_as_float = true;
    IFO_TRY(plan, render::plan_device_volume(s.ctx->limits(), *s.volume, as_float));
    budget.integers_as_float = s.storage == "float" || (s.storage == "auto" && cpu && !plan.streamed);
    budget.integers_as_float = procs.broadcast(budget.integers_as_float ? 1.0 : 0.0) > 0.5;  // (rank 0's, as above)
    spdlog::info("storage: {} data as {}{}", scene::voxel_type_name(s.volume->type), budget.integers_as_float ? "R32F" : "R16",
                 s.storage != "auto" ? fmt::format(", as asked (--storage {})", s.storage)
                 : budget.integers_as_float ? " (the same texel values as R16; on this CPU device R32F filters faster)"
                 : cpu ? " (R32F would stream bricks)" : " (a GPU: half the bandwidth of R32F)");
  }
  return Ok{};
}

// The orbit camera fitted to the occupied extent (app/framing.hpp).
Status frame_occupied(Session& s) {
  // Fitted once, at the scene's own angles, with 5 % of the half frame free: turning the camera
  // afterwards (turntables, the viewer's drag) keeps this distance.
  IFO_TRY(cells, s.renderer->occupied_cells(s.frame));
  if (const auto occ = occupied_extent(cells)) {
    // (at the angles a saved scene was framed from, if it says: the viewer saves a scene orbited
    // after its framing, and the same framing reproduces its picture)
    const auto& c = s.scene.camera;
    s.framed_at_deg = c.fit_at_deg.value_or(std::array<double, 2>{c.azimuth_deg, c.elevation_deg});
    s.framed = scene::fit_orbit(occ->corners, 0.5 * (occ->lo + occ->hi), s.framed_at_deg[0], s.framed_at_deg[1],
                                c.fov_deg, double(s.frame.width) / double(s.frame.height), 0.05);
    const auto e = s.volume->extent();
    spdlog::debug("camera: framing the occupied extent [{:.4g}, {:.4g}] x [{:.4g}, {:.4g}] x [{:.4g}, {:.4g}] of the box "
                  "{:.4g} x {:.4g} x {:.4g} ({} hull corners; {} occupied cells in groups too small to frame): "
                  "distance {:.4g}",
                  occ->lo.x, occ->hi.x, occ->lo.y, occ->hi.y, occ->lo.z, occ->hi.z, e[0], e[1], e[2],
                  occ->corners.size(), occ->left_out, s.framed->distance);
  }
  return Ok{};
}

}  // namespace

Status add_scene_modes(Session& s) {
  s.renderer->clear_modes();
  s.mode_instances.clear();
  for (const auto& m : s.scene.modes) {
    IFO_TRY(loaded, s.registry->load(m.name));
    IFO_TRY_STATUS(loaded->schema().validate(m.params, "$.modes." + m.name));
    IFO_TRY_STATUS(s.renderer->add_mode(*loaded, m.params.dump()));
    s.mode_instances.push_back(m.name);
  }
  return add_lenses(s);
}

Status add_lenses(Session& s) {
  // Each lens is an instance of its mode, ray-cast only inside its region.
  for (size_t k = 0; k < s.scene.lenses.size(); ++k) {
    const auto& l = s.scene.lenses[k];
    IFO_TRY(loaded, s.registry->load(l.mode));
    IFO_TRY_STATUS(loaded->schema().validate(l.params, fmt::format("$.lenses[{}].params", k)));
    const IfoRegion region = l.circle ? render::circle_region(l.cx, l.cy, l.r, l.feather, s.frame.width, s.frame.height)
                                      : render::rect_region(l.x, l.y, l.w, l.h, l.feather);
    auto st = s.renderer->add_mode(*loaded, l.params.dump(), region);
    if (!st) return input_error(fmt::format("$.lenses[{}]: {}", k, st.error().message));
  }
  return Ok{};
}

Status start_session(Session& s, const GlobalOptions& g, const RenderOptions& r, std::unique_ptr<gpu::Context> given_ctx) {
  const Collective& procs = r.processes ? *r.processes : Collective::single();
  // The device, the modes the scene names (and no others), the renderer.
  if (given_ctx) {
    s.ctx = std::move(given_ctx);
  } else if (!s.ctx) {
    auto ctx = gpu::Context::create({g.validate, g.device});
    // (every process reaches this, its own failure included: core/collective.hpp)
    IFO_TRY_STATUS(procs.agree_on(ctx));
    s.ctx = std::move(ctx).value();
  }
  if (!s.registry) s.registry = std::make_unique<plugin::ModeRegistry>(plugin::ModeRegistry::default_search_dirs());
  IFO_TRY(renderer, render::Renderer::create(*s.ctx));
  s.renderer = std::move(renderer);
  if (!r.storage.empty() && r.storage != "auto" && r.storage != "r16" && r.storage != "float")
    return input_error(fmt::format("--storage '{}': expected auto, r16 or float", r.storage));
  s.storage = r.storage.empty() ? "auto" : r.storage;
  IFO_TRY(budget, device_budget(s, r, s.ctx->cpu_device()));
  s.medium = s.full_resolution ? s.full_resolution->medium : app::estimate_medium(*s.volume, s.stats);
  default_tf_from_medium(s);
  // The index map and the transfer function before the upload: the storage choice reads them.
  IFO_TRY(index_map, resolve_index_map(s.scene.index_map, s.medium, s.stats));
  s.index_map = index_map;
  IFO_TRY_STATUS(choose_texel_storage(s, budget, procs, s.ctx->cpu_device()));
  s.budget = budget;
  s.renderer->set_brick_budget(budget);
  s.renderer->set_upload_progress(s.upload_progress);
  IFO_TRY_STATUS(procs.agree(s.renderer->set_volume(s.volume, s.stats)));
  s.renderer->set_upload_progress({});  // (later uploads, a storage change's, are not shown)
  s.renderer->set_transfer_function(s.scene.transfer_function);
  s.renderer->set_index_map(s.index_map);
  IFO_TRY_STATUS(add_scene_modes(s));
  s.context = s.scene.context.empty() ? s.scene.modes.front().name : s.scene.context;
  s.framed.reset();
  if (s.scene.camera.view.empty() && s.scene.camera.fit == "occupied") {
    IFO_TRY_STATUS(frame_occupied(s));
    apply_camera(s, 0.0);
  }
  spdlog::debug("device {}, volume {} ({}x{}x{} {}), {}x{} pixels", s.ctx->device_name(), s.volume_label,
                s.volume->dims[0], s.volume->dims[1], s.volume->dims[2], scene::voxel_type_name(s.volume->type),
                s.frame.width, s.frame.height);
  return Ok{};
}

}  // namespace interfero::app
