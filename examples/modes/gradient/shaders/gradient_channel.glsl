// The gradient channel's hooks (IFO_INTEGRAND_GLSL, combine "sum", two floats of state): along the
// ray, the density gradient's components along the image's right and down axes (central
// differences of the trilinear field half a voxel either side: the neighbourhood it declares).
// Parameters: 0 right (xyz, unit), 1 down (xyz, unit), 2 x: difference distance h (length units),
// y: gain per unit of integrated gradient.
vec3 IFO_CH(right), IFO_CH(down);
float IFO_CH(h);

void IFO_CH(init)() {
  IFO_CH(right) = IFO_PARAM(0).xyz * IFO_PARAM(2).x;
  IFO_CH(down) = IFO_PARAM(1).xyz * IFO_PARAM(2).x;
  IFO_CH(h) = IFO_PARAM(2).x;
}

vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) {
  const float gx = ifo_sample(p + IFO_CH(right)) - ifo_sample(p - IFO_CH(right));
  const float gy = ifo_sample(p + IFO_CH(down)) - ifo_sample(p - IFO_CH(down));
  return vec4(gx, gy, 0.0, 0.0) * (L / (2.0 * IFO_CH(h)));
}

vec3 IFO_CH(hue)(float a) {  // a in [0, 1): a colour wheel
  return clamp(abs(mod(a * 6.0 + vec3(0.0, 4.0, 2.0), 6.0) - 3.0) - 1.0, 0.0, 1.0);
}

// Direction in the image plane as hue, magnitude as brightness.
vec4 IFO_CH(store)(vec4 s) {
  const float m = clamp(length(s.xy) * IFO_PARAM(2).y, 0.0, 1.0);
  return vec4(IFO_CH(hue)((atan(s.y, s.x) + 3.14159265) / 6.2831853) * m, 1.0);
}
