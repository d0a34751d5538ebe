#pragma once
// Focus+context: lenses (screen regions showing another mode) over the context mode, VolumeShop
// style. Each image is first mapped from its mode's display range to [0, 1], then the lenses are
// laid over the context in order (the later lens wins where they overlap), each weighted by its
// mask: 1 inside, 0 outside, falling monotonically (smoothstep) across the feathered rim, which lies
// inside the lens's outline. The outline is drawn last. The device's compositor
// (FrameOutputs::composite, engine/shaders/composite.comp) does it; its CPU reference is
// reference/'s composite_lenses.

#include <vector>

#include <interfero/plugin/mode_abi.h>
#include <interfero/render/renderer.hpp>

namespace interfero::render {

// The lens mask at a pixel centre (px, py) of a width x height image, in [0, 1].
double lens_weight(const IfoRegion& region, int width, int height, double px, double py);
// Signed distance (pixels) from the pixel centre to the lens outline: negative inside.
double lens_distance(const IfoRegion& region, int width, int height, double px, double py);

// A circle of radius r (image heights) at (cx, cy) and a rectangle, as IfoRegions.
IfoRegion circle_region(double cx, double cy, double r, double feather, int width, int height);
IfoRegion rect_region(double x, double y, double w, double h, double feather);

}  // namespace interfero::render
