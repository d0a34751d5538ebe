#pragma once
// `interfero view [SCENE]`: the interactive viewer. A GLFW window with a Vulkan swapchain, the same
// session (scene, renderer, modes) as `render`, Dear ImGui panels (docked left or right, Tab hides
// them): the mode and its optics, each lens's mode and optics, the transfer-function and index-map
// editors over the histogram, wavelength control points placed by Ctrl+click, the camera (orbit,
// pan, zoom, axis views), the slicer with its orthogonal view and calipers, scene save and load.
// A progress bar while the volume loads; a large volume shows a coarse level of its pyramid at once
// and refines to full resolution when that has loaded; reduced resolution while the user drags,
// full when idle.
// Scripted sessions (`--script FILE`) drive it in tests under Xvfb.
#include <string>

#include <interfero/app/session.hpp>

namespace interfero::ui {

struct ViewOptions {
  std::string script;      // commands, one a line (see viewer.cpp: run_script_line)
  std::string screenshot;  // with `frames`: write the last frame here (PNG) and exit
  int frames = 0;          // 0: run until the window closes (or the script says quit)
  int width = 1024, height = 720;
  std::string shader_dir;  // hot reload: edited shaders here recompile; errors show in the panel
  // A large volume is shown first at this level of its pyramid (scene/pyramid.hpp) while the full
  // resolution loads behind it: -1 (the default) the finest level of at most 64 MB when the volume
  // takes more than 256 MB, 0 never, K that level.
  int preview_level = -1;
};

Status cmd_view(const app::GlobalOptions& g, const app::RenderOptions& r, const ViewOptions& v);

}  // namespace interfero::ui
