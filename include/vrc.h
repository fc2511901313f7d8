/* vrc — volumetric radiance caching. Stable C API (C99 and C++).
 *
 * Objects are opaque, reference-counted handles: vrcNew* returns a handle with one reference,
 * vrcRetain* adds one, vrcRelease* drops one and frees the object at zero. Options are set by
 * name (see docs/c-api.md for every name, type, unit and default); an unknown name is an error.
 * Every function records its outcome for the calling thread: vrcGetError returns the first
 * unqueried error and its message, also when a vrcNew* returned NULL. Every call is safe after
 * an error; a failed call changes nothing.
 */
#ifndef VRC_H
#define VRC_H

#include <stddef.h>
#include <stdint.h>
#ifndef __cplusplus
#include <stdbool.h>
#endif

#if defined(_WIN32)
#  if defined(VRC_BUILDING_LIBRARY)
#    define VRC_API __declspec(dllexport)
#  else
#    define VRC_API __declspec(dllimport)
#  endif
#else
#  define VRC_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define VRC_VERSION_MAJOR 0
#define VRC_VERSION_MINOR 1
#define VRC_VERSION_PATCH 0

typedef enum VRCError {
  VRC_ERROR_NONE = 0,
  VRC_ERROR_UNKNOWN = 1,
  VRC_ERROR_INVALID_ARGUMENT = 2,  /* a NULL/wrong handle, a bad value, an unknown option name */
  VRC_ERROR_INVALID_OPERATION = 3, /* e.g. rendering an uncommitted scene */
  VRC_ERROR_OUT_OF_MEMORY = 4,
  VRC_ERROR_NO_DEVICE = 5,         /* no OpenCL device matches the request */
  VRC_ERROR_DEVICE = 6,            /* the OpenCL runtime failed (build log in the message) */
  VRC_ERROR_IO = 7,                /* a file could not be read or written */
  VRC_ERROR_PARSE = 8,             /* malformed scene description */
  VRC_ERROR_CANCELLED = 9          /* the progress callback asked to stop */
} VRCError;

typedef struct VRCDeviceImpl* VRCDevice;
typedef struct VRCSceneImpl* VRCScene;
typedef struct VRCRendererImpl* VRCRenderer;

/* OpenCL handle types, declared the way CL/cl.h declares them, so this header needs no CL headers. */
struct _cl_context;
struct _cl_device_id;
struct _cl_command_queue;
struct _cl_mem;

/* Called on every error, on the thread that raised it, before the call returns. */
typedef void (*VRCErrorFunction)(void* user, VRCError code, const char* message);
/* Called with progress in [0,1]; return false to cancel (the call then returns VRC_ERROR_CANCELLED). */
typedef bool (*VRCProgressFunction)(void* user, double progress);
/* Called after each pass of a progressive render (options target_error, time_limit): the pass's
 * index from 0, the error estimate so far (relMSE: the passes' spread plus the integrator's bias
 * estimate; -1 before the second pass) and the image so far (3*width*height linear RGB floats,
 * valid during the call only); return false to cancel. */
typedef bool (*VRCPassFunction)(void* user, int pass, double error_estimate, const float* rgb, int width, int height);

/* ---- library ---------------------------------------------------------------------------- */

/* The library version as "MAJOR.MINOR.PATCH". */
VRC_API const char* vrcGetVersion(void);
/* First unqueried error of the calling thread (device may be NULL); *message (optional) stays valid
 * until the next vrc call on this thread. Querying clears the error. */
VRC_API VRCError vrcGetError(VRCDevice device, const char** message);

/* ---- devices ---------------------------------------------------------------------------- */

/* Number of OpenCL devices on all platforms, or -1 on error. */
VRC_API int vrcGetDeviceCount(void);
/* Writes a one-line description of device index i ("P:D platform / device") into buf. */
VRC_API VRCError vrcGetDeviceDescription(int index, char* buf, size_t size);
/* A device by spec: NULL or "" or "default" uses $VRC_DEVICE, else the first device; "cpu", "gpu",
 * or "P:D" (platform index : device index). Returns NULL on failure. */
VRC_API VRCDevice vrcNewDevice(const char* spec);
/* A device on a caller's OpenCL context, device and queue (each retained; vrc never creates another
 * context). The queue must belong to the context and the device. Returns NULL on failure. */
VRC_API VRCDevice vrcNewDeviceFromCL(struct _cl_context* context, struct _cl_device_id* device,
                                     struct _cl_command_queue* queue);
VRC_API void vrcRetainDevice(VRCDevice device);
VRC_API void vrcReleaseDevice(VRCDevice device);
/* Calls f on every error raised by calls on this device (NULL removes it). */
VRC_API VRCError vrcSetDeviceErrorFunction(VRCDevice device, VRCErrorFunction f, void* user);
/* A property string of the device: "name", "platform", "type" ("cpu"/"gpu"/"other"), "spec" ("P:D"). */
VRC_API const char* vrcGetDeviceString(VRCDevice device, const char* name);

