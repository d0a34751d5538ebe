#include <interfero/core/parse_number.hpp>
#include <interfero/app/session.hpp>

#include <interfero/scene/brick_layout.hpp>

#include <interfero/app/assets.hpp>
#include <interfero/app/param_overrides.hpp>
#include <interfero/app/storage_choice.hpp>

#include <interfero/io/image_io.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/render/plan_host.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/io/pyramid_cache.hpp>
#include <interfero/io/volume_io.hpp>
#include <interfero/io/zarr.hpp>
#include <interfero/app/framing.hpp>
#include <interfero/app/medium.hpp>
#include <interfero/app/phantom.hpp>
#include <interfero/scene/pyramid.hpp>

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <algorithm>
#include <regex>

namespace interfero::app {

Result<std::array<int, 2>> parse_size(const std::string& s) {
  static const std::regex re(R"(^(\d{1,5})x(\d{1,5})$)");
  std::smatch m;
  if (!std::regex_match(s, m, re)) return input_error(fmt::format("--size '{}': expected WxH, e.g. 640x480", s));
  const int w = int(*parse_integer(m[1].str())), h = int(*parse_integer(m[2].str()));  // (1 to 5 digits: the regex)
  if (w < 1 || h < 1 || w > 16384 || h > 16384)
    return input_error(fmt::format("--size '{}': each side must be 1 to 16384 pixels", s));
  return std::array<int, 2>{w, h};
}

namespace {
void apply_camera(Session& s, double az_offset) {
  const auto& c = s.scene.camera;
  const auto extent = s.volume->extent();
  glm::dvec3 centre(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  scene::Camera cam;
  if (!c.view.empty()) {
    cam = scene::axis_view(extent, c.view).take();  // (a view is checked where it is set: the overrides, the script)
  } else if (s.framed) {
    // The occupied extent as framed when the session started; zoom and pan about its centre.
    centre = s.framed->centre;
    const double diag = std::sqrt(extent[0] * extent[0] + extent[1] * extent[1] + extent[2] * extent[2]);
    cam = scene::orbit_camera(*s.framed, c.azimuth_deg + az_offset, c.elevation_deg, c.fov_deg,
                              double(s.frame.width) / double(s.frame.height),
                              c.orthographic ? scene::Projection::Orthographic : scene::Projection::Perspective, diag + 1.0);
  } else {
    cam = scene::orbit_camera(extent, c.azimuth_deg + az_offset, c.elevation_deg, c.fov_deg);
    if (c.orthographic) {
      const double diag = std::sqrt(extent[0] * extent[0] + extent[1] * extent[1] + extent[2] * extent[2]);
      cam.projection = scene::Projection::Orthographic;
      cam.ortho_height = diag;
      cam.ortho_width = diag * double(s.frame.width) / double(s.frame.height);
    }
  }
  s.frame.camera = c.zoom == 1 && c.pan == std::array<double, 2>{0, 0}
                       ? cam
                       : scene::zoom_and_pan(cam, centre, c.zoom, c.pan[0], c.pan[1]);
}
}  // namespace

Result<uint64_t> host_budget_bytes(const RenderOptions& r) {
  // (the default is the readers' own: files above half the physical memory are mapped anyway)
  if (!r.host_memory_mb) return io::VolumeReadOptions::default_map_above();
  if (!(*r.host_memory_mb >= 1 && *r.host_memory_mb <= 1e9))
    return input_error(fmt::format("--host-memory {}: expected a size in MB from 1 to 1e9", *r.host_memory_mb));
  return uint64_t(*r.host_memory_mb * 1e6);
}

Result<int> parse_channel(const std::string& text) {
  if (text.empty()) return -1;
  if (text == "R" || text == "r") return 0;
  if (text == "G" || text == "g") return 1;
  if (text == "B" || text == "b") return 2;
  char* stop = nullptr;
  const long c = std::strtol(text.c_str(), &stop, 10);
  if (*stop != '\0' || c < 0 || c > 63) return input_error(fmt::format("--channel '{}': expected an index from 0 to 63, or R, G, B", text));
  return int(c);
}

Result<std::vector<double>> parse_numbers(const std::string& text, size_t n, const std::string& flag,
                                          const std::string& form) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(item.c_str(), &stop);
    if (item.empty() || *stop != '\0' || !std::isfinite(v))
      return input_error(fmt::format("{} '{}': expected {}", flag, text, form));
    out.push_back(v);
    start = end + 1;
  }
  if (out.size() != n) return input_error(fmt::format("{} '{}': expected {}", flag, text, form));
  return out;
}

