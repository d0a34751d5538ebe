// The multi-wavelength field, evaluated once per frame into an image that the interference pass
// looks up per pixel (the method's weights; distances in pixels between pixel centres and points):
//   lambda(x) = sum_i w_i lambda_i / sum_i w_i,   w_i = 1 / (1 + |x - x_i|)
// One point gives a constant lambda. Include after `#version 450`. Binding 0: the output (R32F).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, r32f) uniform writeonly image2D out_lambda;
layout(set = 0, binding = 15, std140) uniform Params {
  ivec4 count;       // x: number of points (1 .. 32)
  vec4 points[32];   // xy: position in pixels (origin top left, pixel centres at i + 1/2); z: lambda
} P;

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  const vec2 x = vec2(px) + 0.5;
  float sw = 0.0, swl = 0.0;
  for (int i = 0; i < P.count.x; ++i) {
    const float w = 1.0 / (1.0 + length(x - P.points[i].xy));
    sw += w;
    swl += w * P.points[i].z;
  }
  imageStore(out_lambda, px, vec4(swl / sw, 0.0, 0.0, 0.0));
}
