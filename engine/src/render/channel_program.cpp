#include <interfero/render/channel_program.hpp>

#include <interfero/graph/frame_graph.hpp>

#include <fmt/format.h>

#include <cmath>
#include <cstring>

namespace interfero::render {

namespace {

constexpr size_t kMaxMapPoints = 64;
constexpr uint32_t kMaxParamBytes = 4096;

const char* combine_name(uint32_t c) {
  switch (c) {
    case IFO_COMBINE_SUM: return "sum";
    case IFO_COMBINE_OVER: return "over";
    case IFO_COMBINE_MAX: return "max";
    case IFO_COMBINE_MIN: return "min";
    default: return "?";
  }
}

std::string check_map(const IfoMapPoint* pts, uint32_t n, const char* what, bool required) {
  if (n == 0) return required ? fmt::format("a piecewise-linear channel needs its {} (1 to {} points)", what, kMaxMapPoints) : "";
  if (!pts) return fmt::format("its {} has {} points and a null pointer", what, n);
  if (n > kMaxMapPoints) return fmt::format("its {} has {} points (at most {})", what, n, kMaxMapPoints);
  for (uint32_t i = 0; i < n; ++i) {
    if (!std::isfinite(pts[i].v) || !std::isfinite(pts[i].y))
      return fmt::format("its {} has a non-finite point {}", what, i);
    if (i > 0 && pts[i].v < pts[i - 1].v)
      return fmt::format("its {} goes back in v at point {} ({} after {})", what, i, pts[i].v, pts[i - 1].v);
  }
  return "";
}

// A map as ramps: m(v) = base + sum_i dy_i * clamp((v - v_i) * inv_dv_i, 0, 1), flat pieces dropped
// (they add nothing). The same form the transfer function and the index map always had.
struct Ramps {
  float base = 0;
  std::vector<std::array<float, 4>> ramps;  // v_i, 1 / dv_i (huge for a jump), dy_i, v_i+1
};
Ramps ramps_of(const std::vector<IfoMapPoint>& m) {
  Ramps r;
  r.base = m.empty() ? 0.0f : m.front().y;
  for (size_t i = 0; i + 1 < m.size(); ++i) {
    if (m[i + 1].y == m[i].y) continue;
    const double dv = double(m[i + 1].v) - double(m[i].v);
    // (v1, the ramp's end, for the exact integrator's bounds tests: v0 for a jump)
    r.ramps.push_back({m[i].v, dv > 0 ? float(1.0 / dv) : 3.0e38f, float(double(m[i + 1].y) - double(m[i].y)), m[i + 1].v});
  }
  return r;
}

const char* state_type(uint32_t n) { return n == 1 ? "float" : n == 2 ? "vec2" : n == 3 ? "vec3" : "vec4"; }
const char* swizzle(uint32_t n) { return n == 1 ? ".x" : n == 2 ? ".xy" : n == 3 ? ".xyz" : ""; }
std::string to_vec4(uint32_t n, const std::string& x) {
  return n == 1 ? "vec4(" + x + ", 0.0, 0.0, 0.0)" : n == 2 ? "vec4(" + x + ", 0.0, 0.0)" : n == 3 ? "vec4(" + x + ", 0.0)" : x;
}

// The hooks of a piecewise-linear channel: its map from its parameters, copied to registers per ray
// (lavapipe does not hoist uniform-array loads out of the sample loop: 125 against 98 ms a frame).
std::string pl_hooks(size_t ramps, bool exact) {
  const size_t n = std::max<size_t>(ramps, 1);
  std::string s = fmt::format("float IFO_CH(base);\nvec4 IFO_CH(ramp)[{}];\n", n);
  s += "void IFO_CH(init)() {\n  IFO_CH(base) = IFO_PARAM(0).x;\n";
  s += fmt::format("  for (int i = 0; i < {}; ++i) IFO_CH(ramp)[i] = IFO_PARAM(1 + i);\n}}\n", ramps);
  s += "float IFO_CH(map)(float v) {\n  float f = IFO_CH(base);\n";
  s += fmt::format("  for (int i = 0; i < {}; ++i) f += IFO_CH(ramp)[i].z * clamp((v - IFO_CH(ramp)[i].x) * IFO_CH(ramp)[i].y, 0.0, 1.0);\n", ramps);
  s += "  return f;\n}\n";
  if (!exact) {
    s += "vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) { return vec4(IFO_CH(map)(v) * L); }\n";
    s += "vec4 IFO_CH(sample_pair)(float v, float vt, vec3 p, float L, const bool full) {\n"
         "  return vec4((IFO_CH(map)(v) - IFO_CH(map)(vt)) * L);\n}\n";
    s += "vec4 IFO_CH(sample_twin)(float vt, vec3 p, float L) { return vec4(-IFO_CH(map)(vt) * L); }\n";
    return s;
  }
  // Exact (engine/shaders/pl_exact.glsl): the map's integral over each lattice piece of the segment
  // [g_seg_a, g_seg_b]; a twin's segment is the same one shifted by the shear.
  // A ramp the piece's bounds (its cell's corners) leave below, above or inside costs nothing or
  // the one integral of f the piece shares; only a ramp's end inside the bounds needs the crossings.
  s += fmt::format(R"(float IFO_CH(piece)(float S) {{
  float r = IFO_CH(base) * S, integral_f = 0.0;
  bool have_integral = false;
  for (int i = 0; i < {}; ++i) {{
    const vec4 q = IFO_CH(ramp)[i];  // v0, k, dy, v1
    if (g_cell_max <= q.x) continue;
    if (g_cell_min >= q.w) {{
      r += q.z * S;
    }} else if (g_cell_min >= q.x && g_cell_max <= q.w) {{
      if (!have_integral) {{
        integral_f = ifo_f_int(0.0, S);
        have_integral = true;
      }}
      r += q.z * q.y * (integral_f - q.x * S);
    }} else {{
      r += q.z * ifo_ramp_integral(ifo_piece_slope(), S, q.x, q.y);
    }}
  }}
  return r;
}}
)",
                   ramps);
  s += R"(float IFO_CH(exact)(vec3 a, vec3 b) {
  const float len = distance(a, b);
  if (!(len > 0.0)) return 0.0;
  const vec3 qa = ifo_lattice(a);
  const vec3 dq = (ifo_lattice(b) - qa) / len;  // lattice units per length unit
  ivec3 cell = ivec3(floor(qa));
  ivec3 stepv = ivec3(0);
  vec3 t_next = vec3(3.0e38), t_delta = vec3(3.0e38);
  for (int ax = 0; ax < 3; ++ax) {
    if (dq[ax] > 0.0) {
      stepv[ax] = 1;
      t_next[ax] = (float(cell[ax] + 1) - qa[ax]) / dq[ax];
      t_delta[ax] = 1.0 / dq[ax];
    } else if (dq[ax] < 0.0) {
      // (on a plane going down: the cell below)
      if (float(cell[ax]) == qa[ax]) cell[ax] -= 1;
      stepv[ax] = -1;
      t_next[ax] = (float(cell[ax]) - qa[ax]) / dq[ax];
      t_delta[ax] = -1.0 / dq[ax];
    }
  }
  float s = 0.0, total = 0.0;
  for (int guard = 0; guard < 4096; ++guard) {
    const float e = min(min(t_next.x, t_next.y), min(t_next.z, len));
    if (e > s) {
      // (all eight corners a piece: keeping the face two cells share was measured 2.3x slower on
      // lavapipe, whose SIMD lanes then run every axis's branch)
      ifo_load_piece(cell, qa + dq * s - vec3(cell), dq);
      total += IFO_CH(piece)(e - s);
      s = e;
    }
    if (e >= len) break;
    if (t_next.x <= t_next.y && t_next.x <= t_next.z) { cell.x += stepv.x; t_next.x += t_delta.x; }
    else if (t_next.y <= t_next.z) { cell.y += stepv.y; t_next.y += t_delta.y; }
    else { cell.z += stepv.z; t_next.z += t_delta.z; }
  }
  return total;
}
vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) { return vec4(IFO_CH(exact)(g_seg_a, g_seg_b)); }
vec4 IFO_CH(sample_pair)(float v, float vt, vec3 p, float L, const bool full) {
  return vec4(IFO_CH(exact)(g_seg_a, g_seg_b) - IFO_CH(exact)(g_seg_a + g_shear, g_seg_b + g_shear));
}
vec4 IFO_CH(sample_twin)(float vt, vec3 p, float L) { return vec4(-IFO_CH(exact)(g_seg_a, g_seg_b)); }
)";
  return s;
}

}  // namespace