Status apply_pixel_tools(const RenderOptions& r, app::Scene& sc, int width, int height, plugin::ModeRegistry& registry) {
  if (!r.lenses.empty()) {
    sc.lenses.clear();
    for (const auto& text : r.lenses) {
      const auto c1 = text.find(':'), c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
      if (c2 == std::string::npos)
        return input_error(fmt::format("--lens '{}': expected MODE:circle:CX,CY,R or MODE:rect:X,Y,W,H (pixels)", text));
      app::LensSpec l;
      l.mode = text.substr(0, c1);
      const std::string shape = text.substr(c1 + 1, c2 - c1 - 1), nums = text.substr(c2 + 1);
      if (shape == "circle") {
        IFO_TRY(v, parse_numbers(nums, 3, "--lens", "MODE:circle:CX,CY,R in pixels"));
        if (v[2] < 0) return input_error(fmt::format("--lens '{}': the radius must not be negative", text));
        l.circle = true;
        l.cx = v[0] / width, l.cy = v[1] / height, l.r = v[2] / height;
      } else if (shape == "rect") {
        IFO_TRY(v, parse_numbers(nums, 4, "--lens", "MODE:rect:X,Y,W,H in pixels"));
        if (v[2] < 0 || v[3] < 0) return input_error(fmt::format("--lens '{}': the size must not be negative", text));
        l.circle = false;
        l.x = v[0] / width, l.y = v[1] / height, l.w = v[2] / width, l.h = v[3] / height;
      } else {
        return input_error(fmt::format("--lens '{}': the shape must be circle or rect", text));
      }
      // A lens mode the scene also names takes the scene's parameters for it.
      for (const auto& m : sc.modes)
        if (m.name == l.mode) l.params = m.params;
      sc.lenses.push_back(std::move(l));
    }
  }
  if (!r.wavelength_points.empty()) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& text : r.wavelength_points) {
      IFO_TRY(v, parse_numbers(text, 3, "--wavelength-point", "X,Y,LAMBDA (pixels, length units)"));
      if (!(v[2] > 0)) return input_error(fmt::format("--wavelength-point '{}': lambda must be positive", text));
      pts.push_back({v[0] / width, v[1] / height, v[2]});
    }
    // Every mode (and lens) that takes control points gets them.
    IFO_TRY_STATUS(apply_overrides({{"", "wavelength_points", pts, "--wavelength-point", true}}, sc, registry));
  }
  return Ok{};
}

Status apply_optics_overrides(const RenderOptions& r, app::Scene& sc, plugin::ModeRegistry& registry) {
  if (r.index_contrast) {
    if (!std::isfinite(*r.index_contrast) || std::abs(*r.index_contrast) > 10)
      return input_error("--index-contrast: must be a finite index difference of at most 10");
    sc.index_map.points.clear();
    sc.index_map.delta_n = *r.index_contrast;
  }
  IFO_TRY(overrides, optics_aliases(r));
  for (const auto& text : r.params) {
    IFO_TRY(o, parse_param(text));
    overrides.push_back(std::move(o));
  }
  return apply_overrides(overrides, sc, registry);
}

namespace {
// A linear map's ends (data units). Without a lo, f = 0 ends at the medium's level (optical path
// differences are relative to it), or at the data's minimum when asked or when the border is no medium.
std::array<double, 2> linear_ends(const app::IndexMapSpec& spec, const app::MediumEstimate& medium,
                                  const scene::VolumeStats& stats) {
  const double lo = spec.lo ? *spec.lo : spec.from == "medium" && medium.usable ? medium.level : stats.min;
  return {lo, spec.hi.value_or(stats.max > stats.min ? stats.max : stats.min + 1)};
}
}  // namespace

std::vector<std::pair<double, double>> index_map_curve(const app::IndexMapSpec& spec,
                                                       const app::MediumEstimate& medium,
                                                       const scene::VolumeStats& stats) {
  if (!spec.points.empty()) return spec.points;
  const auto [lo, hi] = linear_ends(spec, medium, stats);
  return {{lo, 0.0}, {hi, spec.delta_n}};
}

