#pragma once
// What the default orbit camera frames: the specimen within the cells the scene's full-frame modes
// can add something to (render::Renderer::occupied_cells), not the medium's noise spikes. A cell
// frames when 9 or more of its 26 neighbours are occupied too, in a connected group of at least 4
// cells and 1 % of the largest (framing.cpp says why); the rest still render, they are only left
// out of the framing.
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include <interfero/render/renderer.hpp>

namespace interfero::app {

struct Occupied {
  glm::dvec3 lo{0}, hi{0};          // the kept cells' bounding box (world)
  std::vector<glm::dvec3> corners;  // the corners of the kept cells on the occupancy's surface
  size_t left_out = 0;              // occupied cells in groups too small to frame
};

// Nothing when no cell is kept.
std::optional<Occupied> occupied_extent(const render::Renderer::OccupiedCells& cells);

}  // namespace interfero::app
