// The viewer's timed recording: movie frame k is the image shown k / 24 s after the start.
#include "viewer_app.hpp"

#include <interfero/io/movie.hpp>

#include <imgui.h>
#include <spdlog/spdlog.h>

#include <chrono>

namespace interfero::ui {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

Status Viewer::write_held(int64_t due) {
  for (; recording_held_.width > 0 && recording_written_ < due; ++recording_written_)
    IFO_TRY_STATUS(recording_->add(recording_held_));
  return Ok{};
}

void Viewer::add_to_recording(io::PngImage shown) {
  // The held image covers every movie frame whose time has come before this one's.
  const double t = std::chrono::duration<double>(Clock::now() - recording_start_).count();
  if (auto st = write_held(int64_t(std::ceil(t * kRecordFps))); !st) {
    // (a window resized while recording: the movie ends with the frames it has)
    spdlog::warn("recording stopped: {}", st.error().message);
    recording_held_ = {};
    if (auto done = record(""); !done) spdlog::error("{}", done.error().message);
    return;
  }
  recording_held_ = std::move(shown);
}

Status Viewer::record(const std::string& mp4, bool window) {
  if (recording_) {
    // The image on screen at the stop, for the time it was shown (one frame at least).
    const double t = std::chrono::duration<double>(Clock::now() - recording_start_).count();
    const Status held = write_held(std::max<int64_t>(recording_written_ + 1, int64_t(std::ceil(t * kRecordFps))));
    recording_held_ = {};
    IFO_TRY_STATUS(held);
    IFO_TRY_STATUS(recording_->finish());
    spdlog::info("recorded {}: {} frames, {:.2f} s at {:g} frames/s", recording_file_, recording_->frames(), t, kRecordFps);
    notices_.add(fmt::format("recorded {} ({} frames, {:.1f} s)", recording_file_, recording_->frames(), t));
    recording_.reset();
    model_.set_full_quality(false);
  }
  if (mp4.empty()) return Ok{};
  std::error_code ec;
  if (fs::path(mp4).has_parent_path()) fs::create_directories(fs::path(mp4).parent_path(), ec);
  const VkRect2D area = image_area();
  const int w = window ? int(extent_.width) : int(area.extent.width), h = window ? int(extent_.height) : int(area.extent.height);
  io::MovieOptions mo;
  mo.fps = kRecordFps;
  IFO_TRY(writer, io::MovieWriter::open(mp4, w, h, mo, model_.session().inputs));
  recording_ = std::move(writer);
  recording_file_ = mp4;
  recording_window_ = window;
  recording_start_ = Clock::now();
  recording_held_ = {};
  recording_written_ = 0;
  // (what is recorded is what a finished picture shows: no reduced drag frames)
  model_.set_full_quality(true);
  model_.invalidate();
  spdlog::info("recording {} to {} ({}x{}, {:g} frames/s by the time each image is shown)",
               window ? "the window" : "the image", mp4, w, h, kRecordFps);
  return Ok{};
}

}  // namespace interfero::ui