uint64_t ChannelSpec::key() const {
  uint64_t h = graph::hash_bytes(identity.data(), identity.size());
  h = graph::hash_bytes(source.data(), source.size(), h);
  const uint32_t fields[5] = {integrand, combine, state_size, flags, format};
  h = graph::hash_bytes(fields, sizeof fields, h);
  h = graph::hash_bytes(params.data(), params.size() * sizeof(params[0]), h);
  h = graph::hash_bytes(map.data(), map.size() * sizeof(IfoMapPoint), h);
  h = graph::hash_bytes(empty_map.data(), empty_map.size() * sizeof(IfoMapPoint), h);
  h = graph::hash_bytes(&never_empty, sizeof never_empty, h);
  return graph::hash_bytes(&neighbourhood_voxels, sizeof neighbourhood_voxels, h);
}

ChannelCheck check_channel(const IfoChannelDesc& d) {
  ChannelCheck r;
  auto fail = [&](std::string why) {
    r.error = std::move(why);
    return r;
  };
  if (d.struct_size < sizeof(IfoChannelDesc))
    return fail(fmt::format("the channel's struct_size {} is below {}", d.struct_size, sizeof(IfoChannelDesc)));
  if (!d.identity || !*d.identity) return fail("a channel without an identity");
  ChannelSpec& s = r.spec;
  s.identity = d.identity;
  const std::string who = "channel " + s.identity;
  if (d.integrand != IFO_INTEGRAND_GLSL && d.integrand != IFO_INTEGRAND_PIECEWISE_LINEAR)
    return fail(fmt::format("{}: integrand {} is neither IFO_INTEGRAND_GLSL nor IFO_INTEGRAND_PIECEWISE_LINEAR", who, d.integrand));
  s.integrand = d.integrand;
  if (d.integrand == IFO_INTEGRAND_GLSL && (!d.glsl_source || !*d.glsl_source))
    return fail(who + ": a GLSL channel without GLSL source (its hooks)");
  if (d.glsl_source) s.source = d.glsl_source;
  s.source_name = d.source_name && *d.source_name ? d.source_name : s.identity;
  if (d.combine < IFO_COMBINE_SUM || d.combine > IFO_COMBINE_MIN)
    return fail(fmt::format("{}: combine {} is not one of IFO_COMBINE_SUM, OVER, MAX, MIN", who, d.combine));
  s.combine = d.combine;
  if (d.state_size < 1 || d.state_size > 4) return fail(fmt::format("{}: {} floats of state (1 to 4)", who, d.state_size));
  s.state_size = d.state_size;
  if (s.combine == IFO_COMBINE_OVER && s.state_size != 4)
    return fail(fmt::format("{}: an \"over\" channel composites (rgb * a, a): its state is 4 floats, not {}", who, s.state_size));
  constexpr uint32_t known = IFO_CHANNEL_TWIN | IFO_CHANNEL_WHOLE_RAY | IFO_CHANNEL_COMPENSATED_OUTPUT;
  if (d.flags & ~known) return fail(fmt::format("{}: unknown flags 0x{:x}", who, d.flags & ~known));
  if ((d.flags & IFO_CHANNEL_COMPENSATED_OUTPUT) &&
      (d.combine != IFO_COMBINE_SUM || d.state_size != 1 || d.output_format != IFO_FORMAT_RGBA32F))
    return fail(who + ": IFO_CHANNEL_COMPENSATED_OUTPUT needs a one-float \"sum\" channel with an RGBA32F output "
                      "(x: the rounded sum, y: its remainder)");
  s.flags = d.flags;
  if (s.twin() && s.combine != IFO_COMBINE_SUM)
    return fail(fmt::format("{}: a twin channel sums (primary minus twin); combine \"{}\" has no difference", who,
                            combine_name(s.combine)));
  if (s.integrand == IFO_INTEGRAND_PIECEWISE_LINEAR && (s.combine != IFO_COMBINE_SUM || s.state_size != 1))
    return fail(who + ": a piecewise-linear channel is one float, summed");
  if (d.output_format != IFO_FORMAT_R32F && d.output_format != IFO_FORMAT_RGBA32F)
    return fail(fmt::format("{}: output format {} is not IFO_FORMAT_R32F or IFO_FORMAT_RGBA32F", who, d.output_format));
  s.format = d.output_format;
  if (s.format == IFO_FORMAT_R32F && s.state_size > 1)
    return fail(fmt::format("{}: an R32F image cannot carry {} floats of state between bricks", who, s.state_size));
  if (d.params_size % 16 != 0 || d.params_size > kMaxParamBytes || (d.params_size && !d.params))
    return fail(fmt::format("{}: a {}-byte parameter block (vec4s: a multiple of 16, at most {})", who, d.params_size,
                            kMaxParamBytes));
  s.params.resize(d.params_size / 16);
  if (d.params_size) std::memcpy(s.params.data(), d.params, d.params_size);
  for (const auto& p : s.params)
    for (float x : p)
      if (!std::isfinite(x)) return fail(who + ": a non-finite parameter");
  if (auto e = check_map(d.map, d.map_count, "map", s.integrand == IFO_INTEGRAND_PIECEWISE_LINEAR); !e.empty())
    return fail(who + ": " + e);
  if (auto e = check_map(d.empty_map, d.empty_map_count, "empty map", false); !e.empty()) return fail(who + ": " + e);
  if (s.integrand == IFO_INTEGRAND_PIECEWISE_LINEAR) s.map.assign(d.map, d.map + d.map_count);
  if (d.empty_map_count) s.empty_map.assign(d.empty_map, d.empty_map + d.empty_map_count);
  else if (s.integrand == IFO_INTEGRAND_PIECEWISE_LINEAR) s.empty_map = s.map;
  s.never_empty = s.empty_map.empty();
  if (!(d.neighbourhood_voxels >= 0 && d.neighbourhood_voxels <= 16))
    return fail(fmt::format("{}: a neighbourhood of {} voxels (0 to 16)", who, d.neighbourhood_voxels));
  s.neighbourhood_voxels = d.neighbourhood_voxels;
  return r;
}

