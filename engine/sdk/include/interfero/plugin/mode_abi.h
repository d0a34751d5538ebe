/* Interfero mode plugin ABI, version 2.
 *
 * A mode is a shared library exporting one C symbol, `interfero_mode_entry`, that returns a
 * versioned, size-stamped table of function pointers. Only plain C types cross this boundary:
 * no C++ classes, no exceptions, no allocator ownership (strings and arrays passed in are borrowed
 * for the duration of the call; strings returned by the mode live as long as the mode instance).
 *
 * A mode never touches Vulkan. Each frame it *plans*: it declares the ray-cast channels it needs
 * over its screen region (what each channel integrates along a ray, in GLSL or as a
 * piecewise-linear map, how its per-ray state combines, what makes space empty for it), may add
 * compute passes of its own (GLSL source over resources it names by handle), and names the
 * resource that is its image. The engine splices every channel asked for over one region into one
 * fused ray loop; it has no channel of its own. The host's frame graph culls what nothing reads and
 * re-runs a pass only when its inputs or parameters changed.
 *
 * Every host call that can refuse writes a one-line reason into the IfoMessage it is given.
 *
 * Compatibility rule: fields are only ever appended. A host accepts a table whose abi_version equals
 * its own and whose struct_size is at least the size this header declares for that version. The
 * GLSL side (docs/writing-a-mode.md: bindings, includes, defines, the channel hooks) carries the same
 * version: every shader the host compiles sees `#define IFO_ABI_VERSION 2`.
 */
#ifndef INTERFERO_PLUGIN_MODE_ABI_H
#define INTERFERO_PLUGIN_MODE_ABI_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define IFO_MODE_ABI_VERSION 2u
#define IFO_MODE_ENTRY_SYMBOL "interfero_mode_entry"

#if defined(_WIN32)
#define IFO_MODE_EXPORT __declspec(dllexport)
#else
#define IFO_MODE_EXPORT __attribute__((visibility("default")))
#endif

typedef enum IfoStatus { IFO_OK = 0, IFO_ERROR_INPUT = 1, IFO_ERROR_INTERNAL = 2 } IfoStatus;

/* A refusal's reason, one line, written by the host (or by the mode for its own errors: for
 * parameter errors start with the JSON path, e.g. "$.gain: ..."). */
typedef struct IfoMessage {
  char text[512];
} IfoMessage;
typedef IfoMessage IfoError;

/* A frame-graph resource, valid during the plan call that produced it (a channel, a pass output).
 * 0 is no resource. IFO_RESOURCE_VOLUME is the volume itself, for own-loop passes. */
typedef uint64_t IfoResource;
#define IFO_RESOURCE_NONE ((IfoResource)0)
#define IFO_RESOURCE_VOLUME ((IfoResource)0xFFFFFFFFFFFFFF01ull)

typedef enum IfoRegionKind { IFO_REGION_FULL = 0, IFO_REGION_RECT = 1, IFO_REGION_CIRCLE = 2 } IfoRegionKind;

/* A screen region in normalised image coordinates ([0,1]^2, origin top left). For a circle the
 * box is its bounding square (in pixels). `feather` is the rim width, normalised to the image height. */
typedef struct IfoRegion {
  uint32_t kind;
  float x0, y0, x1, y1;
  float feather;
} IfoRegion;

typedef enum IfoFormat { IFO_FORMAT_RGBA32F = 1, IFO_FORMAT_R32F = 2 } IfoFormat;

/* How a channel's per-ray state (up to four floats) combines, along the ray and across bricks and
 * processes. The host owns the state; a channel's hooks return contributions.
 *   SUM   compensated (Kahan) sum of the contributions; starts at 0
 *   OVER  front-to-back "over" of premultiplied (rgb * a, a) contributions; starts at 0; the ray may
 *         stop once a >= the scene's termination alpha (unless IFO_CHANNEL_WHOLE_RAY)
 *   MAX   component-wise maximum; starts at -3.4e38
 *   MIN   component-wise minimum; starts at +3.4e38 */
