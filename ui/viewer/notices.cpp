#include "notices.hpp"

#include <imgui.h>

#include <spdlog/spdlog.h>

namespace interfero::ui {

void Notices::add(std::string text) {
  spdlog::info("notice: {}", text);
  shown_.push_back({std::move(text), Clock::now() + kShown});
  // (a burst of files: the last few, the screen is not a log)
  while (shown_.size() > 6) shown_.pop_front();
}

void Notices::draw(int window_height) {
  const auto now = Clock::now();
  while (!shown_.empty() && shown_.front().until <= now) shown_.pop_front();
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  const float line = ImGui::GetTextLineHeightWithSpacing() + 4.0f;
  float y = float(window_height) - 10.0f - line * float(shown_.size());
  for (const auto& n : shown_) {
    const ImVec2 size = ImGui::CalcTextSize(n.text.c_str());
    const ImVec2 at(10.0f, y);
    // (a dark box behind the text: readable over any image)
    dl->AddRectFilled(ImVec2(at.x - 4, at.y - 2), ImVec2(at.x + size.x + 4, at.y + size.y + 2), IM_COL32(0, 0, 0, 190), 3.0f);
    dl->AddText(at, IM_COL32(255, 255, 255, 255), n.text.c_str());
    y += line;
  }
}

}  // namespace interfero::ui