std::array<float, 4> combine_identity(uint32_t combine) {
  if (combine == IFO_COMBINE_MAX) return {-3.4e38f, -3.4e38f, -3.4e38f, -3.4e38f};
  if (combine == IFO_COMBINE_MIN) return {3.4e38f, 3.4e38f, 3.4e38f, 3.4e38f};
  return {0, 0, 0, 0};
}

ChannelProgram channel_program(const std::vector<ChannelSpec>& channels, bool exact) {
  ChannelProgram prog;
  prog.can_terminate = !channels.empty();
  for (const auto& c : channels) {
    prog.twin = prog.twin || c.twin();
    prog.can_terminate = prog.can_terminate && c.terminates();
  }
  std::string& g = prog.glsl;
  // Hooks, each channel in its own names.
  for (size_t i = 0; i < channels.size(); ++i) {
    const auto& c = channels[i];
    const size_t base = prog.params.size();
    g += fmt::format("// channel {}: {} ({})\n#define IFO_CH(name) ch{}_##name\n#define IFO_PARAM(k) ifo_channel_params[{} + (k)]\n",
                     i, c.identity, c.source_name, i, base);
    if (c.integrand == IFO_INTEGRAND_PIECEWISE_LINEAR) {
      const Ramps r = ramps_of(c.map);
      prog.params.push_back({r.base, 0, 0, 0});
      prog.params.insert(prog.params.end(), r.ramps.begin(), r.ramps.end());
      const size_t own = prog.params.size();
      prog.params.insert(prog.params.end(), c.params.begin(), c.params.end());
      g += pl_hooks(r.ramps.size(), exact);
      prog.pl_exact = prog.pl_exact || exact;
      // A store of the channel's own reads its parameters after the map's.
      g += fmt::format("#undef IFO_PARAM\n#define IFO_PARAM(k) ifo_channel_params[{} + (k)]\n", own);
      g += c.source.empty() ? std::string("vec4 IFO_CH(store)(vec4 s) { return s; }\n") : "#line 1\n" + c.source + "\n";
    } else {
      prog.params.insert(prog.params.end(), c.params.begin(), c.params.end());
      g += "#line 1\n" + c.source + "\n";
    }
    g += "#undef IFO_CH\n#undef IFO_PARAM\n";
  }
  if (prog.params.empty()) prog.params.push_back({0, 0, 0, 0});
  // The glue: state, combine, outputs.
  g += "// glue\n";
  const bool guard = !prog.can_terminate || channels.size() > 1;
  std::string begin, load, done, primary, pair, twin, end;
  for (size_t i = 0; i < channels.size(); ++i) {
    const auto& c = channels[i];
    const uint32_t n = c.state_size;
    const char* T = state_type(n);
    const char* sw = swizzle(n);
    const auto id = combine_identity(c.combine);
    g += fmt::format("{} ifo_s{};\n", T, i);
    g += fmt::format("layout(set = 0, binding = {}, {}) uniform IFO_OUT_ACCESS image2D ifo_out{};\n", kFirstOutputBinding + i,
                     c.format == IFO_FORMAT_R32F ? "r32f" : "rgba32f", i);
    begin += fmt::format("  ifo_s{} = {}({:.9g});\n  ch{}_init();\n", i, T, id[0], i);
    if (c.compensated()) {
      // Both words carried between bricks: the sum and its compensation.
      load += fmt::format("  {{\n    const vec4 t = imageLoad(ifo_out{0}, px);\n    ifo_s{0} = t.x;\n    ifo_c{0} = t.y;\n  }}\n", i);
    } else {
      load += fmt::format("  ifo_s{} = imageLoad(ifo_out{}, px){};\n", i, i, sw);
    }
    std::string add;  // how a contribution x (a vec4 expression) joins the state
    std::string fin = fmt::format("ifo_s{}", i);
    switch (c.combine) {
      case IFO_COMBINE_SUM:
        // Kahan: every value `precise`, so nothing is reassociated or fused away (SPIR-V NoContraction);
        // a `precise` global with an initializer makes glslang 12 emit invalid SPIR-V, so the
        // precision lives on the temporaries.
        g += fmt::format("{0} ifo_c{1};\nvoid ifo_add{1}({0} x) {{\n  precise {0} y = x - ifo_c{1};\n  precise {0} t = ifo_s{1} + y;\n"
                         "  precise {0} c = (t - ifo_s{1}) - y;\n  ifo_c{1} = c;\n  ifo_s{1} = t;\n}}\n",
                         T, i);
        begin += fmt::format("  ifo_c{} = {}(0.0);\n", i, T);
        add = fmt::format("ifo_add{}(({}){})", i, "{}", sw);
        fin = fmt::format("ifo_fin{}", i);
        end += fmt::format("  precise {} ifo_fin{} = ifo_s{} - ifo_c{};\n", T, i, i, i);
        if (c.compensated()) {
          // The two words: the rounded sum and what rounding it left (an exact two-sum).
          end += fmt::format("  precise float ifo_lo{0} = (ifo_s{0} - ifo_fin{0}) - ifo_c{0};\n", i);
        }
        break;
      case IFO_COMBINE_OVER:
        add = fmt::format("ifo_s{0} += (1.0 - ifo_s{0}.a) * ({1})", i, "{}");
        if (c.terminates()) done += fmt::format(" && ifo_s{}.a >= P.norm.z", i);
        break;
      case IFO_COMBINE_MAX: add = fmt::format("ifo_s{0} = max(ifo_s{0}, ({1}){2})", i, "{}", sw); break;
      case IFO_COMBINE_MIN: add = fmt::format("ifo_s{0} = min(ifo_s{0}, ({1}){2})", i, "{}", sw); break;
    }
    auto apply = [&](const std::string& x) { return fmt::format(fmt::runtime(add), x); };
    std::string pri = apply(fmt::format("ch{}_sample(v, p, L, full)", i));
    if (c.combine == IFO_COMBINE_OVER && guard) pri = fmt::format("if (!(ifo_s{}.a >= P.norm.z)) {}", i, pri);
    primary += "  " + pri + ";\n";
    if (c.twin()) {
      pair += "  " + apply(fmt::format("ch{}_sample_pair(v, vt, p, L, full)", i)) + ";\n";
      twin += "  " + apply(fmt::format("ch{}_sample_twin(vt, p, L)", i)) + ";\n";
    } else {
      pair += "  " + pri + ";\n";
    }
    if (c.compensated())
      end += fmt::format("  imageStore(ifo_out{0}, px, last ? ch{0}_store(vec4(ifo_fin{0}, ifo_lo{0}, 0.0, 0.0)) : "
                         "vec4(ifo_s{0}, ifo_c{0}, 0.0, 0.0));\n",
                         i);
    else
      end += fmt::format("  imageStore(ifo_out{}, px, last ? ch{}_store({}) : {});\n", i, i, to_vec4(n, fin), to_vec4(n, fin));
  }
  g += "#ifdef BARE_SAMPLING\nvec2 g_bare = vec2(0.0);\n#endif\n";
  g += "void ifo_begin() {\n" + begin + "}\n";
  g += "#ifdef BRICK_AXIS\nvoid ifo_load(ivec2 px) {\n" + load + "}\n#endif\n";
  g += prog.can_terminate ? "bool ifo_done() { return true" + done + "; }\n" : "bool ifo_done() { return false; }\n";
  g += "bool ifo_primary(float v, vec3 p, float L, const bool full) {\n" + primary + "  return ifo_done();\n}\n";
  if (prog.twin) {
    g += "void ifo_pair(float v, float vt, vec3 p, float L, const bool full) {\n" + pair + "}\n";
    g += "void ifo_twin(float vt, vec3 p, float L) {\n" + twin + "}\n";
  }
  g += "void ifo_end(ivec2 px, bool last) {\n#ifdef BARE_SAMPLING\n  imageStore(ifo_out0, px, vec4(g_bare, 0.0, 0.0));\n#else\n" +
       end + "#endif\n}\n";
  return prog;
}

