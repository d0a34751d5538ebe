// @NAME@'s ray-cast channel (mode_abi.h, IFO_INTEGRAND_GLSL, combine "sum", two floats of state):
// along the ray, the integral of the normalised value and the path length inside the box; stored
// as their ratio, the mean value along the ray. Every name goes through IFO_CH(...), so two
// channels never collide in the fused loop.
void IFO_CH(init)() {}
vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) { return vec4(v * L, L, 0.0, 0.0); }
vec4 IFO_CH(store)(vec4 s) { return vec4(s.y > 0.0 ? s.x / s.y : 0.0); }
