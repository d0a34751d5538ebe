#pragma once
// On-screen notices: one line for every file the viewer writes ("saved to …", "screenshot …"),
// shown for a few seconds over the image's bottom left corner, newest last. Each is logged too.
#include <chrono>
#include <deque>
#include <string>

namespace interfero::ui {

class Notices {
 public:
  using Clock = std::chrono::steady_clock;
  // How long a notice stays on screen.
  static constexpr std::chrono::milliseconds kShown{4000};
  void add(std::string text);
  // Draws the notices still due (between the presenter's begin_ui and ImGui::Render); the older
  // ones go. The loop draws a frame at least every 0.1 s, so a notice leaves on time.
  void draw(int window_height);

 private:
  struct Notice {
    std::string text;
    Clock::time_point until;
  };
  std::deque<Notice> shown_;
};

}  // namespace interfero::ui
