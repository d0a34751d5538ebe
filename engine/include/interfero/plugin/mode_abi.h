/* Interfero mode plugin ABI, version 1.
 *
 * A mode is a shared library exporting one C symbol, `interfero_mode_entry`, that returns a
 * versioned, size-stamped table of function pointers. Only plain C types cross this boundary:
 * no C++ classes, no exceptions, no allocator ownership (strings passed in are borrowed for the
 * duration of the call; strings returned by the mode live as long as the mode instance).
 *
 * A mode never touches Vulkan. Each frame it *plans*: it asks the host for ray-cast channels over
 * its screen region (the whole image, or a lens), may add compute passes of its own (GLSL source
 * with named inputs and outputs), and names the resource that is its image. The host's frame graph
 * culls what nothing reads and re-runs a pass only when its inputs or parameters changed.
 *
 * Compatibility rule: fields are only ever appended. A host accepts a table whose abi_version equals
 * its own and whose struct_size is at least the size this header declares for that version.
 */
#ifndef INTERFERO_PLUGIN_MODE_ABI_H
#define INTERFERO_PLUGIN_MODE_ABI_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define IFO_MODE_ABI_VERSION 1u
#define IFO_MODE_ENTRY_SYMBOL "interfero_mode_entry"

#if defined(_WIN32)
#define IFO_MODE_EXPORT __declspec(dllexport)
#else
#define IFO_MODE_EXPORT __attribute__((visibility("default")))
#endif

typedef enum IfoStatus { IFO_OK = 0, IFO_ERROR_INPUT = 1, IFO_ERROR_INTERNAL = 2 } IfoStatus;

/* Ray-cast channels the host's shared ray loop can produce. One loop computes every channel any
 * mode asked for; modes never cast rays for these themselves. */
typedef enum IfoChannelBits {
  IFO_CHANNEL_DVR_COLOR = 1u << 0, /* RGBA32F: premultiplied emission-absorption colour over the background */
  IFO_CHANNEL_OPD = 1u << 1,       /* R32F: optical path difference d = integral f(D) ds, volume length unit */
  IFO_CHANNEL_DOPD = 1u << 2       /* R32F: sheared-pair differential OPD, volume length unit */
} IfoChannelBits;

typedef enum IfoRegionKind { IFO_REGION_FULL = 0, IFO_REGION_RECT = 1, IFO_REGION_CIRCLE = 2 } IfoRegionKind;

/* A screen region in normalised image coordinates ([0,1]^2, origin top left). For a circle the
 * box is its bounding square (in pixels). `feather` is the rim width, normalised to the image height. */
typedef struct IfoRegion {
  uint32_t kind;
  float x0, y0, x1, y1;
  float feather;
} IfoRegion;

typedef enum IfoFormat { IFO_FORMAT_RGBA32F = 1, IFO_FORMAT_R32F = 2 } IfoFormat;

typedef struct IfoChannelRequest {
  uint32_t struct_size;
  uint32_t channels; /* IfoChannelBits */
  IfoRegion region;
  /* Shear of the twin ray for IFO_CHANNEL_DOPD, in the image plane: volume length units along the
   * image's +x (right) and +y (down) axes. Ignored for the other channels. */
  float shear_right, shear_down;
} IfoChannelRequest;

/* Names of the host resources holding the requested channels (borrowed; valid until plan returns;
 * copy them). A name is empty when that channel was not requested. */
typedef struct IfoChannelNames {
  char dvr_color[64];
  char opd[64];
  char dopd[64];
} IfoChannelNames;

/* A compute pass of the mode's own. Bindings, in this order, in descriptor set 0:
 *   0 .. input_count-1                       inputs, `uniform sampler2D` (nearest, clamp); an input
 *                                            named "volume" is the volume, `uniform sampler3D` (trilinear)
 *   input_count .. input_count+output_count-1 outputs, `writeonly image2D` in the declared formats
 *   14                                       the frame: camera rays, box, step, normalisation
 *                                            (`#include "ifo_frame.glsl"`, which declares it)
 *   15                                       `uniform Params { ... }` holding params_size bytes (std140)
 * and `layout(local_size_x = 8, local_size_y = 8) in;` over the output size. The host defines
 * IFO_WIDTH and IFO_HEIGHT. Parameters are compared bytewise to decide whether the pass re-runs. */
