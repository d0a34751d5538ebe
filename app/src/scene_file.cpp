#include <interfero/core/json.hpp>
#include <interfero/app/scene_file.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace interfero::app {

using namespace interfero::scene;  // (the engine's scene types: Volume, Camera, TransferFunction, ...)

namespace {

// Ordered, so that "modes" keeps the order the file gives (lenses stack in it).
using json = nlohmann::ordered_json;

// Reads one JSON object strictly: every key must be consumed, values are type- and range-checked,
// and every error names the JSON path.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string path) : j_(j), path_(std::move(path)) {}
  static Result<ObjectReader> of(const json& j, const std::string& path) {
    if (!j.is_object()) return input_error(fmt::format("{}: must be an object", path));
    return ObjectReader(j, path);
  }
  bool has(const char* key) const { return j_.contains(key); }
  std::string path(const char* key) const { return path_ + "." + key; }
  const json& at(const char* key) {
    used_.insert(key);
    return j_.at(key);
  }
  Result<double> number(const char* key, double fallback, double lo, double hi) {
    if (!has(key)) return fallback;
    const json& v = at(key);
    if (!v.is_number()) return input_error(fmt::format("{}: must be a number", path(key)));
    double d = v.get<double>();
    if (!std::isfinite(d) || d < lo || d > hi)
      return input_error(fmt::format("{}: {} is out of range [{}, {}]", path(key), d, lo, hi));
    return d;
  }
  Result<std::string> string(const char* key, const std::string& fallback) {
    if (!has(key)) return fallback;
    const json& v = at(key);
    if (!v.is_string()) return input_error(fmt::format("{}: must be a string", path(key)));
    return v.get<std::string>();
  }
  Status finish() const {
    for (const auto& [k, v] : j_.items())
      if (!used_.count(k)) return input_error(fmt::format("{}.{}: unknown key", path_, k));
    return Ok{};
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
};

Result<std::vector<double>> number_array(const json& v, const std::string& path, size_t n, double lo, double hi) {
  if (!v.is_array() || v.size() != n) return input_error(fmt::format("{}: must be an array of {} numbers", path, n));
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    if (!v[i].is_number()) return input_error(fmt::format("{}[{}]: must be a number", path, i));
    double d = v[i].get<double>();
    if (!std::isfinite(d) || d < lo || d > hi)
      return input_error(fmt::format("{}[{}]: {} is out of range [{}, {}]", path, i, d, lo, hi));
    out.push_back(d);
  }
  return out;
}

Status parse_volume(const json& j, const std::filesystem::path& base, Scene& s) {
  IFO_TRY(r, ObjectReader::of(j, "$.volume"));
  IFO_TRY(file, r.string("file", ""));
  IFO_TRY(phantom, r.string("phantom", ""));
  IFO_TRY(size, r.number("size", 160, 2, 1024));
  if (file.empty() == phantom.empty())
    return input_error("$.volume: give exactly one of \"file\" and \"phantom\"");
  if (!file.empty() && r.has("size")) return input_error("$.volume.size: only a phantom takes a size");
  if (size != std::floor(size)) return input_error("$.volume.size: must be a whole number of voxels");
  s.volume.file = file.empty() ? "" : (base / file).lexically_normal().string();
  s.volume.phantom = phantom;
  s.volume.phantom_size = int64_t(size);
  if (r.has("dims")) {
    if (!file.empty()) return input_error("$.volume.dims: only a phantom takes dimensions");
    if (r.has("size")) return input_error("$.volume: give \"size\" or \"dims\", not both");
    IFO_TRY(d, number_array(r.at("dims"), "$.volume.dims", 3, 2, 8192));
    for (int a = 0; a < 3; ++a) {
      if (d[size_t(a)] != std::floor(d[size_t(a)]))
        return input_error(fmt::format("$.volume.dims[{}]: must be a whole number of voxels", a));
      s.volume.phantom_dims[size_t(a)] = int64_t(d[size_t(a)]);
    }
  }
  return r.finish();
}

