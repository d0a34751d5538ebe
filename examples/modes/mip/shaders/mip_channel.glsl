// The MIP channel's hooks (mode_abi.h, IFO_INTEGRAND_GLSL, combine "max"): each segment offers its
// normalised value; the host keeps the largest, along the ray and across bricks.
void IFO_CH(init)() {}
vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) { return vec4(v); }
// The state starts at -3.4e38 (max's identity): a ray that meets nothing shows 0.
vec4 IFO_CH(store)(vec4 s) { return vec4(max(s.x, 0.0)); }
