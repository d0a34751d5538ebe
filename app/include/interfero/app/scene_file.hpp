#pragma once
// The scene file: versioned JSON. Unknown keys and bad values are errors naming the JSON path.
//
// {
//   "interfero_scene": 1,
//   "volume": {"phantom": "cell", "size": 160}   or   {"file": "specimen.nrrd"},
//   "nonfinite": "error" | "zero",
//   "camera": {"projection": "perspective"|"orthographic", "azimuth_deg": 45, "elevation_deg": 30,
//              "fov_deg": 30, "fit": "occupied"|"box", "fit_at_deg": [az, el]}   or   {"view": "+z"},
//              either with "zoom": 1,
//              "pan": [x, y] (image heights)
//              (azimuth_deg within +-36000, elevation_deg within +-90, fov_deg in [0.01, 160],
//              zoom in [0.01, 1000], pan within +-100)
//   "transfer_function": [{"t": 0.1, "rgba": [r, g, b, opacity_per_voxel]}, ...],   (t, rgba in [0, 1])
//   "index_map": {"delta_n": 0.03, "lo": D0, "hi": D1}   (lo/hi default: the data range)
//             or {"points": [[D, f], ...]}            (f = n - 1 of the specimen minus the medium's)
//             (data values within +-1e30, so t reaches the device as a finite float; delta_n, f within +-10)
//   "background": [r, g, b],
//   "png": {"auto_contrast": [0.1, 99.9]}   (or true: those percentiles; PNGs only, the EXR stays linear)
//   "display": {"contrast": "auto" | "mode" | [lo, hi]}   (the viewer's screen and screenshots:
//              "auto", the default, P0.1..P99.9 of each image's luminance, found on the device;
//              "mode", the modes' own ranges; [lo, hi], the context image's window, within +-1e30)
//   "step_voxels": 1.0,
//   "size": [640, 480],              (omit: 640x480, or the volume's cross-section for an axis view)
//   "modes": {"dvr": {}, ...}        (each mode's own parameters, in order)
//   "slicer": {"rotation_deg": [rx, ry, rz], "center": 0, "thickness": 20, "snap_deg": 3}
//   "lenses": [{"mode": "pcvr", "circle": [cx, cy, r]} | {"mode": "dicvr", "rect": [x, y, w, h]},
//              "feather": 0.01, "params": {...}]   (normalised image coordinates, origin top left;
//              a circle's radius and the feather are in units of the image height; later lenses on top)
//   "context": "dvr"                 (the mode under the lenses; default: the first of "modes")
// }

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <interfero/core/error.hpp>
#include <interfero/scene/slicer.hpp>
#include <interfero/scene/transfer_function.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::app {

constexpr int kSceneVersion = 1;

struct VolumeSource {
  std::string file;     // resolved against the scene file's folder
  std::string phantom;  // or a bundled phantom
  int64_t phantom_size = 160;
  std::array<int64_t, 3> phantom_dims{0, 0, 0};  // "dims": a non-cubic phantom (0: use the size)
};

struct CameraSpec {
  std::string view;  // "+z" etc.: orthographic along an axis; empty = orbit
  bool orthographic = false;
  double azimuth_deg = 45, elevation_deg = 30, fov_deg = 30;
  // The viewer's magnification and pan, for every projection and axis views alike: zoom divides the
  // view's height at the box centre; pan moves the box centre on the image (image heights, x right,
  // y down), so a pan of (0.1, 0) shows the specimen a tenth of the image height to the right.
  double zoom = 1;
  std::array<double, 2> pan{0, 0};
  // What an orbit frames: "occupied" (the box where the full-frame modes' channels can add
  // something, 5 % of the half frame free around it) or "box" (the volume's bounding sphere fills
  // the view: the benchmark's and the peer's camera).
  std::string fit = "occupied";
  // The angles (azimuth, elevation; degrees) the "occupied" framing is fitted from; absent: the
  // camera's own. The viewer fits once and keeps that distance while the camera turns, so a scene it
  // saves after turning names the angles it was framed from.
  std::optional<std::array<double, 2>> fit_at_deg;
};

// The orbit's vertical field of view, degrees (app/src/scene_file.cpp, read_camera: why these bounds).
constexpr double kMinFovDeg = 0.01, kMaxFovDeg = 160;

struct IndexMapSpec {
  double delta_n = 0.03;  // index difference at hi: cytoplasm vs water is about 0.02-0.05
  std::optional<double> lo, hi;  // data units; default lo: the medium's level (`from`), hi: the data's max
  // Where f = 0 ends without a `lo`: "medium" (app/medium.hpp: just above the border's noise; the
  // data's minimum when the border is no medium) or "minimum" (the data's minimum).
  std::string from = "medium";
  std::vector<std::pair<double, double>> points;  // a curve (data value, f) instead
};

struct LensSpec {
  std::string mode;
  bool circle = true;
  double cx = 0.5, cy = 0.5, r = 0.1;       // circle: centre (normalised), radius (image heights)
  double x = 0, y = 0, w = 0, h = 0;        // rect: top-left corner and size (normalised)
  double feather = 0;                       // rim width, image heights
  nlohmann::json params = nlohmann::json::object();
};

struct ModeSpec {
  std::string name;
  nlohmann::json params = nlohmann::json::object();
};

struct Scene {
  VolumeSource volume{"", "cell", 160};
  scene::NonFinitePolicy nonfinite = scene::NonFinitePolicy::Error;
  CameraSpec camera;
  scene::TransferFunction transfer_function = scene::TransferFunction::default_tf();
  // False until a scene file names one: the default's t axis is then mapped onto [the medium's
  // level, 1] (the session), so the medium and its noise stay transparent.
  bool transfer_function_given = false;
  IndexMapSpec index_map;
  std::array<double, 3> background{0, 0, 0};
  // PNG auto-contrast: each image's display range becomes these percentiles (%) of its pixels'
  // luminance; empty: the mode's own range.
  std::optional<std::array<double, 2>> png_auto_contrast;
  // How the viewer shows the images: the percentiles found on the device (the default), the modes'
  // own ranges, or a window [lo, hi] for the context image (the lenses keep their modes' ranges).
  enum class Contrast { Auto, Mode, Window };
  Contrast display_contrast = Contrast::Auto;
  std::array<double, 2> display_window{0, 1};
  double step_voxels = 1.0;
  std::optional<std::array<int, 2>> size;
  std::vector<ModeSpec> modes{{"dvr", nlohmann::json::object()}};
  std::optional<scene::SlicerSpec> slicer;
  std::vector<LensSpec> lenses;
  std::string context;  // empty = the first mode
};

// A camera object over `base`: the keys `j` gives replace base's, each checked as the scene file's
// "camera" is (types, ranges, names, an axis view taking no angles, no unknown key); errors name
// `path` and the key ("$.camera.fov_deg: 0 is out of range [0.01, 179]"). The one check of camera
// values: the scene file and the Python module's camera dict both come through it.
Result<CameraSpec> parse_camera(const nlohmann::json& j, const CameraSpec& base, const std::string& path);

Result<Scene> parse_scene(const std::string& json_text, const std::filesystem::path& base_dir);
Result<Scene> load_scene(const std::filesystem::path& file);
nlohmann::ordered_json scene_to_json(const Scene& s);

}  // namespace interfero::app
