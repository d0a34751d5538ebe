#include <interfero/app/outputs.hpp>

#include <interfero/io/image_io.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/render/plan_host.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace interfero::app {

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
