// A test mode emulating a GPU's texture filter: the sheared-pair dOPD through the index map, each
// sample a manual trilinear interpolation of texelFetch'ed texels whose weights are rounded to
// `weight_bits` bits (Vulkan's subTexelPrecisionBits: 8 on most desktop GPUs; 0 = float weights,
// lavapipe's). Lets a test on lavapipe show which results depend on the device's filter precision.
// Parameters: weight_bits (0..16), shear_voxels, shear_angle_deg. Output: the dOPD as colour (x)
// and as the extra channel `dopd`.
#include <interfero/plugin/mode_helper.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace {

// The hooks (GLSL): IFO_PARAM(0) = (base, weight steps 2^bits or 0, ramps, 0); IFO_PARAM(1 + i) = a
// ramp (v0, k, dy, 0) of the index map.
const char* kHooks = R"(
float IFO_CH(map)(float v) {
  float f = IFO_PARAM(0).x;
  for (int i = 0; i < int(IFO_PARAM(0).z); ++i) {
    const vec4 r = IFO_PARAM(1 + i);
    f += r.z * clamp((v - r.x) * r.y, 0.0, 1.0);
  }
  return f;
}
float IFO_CH(texel)(ivec3 i) {
  return texelFetch(u_volume, clamp(i, ivec3(0), textureSize(u_volume, 0) - 1), 0).r * P.norm.x + P.norm.y;
}
// The sampler's trilinear interpolation (texel centres at i + 1/2, clamp to edge), its weights
// rounded to the device's sub-texel steps.
float IFO_CH(value)(vec3 p) {
  const vec3 q = p * P.inv_extent.xyz * vec3(textureSize(u_volume, 0)) - 0.5;
  const vec3 base = floor(q);
  vec3 w = q - base;
  const float steps = IFO_PARAM(0).y;
  if (steps > 0.0) w = floor(w * steps + 0.5) / steps;
  const ivec3 i = ivec3(base);
  const float c00 = mix(IFO_CH(texel)(i), IFO_CH(texel)(i + ivec3(1, 0, 0)), w.x);
  const float c10 = mix(IFO_CH(texel)(i + ivec3(0, 1, 0)), IFO_CH(texel)(i + ivec3(1, 1, 0)), w.x);
  const float c01 = mix(IFO_CH(texel)(i + ivec3(0, 0, 1)), IFO_CH(texel)(i + ivec3(1, 0, 1)), w.x);
  const float c11 = mix(IFO_CH(texel)(i + ivec3(0, 1, 1)), IFO_CH(texel)(i + ivec3(1, 1, 1)), w.x);
  return clamp(mix(mix(c00, c10, w.y), mix(c01, c11, w.y), w.z), 0.0, 1.0);
}
void IFO_CH(init)() {}
vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) { return vec4(IFO_CH(map)(IFO_CH(value)(p)) * L); }
vec4 IFO_CH(sample_pair)(float v, float vt, vec3 p, float L, const bool full) {
  return vec4((IFO_CH(map)(IFO_CH(value)(p)) - IFO_CH(map)(IFO_CH(value)(p + g_shear))) * L);
}
vec4 IFO_CH(sample_twin)(float vt, vec3 p, float L) { return vec4(-IFO_CH(map)(IFO_CH(value)(p)) * L); }
vec4 IFO_CH(store)(vec4 s) { return vec4(s.x, 0.0, 0.0, 1.0); }
)";

class WeightsMode final : public interfero::mode::Mode {
 public:
  explicit WeightsMode(interfero::mode::Params& p) {
    bits_ = int(p.number("weight_bits", 8));
    if (bits_ < 0 || bits_ > 16) throw interfero::mode::ParamError("$.weight_bits: 0 to 16");
    shear_ = p.number("shear_voxels", 0.1);
    angle_ = p.number("shear_angle_deg", 0.0);
  }
  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    struct V4 {
      float x, y, z, w;
    };
    std::vector<V4> params(1);
    const IfoMapPoint* m = frame.index_map;
    const uint32_t n = frame.index_map_count;
    params[0] = {n ? m[0].y : 0.0f, bits_ ? float(1 << bits_) : 0.0f, 0.0f, 0.0f};
    for (uint32_t i = 0; i + 1 < n; ++i) {
      if (m[i + 1].y == m[i].y) continue;
      const double dv = double(m[i + 1].v) - double(m[i].v);
      params.push_back({m[i].v, dv > 0 ? float(1.0 / dv) : 3.0e38f, m[i + 1].y - m[i].y, 0.0f});
    }
    params[0].z = float(params.size() - 1);
    const double a = angle_ * 3.14159265358979323846 / 180.0, amount = shear_ * frame.min_spacing;
    auto ch = interfero::mode::Channel("org.interfero.test.weights" + std::to_string(bits_), kHooks, "weights.glsl")
                  .flags(IFO_CHANNEL_TWIN)
                  .format(IFO_FORMAT_RGBA32F)
                  .params_bytes(params.data(), params.size() * sizeof(V4));
    const IfoResource d = planner.cast({ch}, frame.region, float(amount * std::cos(a)), float(-amount * std::sin(a)))[0];
    interfero::mode::Output out(d, -1.0f, 1.0f);
    out.extra(d, "dopd", frame.length_unit ? frame.length_unit : "");
    planner.set_output(out);
  }
  std::string describe() const override { return "{\"weight_bits\": " + std::to_string(bits_) + "}"; }

 private:
  int bits_ = 8;
  double shear_ = 0.1, angle_ = 0.0;
};

}  // namespace

IFO_EXPORT_MODE(WeightsMode, "weights", "org.interfero.test.weights", "Test mode: emulated filter-weight precision", "1.0")