Result<scene::IndexMap> resolve_index_map(const app::IndexMapSpec& spec, const app::MediumEstimate& medium,
                                          const scene::VolumeStats& stats) {
  if (spec.points.empty() && !spec.lo && spec.from == "medium") {
    if (medium.usable)
      spdlog::info("index map: {}", medium.describe());
    else
      spdlog::warn("index map: the volume's border (median {:.6g}) is no medium below the specimen; f = 0 at the "
                   "data's minimum instead",
                   medium.median);
  }
  const auto [lo, hi] = linear_ends(spec, medium, stats);
  auto m = spec.points.empty() ? scene::IndexMap::linear(spec.delta_n, lo, hi, stats)
                               : scene::IndexMap::curve(spec.points, stats);
  if (!m) return input_error("$.index_map: " + m.error().message);
  return m;
}

const nlohmann::ordered_json& default_mode_params() { return default_scene_json()["modes"]; }

void Session::set_azimuth_offset(double degrees) { apply_camera(*this, degrees); }

namespace {
// Under --storage auto, float data's format for the scene as it is: the rounding's criterion, and
// whether R32F texels would stay resident under `budget`.
Result<StorageChoice> auto_float_storage(const Session& s, render::BrickBudget budget) {
  budget.quantise_float_to_r16 = false;
  IFO_TRY(as_float, render::plan_device_volume(s.ctx->limits(), *s.volume, budget));
  return choose_storage(s.scene, *s.volume, s.index_map, s.frame.integrator, !as_float.streamed);
}
}  // namespace

