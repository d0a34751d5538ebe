#pragma once
// Scripted viewer sessions (`view --script FILE`, the viewer's tests under Xvfb): one command a
// line, `#` starts a comment, each run after a frame is shown. The commands drive the viewer model
// and the interaction as the panel and the mouse do; what belongs to the window (its size, a grab,
// the panel's docking, a frame drawn now, loading a scene behind the progress bar) is asked of the
// host.
//   wait N | wait-drag | wait-input N | wait-edits N (in all) | wait-file FILE | mode NAME | lens add MODE CX CY R | lens move I CX CY |
//   lens resize I R | lens set I KEY VALUE | lens remove I | slab CENTRE THICKNESS | slab off |
//   slab-plane 0|1 POS | orbit DAZ DEL | view +x | ortho on|off | zoom FACTOR | pan DX DY (image
//   heights) | set KEY VALUE (a context-mode parameter; a failure stops the script) | edit KEY VALUE
//   (the same as the panel makes it: a refusal is shown and undone) | drag DX DY |
//   tf-opacity I A | index-scale F | contrast auto|mode|LO HI | wl-point U V | wl-set I LAMBDA | load FILE | resize W H |
//   dock left|right | panel on|off | open SECTION | close SECTION | grab FILE (the window as shown) |
//   screenshot FILE | save FILE | measure-drag N | measure-frame N | measure-lambda |
//   record FILE.mp4 [window] (what is shown, timed, until) | record stop |
//   locate BUTTON FILE (where the panel drew it, "x y" window pixels) |
//   copy FROM TO | sleep MS | expect-error TEXT | memory LABEL | quit
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "interaction.hpp"
#include "panel.hpp"
#include "viewer_model.hpp"

namespace interfero::ui {

class ScriptHost {
 public:
  virtual ~ScriptHost() = default;
  // One frame as the loop draws it: the panel, the frame composed, presented. Returns its time, ms.
  virtual Result<double> frame() = 0;
  virtual Status load_scene(const std::filesystem::path& file) = 0;
  virtual void resize_window(int width, int height) = 0;
  virtual bool can_grab() const = 0;
  virtual void grab_next(const std::string& png) = 0;
  // What is shown from now on into an H.264 movie (io/movie.hpp), timed: at a fixed rate, each
  // movie frame the image shown at its time; the image's area at full quality, or with `window` the
  // window as shown (the panel too). "" stops and finishes it.
  virtual Status record(const std::string& mp4, bool window = false) = 0;
  virtual Panel& panel() = 0;
  virtual void quit() = 0;
};

class Script {
 public:
  Script(ViewerModel& model, Interaction& input, ScriptHost& host) : m_(model), input_(input), host_(host) {}
  Status load(const std::string& file);
  // After a frame is shown: the next command, unless a wait holds it.
  Status step();
  // Commands left, or a wait under way.
  bool active() const {
    return pos_ < lines_.size() || wait_frames_ > 0 || waiting_input_ || wait_edits_ >= 0 || !wait_file_.empty();
  }

 private:
  Status run(const std::string& line);
  Status measure_drag(int n);
  Status measure_frame(int n);
  Status measure_lambda();
  ViewerModel& m_;
  Interaction& input_;
  ScriptHost& host_;
  std::string file_;
  std::vector<std::string> lines_;
  size_t pos_ = 0;
  int wait_frames_ = 0;
  bool waiting_input_ = false;
  int wait_inputs_ = 0;  // 0: the first drag
  int wait_edits_ = -1;  // wait-edits: the model's edit count waited for
  int edits_at_start_ = -1;
  std::string wait_file_;  // wait-file
  std::chrono::steady_clock::time_point waiting_since_{};
};

}  // namespace interfero::ui
