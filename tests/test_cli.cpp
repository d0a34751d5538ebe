// The `interfero` command's exit codes and messages: 0 success; 1 with one `error:` line for bad
// input or arguments; outputs never overwrite inputs.
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <sys/resource.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {

struct Run {
  int code = -1;
  std::string out, err;
};

Run run(const std::string& args, const std::string& name) {
  const fs::path dir = interfero::test::scratch_dir("cli_" + name);
  const std::string cmd = std::string(INTERFERO_BIN) + " " + args + " >" + (dir / "stdout").string() + " 2>" +
                          (dir / "stderr").string();
  const int status = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const fs::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  r.out = slurp(dir / "stdout");
  r.err = slurp(dir / "stderr");
  return r;
}

int count_lines(const std::string& s, const std::string& prefix) {
  std::istringstream in(s);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += line.rfind(prefix, 0) == 0;
  return n;
}

void expect_input_error(const std::string& args, const std::string& name, const std::string& contains) {
  Run r = run(args, name);
  INFO("interfero " << args << "\nstderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(count_lines(r.err, "error: ") == 1);
  CHECK_THAT(r.err, Catch::Contains(contains));
}

}  // namespace

TEST_CASE("bad arguments exit 1 with one error line", "[cli]") {
  expect_input_error("", "none", "error: ");
  expect_input_error("frobnicate", "unknown_sub", "frobnicate");
  expect_input_error("render --size 12", "bad_size", "--size '12'");
  expect_input_error("render --size 0x10", "zero_size", "1 to 16384");
  expect_input_error("render --mode nosuch --size 8x8", "bad_mode", "unknown mode 'nosuch'");
  expect_input_error("render --view +q", "bad_view", "+q");
  expect_input_error("render --volume /nonexistent/v.nrrd", "missing_volume", "/nonexistent/v.nrrd: no such file");
  expect_input_error("render /nonexistent/scene.json", "missing_scene", "cannot open the scene file");
  expect_input_error("info /nonexistent.nrrd", "info_missing", "no such file");
  expect_input_error("phantom nope --out x.nrrd", "bad_phantom", "unknown phantom 'nope'");
  expect_input_error("render --step 0", "bad_step", "--step 0");
  expect_input_error("render --nonfinite maybe", "bad_nonfinite", "--nonfinite 'maybe'");
}

TEST_CASE("phantom, info and render work end to end and exit 0", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_e2e");
  const std::string vol = (dir / "ramp.nrrd").string();
  Run p = run("phantom ramp --size 12 --out " + vol, "e2e_phantom");
  INFO(p.err);
  REQUIRE(p.code == 0);
  Run i = run("info --json " + vol, "e2e_info");
  REQUIRE(i.code == 0);
  CHECK_THAT(i.out, Catch::Contains("\"dims\"") && Catch::Contains("12"));
  Run r = run("--validate render --volume " + vol + " --view +z --out " + (dir / "out").string(), "e2e_render");
  INFO(r.err);
  REQUIRE(r.code == 0);
  REQUIRE(fs::exists(dir / "out/dvr.png"));
  REQUIRE(fs::exists(dir / "out/dvr.exr"));
  // --view +z defaults the size to the volume's x-y cross-section: pixel centres on voxel centres.
  auto exr = interfero::io::read_exr(dir / "out/dvr.exr").take();
  CHECK(exr.width == 12);
  CHECK(exr.height == 12);
  CHECK(exr.channels.count("R") == 1);
  CHECK(exr.channels.count("A") == 1);
  CHECK(exr.attributes["interfero.mode"] == "dvr");
  CHECK_THAT(exr.attributes["interfero.scene"], Catch::Contains("\"step_voxels\""));
  CHECK(exr.attributes["unit.A"] == "opacity");
}

TEST_CASE("an output never overwrites an input", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_protect");
  // A volume file whose name collides with an output: the content says NRRD, the name says PNG.
  const fs::path vol = dir / "dvr.png";
  Run p = run("phantom ramp --size 8 --out " + vol.string(), "protect_phantom");
  REQUIRE(p.code == 0);
  const auto before = fs::file_size(vol);
  Run r = run("render --volume " + vol.string() + " --size 8x8 --out " + dir.string(), "protect_render");
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("refusing to overwrite an input file"));
  CHECK(fs::file_size(vol) == before);
}