// Every camera value, whichever path it comes by (a scene file, the Python module's camera dict),
// is checked here. The field of view's bounds keep the frame showing the specimen, not merely
// finite: at 0 the view has no height, and past 160 degrees the box's near corners take the frame
// while the specimen at its centre shrinks to nothing (the 48^3 cell at 64x48 covered 24 % of the
// pixels at 30 degrees, 2.8 % at 150, 1.3 % at 160, 0.4 % at 170 and none at 179, which the scene
// file took). An elevation of exactly +-90 is fine (look_at picks another up axis there).
Result<CameraSpec> read_camera(const json& j, const CameraSpec& base, const std::string& where) {
  IFO_TRY(r, ObjectReader::of(j, where));
  IFO_TRY(view, r.string("view", base.view));
  IFO_TRY(proj, r.string("projection", base.orthographic ? "orthographic" : "perspective"));
  IFO_TRY(az, r.number("azimuth_deg", base.azimuth_deg, -36000, 36000));
  IFO_TRY(el, r.number("elevation_deg", base.elevation_deg, -90, 90));
  IFO_TRY(fov, r.number("fov_deg", base.fov_deg, kMinFovDeg, kMaxFovDeg));
  IFO_TRY(zoom, r.number("zoom", base.zoom, 0.01, 1000));
  std::array<double, 2> pan = base.pan;
  if (r.has("pan")) {
    IFO_TRY(p, number_array(r.at("pan"), where + ".pan", 2, -100, 100));
    pan = {p[0], p[1]};
  }
  IFO_TRY(fit, r.string("fit", base.fit));
  if (fit != "occupied" && fit != "box")
    return input_error(fmt::format("{}.fit: '{}' is neither \"occupied\" nor \"box\"", where, fit));
  if (proj != "perspective" && proj != "orthographic")
    return input_error(fmt::format("{}.projection: '{}' is neither \"perspective\" nor \"orthographic\"", where, proj));
  static const std::set<std::string> views = {"", "+x", "-x", "+y", "-y", "+z", "-z"};
  if (!views.count(view)) return input_error(fmt::format("{}.view: '{}' is not one of +x -x +y -y +z -z", where, view));
  // (the angles the framing was fitted at, when the camera has turned since: a saved view frames
  // as it did)
  std::optional<std::array<double, 2>> fit_at = base.fit_at_deg;
  if (r.has("fit_at_deg")) {
    IFO_TRY(a, number_array(r.at("fit_at_deg"), where + ".fit_at_deg", 2, -36000, 36000));
    if (a[1] < -90 || a[1] > 90) return input_error(where + ".fit_at_deg[1]: an elevation must lie in [-90, 90]");
    fit_at = std::array<double, 2>{a[0], a[1]};
  }
  if (!view.empty() && (r.has("azimuth_deg") || r.has("elevation_deg") || r.has("fov_deg") || r.has("projection") ||
                        r.has("fit") || r.has("fit_at_deg")))
    return input_error(where + ": an axis \"view\" is orthographic, one pixel a voxel, and takes no angles, projection or fit");
  IFO_TRY_STATUS(r.finish());
  return CameraSpec{view, proj == "orthographic", az, el, fov, zoom, pan, fit, fit_at};
}

Status parse_tf(const json& j, Scene& s) {
  if (!j.is_array()) return input_error("$.transfer_function: must be an array of control points");
  std::vector<TfPoint> pts;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string path = fmt::format("$.transfer_function[{}]", i);
    IFO_TRY(r, ObjectReader::of(j[i], path));
    IFO_TRY(t, r.number("t", 0, 0, 1));
    if (!r.has("t") || !r.has("rgba")) return input_error(fmt::format("{}: needs \"t\" and \"rgba\"", path));
    IFO_TRY(rgba, number_array(r.at("rgba"), path + ".rgba", 4, 0, 1));
    IFO_TRY_STATUS(r.finish());
    pts.push_back({t, {rgba[0], rgba[1], rgba[2], rgba[3]}});
  }
  auto tf = TransferFunction::create(std::move(pts));
  if (!tf) return input_error("$.transfer_function: " + tf.error().message);
  s.transfer_function = std::move(tf).value();
  s.transfer_function_given = true;
  return Ok{};
}