/* ---- scenes ----------------------------------------------------------------------------- */

VRC_API VRCScene vrcNewScene(VRCDevice device);
VRC_API void vrcRetainScene(VRCScene scene);
VRC_API void vrcReleaseScene(VRCScene scene);
/* Adds everything a JSON scene file describes (docs/scene-format.md); relative paths in it are
 * resolved against the file's folder. On error the scene is unchanged. */
VRC_API VRCError vrcSceneLoadFile(VRCScene scene, const char* path);
/* The same from a string; base_dir (may be NULL: the working directory) resolves relative paths. */
VRC_API VRCError vrcSceneLoadString(VRCScene scene, const char* json, const char* base_dir);
/* Frame `frame` of an animated scene file (docs/scene-format.md, "animation"), replacing the whole
 * content of `scene` (not adding to it as vrcSceneLoadFile does). Frames that share their grid files
 * share the loaded grids. */
VRC_API VRCError vrcSceneLoadFileFrame(VRCScene scene, const char* path, int frame);
/* The number of frames of the scene last loaded (1 for a still scene). */
VRC_API VRCError vrcGetSceneFrameCount(VRCScene scene, int* count);
/* Adds a triangle mesh: positions (3 floats per vertex), indices (3 per triangle, counter-clockwise
 * seen from the front), diffuse albedo (RGB in [0,1]), emitted radiance (RGB >= 0; non-zero makes
 * the mesh a one-sided area light on its front side). */
VRC_API VRCError vrcSceneAddMesh(VRCScene scene, const float* positions, size_t vertex_count,
                                 const uint32_t* indices, size_t triangle_count,
                                 const float albedo[3], const float emission[3]);
/* Typed scene data, for a renderer that hands over its own scene instead of JSON. Each call appends
 * one item, checked as the JSON loader checks it (docs/scene-format.md gives every range); on error
 * nothing is added. Vectors are 3 floats; directions need not be normalized but must be non-zero.
 * Lights count in the order they are added (JSON lights included): the N-th is "light:N" of
 * vrcSetRendererForce. Area lights are emissive meshes (vrcSceneAddMesh). */
/* Isotropic point light: intensity in W/sr (RGB). */
VRC_API VRCError vrcSceneAddPointLight(VRCScene scene, const float position[3], const float intensity[3]);
/* Point light of intensity I * max(0, cos theta) about direction. */
VRC_API VRCError vrcSceneAddCosineLight(VRCScene scene, const float position[3], const float direction[3],
                                        const float intensity[3]);
/* Mitsuba 3 spot light: full intensity within beam_width degrees of direction, falling linearly in
 * angle to 0 at cutoff_angle; cutoff_angle in (0, 90], beam_width in [0, cutoff_angle] (the JSON
 * default is 3/4 of cutoff_angle). */
VRC_API VRCError vrcSceneAddSpotLight(VRCScene scene, const float position[3], const float direction[3],
                                      const float intensity[3], float cutoff_angle, float beam_width);
/* Light from infinitely far travelling along direction, irradiance in W/m^2. */
VRC_API VRCError vrcSceneAddDirectionalLight(VRCScene scene, const float direction[3], const float irradiance[3]);
/* A homogeneous medium: extinction sigma_t (1/m, >= 0), single-scattering albedo in [0,1], HG g in
 * (-1,1), inside a closed boundary mesh given as for vrcSceneAddMesh (outward-facing: triangles
 * counter-clockwise seen from outside). The boundary is index-matched: light crosses it unchanged.
 * Nesting with other media and the density bound are checked at commit. */
VRC_API VRCError vrcSceneAddHomogeneousMedium(VRCScene scene, const float sigma_t[3], const float albedo[3], float g,
                                              const float* positions, size_t vertex_count, const uint32_t* indices,
                                              size_t triangle_count);
/* A heterogeneous medium from the caller's dense density array: density[x + nx * (y + ny * z)] >= 0,
 * voxel (x, y, z) centred at origin + voxel_size * (x + 1/2, y + 1/2, z + 1/2), sampled trilinearly
 * between voxel centres (0 outside); sigma_t(p) = sigma_t * density(p), constant albedo and g. The
 * array is copied (zeros are stored sparsely). Boundary: the mesh given as for
 * vrcSceneAddHomogeneousMedium, or, with positions NULL and counts 0, the array's box
 * [origin, origin + voxel_size * (nx, ny, nz)]. NaN, infinite or negative densities and an all-zero
 * array are refused. */