Status Session::ensure_storage() {
  if (storage != "auto" || volume->type != scene::VoxelType::F32 || !renderer) return Ok{};
  IFO_TRY(choice, auto_float_storage(*this, budget));
  if (choice.r16 == budget.quantise_float_to_r16) return Ok{};
  budget.quantise_float_to_r16 = choice.r16;
  const auto t0 = std::chrono::steady_clock::now();
  renderer->set_brick_budget(budget);
  IFO_TRY_STATUS(renderer->set_volume(volume, stats));
  spdlog::info("storage: float32 data now as {} ({}); uploading it again took {:.0f} ms", choice.r16 ? "R16" : "R32F",
               choice.why, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  return Ok{};
}

Session& Session::operator=(Session&& other) noexcept {
  if (this == &other) return *this;
  // (Session is final and has no const or reference members: ending and restarting its lifetime in
  // place is well defined.)
  std::destroy_at(this);
  std::construct_at(this, std::move(other));
  return *this;
}

Result<Session> open_session(const GlobalOptions& g, const RenderOptions& r) { return open_session(g, r, nullptr); }

Result<Session> open_session(const GlobalOptions& g, const RenderOptions& r, std::unique_ptr<gpu::Context> given_ctx) {
  IFO_TRY(s, load_session(r));
  IFO_TRY_STATUS(start_session(s, g, r, std::move(given_ctx)));
  return s;
}

Result<Session> load_session(const RenderOptions& r, io::ReadProgress* progress) {
  Session s;
  const Collective& procs = r.processes ? *r.processes : Collective::single();
  const bool split = procs.size() > 1;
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

  // The volume.
  // An OME-Zarr store keeps its own levels: --level (or the viewer's preview) reads one of them, and
  // no pyramid is built.
  const bool store = !r.volume && !s.scene.volume.file.empty() && io::looks_like_zarr(s.scene.volume.file);
  int store_level = 0;
  if (r.volume) {
    s.volume = r.volume;
    s.volume_label = r.volume_label.empty() ? "the volume given" : r.volume_label;
  } else if (!s.scene.volume.file.empty()) {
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
  } else {
    const auto& pd = s.scene.volume.phantom_dims;
    auto v = pd[0] > 0 ? app::make_phantom(s.scene.volume.phantom, pd)
                       : app::make_phantom(s.scene.volume.phantom, s.scene.volume.phantom_size);
    if (!v) return v.error();
    s.volume = std::make_shared<scene::Volume>(std::move(v).value());
    s.volume_label = pd[0] > 0 ? fmt::format("phantom {} {}x{}x{}", s.scene.volume.phantom, pd[0], pd[1], pd[2])
                               : fmt::format("phantom {} {}", s.scene.volume.phantom, s.scene.volume.phantom_size);
  }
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
  if (split) {
    // Slab r of N: whole cells of the empty-space grid (8 slices), as evenly as they go; a slab may
    // be empty when there are more processes than cells.
    const int64_t nz = s.volume->dims[2], cells = (nz + scene::BrickLayout::kCell - 1) / scene::BrickLayout::kCell;
    const int64_t rank = procs.rank(), n = procs.size();
    auto bound = [&](int64_t k) { return std::min(nz, scene::BrickLayout::kCell * (cells * k / n)); };
    s.volume->share = scene::Volume::Share{bound(rank), bound(rank + 1), &procs};
    spdlog::debug("process {} of {}: slices [{}, {}) of {}", rank, n, bound(rank), bound(rank + 1), nz);
  }
  IFO_TRY(stats, scene::sanitize_volume(*s.volume, s.scene.nonfinite, s.volume_label));
  s.stats = s.full_resolution ? s.full_resolution->stats : stats;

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
  return s;
}

Status add_scene_modes(Session& s) {
  s.renderer->clear_modes();
  s.mode_instances.clear();
  for (const auto& m : s.scene.modes) {
    IFO_TRY(loaded, s.registry->load(m.name));
    IFO_TRY_STATUS(loaded->schema().validate(m.params, "$.modes." + m.name));
    IFO_TRY_STATUS(s.renderer->add_mode(*loaded, m.params.dump()));
    s.mode_instances.push_back(m.name);
  }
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
  // A CPU device (lavapipe): its device memory is host memory.
  const bool cpu = s.ctx->cpu_device();
  {
    // The host budget (--host-memory): on a CPU device the bricks' slots and their upload buffer are
    // host memory too, beside what the volume holds in memory (a mapped volume: nothing of its own).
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
  }
  s.medium = s.full_resolution ? s.full_resolution->medium : app::estimate_medium(*s.volume, s.stats);
  if (!s.scene.transfer_function_given && s.scene.index_map.from == "medium" && s.stats.max > s.stats.min) {
    // The default transfer function, tuned to the bundled cell whose medium sits at the data's
    // minimum, starts its opacity at t = 0.18 of the data range. Another volume's medium (CT's air
    // at -1000 HU of a range to 3000, a cryo-EM map's zero-mean noise in the middle of its range)
    // would glow: its t axis goes onto [the medium's level, 1] instead.
    if (s.medium.usable) {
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
  }
  // The index map and the transfer function before the upload: the storage choice reads them.
  IFO_TRY(index_map, resolve_index_map(s.scene.index_map, s.medium, s.stats));
  s.index_map = index_map;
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
    apply_camera(s, 0.0);
  }
  spdlog::debug("device {}, volume {} ({}x{}x{} {}), {}x{} pixels", s.ctx->device_name(), s.volume_label,
                s.volume->dims[0], s.volume->dims[1], s.volume->dims[2], scene::voxel_type_name(s.volume->type),
                s.frame.width, s.frame.height);
  return Ok{};
}

void apply_auto_contrast(const Session& s, std::vector<render::ModeImage>& images) {
  if (!s.scene.png_auto_contrast) return;
  const auto [p_lo, p_hi] = *s.scene.png_auto_contrast;
  for (auto& img : images) {
    if (img.rgba.empty()) continue;  // (not read back: render::FrameOutputs)
    const auto [x0, y0, x1, y1] = render::region_rect(img.region, img.width, img.height);
    std::vector<float> lum;
    lum.reserve(size_t(std::max(0, x1 - x0)) * size_t(std::max(0, y1 - y0)));
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const float* p = &img.rgba[4 * (size_t(y) * size_t(img.width) + size_t(x))];
        lum.push_back(0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2]);
      }
    if (lum.empty()) continue;
    auto at = [&](double pct) {
      const size_t k = std::min(lum.size() - 1, size_t(pct / 100.0 * double(lum.size())));
      std::nth_element(lum.begin(), lum.begin() + std::ptrdiff_t(k), lum.end());
      return lum[k];
    };
    const float lo = at(p_lo), hi = at(p_hi);
    if (!(hi > lo)) continue;  // a flat image keeps the mode's range
    spdlog::info("{}: PNG auto-contrast: P{:g}..P{:g} of the luminance, {:.4g}..{:.4g} (the mode's range {:g}..{:g})",
                 img.instance, p_lo, p_hi, lo, hi, img.display_lo, img.display_hi);
    img.display_lo = lo;
    img.display_hi = hi;
  }
}

Status check_validation(const Session& s) {
  if (!s.ctx || !s.ctx->validation_enabled()) return Ok{};
  const size_t n = s.ctx->validation_message_count();
  if (n == 0) return Ok{};
  return internal_error(fmt::format("the Vulkan validation layer reported {} message(s); first: {}", n,
                                    s.ctx->validation_messages().front()));
}