// Data values (lo, hi, a curve's D) are mapped to t = (D - min) / (max - min) and reach the device
// as float: beyond 1e30 data units a point's t leaves float's range for any data range above 1e-8.
// The index difference f (n - 1 of the specimen less the medium's) is IndexMap's |f| <= 10, checked
// here to name the key.
constexpr double kMaxDataValue = 1e30, kMaxIndexDifference = 10;

Status parse_index_map(const json& j, Scene& s) {
  IFO_TRY(r, ObjectReader::of(j, "$.index_map"));
  IFO_TRY(dn, r.number("delta_n", 0.03, -kMaxIndexDifference, kMaxIndexDifference));
  s.index_map.delta_n = dn;
  if (r.has("lo")) {
    IFO_TRY(lo, r.number("lo", 0, -kMaxDataValue, kMaxDataValue));
    s.index_map.lo = lo;
  }
  if (r.has("hi")) {
    IFO_TRY(hi, r.number("hi", 0, -kMaxDataValue, kMaxDataValue));
    s.index_map.hi = hi;
  }
  IFO_TRY(from, r.string("from", "medium"));
  if (from != "medium" && from != "minimum") return input_error("$.index_map.from: must be \"medium\" or \"minimum\"");
  s.index_map.from = from;
  if (r.has("points")) {
    if (r.has("delta_n") || r.has("lo") || r.has("hi"))
      return input_error("$.index_map: give either \"points\" or \"delta_n\"/\"lo\"/\"hi\", not both");
    const json& pts = r.at("points");
    if (!pts.is_array() || pts.empty()) return input_error("$.index_map.points: must be a non-empty array of [D, f] pairs");
    for (size_t i = 0; i < pts.size(); ++i) {
      const std::string at = fmt::format("$.index_map.points[{}]", i);
      IFO_TRY(pair, number_array(pts[i], at, 2, -kMaxDataValue, kMaxDataValue));
      if (std::abs(pair[1]) > kMaxIndexDifference)
        return input_error(fmt::format("{}[1]: {} is out of range [{}, {}] (the index difference f)", at, pair[1],
                                       -kMaxIndexDifference, kMaxIndexDifference));
      if (i > 0 && pair[0] < s.index_map.points.back().first)
        return input_error(fmt::format("$.index_map.points[{}]: data values must not decrease", i));
      s.index_map.points.emplace_back(pair[0], pair[1]);
    }
  }
  if (s.index_map.lo && s.index_map.hi && !(*s.index_map.hi > *s.index_map.lo))
    return input_error("$.index_map.hi: must exceed lo");
  return r.finish();
}

Status parse_slicer(const json& j, Scene& s) {
  IFO_TRY(r, ObjectReader::of(j, "$.slicer"));
  SlicerSpec sl;
  if (r.has("rotation_deg")) {
    IFO_TRY(rot, number_array(r.at("rotation_deg"), "$.slicer.rotation_deg", 3, -3600, 3600));
    sl.rotation_deg = {rot[0], rot[1], rot[2]};
  }
  IFO_TRY(c, r.number("center", 0, -1e12, 1e12));
  if (!r.has("thickness")) return input_error("$.slicer.thickness: missing (length units)");
  IFO_TRY(t, r.number("thickness", 0, 1e-12, 1e12));
  IFO_TRY(snap, r.number("snap_deg", 3, 0, 45));
  if (r.has("normal")) {
    IFO_TRY(n, number_array(r.at("normal"), "$.slicer.normal", 3, -1e6, 1e6));
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) return input_error("$.slicer.normal: must not be zero");
    sl.normal = glm::dvec3(n[0], n[1], n[2]);
  }
  sl.center = c;
  sl.thickness = t;
  sl.snap_deg = snap;
  s.slicer = sl;
  return r.finish();
}

