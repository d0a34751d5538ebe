// The viewer's loading: a scene's volume read on a worker thread behind a progress bar, the
// session started on the viewer's device, a preview level refined to the finer ones.
#include "viewer_app.hpp"

#include <interfero/app/opd_difference.hpp>
#include <interfero/app/outputs.hpp>

#include <imgui.h>
#include <spdlog/spdlog.h>

#include <chrono>

namespace interfero::ui {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

Status Viewer::load(const app::GlobalOptions& g, const app::RenderOptions& r) {
  glfwSetWindowTitle(window_, "Interfero - loading");
  io::ReadProgress progress;
  const auto t0 = Clock::now();
  // A scene loaded over a preview's pending full resolution: that one is no longer wanted.
  if (full_.valid()) (void)full_.get();
  if (finer_.valid()) (void)finer_.get();
  // A large volume's preview level first (app::RenderOptions::level -1: chosen from its size).
  app::RenderOptions first = r;
  first.level = opt_.preview_level;
  // The worker touches no device: the queue stays this thread's (presenting the progress frames).
  auto worker = std::async(std::launch::async, [&first, &progress] { return app::load_session(first, &progress); });
  const std::string what = r.volume_file.empty() ? (r.scene_file.empty() ? "the default specimen" : r.scene_file)
                                                 : r.volume_file;
  int frames = 0;
  do {
    glfwPollEvents();
    if (closing()) {
      // Closed (or Esc) while loading: the read stops at its next piece, and the viewer ends.
      progress.cancelled = true;
      IFO_TRY_STATUS(show_progress(fmt::format("Cancelling the load of {}", what), -1.0f));
      const auto t_cancel = Clock::now();
      (void)worker.get();
      spdlog::info("closed while loading {}: the load was cancelled ({:.2f} s after the close, {:.1f} of {:.1f} MB read)",
                   what, std::chrono::duration<double>(Clock::now() - t_cancel).count(), double(progress.done) / 1e6,
                   double(progress.total) / 1e6);
      return Ok{};
    }
    const uint64_t done = progress.done, total = progress.total;
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string text =
        total > 0 ? fmt::format("Loading {}: {:.0f} of {:.0f} MB read ({:.1f} s)", what, done / 1e6, total / 1e6, secs)
                  : fmt::format("Loading {} ({:.1f} s)", what, secs);
    IFO_TRY_STATUS(show_progress(text, total > 0 ? float(double(done) / double(total)) : -1.0f));
    ++frames;
  } while (worker.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready);
  IFO_TRY(session, worker.get());
  if (closing()) return Ok{};  // (closed as the read ended: nothing is uploaded)
  const double read_s = std::chrono::duration<double>(Clock::now() - t0).count();
  app::Session& s = model_.session_for_loading();
  vkDeviceWaitIdle(s.ctx->device());  // (a scene loaded in the viewer replaces a session whose work is done)
  session.ctx = std::move(s.ctx);
  s = std::move(session);
  g_ = g;
  r_ = r;
  // The upload in slabs, each shown as it reaches the device; a close stops it.
  const auto t_upload = Clock::now();
  Status shown = Ok{};
  s.upload_progress = [&](uint64_t done, uint64_t total) {
    glfwPollEvents();
    if (closing()) return false;
    const double secs = std::chrono::duration<double>(Clock::now() - t_upload).count();
    const std::string text = fmt::format("Uploading {} to the device: {:.0f} of {:.0f} MB ({:.1f} s)", s.volume_label,
                                         double(done) / 1e6, double(total) / 1e6, secs);
    if (shown) shown = show_progress(text, total > 0 ? float(double(done) / double(total)) : -1.0f);
    spdlog::debug("upload: {:.1f} of {:.1f} MB shown", double(done) / 1e6, double(total) / 1e6);
    ++frames;
    return bool(shown);
  };
  IFO_TRY_STATUS(show_progress(fmt::format("Uploading {} to the device", s.volume_label), 0.0f));
  const Status started = app::start_session(s, g, r, nullptr);
  s.upload_progress = {};
  IFO_TRY_STATUS(shown);
  if (!started && closing()) {
    spdlog::info("closed while uploading {}: the upload was cancelled", s.volume_label);
    return Ok{};
  }
  IFO_TRY_STATUS(started);
  spdlog::info("loaded {} in {:.2f} s (read and checked in {:.2f} s, {:.1f} MB; {} progress frames shown)", s.volume_label,
               std::chrono::duration<double>(Clock::now() - t0).count(), read_s, double(progress.done) / 1e6, frames + 1);
  layout();
  IFO_TRY_STATUS(model_.session_started());
  loaded_ = true;
  glfwSetWindowTitle(window_, model_.title().c_str());
  if (s.level > 0) {
    spdlog::info("showing level {} of {}'s pyramid ({}x{}x{} voxels) while its full resolution loads", s.level, what,
                 s.volume->dims[0], s.volume->dims[1], s.volume->dims[2]);
    preview_start_ = Clock::now();
    load_level(0, full_, full_progress_);
    if (s.volume->mapped && s.level > 1) load_level(s.level - 1, finer_, finer_progress_);
  }
  return Ok{};
}

void Viewer::load_level(int level, std::future<Result<app::Session>>& into, io::ReadProgress& progress) {
  // (a level in the decode cache opens at once; a volume read whole is read once more, for full
  // resolution only)
  app::RenderOptions finer = r_;
  finer.level = level;
  progress.done = 0;
  progress.total = 0;
  progress.cancelled = false;
  into = std::async(std::launch::async, [finer, &progress] {
    const auto t0 = Clock::now();
    auto loaded = app::load_session(finer, &progress);
    spdlog::debug("level {} read and checked behind the preview in {:.2f} s", finer.level,
                  std::chrono::duration<double>(Clock::now() - t0).count());
    return loaded;
  });
}

Status Viewer::refine(Result<app::Session> loaded) {
  if (!loaded) {
    // The preview stays; the reason is the one line the user sees.
    spdlog::error("a finer level cannot be shown: {}", loaded.error().message);
    return Ok{};
  }
  app::Session& s = model_.session_for_loading();
  const int level = s.level;
  // The preview's frame as it is shown now, read back, against the full one's at the same camera;
  // both at a quarter of the pixels (a frame of a large volume streaming its bricks takes seconds).
  const auto compared = [](render::FrameSettings f) {
    f.width = std::max(16, f.width / 2);
    f.height = std::max(16, f.height / 2);
    return f;
  };
  IFO_TRY(before, s.renderer->render(compared(s.frame), app::written_outputs(s)));
  vkDeviceWaitIdle(s.ctx->device());
  app::Session full = std::move(loaded).value();
  full.scene = s.scene;  // (the user's edits of the preview)
  const auto preview_framing = s.framed;
  const int shown_w = s.frame.width, shown_h = s.frame.height;
  full.ctx = std::move(s.ctx);
  s = std::move(full);
  IFO_TRY_STATUS(app::start_session(s, g_, r_, nullptr));
  // (at the size shown: the image's area, which the options' window size is not)
  s.frame.width = shown_w;
  s.frame.height = shown_h;
  // The full resolution at the preview's camera, for the comparison; then framed anew (its occupied
  // extent is a little tighter than the level's), so that what is shown is what a direct load shows.
  const auto own_framing = s.framed;
  s.framed = preview_framing;
  s.set_azimuth_offset(0);
  IFO_TRY(after, s.renderer->render(compared(s.frame), app::written_outputs(s)));
  s.framed = own_framing;
  s.set_azimuth_offset(0);
  IFO_TRY_STATUS(model_.session_started());
  std::string cost;
  // The context image's colour (linear RGBA), then each OPD/dOPD image's.
  if (!after.images.empty() && !before.images.empty() && after.images[0].rgba.size() == before.images[0].rgba.size()) {
    const app::ColourDifference d = app::colour_difference(after.images[0], before.images[0]);
    cost += fmt::format(": {} colour: largest {:.3g}, RMS {:.3g}", after.images[0].instance, d.max, d.rms);
  }
  for (const auto& d : app::opd_differences(after.images, before.images))
    cost += fmt::format("; {} {}: largest {:.3g}, RMS {:.3g} of its largest |value|", d.image, d.channel, d.max_rel, d.rms_rel);
  spdlog::info("refined from level {} to {} ({}x{}x{} voxels) {:.2f} s after the preview; level {} differed from it by{}", level,
               s.level > 0 ? fmt::format("level {}", s.level) : std::string("full resolution"), s.volume->dims[0],
               s.volume->dims[1], s.volume->dims[2], std::chrono::duration<double>(Clock::now() - preview_start_).count(),
               level, cost.empty() ? ": not measured (no image read back)" : cost);
  glfwSetWindowTitle(window_, model_.title().c_str());
  // The next finer level, while full resolution is still loading.
  if (s.level > 1 && full_.valid() && !finer_.valid()) load_level(s.level - 1, finer_, finer_progress_);
  return Ok{};
}

Status Viewer::load_scene_file(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return input_error(fmt::format("{}: no such scene file", file.string()));
  app::RenderOptions r = r_;
  r.scene_file = file.string();
  r.volume_file.clear();
  r.modes.clear();
  // (the image's size, beside the panel)
  const VkRect2D area = image_area();
  r.size = fmt::format("{}x{}", area.extent.width, area.extent.height);
  IFO_TRY_STATUS(load(g_, r));
  model_.set_scene_file(file.string());
  glfwSetWindowTitle(window_, model_.title().c_str());
  spdlog::info("loaded the scene {}", file.string());
  return Ok{};
}

Status Viewer::show_progress(const std::string& text, float fraction) {
  presenter_->begin_ui();
  const float w = std::min(520.0f, float(extent_.width) - 20.0f);
  ImGui::SetNextWindowPos(ImVec2(0.5f * (float(extent_.width) - w), 0.5f * float(extent_.height) - 40.0f), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(w, 0.0f), ImGuiCond_Always);
  ImGui::Begin("Loading", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  ImGui::TextWrapped("%s", text.c_str());
  if (fraction >= 0) ImGui::ProgressBar(fraction, ImVec2(-1.0f, 0.0f));
  ImGui::End();
  ImGui::Render();
  IFO_TRY(remade, presenter_->present(nullptr, {}));
  if (remade) extent_ = presenter_->extent();
  return Ok{};
}

}  // namespace interfero::ui