TEST_CASE("non-finite voxels: error by default, replaced with --nonfinite zero", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_nan");
  {
    std::ofstream f(dir / "nan.nrrd", std::ios::binary);
    f << "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n\n";
    const float vals[8] = {0, 1, NAN, 2, 3, INFINITY, 4, 5};
    f.write(reinterpret_cast<const char*>(vals), sizeof vals);
  }
  expect_input_error("render --volume " + (dir / "nan.nrrd").string() + " --size 4x4 --out " + (dir / "o").string(),
                     "nan_default", "2 of 8 voxels are NaN or infinite");
  CHECK_FALSE(fs::exists(dir / "o/dvr.png"));  // nothing written
  Run r = run("render --nonfinite zero --volume " + (dir / "nan.nrrd").string() + " --size 4x4 --out " +
                  (dir / "o").string(),
              "nan_zero");
  INFO(r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("replaced 2 NaN or infinite voxels by 0"));
  // The same rule holds for every mode: it is decided once, before any mode sees the volume.
  expect_input_error("render --mode pcvr --mode dicvr --volume " + (dir / "nan.nrrd").string() + " --size 4x4 --out " +
                         (dir / "o2").string(),
                     "nan_pcvr", "2 of 8 voxels are NaN or infinite");
  CHECK_FALSE(fs::exists(dir / "o2/pcvr.png"));
}

TEST_CASE("bench --json prints one object with median and p90 per mode", "[cli][gpu]") {
  Run r = run("bench --size 32x24 --frames 3 --json", "bench_json");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("\"modes\"") && Catch::Contains("\"dvr\"") && Catch::Contains("\"median_ms\"") &&
                        Catch::Contains("\"p90_ms\""));
}

TEST_CASE("PCVR and DICVR outputs carry their quantitative channels and the wavelength", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_optics");
  Run r = run("--validate render --mode pcvr --mode dicvr --size 48x36 --opd-map --shear 0.5,30 --index-contrast 0.04 --out " +
                  (dir / "out").string(),
              "optics_render");
  INFO(r.err);
  REQUIRE(r.code == 0);
  auto pcvr = interfero::io::read_exr(dir / "out/pcvr.exr").take();
  CHECK(pcvr.channels.count("opd") == 1);
  CHECK(pcvr.attributes["unit.opd"] == "voxel");
  CHECK(pcvr.attributes.count("interfero.wavelength") == 1);
  CHECK_THAT(pcvr.attributes["interfero.mode_params"], Catch::Contains("\"wavelength\":\"auto\""));
  auto dicvr = interfero::io::read_exr(dir / "out/dicvr.exr").take();
  CHECK(dicvr.channels.count("dopd") == 1);
  CHECK_THAT(dicvr.attributes["interfero.mode_params"], Catch::Contains("\"shear_voxels\":0.5") &&
                                                            Catch::Contains("\"shear_angle_deg\":30.0"));
  CHECK_THAT(dicvr.attributes["interfero.scene"], Catch::Contains("\"delta_n\":0.04"));
  CHECK(fs::exists(dir / "out/pcvr-opd.png"));
  CHECK(fs::exists(dir / "out/dicvr-opd.png"));
  CHECK_THAT(r.err, Catch::Contains("opd map") && Catch::Contains("spans"));
  CHECK_THAT(r.err, Catch::Contains("wavelength"));
  Run fixed = run("render --mode pcvr --size 16x12 --wavelength 0.25 --phase 0 --modulation 1 --out " +
                      (dir / "fixed").string(),
                  "optics_fixed");
  REQUIRE(fixed.code == 0);
  auto f = interfero::io::read_exr(dir / "fixed/pcvr.exr").take();
  CHECK_THAT(f.attributes["interfero.mode_params"], Catch::Contains("\"wavelength\":0.25") &&
                                                        Catch::Contains("\"modulation\":1.0"));
}

TEST_CASE("bad optics arguments exit 1 with one error line", "[cli]") {
  expect_input_error("render --mode pcvr --modulation 1.5", "mu_high", "--modulation 1.5: must lie in [0, 1]");
  expect_input_error("render --mode pcvr --wavelength -2", "lambda_neg", "--wavelength '-2'");
  expect_input_error("render --mode pcvr --wavelength blue", "lambda_word", "--wavelength 'blue'");
  expect_input_error("render --mode dicvr --shear 1,2,3", "shear_bad", "--shear '1,2,3'");
  expect_input_error("render --mode pcvr --index-contrast 99", "dn_big", "--index-contrast");
}

