#pragma once
// The options a render is opened with (the command line's, the Python module's) and the rules that
// read them: sizes, channels, lists of numbers, and the overrides they write into the scene.
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <interfero/app/scene_file.hpp>
#include <interfero/core/collective.hpp>
#include <interfero/core/error.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::app {

struct GlobalOptions {
  bool validate = false;
  std::string device;
  std::string log_level = "info";
};

struct RenderOptions {
  std::string scene_file;
  // A scene's text given directly (the Python module), instead of a file; relative paths in it are
  // relative to the working folder.
  std::string scene_json;
  std::string volume_file;
  // A volume given in memory (the Python module: a numpy array, its voxels borrowed where they lie
  // as the engine keeps them), instead of the scene's file; `volume_label` names it in the log.
  std::shared_ptr<scene::Volume> volume;
  std::string volume_label;
  std::vector<std::string> modes;
  std::string size;  // "WxH"
  std::string view;  // "+z" etc.
  std::string nonfinite;  // "", "error", "zero"
  std::string channel;    // a multi-channel image's channel: "", an index, R, G, B
  int time = -1;          // an OME-Zarr store's time point (-1: the first)
  double map_above_mb = -1;  // raw files larger than this are mapped, not read (io::VolumeReadOptions); < 0: the default
  std::string storage;    // "", "auto" (storage_choice.hpp), "r16" or "float": float data's device format
  std::optional<double> brick_mb;  // largest brick image, MB (1e6 bytes); forces bricks when small
  std::optional<double> device_mb;  // device memory for resident bricks, MB; beyond it bricks stream
  // Host memory the volume may take, MB (host_budget_bytes(): default half the physical memory).
  // Files larger than it are mapped where they can be (unless --map-above says otherwise); on a CPU
  // device, whose device memory is host memory, the resident brick slots and the upload buffer
  // count against it beside what the volume holds in memory.
  std::optional<double> host_memory_mb;
  std::optional<double> step_voxels;
  // The pyramid level to render (scene/pyramid.hpp; 0, the default: full resolution): each level
  // halves every axis, the box staying the same. -1 (the viewer's preview): the finest level whose
  // voxels take at most `preview_mb`, when the volume's take more than four times that; else 0.
  int level = 0;
  double preview_mb = 64;
  // Front-to-back compositing stops at this accumulated opacity (render::FrameSettings; 1: never early).
  std::optional<double> termination_alpha;
  std::string integrator;  // "", "midpoint", "exact": how piecewise-linear channels integrate
  // Mode parameters: --param MODE.KEY=VALUE, and aliases set on every mode whose schema has the key.
  std::vector<std::string> params;
  std::string wavelength;  // length units, or "auto"
  std::string phase;  // rad, or "auto"
  std::optional<double> modulation, index_contrast;
  std::string shear;  // "AMOUNT[,ANGLE_DEG]", amount in voxels of the smallest spacing
  // Tools, in pixels of the output size (origin top left), overriding the scene's.
  std::vector<std::string> lenses;             // MODE:circle:CX,CY,R | MODE:rect:X,Y,W,H
  std::string slab;                            // CENTER,THICKNESS (length units)
  std::string slab_normal;                     // NX,NY,NZ
  std::vector<std::string> wavelength_points;  // X,Y,LAMBDA
  // Modes named in `modes` that the scene does not give parameters take the bundled default scene's
  // (the viewer's default set includes the multi-wavelength modes, which need control points).
  bool default_params = false;
  // --auto-contrast: the scene's png.auto_contrast at the 0.1st and 99.9th percentiles.
  bool auto_contrast = false;
  // Not an option: the processes of a split render (`mpirun -np N interfero render ...`,
  // core/collective.hpp), each rendering the bricks of its own slab of the volume along z; null: one
  // process.
  const Collective* processes = nullptr;
};

// --host-memory in bytes, or its default (half the physical memory); an input error outside
// [1 MB, 1e9 MB].
Result<uint64_t> host_budget_bytes(const RenderOptions& r);
// --channel: "" -> -1 (none), R/G/B -> 0/1/2, or an index from 0 to 63.
Result<int> parse_channel(const std::string& text);
Result<std::vector<double>> parse_numbers(const std::string& text, size_t n, const std::string& flag,
                                          const std::string& form);
// Writes --lens and --wavelength-point (pixels of the output size) into the scene, normalised.
Status apply_pixel_tools(const RenderOptions& r, app::Scene& sc, int width, int height, plugin::ModeRegistry& registry);
// Writes --index-contrast, --param and its aliases (--wavelength, --phase, --modulation, --shear)
// into the scene, each mode's by its schema.
Status apply_optics_overrides(const RenderOptions& r, app::Scene& sc, plugin::ModeRegistry& registry);
Result<std::array<int, 2>> parse_size(const std::string& s);

}  // namespace interfero::app
