// Scene files: versioned, strict, every error names its JSON path.
#include "test_support.hpp"

#include <interfero/scene/camera.hpp>
#include <interfero/app/scene_file.hpp>

#include <tuple>

using namespace interfero;

namespace {
std::string error_of(const std::string& json) {
  auto r = app::parse_scene(json, ".");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::Input);
  return r.error().message;
}
}  // namespace

TEST_CASE("a minimal scene takes the documented defaults", "[scene]") {
  auto s = app::parse_scene(R"({"interfero_scene": 1})", ".");
  REQUIRE(s.ok());
  CHECK(s->volume.phantom == "cell");
  CHECK(s->volume.phantom_size == 160);
  CHECK(s->step_voxels == 1.0);
  CHECK(s->modes.size() == 1);
  CHECK(s->modes[0].name == "dvr");
  CHECK_FALSE(s->size.has_value());
}

TEST_CASE("a full scene round-trips through JSON", "[scene]") {
  const char* text = R"({
    "interfero_scene": 1,
    "volume": {"phantom": "blobs", "size": 32},
    "nonfinite": "zero",
    "camera": {"projection": "orthographic", "azimuth_deg": 10, "elevation_deg": -20, "fov_deg": 40},
    "transfer_function": [{"t": 0, "rgba": [0, 0, 0, 0]}, {"t": 1, "rgba": [1, 1, 1, 0.5]}],
    "background": [0.1, 0.2, 0.3],
    "step_voxels": 0.5,
    "size": [64, 32],
    "modes": {"dvr": {}}
  })";
  auto s = app::parse_scene(text, ".");
  REQUIRE(s.ok());
  CHECK(s->camera.orthographic);
  CHECK(s->camera.elevation_deg == -20);
  CHECK(s->nonfinite == scene::NonFinitePolicy::Zero);
  auto again = app::parse_scene(app::scene_to_json(*s).dump(), ".");
  REQUIRE(again.ok());
  CHECK(app::scene_to_json(*again) == app::scene_to_json(*s));
}

TEST_CASE("scene errors name the JSON path", "[scene]") {
  CHECK_THAT(error_of("{"), Catch::StartsWith("$: not valid JSON"));
  CHECK_THAT(error_of("{}"), Catch::Contains("$.interfero_scene: missing"));
  CHECK_THAT(error_of(R"({"interfero_scene": 2})"), Catch::Contains("$.interfero_scene: version 2 is not supported"));
  CHECK(error_of(R"({"interfero_scene": 1, "colour": 1})") == "$.colour: unknown key");
  CHECK(error_of(R"({"interfero_scene": 1, "camera": {"fovv": 3}})") == "$.camera.fovv: unknown key");
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "camera": {"fov_deg": 0}})"), Catch::StartsWith("$.camera.fov_deg: 0 is out of range"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "camera": {"view": "+w"}})"), Catch::StartsWith("$.camera.view"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "step_voxels": "one"})"), Catch::StartsWith("$.step_voxels: must be a number"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "size": [640]})"), Catch::StartsWith("$.size: must be an array of 2"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "background": [0, 2, 0]})"), Catch::StartsWith("$.background[1]: 2 is out of range"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "volume": {"phantom": "cell", "file": "a.nrrd"}})"),
             Catch::StartsWith("$.volume: give exactly one"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "transfer_function": [{"t": 0.5, "rgba": [0, 0, 0]}]})"),
             Catch::StartsWith("$.transfer_function[0].rgba: must be an array of 4"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "transfer_function": [{"t": 0.5, "rgba": [0,0,0,0]}, {"t": 0.2, "rgba": [0,0,0,0]}]})"),
             Catch::Contains("t must not decrease"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "modes": {}})"), Catch::StartsWith("$.modes: must be an object naming"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "modes": {"dvr": 3}})"), Catch::StartsWith("$.modes.dvr: must be an object"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "nonfinite": "ignore"})"), Catch::StartsWith("$.nonfinite"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "index_map": {"delta_n": "big"}})"), Catch::StartsWith("$.index_map.delta_n"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "index_map": {"lo": 2, "hi": 1}})"), Catch::StartsWith("$.index_map.hi"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "index_map": {"points": [[0, 0], [1]]}})"),
             Catch::StartsWith("$.index_map.points[1]"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "index_map": {"points": [[0, 0]], "delta_n": 1}})"),
             Catch::StartsWith("$.index_map: give either"));
}