TEST_CASE("mode parameters from the command line: --param by the schema, an alias on every mode that takes its key", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_param");
  Run r = run("--validate render --mode pcvr --mode dicvr --size 16x12 --param dicvr.form=pixel-difference "
              "--param pcvr.modulation=0.8 --wavelength 0.5 --out " + (dir / "out").string(),
              "param_render");
  INFO(r.err);
  REQUIRE(r.code == 0);
  auto pcvr = interfero::io::read_exr(dir / "out/pcvr.exr").take();
  CHECK_THAT(pcvr.attributes["interfero.mode_params"], Catch::Contains("\"modulation\":0.8") &&
                                                           Catch::Contains("\"wavelength\":0.5"));
  auto dicvr = interfero::io::read_exr(dir / "out/dicvr.exr").take();
  CHECK_THAT(dicvr.attributes["interfero.mode_params"], Catch::Contains("\"form\":\"pixel-difference\"") &&
                                                            Catch::Contains("\"wavelength\":0.5") &&
                                                            Catch::Contains("\"modulation\":0.5"));
  // render --help lists every mode found with its parameters (from the schemas).
  Run help = run("render --help", "param_help");
  CHECK(help.code == 0);
  CHECK_THAT(help.out, Catch::Contains("pcvr:") && Catch::Contains("length_or_auto") && Catch::Contains("shear_voxels") &&
                           Catch::Contains("dvr: no parameters"));
  expect_input_error("render --mode pcvr --param pcvr.modulation=2", "param_range", "--param pcvr.modulation=2: modulation 2 is out of range [0, 1]");
  expect_input_error("render --mode pcvr --param pcvr.nosuch=1", "param_unknown", "mode pcvr has no parameter nosuch (it takes wavelength");
  expect_input_error("render --mode dvr --param pcvr.modulation=1", "param_nomode", "this scene has no mode pcvr (it has dvr)");
  expect_input_error("render --mode pcvr --param pcvr", "param_form", "expected MODE.KEY=VALUE");
  expect_input_error("render --mode dicvr --param dicvr.form=sideways", "param_choice", "form must be one of \"sheared-pair\", \"pixel-difference\"");
  // A scene's parameters are checked against the schema before the mode is made.
  { std::ofstream(dir / "scene.json") << R"({"interfero_scene": 1, "volume": {"phantom": "cell", "size": 16}, "modes": {"pcvr": {"modulation": "high"}}})"; }
  expect_input_error("render " + (dir / "scene.json").string(), "param_scene", "$.modes.pcvr.modulation: must be a number");
}

TEST_CASE("lenses, the slicer, multi-wavelength points and turntables from the command line", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_tools");
  Run r = run("--validate render --mode dvr --mode pcvr-mw --size 64x48 --lens pcvr:circle:30,20,12 "
              "--lens dicvr:rect:40,10,30,20 --wavelength-point 10,10,2 --wavelength-point 50,40,5 --slab 0,12 "
              "--slab-normal 0,1,1 --out " + (dir / "out").string(),
              "tools_render");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(fs::exists(dir / "out/composite.png"));
  CHECK(fs::exists(dir / "out/dvr.png"));
  auto comp = interfero::io::read_exr(dir / "out/composite.exr").take();
  CHECK_THAT(comp.attributes["interfero.lenses"], Catch::Contains("pcvr@lens1") && Catch::Contains("dicvr@lens2"));
  CHECK_THAT(comp.attributes["interfero.scene"], Catch::Contains("\"slicer\"") && Catch::Contains("\"thickness\":12"));
  auto mw = interfero::io::read_exr(dir / "out/pcvr-mw.exr").take();
  REQUIRE(mw.channels.count("wavelength") == 1);
  const auto& l = mw.channels["wavelength"];
  CHECK(*std::min_element(l.begin(), l.end()) > 2.0);
  CHECK(*std::max_element(l.begin(), l.end()) < 5.0);
  Run t = run("render --size 16x12 --turntable 3 --out " + (dir / "turn").string(), "tools_turntable");
  INFO(t.err);
  REQUIRE(t.code == 0);
  for (const char* f : {"dvr-000.png", "dvr-001.png", "dvr-002.png"}) CHECK(fs::exists(dir / "turn" / f));
  CHECK_FALSE(fs::exists(dir / "turn/dvr-003.png"));
  expect_input_error("render --lens pcvr:square:1,2,3", "lens_shape", "the shape must be circle or rect");
  expect_input_error("render --lens pcvr:circle:1,2", "lens_nums", "MODE:circle:CX,CY,R");
  expect_input_error("render --slab 0", "slab_nums", "--slab '0'");
  expect_input_error("render --slab 0,-1", "slab_neg", "thickness -1 must be a positive length");
  expect_input_error("render --mode pcvr-mw --size 8x8", "mw_none", "wavelength_points: needs at least one control point");
  expect_input_error("render --wavelength-point 1,2,0 --mode pcvr-mw", "mw_zero", "lambda must be positive");
}