Status parse_lenses(const json& j, Scene& s) {
  if (!j.is_array()) return input_error("$.lenses: must be an array of lenses");
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string path = fmt::format("$.lenses[{}]", i);
    IFO_TRY(r, ObjectReader::of(j[i], path));
    LensSpec l;
    IFO_TRY(mode, r.string("mode", ""));
    if (mode.empty()) return input_error(path + ".mode: missing (the lens's mode, e.g. \"pcvr\")");
    l.mode = mode;
    if (r.has("circle") == r.has("rect")) return input_error(path + ": give exactly one of \"circle\" and \"rect\"");
    if (r.has("circle")) {
      IFO_TRY(c, number_array(r.at("circle"), path + ".circle", 3, -10, 10));
      if (c[2] < 0) return input_error(path + ".circle[2]: the radius must not be negative");
      l.circle = true;
      l.cx = c[0], l.cy = c[1], l.r = c[2];
    } else {
      IFO_TRY(c, number_array(r.at("rect"), path + ".rect", 4, -10, 10));
      if (c[2] < 0 || c[3] < 0) return input_error(path + ".rect: width and height must not be negative");
      l.circle = false;
      l.x = c[0], l.y = c[1], l.w = c[2], l.h = c[3];
    }
    IFO_TRY(f, r.number("feather", 0, 0, 1));
    l.feather = f;
    if (r.has("params")) {
      const json& p = r.at("params");
      if (!p.is_object()) return input_error(path + ".params: must be an object");
      l.params = nlohmann::json::parse(p.dump());
    }
    IFO_TRY_STATUS(r.finish());
    s.lenses.push_back(std::move(l));
  }
  return Ok{};
}

}  // namespace

Result<CameraSpec> parse_camera(const nlohmann::json& j, const CameraSpec& base, const std::string& path) {
  return read_camera(json(j), base, path);
}