namespace {
// A perceptually ordered map (dark blue - teal - green - yellow), linear between five anchors.
std::array<float, 3> false_colour(double x) {
  static const float stops[5][3] = {{0.267f, 0.005f, 0.329f}, {0.231f, 0.322f, 0.545f}, {0.129f, 0.569f, 0.553f},
                                    {0.365f, 0.788f, 0.384f}, {0.993f, 0.906f, 0.144f}};
  x = std::clamp(x, 0.0, 1.0) * 4.0;
  const int i = std::min(int(x), 3);
  const float w = float(x - i);
  return {stops[i][0] + w * (stops[i + 1][0] - stops[i][0]), stops[i][1] + w * (stops[i + 1][1] - stops[i][1]),
          stops[i][2] + w * (stops[i + 1][2] - stops[i][2])};
}

// The PNG writer sRGB-encodes linear values; this map is defined in sRGB, so decode first.
float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }
}  // namespace

Status write_mode_outputs(const Session& s, const render::ModeImage& img, const std::filesystem::path& dir,
                          const std::string& stem, bool opd_map) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return input_error(fmt::format("{}: cannot create the output folder ({})", dir.string(), ec.message()));
  const std::string scene_json = app::scene_to_json(s.scene).dump();
  std::map<std::string, std::string> attrs = {
      {"interfero.mode", img.mode},
      {"interfero.mode_params", img.params_json},
      {"interfero.scene", scene_json},
      {"interfero.volume", s.volume_label},
      {"interfero.length_unit", s.volume->unit},
      {"interfero.device", s.ctx->device_name()},
      {"interfero.camera", fmt::format("{} pos ({:.6g},{:.6g},{:.6g}) forward ({:.6g},{:.6g},{:.6g}) fov_y_deg {:.6g}",
                                       s.frame.camera.projection == scene::Projection::Perspective ? "perspective"
                                                                                                   : "orthographic",
                                       s.frame.camera.position.x, s.frame.camera.position.y, s.frame.camera.position.z,
                                       s.frame.camera.forward.x, s.frame.camera.forward.y, s.frame.camera.forward.z,
                                       s.frame.camera.fov_y_deg)},
      {"interfero.step_voxels", fmt::format("{}", s.frame.step_voxels)},
      {"interfero.integrator", s.frame.integrator == render::Integrator::Exact ? "exact" : "midpoint"},
      {"interfero.display_range", fmt::format("{} {}", img.display_lo, img.display_hi)}};
  if (s.scene.png_auto_contrast)
    attrs["interfero.png_auto_contrast"] =
        fmt::format("P{:g} P{:g} of the luminance (display_range)", (*s.scene.png_auto_contrast)[0],
                    (*s.scene.png_auto_contrast)[1]);
  for (const auto& [name, value] : img.scalars) {
    attrs["interfero." + name] = fmt::format("{:.9g}", value);
    if (name == "wavelength")
      spdlog::info("{}: wavelength {:.6g} {} (automatic: the OPD range spans about lambda/4)", img.mode, value,
                   s.volume->unit);
  }
  const size_t n = size_t(img.width) * img.height;
  std::vector<io::ImageChannel> chans;
  const char* names[4] = {"R", "G", "B", "A"};
  for (int c = 0; c < 4; ++c) {
    io::ImageChannel ch{names[c], c < 3 ? "linear radiance, relative" : "opacity", {}};
    ch.values.resize(n);
    for (size_t i = 0; i < n; ++i) ch.values[i] = img.rgba[4 * i + c];
    chans.push_back(std::move(ch));
  }
  for (const auto& e : img.extra) {
    chans.push_back({e.name, e.unit, e.values});
    // A compensated value's remainder beside it: name + name_lo, added in double, is the value to
    // about twice float's precision (an OPD of 1e4 wavelengths keeps its phase).
    if (!e.low.empty()) chans.push_back({e.name + "_lo", e.unit + ", the remainder of " + e.name, e.low});
  }
  IFO_TRY_STATUS(io::write_exr(dir / (stem + ".exr"), img.width, img.height, chans, attrs, s.inputs));
  std::map<std::string, std::string> text = {{"Software", "interfero"},
                                             {"interfero.mode", img.mode},
                                             {"interfero.display_range", attrs["interfero.display_range"]}};
  if (attrs.count("interfero.png_auto_contrast")) text["interfero.png_auto_contrast"] = attrs["interfero.png_auto_contrast"];
  IFO_TRY_STATUS(io::write_png(dir / (stem + ".png"), img.width, img.height, img.rgba, img.display_lo, img.display_hi,
                               text, s.inputs));
  if (opd_map) {
    const render::ExtraChannel* ch = nullptr;
    for (const auto& e : img.extra)
      if (e.name == "opd" || e.name == "dopd") ch = &e;
    if (!ch) {
      spdlog::info("{}: no opd channel, no OPD map", img.mode);
      return Ok{};
    }
    double lo = 1e300, hi = -1e300;
    for (float v : ch->values) {
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
    }
    std::vector<float> rgba(4 * n);
    for (size_t i = 0; i < n; ++i) {
      const auto c = false_colour(hi > lo ? (ch->values[i] - lo) / (hi - lo) : 0.0);
      for (int k = 0; k < 3; ++k) rgba[4 * i + k] = srgb_to_linear(c[k]);
      rgba[4 * i + 3] = 1;
    }
    const std::string range = fmt::format("{:.9g} {:.9g} {}", lo, hi, ch->unit);
    std::map<std::string, std::string> map_text = {{"Software", "interfero"},
                                                   {"interfero.mode", img.mode},
                                                   {"interfero.channel", ch->name},
                                                   {"interfero.range", range},
                                                   {"interfero.colour_map", "dark blue (min) to yellow (max), linear"}};
    const auto file = dir / (stem + "-opd.png");
    IFO_TRY_STATUS(io::write_png(file, img.width, img.height, rgba, 0, 1, map_text, s.inputs));
    spdlog::info("{}: {} map {} spans {:.6g} to {:.6g} {}", img.mode, ch->name, file.string(), lo, hi, ch->unit);
  }
  return Ok{};
}

}  // namespace interfero::app