typedef enum IfoCombine { IFO_COMBINE_SUM = 1, IFO_COMBINE_OVER = 2, IFO_COMBINE_MAX = 3, IFO_COMBINE_MIN = 4 } IfoCombine;

/* What a channel integrates along the ray.
 *   GLSL              the channel's source defines the hooks (docs/writing-a-mode.md):
 *                       void IFO_CH(init)()                 once per ray (copy parameters to registers)
 *                       vec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full)
 *                                                           a segment of length L whose midpoint p has
 *                                                           the normalised value v; full: L == step
 *                       vec4 IFO_CH(store)(vec4 state)      the value written out from the final state
 *                     and, with IFO_CHANNEL_TWIN (the sheared twin ray, SUM only):
 *                       vec4 IFO_CH(sample_pair)(float v, float v_twin, vec3 p, float L, const bool full)
 *                       vec4 IFO_CH(sample_twin)(float v_twin, vec3 p_twin, float L)
 *   PIECEWISE_LINEAR  the integral of a map m(v) of the normalised value given by `map` (SUM, one
 *                     float: the contribution is m(v) L; with the twin, (m(v) - m(v_twin)) L); the
 *                     engine writes the hooks, so it can integrate the map exactly. The source may
 *                     define only IFO_CH(store) (default: the sum itself). */
typedef enum IfoIntegrand { IFO_INTEGRAND_GLSL = 1, IFO_INTEGRAND_PIECEWISE_LINEAR = 2 } IfoIntegrand;

typedef enum IfoChannelFlags {
  IFO_CHANNEL_TWIN = 1u << 0,      /* sample the sheared twin ray too (the cast request's shear) */
  IFO_CHANNEL_WHOLE_RAY = 1u << 1, /* no early termination on this channel's account */
  /* A one-float "sum" channel whose output carries the compensated sum as two words: an RGBA32F
   * image with x the sum rounded to float and y what that rounding left (x + y, formed in double,
   * is the sum to about twice float's precision); z, w zero. For integrals whose last digits matter
   * (an OPD of 1e4 wavelengths). */
  IFO_CHANNEL_COMPENSATED_OUTPUT = 1u << 2
} IfoChannelFlags;

/* A point of a piecewise-linear map of the normalised value v in [0, 1]; constant beyond its ends. */
typedef struct IfoMapPoint {
  float v, y;
} IfoMapPoint;

/* One ray-cast channel. Two channels are the same channel (computed once, shared by every mode and
 * lens that asks) when identity, source, parameters, maps, state, combine, flags and format are
 * equal (and, for a twin channel, the shear). */
typedef struct IfoChannelDesc {
  uint32_t struct_size;
  const char* identity;    /* e.g. "org.interfero.dvr.color": what the channel is */
  const char* glsl_source; /* the hooks (GLSL), or NULL for a PIECEWISE_LINEAR channel's default store */
  const char* source_name; /* shown in compile errors with the line */
  uint32_t integrand;      /* IfoIntegrand */
  uint32_t combine;        /* IfoCombine */
  uint32_t state_size;     /* floats of per-ray state, 1 to 4 */
  uint32_t flags;          /* IfoChannelFlags */
  uint32_t output_format;  /* IfoFormat: the image store() is written to; it must hold state_size floats */
  /* Parameters the hooks read as IFO_PARAM(i), i < params_size / 16 (vec4s, std140 layout). */
  const void* params;
  uint32_t params_size; /* a multiple of 16, at most 4096 */
  /* PIECEWISE_LINEAR: the map m(v), 1 to 64 points, v non-decreasing. */
  const IfoMapPoint* map;
  uint32_t map_count;
  /* Where the channel adds nothing: wherever the map `empty_map` is zero over a cell's whole value
   * range, the cell is empty for this channel (and a ray's span outside every channel's occupied
   * cells is skipped). 0 points: never empty. A PIECEWISE_LINEAR channel with no empty_map uses its
   * own map. Evaluated exactly by the engine on the trilinear footprint's value range. */
  const IfoMapPoint* empty_map;
  uint32_t empty_map_count;
  /* How far from the sample point the hooks read the volume (ifo_sample), voxels of the smallest
   * spacing. Bricked volumes hold half a voxel beyond each cut; a larger radius is refused there. */
  float neighbourhood_voxels;
} IfoChannelDesc;