std::string ray_cast_source(const ChannelProgram& prog, size_t channels, const RayCastVariant& v) {
  std::string src = "#version 450\n#extension GL_GOOGLE_include_directive : require\n";
  auto def = [&](const std::string& name, const std::string& value) { src += "#define " + name + " " + value + "\n"; };
  def("IFO_ABI_VERSION", std::to_string(IFO_MODE_ABI_VERSION));
  def("IFO_CHANNELS", std::to_string(channels));
  def("IFO_PARAM_VEC4S", std::to_string(prog.params.size()));
  if (prog.twin) def("IFO_TWIN", "1");
  if (prog.pl_exact) def("IFO_PL_EXACT", "1");
  if (prog.can_terminate) def("IFO_CAN_TERMINATE", "1");
  if (v.step_is_ref) def("IFO_STEP_IS_REF", "1");
  if (v.bare) def("BARE_SAMPLING", "1");
  if (v.slab) def("SLAB", "1");
  if (v.brick_axis >= 0) def("BRICK_AXIS", std::to_string(v.brick_axis));
  // Bricks read what the earlier bricks left and write it back.
  def("IFO_OUT_ACCESS", v.brick_axis >= 0 ? "" : "writeonly");
  if (v.skip) def("SKIP_EMPTY", "1");
  if (v.float64) def("RAY_SETUP_DOUBLE", "1");
  return src + "#include \"ray_head.glsl\"\n" + prog.glsl + "#include \"ray_loop.glsl\"\n";
}

}  // namespace interfero::render