TEST_CASE("modes keep the order the scene file gives", "[scene]") {
  auto s = app::parse_scene(R"({"interfero_scene": 1, "modes": {"pcvr": {}, "dvr": {}, "dicvr": {}}})", ".");
  REQUIRE(s.ok());
  REQUIRE(s->modes.size() == 3);
  CHECK(s->modes[0].name == "pcvr");
  CHECK(s->modes[1].name == "dvr");
  CHECK(s->modes[2].name == "dicvr");
  CHECK(app::scene_to_json(*s)["modes"].begin().key() == "pcvr");
}

TEST_CASE("scene file paths resolve against the scene's folder", "[scene]") {
  auto s = app::parse_scene(R"({"interfero_scene": 1, "volume": {"file": "data/v.nrrd"}})", "/tmp/scenes");
  REQUIRE(s.ok());
  CHECK(s->volume.file == "/tmp/scenes/data/v.nrrd");
  auto missing = app::load_scene("/nonexistent/scene.json");
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Catch::Contains("cannot open the scene file"));
}

TEST_CASE("the bundled default scene is valid and matches the built-in defaults", "[scene]") {
  auto s = app::load_scene(interfero::test::source_dir() / "assets/scenes/default.json");
  INFO((s.ok() ? "" : s.error().message));
  REQUIRE(s.ok());
  app::Scene builtin;
  builtin.size = std::array<int, 2>{640, 480};
  // Everything but the modes and the lenses is the built-in default; the modes come in order.
  auto got = app::scene_to_json(*s), want = app::scene_to_json(builtin);
  REQUIRE(s->modes.size() == 5);
  CHECK(s->modes[0].name == "dvr");
  CHECK(s->modes[1].name == "pcvr");
  CHECK(s->modes[2].name == "dicvr");
  CHECK(s->modes[3].name == "pcvr-mw");
  CHECK(s->modes[4].name == "dicvr-mw");
  REQUIRE(s->lenses.size() == 2);
  CHECK(s->lenses[0].mode == "pcvr");
  CHECK(s->lenses[1].mode == "dicvr");
  CHECK(s->context == "dvr");
  // The bundled scene turns the PNG auto-contrast on (a newcomer's first pictures); a scene without
  // "png" keeps each mode's own display range.
  REQUIRE(s->png_auto_contrast.has_value());
  CHECK(*s->png_auto_contrast == std::array<double, 2>{0.1, 99.9});
  CHECK(!builtin.png_auto_contrast.has_value());
  for (const char* k : {"modes", "lenses", "context", "png"}) {
    got.erase(k);
    want.erase(k);
  }
  CHECK(got == want);
}