VRC_API VRCError vrcSceneAddGridMedium(VRCScene scene, const float* density, int nx, int ny, int nz,
                                       const float origin[3], float voxel_size, const float sigma_t[3],
                                       const float albedo[3], float g, const float* positions, size_t vertex_count,
                                       const uint32_t* indices, size_t triangle_count);
/* The same from float grid `grid` (NULL: the first float grid) of an OpenVDB file, placed by the
 * file's own transform; its default boundary is the box of its active voxels' cells. */
VRC_API VRCError vrcSceneAddGridMediumFile(VRCScene scene, const char* path, const char* grid,
                                           const float sigma_t[3], const float albedo[3], float g,
                                           const float* positions, size_t vertex_count, const uint32_t* indices,
                                           size_t triangle_count);
/* Sets the perspective camera (horizontal field of view in degrees, resolution in pixels). */
VRC_API VRCError vrcSceneSetCamera(VRCScene scene, const float origin[3], const float target[3],
                                   const float up[3], float fov_degrees, int width, int height);
/* Reads the scene's camera (as set by its file or vrcSceneSetCamera); any output may be NULL. */
VRC_API VRCError vrcGetSceneCamera(VRCScene scene, float origin[3], float target[3], float up[3],
                                   float* fov_degrees, int* width, int* height);
/* Validates the scene and uploads it to the device. Needed after every change, before rendering. */
VRC_API VRCError vrcCommitScene(VRCScene scene);
/* What the last commit found worth a warning but not an error (e.g. a density grid whose few far
 * denser voxels make tracking slow), as a JSON array of one-line strings, "[]" when nothing.
 * NUL-terminated, valid until the next commit of this scene; NULL on error (not committed). */
VRC_API const char* vrcGetSceneWarnings(VRCScene scene);

/* ---- batched in-scattering queries (no cache) ---------------------------------------- */

/* Components of the in-scattered radiance Li = Ls + Lm (bits of a mask). */
#define VRC_COMPONENT_SS_LIGHTS 0x1u   /* single scattering straight from the lights */
#define VRC_COMPONENT_SS_SURFACES 0x2u /* single scattering of light reflected once by surfaces */
#define VRC_COMPONENT_MS 0x4u          /* multiple scattering */

/* In-scattered radiance Li(x, omega) at `count` points of a committed scene (3 floats each) and its
 * gradient with respect to x: the sum of the requested components, each estimated with `samples`
 * samples per point (light samples for SS_LIGHTS, directions to surfaces for SS_SURFACES, random
 * walks for MS; stratified), value and gradient from the same samples. The three together are the
 * whole in-scattered radiance. directions (3 floats each, the travel direction of the camera ray,
 * need not be normalized) may be NULL: the direction-free (isotropic-phase) value. Outputs:
 * radiance 3 per point (RGB); gradient (may be NULL) 9 per point, d/dx d/dy d/dz of R, then G, then
 * B. Points outside every medium get 0. Same seed, same results. 0 and unknown bits are errors. */
VRC_API VRCError vrcQueryInScattering(VRCScene scene, const float* points, const float* directions, size_t count,
                                      unsigned int components, int samples, unsigned int seed, float* radiance,
                                      float* gradient);

/* vrcQueryInScattering on OpenCL buffers of the scene's device's context, without a host round trip:
 * points, directions (may be NULL) and the outputs radiance and gradient (may be NULL) in the same
 * packed float layouts, read and written on the device by commands on the device's queue (the
 * caller's, for vrcNewDeviceFromCL), ordered after what the caller enqueued there before. Returns
 * once the results are in the buffers; same values, bit for bit, as vrcQueryInScattering. The
 * buffers are checked (context, size, access, outputs not overlapping anything); their contents
 * cannot be without reading them back: a point with a non-finite coordinate, or a zero or
 * non-finite direction, gets NaN radiance and gradient. On error the outputs are unchanged. */
VRC_API VRCError vrcQueryInScatteringCL(VRCScene scene, struct _cl_mem* points, struct _cl_mem* directions,
                                        size_t count, unsigned int components, int samples, unsigned int seed,
                                        struct _cl_mem* radiance, struct _cl_mem* gradient);

/* ---- renderers -------------------------------------------------------------------------- */

/* A renderer running integrator "pt" (reference volumetric path tracer), "rc" (radiance cache),
 * "pm" (volumetric photon mapping, the baseline) or "auto" (pt or rc, whichever reaches the
 * target_error or time_limit it needs first: docs/accuracy.md, "Choosing the integrator").
 * NULL on failure. */