/* A group of channels cast together over one region (one fused loop). */
typedef struct IfoCastRequest {
  uint32_t struct_size;
  IfoRegion region;
  /* The twin ray's offset for IFO_CHANNEL_TWIN channels, in the image plane: volume length units
   * along the image's +x (right) and +y (down) axes. */
  float shear_right, shear_down;
  const IfoChannelDesc* channels;
  uint32_t channel_count;
} IfoCastRequest;

/* A compute pass of the mode's own. Bindings, in this order, in descriptor set 0:
 *   0 .. input_count-1                       inputs, `uniform sampler2D` (nearest, clamp); the input
 *                                            IFO_RESOURCE_VOLUME is the volume, `uniform sampler3D`
 *                                            (trilinear; refused on bricked volumes and with a slab)
 *   input_count .. input_count+output_count-1 outputs, `writeonly image2D` in the declared formats
 *   14                                       the frame: camera rays, box, step, normalisation
 *                                            (`#include "ifo_frame.glsl"`, which declares it)
 *   15                                       `uniform Params { ... }` holding params_size bytes (std140)
 * and `layout(local_size_x = 8, local_size_y = 8) in;` over the output size. The host defines
 * IFO_ABI_VERSION, IFO_WIDTH and IFO_HEIGHT. Parameters are compared bytewise to decide whether the
 * pass re-runs. */
typedef struct IfoPassDesc {
  uint32_t struct_size;
  const char* name;        /* unique within the mode */
  const char* glsl_source; /* GLSL 450 compute shader */
  const char* source_name; /* shown in compile errors with the line */
  const IfoResource* inputs;
  uint32_t input_count;
  const char* const* output_names; /* within the mode; the host makes them unique in the frame */
  const uint32_t* output_formats;  /* IfoFormat per output */
  uint32_t output_count;
  const void* params;
  uint32_t params_size;
  /* Output size in pixels; 0 = the frame's size. A 1x1 output makes a reduction pass (one
   * workgroup); the host defines IFO_OUT_WIDTH and IFO_OUT_HEIGHT. */
  uint32_t output_width, output_height;
} IfoPassDesc;

/* The mode's image: the resource holding final RGBA, the linear range mapped to [0,1] in 8-bit
 * output (DVR: [0,1]; PCVR: [0,2]), and extra scalar channels for the EXR. */
typedef struct IfoOutputDesc {
  uint32_t struct_size;
  IfoResource color;
  float display_lo, display_hi;
  const IfoResource* extra;               /* R32F resources of the frame's size */
  const char* const* extra_channel_names; /* EXR channel names, e.g. "opd" */
  const char* const* extra_channel_units; /* unit strings, e.g. the volume's length unit */
  uint32_t extra_count;
  /* 1x1 R32F resources read back as named numbers (logged, and written into image headers),
   * e.g. the wavelength an automatic rule chose. */
  const IfoResource* scalars;
  const char* const* scalar_names;
  uint32_t scalar_count;
} IfoOutputDesc;

/* A control point of the scene's transfer function: normalised value, linear RGB, opacity per
 * length of one voxel of the smallest spacing. */
typedef struct IfoTfPoint {
  float v, r, g, b, a;
} IfoTfPoint;

