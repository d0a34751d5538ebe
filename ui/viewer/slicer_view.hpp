#pragma once
// The slicer's linked orthogonal view: the volume's box seen edge-on to the slab (the slab normal
// points up, the horizontal axis is the camera's view direction projected into the slab's plane,
// so the camera looks from the left), the slab as a band and its two clipping planes as calipers.
// Dragging a plane moves that plane alone (the other stays: centre and thickness follow); dragging
// inside the band moves both. Redrawn every frame from the scene, so it always shows where the slab
// lies in the volume as the box turns, the planes move or the camera orbits.
#include <array>
#include <string>

#include <glm/glm.hpp>

#include <interfero/scene/slicer.hpp>

namespace interfero::ui {

class SlicerView {
 public:
  // Returns true when the user moved a plane. `extent` is the volume's box (length units), `forward`
  // the camera's view direction, `unit` the length unit for the readout.
  bool draw(scene::SlicerSpec& slicer, const std::array<double, 3>& extent, const glm::dvec3& forward,
            const std::string& unit, float height);

 private:
  int dragging_ = -1;  // 0: the lower plane, 1: the upper, 2: the band
  double grab_ = 0;    // where along the normal the drag started, length units
};

// The two planes' positions along the normal (length units from the volume's centre).
inline std::array<double, 2> slab_planes(const scene::SlicerSpec& s) {
  return {s.center - 0.5 * s.thickness, s.center + 0.5 * s.thickness};
}
// Sets the slab from its planes (in either order), at least `min_thickness` apart.
void set_slab_planes(scene::SlicerSpec& s, double a, double b, double min_thickness);

}  // namespace interfero::ui