VRC_API VRCRenderer vrcNewRenderer(VRCDevice device, const char* integrator);
VRC_API void vrcRetainRenderer(VRCRenderer renderer);
VRC_API void vrcReleaseRenderer(VRCRenderer renderer);
/* The committed scene to render (retained). */
VRC_API VRCError vrcSetRendererScene(VRCRenderer renderer, VRCScene scene);
/* The type of a renderer option: set and read with vrcSetRenderer1i/1f and vrcGetRenderer1i/1f. */
typedef enum VRCOptionType { VRC_OPTION_INT = 0, VRC_OPTION_FLOAT = 1 } VRCOptionType;
/* One renderer option of an integrator, as its table holds it (the strings are static). */
typedef struct VRCOptionInfo {
  const char* name;
  VRCOptionType type;
  double default_value, min_value, max_value; /* the range accepted, inclusive */
  const char* description;                    /* one line; docs/c-api.md says more */
} VRCOptionInfo;
/* The number of renderer options of integrator "pt", "rc", "pm" or "auto"; -1 on error. Needs no device. */
VRC_API int vrcGetIntegratorOptionCount(const char* integrator);
/* Option `index` (0 to the count - 1) of an integrator: its name, type, default, range and meaning. */
VRC_API VRCError vrcGetIntegratorOption(const char* integrator, int index, VRCOptionInfo* info);
/* Integer and float options by name ("spp", "seed", "max_scatter", "max_depth", ...; every one is
 * listed by vrcGetIntegratorOption). */
VRC_API VRCError vrcSetRenderer1i(VRCRenderer renderer, const char* name, int value);
VRC_API VRCError vrcSetRenderer1f(VRCRenderer renderer, const char* name, float value);
VRC_API VRCError vrcGetRenderer1i(VRCRenderer renderer, const char* name, int* value);
VRC_API VRCError vrcGetRenderer1f(VRCRenderer renderer, const char* name, float* value);
VRC_API VRCError vrcSetRendererProgressFunction(VRCRenderer renderer, VRCProgressFunction f, void* user);
/* The function called after each pass of a progressive render (NULL removes it). */
VRC_API VRCError vrcSetRendererPassFunction(VRCRenderer renderer, VRCPassFunction f, void* user);
/* Renders the whole image (blocking). */
VRC_API VRCError vrcRender(VRCRenderer renderer);
/* Image size of the last render. */
VRC_API VRCError vrcGetFramebufferSize(VRCRenderer renderer, int* width, int* height);
/* Copies the last image as linear RGB floats, row-major, top row first; rgb holds 3*width*height. */
VRC_API VRCError vrcGetFramebuffer(VRCRenderer renderer, float* rgb, size_t float_count);
/* Copies an auxiliary image of the last render (same size and layout as the framebuffer): for "rc",
 * "records" (record centres and valid radii projected into the image) and "heatmap" (records
 * covering each pixel's march points, blue = none to red = the maximum, cache.heatmap_max in the stats). */
VRC_API VRCError vrcGetRendererImage(VRCRenderer renderer, const char* name, float* rgb, size_t float_count);
/* Statistics of the last render as a JSON object (NUL-terminated, valid until the next render);
 * "passes", "error_estimate" (the estimated relMSE, null for one pass) and "stop_reason" say how a
 * progressive render ended (docs/c-api.md). */
VRC_API const char* vrcGetRendererStats(VRCRenderer renderer);
/* The effects plan for the renderer's scene and current options, as JSON text
 * ({"effects": [{"name", "enabled", "method", "estimate", "reason", "numbers"}], "tolerance", ...};
 * docs/plan.md), made by the planner now if the scene, options or forces changed since it last ran
 * (a render reuses it). Needs a scene. NUL-terminated, valid until the next call on this renderer;
 * NULL on error. */
VRC_API const char* vrcGetRendererPlan(VRCRenderer renderer);
/* Overrides the planner for one effect: value "on", "off" or "auto" (the planner decides). Effects:
 * "ss_lights", "ss_surfaces", "ms", "surface_cache" (integrator "rc"), "light:N" (N-th light in plan
 * order: the scene's point-like lights, then its emissive meshes). An N beyond the scene's lights
 * is reported at the next render or plan query. */
VRC_API VRCError vrcSetRendererForce(VRCRenderer renderer, const char* effect, const char* value);

/* ---- images ----------------------------------------------------------------------------- */

/* Writes linear RGB floats (3 per pixel, row-major, top row first) to path; the format follows the
 * extension: ".exr" (32-bit float R, G, B) or ".png" (8-bit sRGB, values clamped to [0,1]); any other
 * extension is VRC_ERROR_INVALID_ARGUMENT, and so is any NaN or infinite value (nothing is written). */
VRC_API VRCError vrcWriteImage(const char* path, const float* rgb, int width, int height);
/* Reads the R, G, B channels of an EXR file as linear floats (layout as above). With rgb NULL it
 * only returns the size; else float_count must be at least 3*width*height. */
VRC_API VRCError vrcReadImage(const char* path, float* rgb, size_t float_count, int* width, int* height);

#ifdef __cplusplus
}
#endif
#endif /* VRC_H */
