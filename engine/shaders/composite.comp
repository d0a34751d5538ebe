#version 450
// The lens compositor (focus+context), the frame's last pass: render/composite.hpp's
// composite_lenses on the device, which the tests hold it to. Each image is mapped from its display
// range to [0, 1]; the lenses are laid over the context in order, each by its mask (1 inside, a
// smoothstep across the feathered rim inside its outline); the outlines are drawn last. Writes the
// linear result (RGBA32F, what `render` writes to composite.exr and .png) and its sRGB encoding
// (RGBA8, what the viewer presents).
layout(local_size_x = 8, local_size_y = 8) in;

// Compiled in (render/passes/composite.cpp): the lens count and the flags (1 outline, 2 the display
// image in B, G, R order, 4 the display ranges from `ranges`: display_range.comp's, found on the
// device, instead of Params'). The frame's size is the output image's.
#ifndef IFO_LENSES
#error "composite.comp is compiled with IFO_LENSES and IFO_FLAGS"
#endif

layout(binding = 0) uniform sampler2D context_image;
layout(binding = 1) uniform sampler2D lens0;
layout(binding = 2) uniform sampler2D lens1;
layout(binding = 3) uniform sampler2D lens2;
layout(binding = 4) uniform sampler2D lens3;
layout(binding = 5) uniform sampler2D lens4;
layout(binding = 6) uniform sampler2D lens5;
layout(binding = 7) uniform sampler2D lens6;
layout(binding = 8) uniform sampler2D lens7;
layout(binding = 9, rgba32f) uniform writeonly image2D composed;
layout(binding = 10, rgba8) uniform writeonly image2D display;
#if (IFO_FLAGS & 4) != 0
layout(binding = 11) uniform sampler2D ranges;  // texel (k, 0): image k's range (0 the context)
#endif

const int kMaxLenses = 8;  // render::kMaxCompositeLenses
const int REGION_FULL = 0, REGION_CIRCLE = 2;

// (a storage buffer: passes/composite.cpp says why)
layout(std430, binding = 15) readonly buffer CompositeParams {
  vec4 outline;        // rgb, half width (pixels)
  vec4 context_range;  // the context's display range: lo, hi
  vec4 region[kMaxLenses];  // x0, y0, x1, y1 (normalised)
  vec4 look[kMaxLenses];    // kind, feather (image heights), display lo, hi
} P;

vec4 lens_texel(int k, ivec2 p) {
  switch (k) {
    case 0: return texelFetch(lens0, p, 0);
    case 1: return texelFetch(lens1, p, 0);
    case 2: return texelFetch(lens2, p, 0);
    case 3: return texelFetch(lens3, p, 0);
    case 4: return texelFetch(lens4, p, 0);
    case 5: return texelFetch(lens5, p, 0);
    case 6: return texelFetch(lens6, p, 0);
    default: return texelFetch(lens7, p, 0);
  }
}

vec3 normalised(vec3 v, vec2 range) {
  return clamp((v - range.x) / (range.y > range.x ? range.y - range.x : 1.0), 0.0, 1.0);
}

// Signed distance (pixels) from the pixel centre to lens k's outline: negative inside.
float lens_distance(int k, vec2 px) {
  const vec4 g = P.region[k];
  const float W = float(imageSize(composed).x), H = float(imageSize(composed).y);
  const float x0 = g.x * W, x1 = g.z * W, y0 = g.y * H, y1 = g.w * H;
  if (int(P.look[k].x) == REGION_CIRCLE) return length(px - vec2(0.5 * (x0 + x1), 0.5 * (y0 + y1))) - 0.5 * (y1 - y0);
  const vec2 q = abs(px - vec2(0.5 * (x0 + x1), 0.5 * (y0 + y1))) - vec2(0.5 * (x1 - x0), 0.5 * (y1 - y0));
  return length(max(q, vec2(0.0))) + min(max(q.x, q.y), 0.0);
}

bool has_size(int k) {
  const vec4 g = P.region[k];
  return int(P.look[k].x) != REGION_FULL && g.z > g.x && g.w > g.y;
}

float lens_weight(int k, vec2 px) {
  if (int(P.look[k].x) == REGION_FULL) return 1.0;
  if (!has_size(k)) return 0.0;  // a lens of zero size shows nothing
  const float d = lens_distance(k, px);
  const float f = P.look[k].y * float(imageSize(composed).y);
  if (f <= 0.0) return d < 0.0 ? 1.0 : 0.0;
  const float t = clamp(-d / f, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

float srgb(float linear) {
  const float c = clamp(linear, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

void main() {
  const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(p, imageSize(composed)))) return;
  const vec2 px = vec2(p) + 0.5;
#if (IFO_FLAGS & 4) != 0
  vec3 c = normalised(texelFetch(context_image, p, 0).rgb, texelFetch(ranges, ivec2(0, 0), 0).xy);
#else
  vec3 c = normalised(texelFetch(context_image, p, 0).rgb, P.context_range.xy);
#endif
  for (int k = 0; k < IFO_LENSES; ++k) {
    const float w = lens_weight(k, px);
    if (w <= 0.0) continue;
#if (IFO_FLAGS & 4) != 0
    const vec2 lens_range = texelFetch(ranges, ivec2(k + 1, 0), 0).xy;
#else
    const vec2 lens_range = P.look[k].zw;
#endif
    c = (1.0 - w) * c + w * normalised(lens_texel(k, p).rgb, lens_range);
  }
  if ((IFO_FLAGS & 1) != 0)
    for (int k = 0; k < IFO_LENSES; ++k) {
      if (!has_size(k)) continue;
      const float d = abs(lens_distance(k, px));
      if (d < P.outline.w + 0.5) {
        const float a = clamp(P.outline.w + 0.5 - d, 0.0, 1.0);
        c = (1.0 - a) * c + a * P.outline.rgb;
      }
    }
  imageStore(composed, p, vec4(c, 1.0));
  const vec3 e = vec3(srgb(c.r), srgb(c.g), srgb(c.b));
  imageStore(display, p, (IFO_FLAGS & 2) != 0 ? vec4(e.bgr, 1.0) : vec4(e, 1.0));
}