namespace interfero::app {

render::FrameOutputs written_outputs(const Session& s) {
  render::FrameOutputs out;
  out.images = s.scene.png_auto_contrast ? render::FrameOutputs::Images::All : render::FrameOutputs::Images::FullFrame;
  return out;
}

Status write_composite(Session& s, const std::vector<render::ModeImage>& images, const std::filesystem::path& dir,
                       const std::string& stem, bool exr) {
  // The context mode's image: the first full-frame one of the context mode.
  const auto ci = std::find_if(images.begin(), images.end(), [&](const render::ModeImage& img) {
    return img.region.kind == IFO_REGION_FULL && img.mode == s.context;
  });
  if (ci == images.end()) return internal_error("composite: the context mode rendered no image");
  const render::ModeImage* context = &*ci;
  render::FrameOutputs out;
  out.images = render::FrameOutputs::Images::None;
  out.composite = true;
  out.read_composite = true;
  out.context = int(ci - images.begin());
  for (const auto& img : images) out.display_ranges.push_back({img.display_lo, img.display_hi});
  IFO_TRY(frame, s.renderer->render(s.frame, out));
  const std::vector<float>& rgba = frame.composite;
  std::vector<const render::ModeImage*> lenses;
  for (const auto& img : images)
    if (img.region.kind != IFO_REGION_FULL) lenses.push_back(&img);
  std::string lens_list;
  for (const auto* l : lenses)
    lens_list += fmt::format("{}{} [{:.4f} {:.4f} {:.4f} {:.4f}] {}", lens_list.empty() ? "" : "; ", l->instance,
                             l->region.x0, l->region.y0, l->region.x1, l->region.y1,
                             l->region.kind == IFO_REGION_CIRCLE ? "circle" : "rect");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::map<std::string, std::string> attrs = {{"interfero.mode", "composite"},
                                              {"interfero.context", s.context},
                                              {"interfero.lenses", lens_list},
                                              {"interfero.scene", app::scene_to_json(s.scene).dump()},
                                              {"interfero.display_range", "0 1"}};
  if (exr) {
    const size_t n = size_t(context->width) * context->height;
    std::vector<io::ImageChannel> chans;
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
      io::ImageChannel ch{names[c], c < 3 ? "display-normalised linear value (each mode's range mapped to [0, 1])" : "",
                          std::vector<float>(n)};
      for (size_t i = 0; i < n; ++i) ch.values[i] = rgba[4 * i + c];
      chans.push_back(std::move(ch));
    }
    IFO_TRY_STATUS(io::write_exr(dir / (stem + ".exr"), context->width, context->height, chans, attrs, s.inputs));
  }
  return io::write_png(dir / (stem + ".png"), context->width, context->height, rgba, 0, 1,
                       {{"Software", "interfero"}, {"interfero.lenses", lens_list}}, s.inputs);
}

}  // namespace interfero::app