TEST_CASE("zoom and pan put the box centre where the pan says, for both projections", "[scene][camera]") {
  const std::array<double, 3> extent{40, 30, 20};
  const glm::dvec3 centre(20, 15, 10);
  const int W = 320, H = 200;
  for (bool ortho : {false, true}) {
    scene::Camera cam = scene::orbit_camera(extent, 30, 20, 30);
    if (ortho) {
      cam.projection = scene::Projection::Orthographic;
      cam.ortho_height = 50;
      cam.ortho_width = 50.0 * W / H;
    }
    for (auto [zoom, px, py] : {std::tuple{1.0, 0.0, 0.0}, {2.0, 0.1, -0.2}, {0.5, -0.3, 0.25}}) {
      const scene::Camera c = scene::zoom_and_pan(cam, centre, zoom, px, py);
      const scene::RayBasis b = c.ray_basis(W, H);
      // The ray through the image point (pan_x, pan_y) image heights off the centre.
      const double x = 0.5 * W + px * H, y = 0.5 * H + py * H;
      const glm::dvec3 o = b.o + x * b.o_dx + y * b.o_dy, d = glm::normalize(b.d + x * b.d_dx + y * b.d_dy);
      const double miss = glm::length(glm::cross(centre - o, d));
      INFO((ortho ? "orthographic" : "perspective") << " zoom " << zoom << " pan " << px << "," << py
                                                    << ": the centre is " << miss << " off that ray");
      CHECK(miss < 1e-9 * glm::length(centre - o));
      // Zoom magnifies: a point one length unit beside the centre (along right) moves zoom times as far.
      const scene::Camera c1 = scene::zoom_and_pan(cam, centre, 1.0, 0.0, 0.0);
      const scene::RayBasis b1 = c1.ray_basis(W, H);
      auto image_x = [&](const scene::RayBasis& rb, const scene::Camera& cc, const glm::dvec3& p) {
        // Pixel column where p appears (search along the row through the centre's row: linear in x).
        if (cc.projection == scene::Projection::Orthographic) return glm::dot(p - rb.o, cc.right) / glm::length(rb.o_dx);
        const glm::dvec3 q = p - cc.position;
        const double t = glm::dot(q, cc.right) / glm::dot(q, cc.forward);
        return (t - glm::dot(rb.d, cc.right)) / glm::dot(rb.d_dx, cc.right);
      };
      const glm::dvec3 side = centre + cam.right;
      const double span1 = image_x(b1, c1, side) - image_x(b1, c1, centre);
      const double spanz = image_x(b, c, side) - image_x(b, c, centre);
      CHECK(spanz == Approx(zoom * span1).epsilon(1e-9));
    }
  }
}

TEST_CASE("the camera's zoom and pan round-trip through the scene file", "[scene][camera]") {
  auto s = app::parse_scene(R"({"interfero_scene": 1, "camera": {"view": "+z", "zoom": 2.5, "pan": [0.1, -0.2]}})", ".");
  REQUIRE(s.ok());
  CHECK(s->camera.zoom == 2.5);
  CHECK(s->camera.pan[1] == -0.2);
  auto again = app::parse_scene(app::scene_to_json(*s).dump(), ".");
  REQUIRE(again.ok());
  CHECK(again->camera.zoom == 2.5);
  CHECK(again->camera.pan[0] == 0.1);
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "camera": {"zoom": 0}})"), Catch::StartsWith("$.camera.zoom: 0 is out of range"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "camera": {"pan": [0]}})"), Catch::StartsWith("$.camera.pan: must be an array of 2"));
}

TEST_CASE("the angles an orbit was framed from round-trip through the scene file", "[scene][camera]") {
  auto s = app::parse_scene(R"({"interfero_scene": 1, "camera": {"azimuth_deg": 75, "fit_at_deg": [45, 30]}})", ".");
  REQUIRE(s.ok());
  REQUIRE(s->camera.fit_at_deg);
  CHECK((*s->camera.fit_at_deg)[1] == 30.0);
  auto again = app::parse_scene(app::scene_to_json(*s).dump(), ".");
  REQUIRE(again.ok());
  CHECK(again->camera.fit_at_deg == s->camera.fit_at_deg);
  // Without it, none is written.
  auto plain = app::parse_scene(R"({"interfero_scene": 1})", ".");
  CHECK_FALSE(app::scene_to_json(*plain)["camera"].contains("fit_at_deg"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "camera": {"fit_at_deg": [0, 95]}})"),
             Catch::StartsWith("$.camera.fit_at_deg[1]: an elevation must lie in [-90, 90]"));
  CHECK_THAT(error_of(R"({"interfero_scene": 1, "camera": {"view": "+z", "fit_at_deg": [0, 0]}})"),
             Catch::StartsWith("$.camera: an axis \"view\""));
}
