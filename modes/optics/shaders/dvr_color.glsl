// The DVR colour channel's hooks (mode_abi.h, IFO_INTEGRAND_GLSL, combine "over"): the scene's
// transfer function as a sum of clamped ramps, evaluated exactly from its control points (a 1D
// lookup texture's second filtered fetch per sample cost more than this arithmetic: 85 against
// ~58 ms a frame), copied to registers once per ray, and the opacity corrected for the segment:
//   alpha_seg = 1 - (1 - alpha_tf)^(L / ref),  ref = one voxel of the smallest spacing.
// The host defines DVR_TF_SEGMENTS (the non-flat segments, so the loop unrolls) before this source.
// Parameters: 0 the base colour, 1 the background (rgb), then per segment a slope and (t_i, 1/dt_i).
vec4 IFO_CH(base);
vec4 IFO_CH(slope)[max(DVR_TF_SEGMENTS, 1)];
vec2 IFO_CH(seg)[max(DVR_TF_SEGMENTS, 1)];

void IFO_CH(init)() {
  IFO_CH(base) = IFO_PARAM(0);
  for (int i = 0; i < DVR_TF_SEGMENTS; ++i) {
    IFO_CH(slope)[i] = IFO_PARAM(2 + 2 * i);
    IFO_CH(seg)[i] = IFO_PARAM(3 + 2 * i).xy;
  }
}

vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) {
  vec4 c = IFO_CH(base);
  for (int i = 0; i < DVR_TF_SEGMENTS; ++i) c += IFO_CH(slope)[i] * clamp((v - IFO_CH(seg)[i].x) * IFO_CH(seg)[i].y, 0.0, 1.0);
  float a = clamp(c.a, 0.0, 1.0);
#ifdef IFO_STEP_IS_REF
  if (!full) a = 1.0 - pow(1.0 - a, L * ifo_inv_ref_length());
#else
  a = 1.0 - pow(1.0 - a, L * ifo_inv_ref_length());
#endif
  return vec4(a * c.rgb, a);
}

// Premultiplied colour over the background.
vec4 IFO_CH(store)(vec4 s) { return vec4(s.rgb + (1.0 - s.a) * IFO_PARAM(1).rgb, s.a); }