Result<Scene> parse_scene(const std::string& text, const std::filesystem::path& base_dir) {
  auto parsed = parse_json<json>(text);
  if (!parsed) return input_error("$: " + parsed.error().message);
  const json j = std::move(parsed).value();
  IFO_TRY(r, ObjectReader::of(j, "$"));
  if (!r.has("interfero_scene")) return input_error("$.interfero_scene: missing (the scene format version, 1)");
  const json& ver = r.at("interfero_scene");
  if (!ver.is_number_integer() || ver.get<int>() != kSceneVersion)
    return input_error(fmt::format("$.interfero_scene: version {} is not supported (this Interfero reads {})",
                                   ver.dump(), kSceneVersion));
  Scene s;
  if (r.has("volume")) IFO_TRY_STATUS(parse_volume(r.at("volume"), base_dir, s));
  IFO_TRY(nonfinite, r.string("nonfinite", "error"));
  if (nonfinite != "error" && nonfinite != "zero")
    return input_error(fmt::format("$.nonfinite: '{}' is neither \"error\" nor \"zero\"", nonfinite));
  s.nonfinite = nonfinite == "zero" ? NonFinitePolicy::Zero : NonFinitePolicy::Error;
  if (r.has("camera")) {
    IFO_TRY(camera, read_camera(r.at("camera"), CameraSpec{}, "$.camera"));
    s.camera = std::move(camera);
  }
  if (r.has("transfer_function")) IFO_TRY_STATUS(parse_tf(r.at("transfer_function"), s));
  if (r.has("index_map")) IFO_TRY_STATUS(parse_index_map(r.at("index_map"), s));
  if (r.has("background")) {
    IFO_TRY(bg, number_array(r.at("background"), "$.background", 3, 0, 1));
    s.background = {bg[0], bg[1], bg[2]};
  }
  if (r.has("display")) {
    IFO_TRY(dr, ObjectReader::of(r.at("display"), "$.display"));
    if (dr.has("contrast")) {
      const json& c = dr.at("contrast");
      if (c.is_string() && c.get<std::string>() == "auto") {
        s.display_contrast = Scene::Contrast::Auto;
      } else if (c.is_string() && c.get<std::string>() == "mode") {
        s.display_contrast = Scene::Contrast::Mode;
      } else if (c.is_array()) {
        IFO_TRY(w, number_array(c, "$.display.contrast", 2, -1e30, 1e30));
        if (!(w[0] < w[1])) return input_error("$.display.contrast: the window's low end must be below its high end");
        s.display_contrast = Scene::Contrast::Window;
        s.display_window = {w[0], w[1]};
      } else {
        return input_error("$.display.contrast: \"auto\", \"mode\" or a window [lo, hi]");
      }
    }
    IFO_TRY_STATUS(dr.finish());
  }
  if (r.has("png")) {
    IFO_TRY(pr, ObjectReader::of(r.at("png"), "$.png"));
    if (pr.has("auto_contrast")) {
      const json& a = pr.at("auto_contrast");
      if (a.is_boolean()) {
        if (a.get<bool>()) s.png_auto_contrast = std::array<double, 2>{0.1, 99.9};
      } else {
        IFO_TRY(p, number_array(a, "$.png.auto_contrast", 2, 0, 100));
        if (!(p[0] < p[1])) return input_error("$.png.auto_contrast: the lower percentile must be below the upper");
        s.png_auto_contrast = std::array<double, 2>{p[0], p[1]};
      }
    }
    IFO_TRY_STATUS(pr.finish());
  }
  IFO_TRY(step, r.number("step_voxels", 1.0, 1e-3, 64));
  s.step_voxels = step;
  if (r.has("size")) {
    IFO_TRY(sz, number_array(r.at("size"), "$.size", 2, 1, 16384));
    if (sz[0] != std::floor(sz[0]) || sz[1] != std::floor(sz[1]))
      return input_error("$.size: must be whole numbers of pixels");
    s.size = std::array<int, 2>{int(sz[0]), int(sz[1])};
  }
  if (r.has("modes")) {
    const json& m = r.at("modes");
    if (!m.is_object() || m.empty())
      return input_error("$.modes: must be an object naming at least one mode, e.g. {\"dvr\": {}}");
    s.modes.clear();
    for (const auto& [name, params] : m.items()) {
      if (!params.is_object()) return input_error(fmt::format("$.modes.{}: must be an object of parameters", name));
      s.modes.push_back({name, nlohmann::json::parse(params.dump())});
    }
  }
  if (r.has("slicer")) IFO_TRY_STATUS(parse_slicer(r.at("slicer"), s));
  if (r.has("lenses")) IFO_TRY_STATUS(parse_lenses(r.at("lenses"), s));
  IFO_TRY(context, r.string("context", ""));
  if (!context.empty() && std::none_of(s.modes.begin(), s.modes.end(), [&](const ModeSpec& m) { return m.name == context; }))
    return input_error(fmt::format("$.context: '{}' is not one of the scene's modes", context));
  s.context = context;
  IFO_TRY_STATUS(r.finish());
  return s;
}

Result<Scene> load_scene(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    return input_error(fmt::format("{}: is a directory, not a scene file", file.string()));
  std::ifstream f(file, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot open the scene file", file.string()));
  std::ostringstream ss;
  ss << f.rdbuf();
  auto s = parse_scene(ss.str(), file.parent_path());
  if (!s) return input_error(fmt::format("{}: {}", file.string(), s.error().message));
  return s;
}

nlohmann::ordered_json scene_to_json(const Scene& s) {
  nlohmann::ordered_json j;
  j["interfero_scene"] = kSceneVersion;
  if (!s.volume.file.empty())
    j["volume"] = {{"file", s.volume.file}};
  else if (s.volume.phantom_dims[0] > 0)
    j["volume"] = {{"phantom", s.volume.phantom}, {"dims", s.volume.phantom_dims}};
  else
    j["volume"] = {{"phantom", s.volume.phantom}, {"size", s.volume.phantom_size}};
  j["nonfinite"] = s.nonfinite == NonFinitePolicy::Zero ? "zero" : "error";
  if (!s.camera.view.empty())
    j["camera"] = {{"view", s.camera.view}};
  else
    j["camera"] = {{"projection", s.camera.orthographic ? "orthographic" : "perspective"},
                   {"azimuth_deg", s.camera.azimuth_deg},
                   {"elevation_deg", s.camera.elevation_deg},
                   {"fov_deg", s.camera.fov_deg}};
  if (s.camera.zoom != 1) j["camera"]["zoom"] = s.camera.zoom;
  if (s.camera.pan != std::array<double, 2>{0, 0}) j["camera"]["pan"] = s.camera.pan;
  if (s.camera.view.empty() && s.camera.fit != "occupied") j["camera"]["fit"] = s.camera.fit;
  if (s.camera.view.empty() && s.camera.fit_at_deg) j["camera"]["fit_at_deg"] = *s.camera.fit_at_deg;
  nlohmann::json tf = nlohmann::json::array();
  for (const auto& p : s.transfer_function.points()) tf.push_back({{"t", p.t}, {"rgba", p.rgba}});
  j["transfer_function"] = tf;
  if (!s.index_map.points.empty()) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& [D, f] : s.index_map.points) pts.push_back({D, f});
    j["index_map"] = {{"points", pts}};
  } else {
    nlohmann::json im = {{"delta_n", s.index_map.delta_n}};
    if (s.index_map.from != "medium") im["from"] = s.index_map.from;
    if (s.index_map.lo) im["lo"] = *s.index_map.lo;
    if (s.index_map.hi) im["hi"] = *s.index_map.hi;
    j["index_map"] = im;
  }
  j["background"] = s.background;
  if (s.png_auto_contrast) j["png"] = {{"auto_contrast", *s.png_auto_contrast}};
  if (s.display_contrast == Scene::Contrast::Mode) j["display"] = {{"contrast", "mode"}};
  if (s.display_contrast == Scene::Contrast::Window) j["display"] = {{"contrast", s.display_window}};
  j["step_voxels"] = s.step_voxels;
  if (s.size) j["size"] = *s.size;
  nlohmann::ordered_json modes = nlohmann::ordered_json::object();
  for (const auto& m : s.modes) modes[m.name] = nlohmann::ordered_json::parse(m.params.dump());
  j["modes"] = modes;
  if (s.slicer) {
    j["slicer"] = {{"rotation_deg", s.slicer->rotation_deg},
                   {"center", s.slicer->center},
                   {"thickness", s.slicer->thickness},
                   {"snap_deg", s.slicer->snap_deg}};
    if (s.slicer->normal) j["slicer"]["normal"] = {s.slicer->normal->x, s.slicer->normal->y, s.slicer->normal->z};
  }
  if (!s.lenses.empty()) {
    nlohmann::ordered_json lenses = nlohmann::ordered_json::array();
    for (const auto& l : s.lenses) {
      nlohmann::ordered_json o;
      o["mode"] = l.mode;
      if (l.circle)
        o["circle"] = {l.cx, l.cy, l.r};
      else
        o["rect"] = {l.x, l.y, l.w, l.h};
      o["feather"] = l.feather;
      o["params"] = nlohmann::ordered_json::parse(l.params.dump());
      lenses.push_back(o);
    }
    j["lenses"] = lenses;
  }
  if (!s.context.empty()) j["context"] = s.context;
  return j;
}

}  // namespace interfero::app