TEST_CASE("a cryo-EM map's length unit carries through to the OPD channel", "[cli][mrc][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_mrc");
  // A 6x6x6 float MRC map at 1.5 angstrom per voxel.
  std::vector<char> bytes(1024);
  auto word = [&](int w, int32_t v) { std::memcpy(bytes.data() + 4 * (w - 1), &v, 4); };
  auto wordf = [&](int w, float v) { std::memcpy(bytes.data() + 4 * (w - 1), &v, 4); };
  for (int w : {1, 2, 3, 8, 9, 10}) word(w, 6);
  word(4, 2);
  for (int w : {11, 12, 13}) wordf(w, 9.0f);
  word(17, 1), word(18, 2), word(19, 3);
  std::memcpy(bytes.data() + 208, "MAP ", 4);
  bytes[212] = 0x44, bytes[213] = 0x44;
  for (int i = 0; i < 216; ++i) {
    const float v = float((i * 7) % 11) / 10.0f;
    const char* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + 4);
  }
  { std::ofstream(dir / "map.mrc", std::ios::binary).write(bytes.data(), std::streamsize(bytes.size())); }
  Run r = run("--validate render --volume " + (dir / "map.mrc").string() + " --mode pcvr --view +z --out " +
                  (dir / "out").string(),
              "mrc_render");
  INFO(r.err);
  REQUIRE(r.code == 0);
  auto exr = interfero::io::read_exr(dir / "out/pcvr.exr").take();
  CHECK(exr.attributes["unit.opd"] == "angstrom");
  CHECK(exr.attributes["interfero.length_unit"] == "angstrom");
  CHECK(exr.width == 6);
  Run info = run("info " + (dir / "map.mrc").string(), "mrc_info");
  CHECK(info.code == 0);
  CHECK_THAT(info.out, Catch::Contains("MRC") && Catch::Contains("1.5 x 1.5 x 1.5 angstrom"));
  CHECK_THAT(info.err, Catch::Contains("the header's statistics disagree"));  // DMIN.. were left 0
}

TEST_CASE("a fringe phase beyond float's digits is warned about once", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_phase");
  // The default specimen's OPD reaches 1.6 voxel: lambda 1e-7 voxel puts d / lambda at 1.6e7 > 2^22.
  Run r = run("render --mode pcvr --mode dicvr --size 32x24 --wavelength 1e-7 --out " + (dir / "out").string(), "phase_lost");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(count_lines(r.err, "warning: pcvr: d / lambda reaches") == 1);
  int mentions = 0;
  for (size_t at = r.err.find("beyond 2^22"); at != std::string::npos; at = r.err.find("beyond 2^22", at + 1)) ++mentions;
  CHECK(mentions == 1);
  Run ok = run("render --mode pcvr --size 32x24 --wavelength 0.5 --out " + (dir / "ok").string(), "phase_kept");
  REQUIRE(ok.code == 0);
  CHECK(ok.err.find("beyond 2^22") == std::string::npos);
}

