// load_session: the scene with the command line's overrides, the volume read and checked, the frame
// laid out. No device: safe on another thread (the viewer draws a progress bar meanwhile).
#include <interfero/app/session.hpp>

#include "session_internal.hpp"

#include <interfero/app/medium.hpp>
#include <interfero/app/phantom.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/io/pyramid_cache.hpp>
#include <interfero/io/volume_io.hpp>
#include <interfero/io/zarr.hpp>
#include <interfero/scene/brick_layout.hpp>
#include <interfero/scene/pyramid.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>

namespace interfero::app {

namespace {

// The scene (a file, a text, or the default) with the command line's overrides written into it; the
// frame's size if the scene or --size gives one (checked before the volume is read).
Result<std::optional<std::array<int, 2>>> load_scene_with_overrides(Session& s, const RenderOptions& r) {
  if (!r.scene_file.empty()) {
    IFO_TRY(sc, app::load_scene(r.scene_file));
    s.scene = std::move(sc);
    s.inputs.push_back(r.scene_file);
  } else if (!r.scene_json.empty()) {
    IFO_TRY(sc, app::parse_scene(r.scene_json, std::filesystem::current_path()));
    s.scene = std::move(sc);
  }
  if (!r.volume_file.empty()) s.scene.volume = {r.volume_file, "", 0};
  if (!r.modes.empty()) {
    const auto from_scene = std::move(s.scene.modes);
    s.scene.modes.clear();
    for (const auto& m : r.modes) {
      app::ModeSpec spec{m, nlohmann::json::object()};
      if (r.default_params && default_mode_params().contains(m)) spec.params = default_mode_params()[m];
      // Keep the scene's parameters for a mode the command line names again.
      for (const auto& old : from_scene)
        if (old.name == m) spec.params = old.params;
      s.scene.modes.push_back(spec);
    }
  }
  if (!r.view.empty()) s.scene.camera = {r.view, false, 45, 30, 30};
  if (r.auto_contrast) s.scene.png_auto_contrast = std::array<double, 2>{0.1, 99.9};
  // The modes' schemas say which of them an option applies to (the plugins are opened, not run).
  s.registry = std::make_unique<plugin::ModeRegistry>(plugin::ModeRegistry::default_search_dirs());
  IFO_TRY_STATUS(apply_optics_overrides(r, s.scene, *s.registry));
  if (!r.slab.empty() || !r.slab_normal.empty()) {
    scene::SlicerSpec sl = s.scene.slicer.value_or(scene::SlicerSpec{});
    if (!r.slab.empty()) {
      IFO_TRY(v, parse_numbers(r.slab, 2, "--slab", "CENTER,THICKNESS"));
      sl.center = v[0];
      sl.thickness = v[1];
    } else if (!s.scene.slicer) {
      return input_error("--slab-normal needs --slab CENTER,THICKNESS (or a slicer in the scene)");
    }
    if (!r.slab_normal.empty()) {
      IFO_TRY(n, parse_numbers(r.slab_normal, 3, "--slab-normal", "NX,NY,NZ"));
      sl.normal = glm::dvec3(n[0], n[1], n[2]);
    } else if (!s.scene.slicer) {
      sl.normal = glm::dvec3(0, 0, 1);  // the default normal of --slab: +z
    }
    s.scene.slicer = sl;
  }
  if (!r.nonfinite.empty()) {
    if (r.nonfinite != "error" && r.nonfinite != "zero")
      return input_error(fmt::format("--nonfinite '{}': expected error or zero", r.nonfinite));
    s.scene.nonfinite = r.nonfinite == "zero" ? scene::NonFinitePolicy::Zero : scene::NonFinitePolicy::Error;
  }
  if (r.step_voxels) {
    if (!(*r.step_voxels >= 1e-3 && *r.step_voxels <= 64))
      return input_error(fmt::format("--step {}: must lie in [0.001, 64] voxels", *r.step_voxels));
    s.scene.step_voxels = *r.step_voxels;
  }
  if (!s.scene.camera.view.empty()) {
    auto cam = scene::axis_view({1, 1, 1}, s.scene.camera.view);
    if (!cam) return cam.error();
  }
  std::optional<std::array<int, 2>> size = s.scene.size;
  if (!r.size.empty()) {
    IFO_TRY(sz, parse_size(r.size));
    size = sz;
  }
  return size;
}

// The volume's file read (split over processes: process 0 first, the others after it, each mapping
// what it can); its inputs and notes recorded. `store_level`: the level an OME-Zarr store was read at.
Status read_volume_file(Session& s, const RenderOptions& r, io::ReadProgress* progress, bool store, int& store_level) {
  const Collective& procs = r.processes ? *r.processes : Collective::single();
  const bool split = procs.size() > 1;
  IFO_TRY(channel, parse_channel(r.channel));
  io::VolumeFileInfo fi;
  io::VolumeReadOptions ro;
  ro.channel = channel;
  // Files larger than the host budget are mapped where they can be, so that they need not fit.
  IFO_TRY(host_budget, host_budget_bytes(r));
  ro.map_above = std::min(ro.map_above, host_budget);
  if (r.map_above_mb >= 0) ro.map_above = uint64_t(r.map_above_mb * 1048576.0);
  ro.time = r.time;
  if (store)
    ro.level = store_level = r.level >= 0 ? r.level
                                          : scene::preview_level(io::zarr_level_bytes(s.scene.volume.file),
                                                                 uint64_t(r.preview_mb * 1048576.0));
  // A split render maps what it can, so that each process reads only its slab's pages; a file
  // that must be decoded into the cache first is decoded by process 0 alone, the others waiting
  // and then mapping its cache.
  if (split) ro.map_above = 1;
  Result<scene::Volume> read = input_error("(not read)");
  if (split && procs.rank() == 0) read = io::open_volume(s.scene.volume.file, &fi, progress, ro);
  if (split) IFO_TRY_STATUS(procs.agree(procs.rank() == 0 && !read ? Status(read.error()) : Status(Ok{})));
  if (!split || procs.rank() != 0) read = io::open_volume(s.scene.volume.file, &fi, progress, ro);
  // (every process reaches this, its own failure to read included: core/collective.hpp)
  IFO_TRY_STATUS(procs.agree_on(read));
  scene::Volume v = std::move(read).value();
  if (split && !v.mapped)
    spdlog::warn("{}: read whole by every process (the formats that are not mapped in place nor decoded into the "
                 "decode cache: DICOM, MetaImage, gzip MRC, TIFF slices in a folder)",
                 s.scene.volume.file);
  s.volume = std::make_shared<scene::Volume>(std::move(v));
  s.volume_label = s.scene.volume.file;
  s.inputs.push_back(s.scene.volume.file);
  for (const auto& d : fi.data_files) s.inputs.push_back(d);  // (a .mhd's .raw is an input too)
  for (const auto& n : fi.notes) spdlog::info("{}: {}", s.scene.volume.file, n);
  return Ok{};
}

// A bundled phantom, at its size or dims.
Status make_scene_phantom(Session& s) {
  const auto& pd = s.scene.volume.phantom_dims;
  auto v = pd[0] > 0 ? app::make_phantom(s.scene.volume.phantom, pd)
                     : app::make_phantom(s.scene.volume.phantom, s.scene.volume.phantom_size);
  if (!v) return v.error();
  s.volume = std::make_shared<scene::Volume>(std::move(v).value());
  s.volume_label = pd[0] > 0 ? fmt::format("phantom {} {}x{}x{}", s.scene.volume.phantom, pd[0], pd[1], pd[2])
                             : fmt::format("phantom {} {}", s.scene.volume.phantom, s.scene.volume.phantom_size);
  return Ok{};
}

// The pyramid level to render (a store's own, or one built from the volume), the full resolution's
// statistics and medium kept for it.
Status choose_level(Session& s, const RenderOptions& r, bool store, int store_level, bool split) {
  // (before a pyramid level is built from it or anything reads its voxels; a level's spacing is
  // the checked one's times at most its halvings)
  IFO_TRY_STATUS(scene::check_spacing(*s.volume, s.volume_label));
  int level = store ? 0 : r.level;  // (a store's own level is read as it is)
  if (level < 0) {
    // The viewer's preview: each pyramid level's bytes, down to the coarsest bench --levels shows.
    std::vector<uint64_t> bytes;
    for (int k = 0; k < scene::level_count(s.volume->dims); ++k) {
      const auto d = scene::level_dims(s.volume->dims, k);
      bytes.push_back(uint64_t(d[0]) * uint64_t(d[1]) * uint64_t(d[2]) * scene::voxel_type_size(s.volume->type));
    }
    level = scene::preview_level(bytes, uint64_t(r.preview_mb * 1048576.0));
  }
  s.level = store ? store_level : level;
  if (store && store_level > 0)
    spdlog::info("{}: the store's own level {}, {}x{}x{} voxels (its own statistics and medium)", s.volume_label, store_level,
                 s.volume->dims[0], s.volume->dims[1], s.volume->dims[2]);
  if (level != 0) {
    // A coarser level of the volume (a large file's built once into the decode cache, then mapped).
    if (split) return input_error("--level: a split render renders full resolution only");
    std::vector<std::string> notes;
    const auto full = s.volume->dims;
    // (a volume given in memory has no file to key a cache: its levels are made in memory)
    const std::filesystem::path source = r.volume ? std::filesystem::path() : std::filesystem::path(s.scene.volume.file);
    IFO_TRY(full_stats, io::full_resolution_stats(source, *s.volume, io::default_cache_dir(), &notes));
    s.full_resolution = Session::FullResolution{s.volume->min_spacing(), full_stats, app::estimate_medium(*s.volume, full_stats)};
    IFO_TRY(coarse, io::volume_level(source, *s.volume, level, io::default_cache_dir(), &notes));
    for (const auto& n : notes) spdlog::info("{}: level {}: {}", s.volume_label, level, n);
    s.volume = std::make_shared<scene::Volume>(std::move(coarse));
    spdlog::info("{}: level {} of the pyramid, {}x{}x{} voxels of {:.4g}x{:.4g}x{:.4g} {} (full resolution {}x{}x{})",
                 s.volume_label, level, s.volume->dims[0], s.volume->dims[1], s.volume->dims[2], s.volume->spacing[0],
                 s.volume->spacing[1], s.volume->spacing[2], s.volume->unit, full[0], full[1], full[2]);
    s.volume_label += fmt::format(" (level {})", level);
  }
  return Ok{};
}

// Slab `rank` of N: whole cells of the empty-space grid (8 slices), as evenly as they go; a slab may
// be empty when there are more processes than cells.
void share_slab(Session& s, const Collective& procs) {
  const int64_t nz = s.volume->dims[2], cells = (nz + scene::BrickLayout::kCell - 1) / scene::BrickLayout::kCell;
  const int64_t rank = procs.rank(), n = procs.size();
  auto bound = [&](int64_t k) { return std::min(nz, scene::BrickLayout::kCell * (cells * k / n)); };
  s.volume->share = scene::Volume::Share{bound(rank), bound(rank + 1), &procs};
  spdlog::debug("process {} of {}: slices [{}, {}) of {}", rank, n, bound(rank), bound(rank + 1), nz);
}

// The frame: its size (`size`, else an axis view's cross-section, or 640x480), the pixel tools, the
// slab, the step, the integrator, the background and the camera.
Status lay_out_frame(Session& s, const RenderOptions& r, std::optional<std::array<int, 2>> size) {
  if (!size) {
    if (!s.scene.camera.view.empty()) {
      auto d = scene::axis_view_size(s.volume->dims, s.scene.camera.view);
      if (d[0] > 16384 || d[1] > 16384) return input_error("the axis view's default size exceeds 16384 pixels; give --size");
      size = std::array<int, 2>{int(d[0]), int(d[1])};
    } else {
      size = std::array<int, 2>{640, 480};
    }
  }
  s.frame.width = (*size)[0];
  s.frame.height = (*size)[1];
  IFO_TRY_STATUS(apply_pixel_tools(r, s.scene, s.frame.width, s.frame.height, *s.registry));
  if (s.scene.slicer) {
    auto slab = scene::make_slab(*s.scene.slicer, s.volume->extent());
    if (!slab) return input_error("$.slicer: " + slab.error().message);
    s.frame.slab = slab.value();
  }
  s.frame.step_voxels = s.scene.step_voxels;
  // A pyramid level shows the full resolution's specimen: opacity per voxel and shears in voxels
  // keep the full resolution's voxel (the step is the level's own).
  s.frame.reference_length = s.full_resolution ? s.full_resolution->min_spacing : 0.0;
  if (r.termination_alpha) {
    if (!(*r.termination_alpha > 0 && *r.termination_alpha <= 1))
      return input_error(fmt::format("--termination-alpha {}: an opacity in (0, 1]", *r.termination_alpha));
    s.frame.termination_alpha = *r.termination_alpha;
  }
  if (r.integrator == "exact") s.frame.integrator = render::Integrator::Exact;
  else if (r.integrator == "midpoint") s.frame.integrator = render::Integrator::Midpoint;
  else if (!r.integrator.empty())
    return input_error(fmt::format("--integrator {}: midpoint or exact", r.integrator));
  s.frame.background = s.scene.background;
  apply_camera(s, 0.0);
  return Ok{};
}

}  // namespace

Result<Session> load_session(const RenderOptions& r, io::ReadProgress* progress) {
  Session s;
  const Collective& procs = r.processes ? *r.processes : Collective::single();
  const bool split = procs.size() > 1;
  IFO_TRY(size, load_scene_with_overrides(s, r));
  // An OME-Zarr store keeps its own levels: --level (or the viewer's preview) reads one of them, and
  // no pyramid is built.
  const bool store = !r.volume && !s.scene.volume.file.empty() && io::looks_like_zarr(s.scene.volume.file);
  int store_level = 0;
  if (r.volume) {
    s.volume = r.volume;
    s.volume_label = r.volume_label.empty() ? "the volume given" : r.volume_label;
  } else if (!s.scene.volume.file.empty()) {
    IFO_TRY_STATUS(read_volume_file(s, r, progress, store, store_level));
  } else {
    IFO_TRY_STATUS(make_scene_phantom(s));
  }
  IFO_TRY_STATUS(choose_level(s, r, store, store_level, split));
  if (split) share_slab(s, procs);
  IFO_TRY(stats, scene::sanitize_volume(*s.volume, s.scene.nonfinite, s.volume_label));
  s.stats = s.full_resolution ? s.full_resolution->stats : stats;
  IFO_TRY_STATUS(lay_out_frame(s, r, size));
  return s;
}

}  // namespace interfero::app
