#pragma once
// The compositor's CPU reference: what the device's focus+context pass (FrameOutputs::composite,
// engine/shaders/composite.comp) is tested against, pixel by pixel, from the same lens masks
// (render/composite.hpp).
#include <vector>

#include <interfero/render/composite.hpp>

namespace interfero::render {

// RGBA (linear, [0, 1] display units) of the context with the lenses over it.
std::vector<float> composite_lenses(const ModeImage& context, const std::vector<const ModeImage*>& lenses,
                                    const CompositeOptions& options = {});

}  // namespace interfero::render