TEST_CASE("a volume whose medium is mid-range: the default transfer function starts at the medium's level, and the PNG "
          "auto-contrast leaves the EXR linear",
          "[cli][gpu]") {
  // A cryo-EM-like map: zero-mean noise (sigma 0.25) everywhere and a ball of density 2. The medium
  // sits at t ~ 0.35 of the data range, above the default function's opacity onset at t = 0.18.
  const fs::path dir = interfero::test::scratch_dir("cli_medium_tf_data");
  {
    const int n = 32;
    std::vector<float> v(size_t(n) * n * n);
    uint32_t seed = 12345;
    auto uniform = [&] { return ((seed = seed * 1664525u + 1013904223u) >> 8) / 16777216.0; };
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double g = std::sqrt(-2 * std::log(uniform() + 1e-12)) * std::cos(6.283185307179586 * uniform());
          const double r2 = (x - 16) * (x - 16) + (y - 16) * (y - 16) + (z - 16) * (z - 16);
          v[(size_t(z) * n + size_t(y)) * n + size_t(x)] = float((r2 < 64 ? 2.0 : 0.0) + 0.25 * g);
        }
    std::ofstream f(dir / "map.nrrd", std::ios::binary);
    f << "NRRD0004\ntype: float\ndimension: 3\nsizes: 32 32 32\nendian: little\nencoding: raw\n\n";
    f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
  }
  auto corner_alpha = [&](const std::string& out) {
    auto exr = interfero::io::read_exr(dir / out / "dvr.exr");
    REQUIRE(exr.ok());
    const auto& a = exr->channels.at("A");
    return std::max({a[0], a[size_t(exr->width - 1)], a[a.size() - 1]});  // three corners: the medium only
  };
  // Along +z every pixel's ray crosses the box, the corners' only the medium.
  Run r = run("render --view +z --volume " + (dir / "map.nrrd").string() + " --out " + (dir / "a").string(), "medium_tf");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("transfer function: the default's, from the medium's level"));
  CHECK(corner_alpha("a") < 1e-3);
  // The default function as it is, on the data range: the medium's noise glows.
  {
    std::ofstream(dir / "scene.json") << R"({"interfero_scene": 1, "volume": {"file": "map.nrrd"},
      "transfer_function": [{"t": 0.0, "rgba": [0, 0, 0, 0]}, {"t": 0.18, "rgba": [0.3, 0.4, 0.6, 0]},
                            {"t": 0.22, "rgba": [0.3, 0.4, 0.6, 0.002]}, {"t": 0.45, "rgba": [0.55, 0.3, 0.85, 0.012]},
                            {"t": 0.6, "rgba": [0.25, 1, 0.55, 0.1]}, {"t": 0.78, "rgba": [1, 0.8, 0.35, 0.06]},
                            {"t": 1.0, "rgba": [1, 0.25, 0.2, 0.7]}], "camera": {"view": "+z"}})";
  }
  Run raw = run("render " + (dir / "scene.json").string() + " --out " + (dir / "b").string(), "medium_tf_given");
  INFO(raw.err);
  REQUIRE(raw.code == 0);
  CHECK(corner_alpha("b") > 1e-2);
  // --auto-contrast: the PNG's display range moves, the EXR's values do not.
  Run ac = run("render --view +z --auto-contrast --volume " + (dir / "map.nrrd").string() + " --out " +
                   (dir / "c").string(),
               "medium_tf_contrast");
  REQUIRE(ac.code == 0);
  CHECK_THAT(ac.err, Catch::Contains("PNG auto-contrast: P0.1..P99.9"));
  auto e1 = interfero::io::read_exr(dir / "a" / "dvr.exr"), e2 = interfero::io::read_exr(dir / "c" / "dvr.exr");
  REQUIRE((e1.ok() && e2.ok()));
  CHECK(e1->channels.at("R") == e2->channels.at("R"));
  CHECK(e2->attributes.count("interfero.png_auto_contrast") == 1);
  auto p1 = interfero::io::read_png(dir / "a" / "dvr.png"), p2 = interfero::io::read_png(dir / "c" / "dvr.png");
  REQUIRE((p1.ok() && p2.ok()));
  CHECK(p1->rgba != p2->rgba);
}

TEST_CASE("float data's device format is chosen from what the scene's modes need, and said in the log", "[cli][gpu]") {
  const fs::path dir = interfero::test::scratch_dir("cli_storage_data");
  interfero::test::write_ball_nrrd(dir / "ball.nrrd", 24);
  const std::string base = "render --mode dicvr --size 32x24 --volume " + (dir / "ball.nrrd").string() + " --out " + (dir / "o").string();
  auto log_of = [&](const std::string& extra, const std::string& name) {
    Run r = run(base + extra, name);
    INFO(r.err);
    REQUIRE(r.code == 0);
    return r.err;
  };
  // The defaults (a one-voxel shear, the automatic wavelength): R16 would be allowed, but R32F fits
  // the device and filters faster on lavapipe.
  CHECK_THAT(log_of("", "storage_auto"), Catch::Contains("storage: float32 data as R32F: the float texels fit the device"));
  // With 20 kB for the bricks (the float texels are 55 kB) R32F would stream: R16, as the rounding allows.
  const std::string small = " --device-mb 0.02";
  CHECK_THAT(log_of(small, "storage_stream"), Catch::Contains("storage: float32 data as R16: the float texels would stream; R16's rounding is"));
  CHECK_THAT(log_of(small + " --shear 0.5", "storage_shear"), Catch::Contains("storage: float32 data as R32F: a shear of 0.5 voxel"));
  CHECK_THAT(log_of(small + " --integrator exact", "storage_exact"), Catch::Contains("as R32F: the exact integrator"));
  // A fixed wavelength a thousand times below the OPD's scale: a stiff specimen's phase needs float.
  CHECK_THAT(log_of(small + " --wavelength 0.0001", "storage_stiff"), Catch::Contains("as R32F: lambda 0.0001"));
  CHECK_THAT(log_of(" --storage float", "storage_float"), Catch::Contains("as R32F, as asked"));
  expect_input_error(base + " --storage half", "storage_bad", "--storage 'half': expected auto, r16 or float");
  // Integer data: the same texels either way; on lavapipe (a CPU device) as R32F, which filters faster.
  const std::string cell = "render --mode dvr --size 32x24 --out " + (dir / "i").string();
  Run ints = run(cell, "storage_ints");
  CHECK_THAT(ints.err, Catch::Contains("storage: uint16 data as R32F (the same texel values as R16"));
  Run ints16 = run(cell + " --storage r16", "storage_ints_r16");
  CHECK_THAT(ints16.err, Catch::Contains("storage: uint16 data as R16, as asked"));
}

