#pragma once
// What a session writes: each mode's image (PNG and EXR, with the scene in the metadata), the
// lenses composited over the context, the PNG auto-contrast, and the validation layer's verdict.
#include <filesystem>
#include <string>
#include <vector>

#include <interfero/app/session.hpp>
#include <interfero/core/error.hpp>
#include <interfero/render/renderer.hpp>

namespace interfero::app {

// Writes DIR/<stem>.png and .exr: the lenses over the context mode of the frame just rendered
// (`images`), composited on the device with each image's display range as `images` holds it (the
// auto-contrast) and read back; only the compositor's pass runs.
Status write_composite(Session& s, const std::vector<render::ModeImage>& images, const std::filesystem::path& dir,
                       const std::string& stem, bool exr = true);
// What `render` reads back of a frame: the full-frame images (written), and the lenses' too where
// the PNG auto-contrast takes their percentiles.
render::FrameOutputs written_outputs(const Session& s);
// The scene's PNG auto-contrast (png.auto_contrast): each image's display range becomes the
// percentiles of the luminance (Rec. 709 weights on the linear values) over its region's rectangle.
// The EXR's values stay linear; the range chosen is logged and written to both files' metadata.
void apply_auto_contrast(const Session& s, std::vector<render::ModeImage>& images);
// Fails the run when the validation layer said anything (a validation message is a bug).
Status check_validation(const Session& s);
// DIR/<stem>.png and .exr; with `opd_map`, also DIR/<stem>-opd.png, a false-colour map of the
// mode's opd (or dopd) channel with its range in the PNG's text and the log.
Status write_mode_outputs(const Session& s, const render::ModeImage& img, const std::filesystem::path& dir,
                          const std::string& stem, bool opd_map = false);

}  // namespace interfero::app
