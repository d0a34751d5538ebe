// The X-ray channel's store (its integrand is the piecewise-linear absorption map kappa(v), which
// the engine integrates: the state is the line integral of kappa along the ray, 1/length * length).
// Shown as a radiograph: bright where the beam is absorbed, 1 - exp(-integral); alpha carries the
// transmission exp(-integral) itself.
vec4 IFO_CH(store)(vec4 s) {
  const float t = exp(-s.x);
  return vec4(vec3(1.0 - t), t);
}