// Out of core (a slow test: the full suite runs it, `./interfero test --quick` does not): a 2 GiB
// float32 raw file, mapped and streamed through a 256 MB host budget (on lavapipe the bricks' slots
// and upload buffer are host memory), renders the image the read file renders with the same bricks,
// while the process stays within the budget and what it holds without any volume.
TEST_CASE("out of core: a 2 GiB raw file mapped and streamed renders as read, in a fraction of its size", "[.slow]") {
  const fs::path dir = interfero::test::scratch_dir("out_of_core");
  // (2 GiB of file and two renders' outputs: on a disk without room the test says so and stops)
  std::error_code ec;
  const auto room = fs::space(dir, ec);
  if (ec || room.available < (uint64_t(5) << 30)) {
    WARN("out of core: not run, " << (ec ? 0 : room.available >> 20) << " MiB free where it writes (needs 5 GiB)");
    return;
  }
  const int nx = 1024, ny = 1024, nz = 512;
  {
    std::ofstream f(dir / "big.raw", std::ios::binary);
    std::vector<float> slice(size_t(nx) * ny);
    for (int z = 0; z < nz; ++z) {
      const double zc = (z - nz / 2) / double(nz / 2);
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const double r2 = std::pow((x - nx / 2) / double(nx / 2), 2) + std::pow((y - ny / 2) / double(ny / 2), 2) + zc * zc;
          slice[size_t(y) * nx + x] = r2 < 0.36 ? float(1.0 + 0.2 * std::sin(0.1 * z + 0.05 * y)) : 0.0f;
        }
      f.write(reinterpret_cast<const char*>(slice.data()), std::streamsize(slice.size() * sizeof(float)));
    }
    REQUIRE(f.good());
  }
  { std::ofstream(dir / "big.raw.json") << R"({"dims": [1024, 1024, 512], "type": "float32"})"; }
  const std::string common = "render --volume " + (dir / "big.raw").string() +
                             " --mode dvr --storage float --size 320x240 --out ";
  // (the children's peak resident memory so far: this one is the first)
  const Run mapped = run(common + (dir / "mapped").string() + " --host-memory 256", "ooc_mapped");
  INFO(mapped.err);
  REQUIRE(mapped.code == 0);
  struct rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  const double peak_mb = double(ru.ru_maxrss) / 1024.0;
  CHECK_THAT(mapped.err, Catch::Contains("mapped, not read"));
  // The budget's bricks: a quarter of 256 MB at most, three quarters resident.
  const std::string layout = "64 bricks along z (2048 MiB of texels), streamed through 4 resident slot(s)";
  CHECK_THAT(mapped.err, Catch::Contains(layout));
  // Read whole instead (4.2 GB: the file and its copy checked), with the same bricks.
  const Run read = run(common + (dir / "read").string() + " --map-above 0 --device-mb 192 --brick-mb 64", "ooc_read");
  REQUIRE(read.code == 0);
  CHECK_THAT(read.err, Catch::Contains(layout));
  // Measured 344 MB (lavapipe; the process without a volume holds about 90 MB).
  INFO("peak resident memory of the mapped render: " << peak_mb << " MB (the file: 2048 MB; the budget: 256 MB)");
  CHECK(peak_mb < 256 + 160);
  auto bytes = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  const std::string a = bytes(dir / "mapped/dvr.exr");
  CHECK(a.size() > 1000);
  CHECK(a == bytes(dir / "read/dvr.exr"));
  fs::remove_all(dir);
}

TEST_CASE("render --level and bench --levels: a level renders the full resolution's specimen, more coarsely sampled",
          "[cli][gpu][pyramid]") {
  const fs::path dir = interfero::test::scratch_dir("cli_levels");
  Run l1 = run("--validate render --level 1 --mode pcvr --size 64x48 --out " + (dir / "l1").string(), "level1");
  INFO(l1.err);
  REQUIRE(l1.code == 0);
  CHECK_THAT(l1.err, Catch::Contains("level 1 of the pyramid, 80x80x80 voxels"));
  auto exr = interfero::io::read_exr(dir / "l1/pcvr.exr").take();
  CHECK_THAT(exr.attributes["interfero.volume"], Catch::Contains("(level 1)"));
  // A level the volume does not have: one error line naming the range (160 voxels: 9 levels).
  expect_input_error("render --level 9 --mode dvr --size 8x8 --out " + (dir / "l9").string(), "level9", "levels 0 to 8");
  CHECK_FALSE(fs::exists(dir / "l9"));
  // What a level costs, on the bundled cell at the same camera (lavapipe; measured at 160x120:
  // level 1's OPD RMS 0.73 % of the largest OPD and its dOPD's 3.3 %; a level with its own
  // statistics and medium instead of the full resolution's gave 2.2 % OPD, one whose shear was in
  // its own coarser voxels 11 % dOPD).
  Run b = run("--validate bench --levels --frames 1 --size 160x120 --mode pcvr --mode dicvr --json", "levels");
  INFO(b.err);
  REQUIRE(b.code == 0);
  const auto j = nlohmann::json::parse(b.out);
  const auto& levels = j["levels"];
  REQUIRE(levels.size() == 4);  // 160, 80, 40 and 20 voxels: down to where no axis exceeds 32
  auto metric = [&](int level, const char* mode, const char* key) {
    for (const auto& m : levels[size_t(level)]["modes"])
      if (m["mode"] == mode) return m[key].get<double>();
    FAIL("no " << mode << " at level " << level);
    return 0.0;
  };
  CHECK(metric(0, "pcvr", "opd_rms_rel") == 0.0);
  CHECK(metric(1, "pcvr", "opd_rms_rel") > 0.0);
  CHECK(metric(1, "pcvr", "opd_rms_rel") < 0.015);
  CHECK(metric(1, "dicvr", "dopd_rms_rel") < 0.05);
  CHECK(metric(2, "pcvr", "opd_rms_rel") > metric(1, "pcvr", "opd_rms_rel"));
}

TEST_CASE("cache lists the decode cache and --clear empties it of Interfero's files only", "[cli]") {
  const fs::path dir = interfero::test::scratch_dir("cli_cache");
  const fs::path cache = dir / "xdg" / "interfero";
  fs::create_directories(cache);
  std::ofstream(cache / "a.raw-0123456789abcdef.voxels") << std::string(1000, 'x');
  std::ofstream(cache / "a.raw-0123456789abcdef.L1.voxels") << std::string(125, 'x');
  std::ofstream(cache / "a.raw-fedcba9876543210.stats.json") << "{}";
  std::ofstream(cache / "notes.txt") << "not ours";
  setenv("XDG_CACHE_HOME", (dir / "xdg").c_str(), 1);
  Run list = run("cache", "cache_list");
  Run clear = run("cache --clear", "cache_clear");
  Run again = run("cache", "cache_again");
  unsetenv("XDG_CACHE_HOME");
  INFO(list.out << clear.out << list.err);
  CHECK(list.code == 0);
  CHECK_THAT(list.out, Catch::Contains("3 files") && Catch::Contains("a.raw-0123456789abcdef.L1.voxels"));
  CHECK_THAT(list.out, !Catch::Contains("notes.txt"));
  CHECK(clear.code == 0);
  CHECK_THAT(clear.out, Catch::Contains("removed 3 files"));
  CHECK_THAT(again.out, Catch::Contains("0 files"));
  CHECK(fs::exists(cache / "notes.txt"));
}