typedef struct IfoPassDesc {
  uint32_t struct_size;
  const char* name;        /* unique within the mode */
  const char* glsl_source; /* GLSL 450 compute shader */
  const char* source_name; /* shown in compile errors with the line */
  const char* const* inputs;
  uint32_t input_count;
  const char* const* outputs; /* the host prefixes nothing: choose "<frame->instance>.<name>" */
  const uint32_t* output_formats; /* IfoFormat per output */
  uint32_t output_count;
  const void* params;
  uint32_t params_size;
  /* Output size in pixels; 0 = the frame's size. A 1x1 output makes a reduction pass (one
   * workgroup); the host defines IFO_OUT_WIDTH and IFO_OUT_HEIGHT. */
  uint32_t output_width, output_height;
} IfoPassDesc;

/* The mode's image: the resource holding final RGBA, the linear range mapped to [0,1] in 8-bit
 * output (DVR: [0,1]; PCVR: [0,2]), and extra named scalar channels for the EXR. */
typedef struct IfoOutputDesc {
  uint32_t struct_size;
  const char* color_resource;
  float display_lo, display_hi;
  const char* const* extra_resources;     /* R32F resources */
  const char* const* extra_channel_names; /* EXR channel names, e.g. "opd" */
  const char* const* extra_channel_units; /* unit strings, e.g. the volume's length unit */
  uint32_t extra_count;
  /* 1x1 R32F resources read back as named numbers (logged, and written into image headers),
   * e.g. the wavelength an automatic rule chose. */
  const char* const* scalar_resources;
  const char* const* scalar_names;
  uint32_t scalar_count;
} IfoOutputDesc;

typedef struct IfoFrameInfo {
  uint32_t struct_size;
  uint32_t width, height;  /* output size in pixels */
  IfoRegion region;        /* where this mode is shown: the whole image or its lens */
  float volume_extent[3];  /* box size, volume length units */
  float min_spacing;       /* smallest voxel spacing, volume length units */
  const char* length_unit; /* e.g. "voxel", "angstrom", "mm" */
  float pixel_size;        /* length units per pixel in the plane through the box centre */
  /* This instance's name, unique in the frame ("pcvr", or "pcvr@lens1" for a lens): start the names
   * of your own resources with it, "<instance>.<name>", so two instances never collide. */
  const char* instance;
} IfoFrameInfo;

typedef struct IfoPlanBuilder IfoPlanBuilder; /* host-owned, opaque */
typedef struct IfoMode IfoMode;               /* mode-owned, opaque */

typedef struct IfoError {
  char message[512]; /* one line; for parameter errors start with the JSON path, e.g. "$.gain: ..." */
} IfoError;

typedef struct IfoHostApi {
  uint32_t abi_version;
  uint32_t struct_size;
  IfoStatus (*request_channels)(IfoPlanBuilder* builder, const IfoChannelRequest* request, IfoChannelNames* out);
  IfoStatus (*add_pass)(IfoPlanBuilder* builder, const IfoPassDesc* pass);
  IfoStatus (*set_output)(IfoPlanBuilder* builder, const IfoOutputDesc* output);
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
  IfoStatus (*create)(const IfoHostApi* host, const char* params_json, IfoMode** out, IfoError* err);
  void (*destroy)(IfoMode* mode);
  IfoStatus (*plan)(IfoMode* mode, const IfoFrameInfo* frame, IfoPlanBuilder* builder, IfoError* err);
  /* The effective parameters as a JSON object (written into image headers); owned by the mode. */
  const char* (*describe)(IfoMode* mode);
} IfoModeTable;

typedef const IfoModeTable* (*IfoModeEntryFn)(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif
