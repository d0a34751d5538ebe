// The Python module's native part (`interfero._native`): a Renderer that keeps one session (the
// device, the modes, the volume on the device) between calls, numpy arrays in and out. The
// Python-facing API, its defaults and the Scene class are in interfero/__init__.py; this file only
// converts. Errors from the engine come out as interfero.Error with their one-line message.
#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/io/volume_io.hpp>
#include <interfero/app/outputs.hpp>
#include <interfero/app/session.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <spdlog/spdlog.h>

#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace py = pybind11;
using namespace interfero;

namespace {

// The engine's one error, as the Python exception the module registers.
struct PyError {
  std::string message;
};

template <class T>
T take(Result<T> r) {
  if (!r) throw PyError{r.error().message};
  return std::move(r).value();
}
void check(const Status& s) {
  if (!s) throw PyError{s.error().message};
}

// A numpy array indexed [z, y, x] as a volume (x fastest): uint8, uint16 and float32 in C order are
// used in place (the array is kept alive by the volume); other dtypes the readers take (int8, int16,
// int32, uint32, int64, uint64, float16 as MRC mode 12, float64) and other layouts are converted to
// float32 (or copied).
std::shared_ptr<scene::Volume> volume_from(const py::array& a, const std::vector<double>& spacing_zyx,
                                           const std::string& unit) {
  if (a.ndim() != 3) throw PyError{fmt::format("volume: a 3-D array indexed [z, y, x] is needed, not {}-D", a.ndim())};
  auto v = std::make_shared<scene::Volume>();
  v->dims = {int64_t(a.shape(2)), int64_t(a.shape(1)), int64_t(a.shape(0))};
  for (auto d : v->dims)
    if (d < 1) throw PyError{"volume: every axis needs at least one voxel"};
  if (!spacing_zyx.empty()) {
    if (spacing_zyx.size() != 3) throw PyError{"spacing: (z, y, x), three lengths"};
    v->spacing = {spacing_zyx[2], spacing_zyx[1], spacing_zyx[0]};
    v->unit = unit.empty() ? "unit" : unit;
  } else if (!unit.empty()) {
    v->unit = unit;
  }
  const auto kind = a.dtype().kind();
  const auto size = a.dtype().itemsize();
  const bool c_order = (a.flags() & py::array::c_style) != 0;
  scene::VoxelType type = scene::VoxelType::F32;
  bool kept = false;
  if (kind == 'u' && size == 1) type = scene::VoxelType::U8, kept = true;
  else if (kind == 'u' && size == 2) type = scene::VoxelType::U16, kept = true;
  else if (kind == 'f' && size == 4) type = scene::VoxelType::F32, kept = true;
  else if (!((kind == 'i' && (size == 1 || size == 2 || size == 4 || size == 8)) || (kind == 'u' && (size == 4 || size == 8)) ||
             (kind == 'f' && (size == 2 || size == 8))))
    throw PyError{fmt::format("volume: dtype {} is not a voxel type (uint8, uint16, float32; int8-64, uint32/64, "
                              "float16, float64 as float32)",
                              std::string(py::str(a.dtype())))};
  v->type = type;
  const bool native = a.dtype().byteorder() != '>' && a.dtype().byteorder() != '!';
  if (kept && c_order && native && reinterpret_cast<uintptr_t>(a.data()) % size_t(size) == 0) {
    // In place: the volume holds the array (released with the GIL held).
    auto* owner = new py::array(a);
    std::shared_ptr<const void> keep(owner, [](const void* p) {
      py::gil_scoped_acquire gil;
      delete static_cast<const py::array*>(p);
    });
    v->mapped = MappedFile::borrow({static_cast<const std::byte*>(a.data()), size_t(a.nbytes())}, std::move(keep));
    v->mapped_offset = 0;
    return v;
  }
  // A copy in the engine's layout: numpy converts (C order, native, the dtype as kept or float32).
  const py::dtype target = kept ? a.dtype() : py::dtype::of<float>();
  py::array c = py::array::ensure(a.attr("astype")(target.attr("newbyteorder")("="), "C"), py::array::c_style);
  v->data.resize(size_t(c.nbytes()));
  std::memcpy(v->data.data(), c.data(), v->data.size());
  return v;
}

// A volume file (any format the readers take) as the engine keeps it: voxels [z, y, x] (uint8, uint16
// or float32), spacing (z, y, x), its unit, the format and the readers' notes.
py::dict read_volume(const std::string& path, int level, int time, int channel) {
  io::VolumeReadOptions o;
  o.level = level;
  o.time = time;
  o.channel = channel;
  io::VolumeFileInfo fi;
  scene::Volume v;
  {
    py::gil_scoped_release nogil;
    v = take(io::open_volume(path, &fi, nullptr, o));
  }
  const std::vector<py::ssize_t> shape = {py::ssize_t(v.dims[2]), py::ssize_t(v.dims[1]), py::ssize_t(v.dims[0])};
  py::array a;
  switch (v.type) {
    case scene::VoxelType::U8: a = py::array_t<uint8_t>(shape); break;
    case scene::VoxelType::U16: a = py::array_t<uint16_t>(shape); break;
    case scene::VoxelType::F32: a = py::array_t<float>(shape); break;
  }
  std::memcpy(a.mutable_data(), v.voxels().data(), size_t(a.nbytes()));
  py::dict out;
  out["voxels"] = a;
  out["spacing"] = py::make_tuple(v.spacing[2], v.spacing[1], v.spacing[0]);
  out["unit"] = v.unit;
  out["format"] = fi.format;
  out["notes"] = fi.notes;
  return out;
}

class Renderer {
 public:
  // `scene_json`: the scene's text ("" for the bundled defaults); `volume_path` or `volume`.
  Renderer(const std::string& scene_json, const std::string& volume_path, const py::object& volume,
           const std::vector<double>& spacing, const std::string& unit, const std::vector<std::string>& modes,
           const std::vector<int>& size, const std::string& view, int level, bool validate) {
    app::RenderOptions r;
    r.scene_json = scene_json;
    r.volume_file = volume_path;
    if (!volume.is_none()) {
      r.volume = volume_from(py::array::ensure(volume), spacing, unit);
      r.volume_label = fmt::format("an array of {}x{}x{}", r.volume->dims[0], r.volume->dims[1], r.volume->dims[2]);
    }
    r.modes = modes;
    r.default_params = true;
    if (size.size() == 2) r.size = fmt::format("{}x{}", size[0], size[1]);
    else if (!size.empty()) throw PyError{"size: (width, height) in pixels"};
    r.view = view;
    if (level < 0) throw PyError{"level: 0 (full resolution) or a coarser pyramid level"};
    r.level = level;
    app::GlobalOptions g;
    g.validate = validate;
    py::gil_scoped_release nogil;
    session_ = std::make_unique<app::Session>(take(app::open_session(g, r)));
  }

  // The modes' parameters as the scene holds them, {mode: {key: value}}, as JSON text.
  std::string params() {
    py::gil_scoped_release nogil;
    std::lock_guard lock(mutex_);
    nlohmann::json j = nlohmann::json::object();
    for (const auto& m : session_->scene.modes) j[m.name] = m.params;
    return j.dump();
  }

  // `camera_json`: "" (as it is), or {"view": "+z"} or {"azimuth_deg", "elevation_deg", "fov_deg",
  // "projection"} merged into the scene's camera (checked as a scene file's camera is); `params_json`:
  // {mode: {key: value}} merged into the modes' parameters (checked against their schemas).
  // One call at a time: the edits, the frame and its read-back run under the renderer's lock, taken
  // only once the GIL is released (a thread holding the lock never waits for the GIL while another
  // holds the GIL and waits for the lock), so threads sharing a renderer queue on it instead of
  // recording into one command pool and queue at once (lavapipe crashed or hung in submit_and_wait).
  py::dict render(const std::string& camera_json, const std::string& params_json) {
    render::Frame frame;
    {
      py::gil_scoped_release nogil;
      std::lock_guard lock(mutex_);
      app::Session& s = *session_;
      if (!camera_json.empty()) apply_camera(nlohmann::json::parse(camera_json));
      if (!params_json.empty()) apply_params(nlohmann::json::parse(params_json));
      frame = take(s.renderer->render(s.frame, app::written_outputs(s)));
      check(app::check_validation(s));
    }
    py::dict out;
    for (const auto& img : frame.images) {
      if (img.region.kind != IFO_REGION_FULL) continue;
      py::dict m;
      py::array_t<float> rgba({img.height, img.width, 4});
      std::memcpy(rgba.mutable_data(), img.rgba.data(), img.rgba.size() * sizeof(float));
      m["rgba"] = rgba;
      for (const auto& ch : img.extra) {
        if (ch.low.empty()) {
          py::array_t<float> a({img.height, img.width});
          std::memcpy(a.mutable_data(), ch.values.data(), ch.values.size() * sizeof(float));
          m[py::str(ch.name)] = a;
        } else {
          // A compensated channel: both words added in double.
          py::array_t<double> a({img.height, img.width});
          for (size_t i = 0; i < ch.values.size(); ++i) a.mutable_data()[i] = ch.value(i);
          m[py::str(ch.name)] = a;
        }
        m[py::str(ch.name + "_unit")] = ch.unit;
      }
      py::dict scalars;
      for (const auto& [k, v] : img.scalars) scalars[py::str(k)] = v;
      m["scalars"] = scalars;
      m["params_json"] = img.params_json;
      out[py::str(img.mode)] = m;
    }
    return out;
  }

  // (no lock: the volume is the construction's, never replaced)
  std::vector<int64_t> dims() const {
    const auto& d = session_->volume->dims;
    return {d[2], d[1], d[0]};  // (z, y, x)
  }

 private:
  // The scene file's own camera check (app::parse_camera) over the camera as it is, the axis view
  // cleared unless the dict names one; a camera it refuses leaves the camera as it was.
  void apply_camera(const nlohmann::json& j) {
    app::Session& s = *session_;
    if (!j.is_object()) throw PyError{"camera: a view (\"+z\", ...) or a dict of azimuth_deg, elevation_deg, fov_deg"};
    app::CameraSpec base = s.scene.camera;
    base.view.clear();
    s.scene.camera = take(app::parse_camera(j, base, "camera"));
    s.set_azimuth_offset(0);
  }

  void apply_params(const nlohmann::json& j) {
    app::Session& s = *session_;
    if (!j.is_object()) throw PyError{"params: a dict {mode: {key: value}}"};
    auto modes = s.scene.modes;
    for (const auto& [name, kv] : j.items()) {
      auto it = std::find_if(modes.begin(), modes.end(), [&](const app::ModeSpec& m) { return m.name == name; });
      if (it == modes.end()) throw PyError{fmt::format("params: '{}' is not one of this renderer's modes", name)};
      if (!kv.is_object()) throw PyError{fmt::format("params['{}']: a dict of the mode's parameters", name)};
      for (const auto& [k, v] : kv.items()) it->params[k] = v;
    }
    // The modes (and lenses) built again, the volume staying on the device; a change they refuse
    // leaves the modes as they were.
    auto before = std::move(s.scene.modes);
    s.scene.modes = modes;
    if (Status st = app::add_scene_modes(s); !st) {
      s.scene.modes = std::move(before);
      check(app::add_scene_modes(s));
      throw PyError{st.error().message};
    }
  }

  std::unique_ptr<app::Session> session_;
  std::mutex mutex_;  // one call at a time on the session (render, params)
};

}  // namespace

PYBIND11_MODULE(_native, m) {
  m.doc() = "Interfero's native renderer (use the interfero package)";
  static py::exception<PyError> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const PyError& e) {
      PyErr_SetString(error.ptr(), e.message.c_str());
    } catch (const Failure& f) {
      PyErr_SetString(error.ptr(), f.error().message.c_str());
    } catch (const nlohmann::json::exception& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  m.def("read", &read_volume, py::arg("path"), py::arg("level"), py::arg("time"), py::arg("channel"));
  m.def("set_log_level", [](const std::string& level) { spdlog::set_level(spdlog::level::from_str(level)); });
  py::class_<Renderer>(m, "Renderer")
      .def(py::init<const std::string&, const std::string&, const py::object&, const std::vector<double>&,
                    const std::string&, const std::vector<std::string>&, const std::vector<int>&, const std::string&,
                    int, bool>(),
           py::arg("scene_json"), py::arg("volume_path"), py::arg("volume"), py::arg("spacing"), py::arg("unit"),
           py::arg("modes"), py::arg("size"), py::arg("view"), py::arg("level"), py::arg("validate"))
      .def("render", &Renderer::render, py::arg("camera_json"), py::arg("params_json"))
      .def("params_json", &Renderer::params)
      .def("dims", &Renderer::dims);
}