TEST_CASE("render reads an OME-Zarr store: its own levels with --level, a time point and a channel", "[cli][gpu][zarr]") {
  const fs::path store = interfero::test::scratch_dir("cli_zarr") / "img.zarr";
  fs::remove_all(store);
  fs::create_directories(store / "0");
  fs::create_directories(store / "1");
  std::ofstream(store / ".zattrs") << R"({"multiscales": [{"axes": [{"name": "t", "type": "time"}, {"name": "c", "type": "channel"},
      {"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}],
    "datasets": [{"path": "0"}, {"path": "1"}]}]})";
  // Level 0: 2 time points, 2 channels of 16^3 (one uncompressed chunk each); level 1: 8^3.
  auto level = [&](const fs::path& dir, int n) {
    std::ofstream(dir / ".zarray") << "{\"zarr_format\": 2, \"shape\": [2, 2, " << n << ", " << n << ", " << n
                                   << "], \"chunks\": [1, 1, " << n << ", " << n << ", " << n
                                   << "], \"dtype\": \"<u2\", \"order\": \"C\", \"compressor\": null, \"fill_value\": 0}";
    for (int t = 0; t < 2; ++t)
      for (int c = 0; c < 2; ++c) {
        std::vector<uint16_t> v(size_t(n) * n * n);
        for (int z = 0; z < n; ++z)
          for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
              const double r2 = (x - n / 2.0) * (x - n / 2.0) + (y - n / 2.0) * (y - n / 2.0) + (z - n / 2.0) * (z - n / 2.0);
              v[size_t((z * n + y) * n + x)] = uint16_t(r2 < n * n / 9.0 ? 1000 * (1 + t + 2 * c) : 10);
            }
        std::ofstream(dir / fmt::format("{}.{}.0.0.0", t, c), std::ios::binary)
            .write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 2));
      }
  };
  level(store / "0", 16);
  level(store / "1", 8);
  Run full = run("--validate render --volume " + store.string() + " --mode pcvr --size 32x24 --time 1 --channel 1 --out " +
                     (store.parent_path() / "full").string(),
                 "zarr_full");
  INFO(full.err);
  REQUIRE(full.code == 0);
  CHECK_THAT(full.err, Catch::Contains("OME-Zarr level 0 of 2"));
  Run coarse = run("--validate render --volume " + store.string() + " --mode pcvr --size 32x24 --level 1 --out " +
                       (store.parent_path() / "coarse").string(),
                   "zarr_coarse");
  INFO(coarse.err);
  REQUIRE(coarse.code == 0);
  CHECK_THAT(coarse.err, Catch::Contains("the store's own level 1, 8x8x8 voxels"));
  expect_input_error("render --volume " + store.string() + " --mode dvr --size 8x8 --time 2 --out " +
                         (store.parent_path() / "bad").string(),
                     "zarr_bad_time", "2 time points");
}

TEST_CASE("compare: two renders of one scene are the same by value; one changed value is found and named", "[cli]") {
  const fs::path dir = interfero::test::scratch_dir("cli_compare");
  for (const char* name : {"a", "b"}) {
    Run r = run("render --mode pcvr --size 32x24 --out " + (dir / name).string(), std::string("compare_") + name);
    INFO(r.err);
    REQUIRE(r.code == 0);
  }
  Run same = run("compare " + (dir / "a").string() + " " + (dir / "b").string(), "compare_same");
  INFO(same.out << same.err);
  CHECK(same.code == 0);
  CHECK_THAT(same.out, Catch::Contains("1 of 1 images the same (every value)"));
  // One value of the opd channel moved by a float's last bit.
  auto img = interfero::io::read_exr(dir / "b/pcvr.exr").take();
  std::vector<interfero::io::ImageChannel> chans;
  for (auto& [name, values] : img.channels) {
    if (name == "opd") values[100] = std::nextafter(values[100], 1e30f);
    chans.push_back({name, "", values});
  }
  fs::remove(dir / "b/pcvr.exr");
  REQUIRE(interfero::io::write_exr(dir / "b/pcvr.exr", img.width, img.height, chans, {}).ok());
  Run differs = run("compare " + (dir / "a").string() + " " + (dir / "b").string(), "compare_differs");
  INFO(differs.out << differs.err);
  CHECK(differs.code == 1);
  CHECK_THAT(differs.out, Catch::Contains("channel opd: 1 values differ"));
  // Within a tolerance, the same; a file without a twin, not.
  CHECK(run("compare --tolerance 1e-3 " + (dir / "a").string() + " " + (dir / "b").string(), "compare_tol").code == 0);
  fs::copy_file(dir / "a/pcvr.exr", dir / "a/extra.exr");
  Run missing = run("compare " + (dir / "a").string() + " " + (dir / "b").string(), "compare_missing");
  CHECK(missing.code == 1);
  CHECK_THAT(missing.out, Catch::Contains("extra.exr: missing"));
}
