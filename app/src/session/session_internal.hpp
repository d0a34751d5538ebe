#pragma once
// What the session's own files share (load.cpp, start.cpp, session.cpp). Private to app/.
#include <interfero/app/session.hpp>
#include <interfero/app/storage_choice.hpp>

namespace interfero::app {

// The scene's camera on the frame, turned `az_offset` degrees about the vertical (the framed
// orbit's when the session framed one).
void apply_camera(Session& s, double az_offset);
// Under --storage auto, float data's format for the scene as it is: the rounding's criterion, and
// whether R32F texels would stay resident under `budget`.
Result<StorageChoice> auto_float_storage(const Session& s, render::BrickBudget budget);

}  // namespace interfero::app