typedef struct IfoFrameInfo {
  uint32_t struct_size;
  uint32_t width, height;  /* output size in pixels */
  IfoRegion region;        /* where this mode is shown: the whole image or its lens */
  float volume_extent[3];  /* box size, volume length units */
  float min_spacing;       /* one voxel of the voxel-relative parameters (a shear in voxels, the
                            * opacity per voxel): the smallest voxel spacing, the full
                            * resolution's when a coarser pyramid level renders; length units */
  const char* length_unit; /* e.g. "voxel", "angstrom", "mm" */
  float pixel_size;        /* length units per pixel in the plane through the box centre */
  const char* instance;    /* this instance's name, unique in the frame ("pcvr", "pcvr@lens1") */
  /* The scene's shared optics (modes that composite over one DVR image must agree on them). */
  const IfoTfPoint* transfer_function;
  uint32_t transfer_function_count;
  const IfoMapPoint* index_map; /* the refractive-index map f(v), n = 1 + f */
  uint32_t index_map_count;
  float background[3];          /* linear RGB */
  float step;                   /* the ray loop's step, length units */
  float termination_alpha;      /* OVER channels stop at this opacity */
  uint32_t bricked;             /* 1 when the volume is cut into bricks (own-loop passes are refused) */
  uint32_t slab;                /* 1 when the slicer's slab is active (own-loop passes are refused) */
  float camera_right[3], camera_down[3], camera_forward[3]; /* the camera's unit axes (world) */
  /* Appended (read them only when struct_size covers them): */
  uint32_t orthographic; /* 1 when every ray of the frame is parallel (an orthographic camera) */
  /* Orthographic: the world distance, length units, between neighbouring pixels' rays along
   * camera_right and camera_down (a twin ray shifted by whole steps is another pixel's ray). */
  double pixel_step[2];
} IfoFrameInfo;

typedef struct IfoPlanBuilder IfoPlanBuilder; /* host-owned, opaque */
typedef struct IfoMode IfoMode;               /* mode-owned, opaque */

typedef struct IfoHostApi {
  uint32_t abi_version;
  uint32_t struct_size;
  /* out: one handle per channel, in the request's order. */
  IfoStatus (*request_cast)(IfoPlanBuilder* builder, const IfoCastRequest* request, IfoResource* out,
                            IfoMessage* why);
  /* out: one handle per output, in the descriptor's order. */
  IfoStatus (*add_pass)(IfoPlanBuilder* builder, const IfoPassDesc* pass, IfoResource* out, IfoMessage* why);
  IfoStatus (*set_output)(IfoPlanBuilder* builder, const IfoOutputDesc* output, IfoMessage* why);
  void (*log)(int level, const char* message); /* 0 debug, 1 info, 2 warning, 3 error */
} IfoHostApi;

typedef struct IfoModeTable {
  uint32_t abi_version; /* IFO_MODE_ABI_VERSION the mode was built against */
  uint32_t struct_size; /* sizeof(IfoModeTable) as the mode saw it */
  const char* name;     /* short id used by scenes and --mode; equals the library's file stem */
  const char* id;       /* stable reverse-DNS id, e.g. "org.interfero.dvr" */
  const char* description;
  const char* version;
  /* params_json: the mode's object from the scene ("{}" when absent). */
  IfoStatus (*create)(const IfoHostApi* host, const char* params_json, IfoMode** out, IfoMessage* err);
  void (*destroy)(IfoMode* mode);
  IfoStatus (*plan)(IfoMode* mode, const IfoFrameInfo* frame, IfoPlanBuilder* builder, IfoMessage* err);
  /* The effective parameters as a JSON object (written into image headers); owned by the mode. */
  const char* (*describe)(IfoMode* mode);
  /* The parameters the mode takes, as a JSON array of {name, type, unit, min, max, default, doc}
   * (docs/writing-a-mode.md), or NULL when it does not describe them. */
  const char* params_schema;
} IfoModeTable;

typedef const IfoModeTable* (*IfoModeEntryFn)(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif
