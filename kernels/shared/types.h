/* Data layouts shared by the host (C++) and the kernels (OpenCL C). Every struct is built from
 * 4-byte scalars and 16-byte vectors only, so both compilers lay it out identically. */
#ifndef VRC_SHARED_TYPES_H
#define VRC_SHARED_TYPES_H

#ifdef __OPENCL_VERSION__
typedef float4 vrc_float4;
typedef uint vrc_uint;
#else
#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>
typedef cl_float4 vrc_float4;
typedef cl_uint vrc_uint;
#endif

/* Triangle with precomputed edges. material < 0: not a surface (a medium boundary, medium >= 0).
 * light >= 0: this triangle is area light number `light`. */
typedef struct {
  vrc_float4 v0, e1, e2; /* e1 = v1 - v0, e2 = v2 - v0; w unused */
  int material;
  int medium;   /* >= 0: boundary of media[medium]; front side faces out of it */
  int light;
  int pad;
} vrc_triangle;

/* Four-wide BVH node, children in structure-of-arrays form so one ray tests all four boxes with
 * 4-wide vector operations (lib/geometry/device_bvh.cpp builds it). Lane k: box [lo, hi] and
 * child[k] = VRC_BVH_INNER(node index), VRC_BVH_LEAF(first triangle, count) or VRC_BVH_EMPTY. The
 * root's children are node 0's lanes. 128 bytes: two cache lines. */
typedef struct {
  vrc_float4 lo_x, lo_y, lo_z;
  vrc_float4 hi_x, hi_y, hi_z;
  int child[4];
  int pad[4];
} vrc_bvh_node;

/* Child references: an inner node by its index (>= 0); a leaf, triangles [first, first + count)
 * with 1 <= count <= 32, as -2 - (first << 5 | (count - 1)); an unused lane as VRC_BVH_EMPTY, its
 * box empty (lo = +inf, hi = -inf) and masked out by traversal. */
#define VRC_BVH_MAX_DEPTH 40 /* levels below the root; the kernels' stack holds 3 entries per level */
#define VRC_BVH_LEAF_BITS 5
#define VRC_BVH_MAX_LEAF (1 << VRC_BVH_LEAF_BITS)
#define VRC_BVH_EMPTY (-1)
#define VRC_BVH_LEAF(first, count) (-2 - (((first) << VRC_BVH_LEAF_BITS) | ((count) - 1)))
#define VRC_BVH_LEAF_FIRST(ref) ((-2 - (ref)) >> VRC_BVH_LEAF_BITS)
#define VRC_BVH_LEAF_COUNT(ref) (((-2 - (ref)) & (VRC_BVH_MAX_LEAF - 1)) + 1)

typedef struct {
  vrc_float4 albedo;   /* diffuse reflectance */
  vrc_float4 emission; /* radiance of the front side */
} vrc_material;

#define VRC_MEDIUM_HOMOGENEOUS 0
#define VRC_MEDIUM_GRID 1

/* A medium. Homogeneous: constant coefficients. Grid: sigma_t(x) = sigma_t * density(x) and
 * sigma_s(x) = sigma_s * density(x), density(x) trilinear in a NanoVDB float grid stored at byte
 * `grid` of the scene's grid buffer, its majorants (lib/scene/density_grid.h) at byte `majorants`. */
typedef struct {
  vrc_float4 sigma_t; /* 1/m (grid: per unit density) */
  vrc_float4 sigma_s; /* 1/m (grid: per unit density) */
  vrc_float4 to_index[3]; /* grid: world -> index space, rows (a0, a1, a2, b) */
  vrc_float4 block_origin; /* grid: index position of the majorant blocks' corner; w: 1 / block edge (voxels) */
  int block_dims[4];       /* grid: blocks per axis; [3]: unused */
  float g;            /* Henyey-Greenstein asymmetry */
  int parent;         /* the medium this one sits in (-1: vacuum): where a ray goes when it exits */
  int kind;
  int grid;           /* grid: byte offset of the NanoVDB grid in the grid buffer */
  int majorants;      /* grid: byte offset of the blocks' majorant densities (floats, x fastest) */
  float background;   /* grid: the density where no voxel is stored */
  float step;         /* grid: the deterministic quadratures' step, world units (half the smallest voxel edge) */
  float density_max;  /* grid: the largest density anywhere */
} vrc_medium;

#define VRC_LIGHT_POINT 0
#define VRC_LIGHT_COSINE 1
#define VRC_LIGHT_SPOT 2
#define VRC_LIGHT_DIRECTIONAL 3
#define VRC_LIGHT_AREA 4
#define VRC_LIGHT_CONSTANT 5 /* the constant environment: radiance `intensity` from every direction at infinity */
#define VRC_LIGHT_ON_BOUNDARY (-2) /* vrc_light.medium of a point-like light on a medium boundary */
/* How far off a medium boundary, in ray epsilons, a point is taken to tell which side it is on: the
 * host's probes of media nesting and of lights on boundaries, and a photon leaving such a light. */
#define VRC_SIDE_PROBE_EPSILONS 10.0f

typedef struct {
  vrc_float4 position;  /* point-like lights */
  vrc_float4 direction; /* unit axis (cosine, spot); travel direction (directional) */
  vrc_float4 intensity; /* W/sr; W/m^2 (directional); radiance (area) */
  int type;
  int triangle;         /* area: index into the triangle array */
  float cutoff;         /* spot, radians */
  float beam;           /* spot: beam_width, radians (compared as angles: see vrc_spot_profile) */
  int medium;           /* point-like: the medium the light sits in (-1: vacuum), found with the media;
                           VRC_LIGHT_ON_BOUNDARY: on a medium boundary, in one medium or another by direction */
  float inv_transition; /* spot: 1 / (cutoff - beam_width), radians */
  float pmf;            /* probability of choosing this light by power */
  float cdf;            /* sum of pmf up to and including this light */
  int leaf;             /* its node in the light hierarchy (vrc_light_node) */
  int pad_light[3];
} vrc_light;

/* How the kernels choose a light (vrc_scene_info.light_sampler). */
#define VRC_LIGHT_SAMPLER_POWER 0
#define VRC_LIGHT_SAMPLER_TREE 1

/* A node of the light hierarchy (lib/scene/light_tree.h builds it, device/light_choice.h walks it):
 * the lights below it lie in the box [lo, hi], emit phi in all (luminance-weighted watts), and emit
 * only in directions within theta_o of `axis`, each with a spread of theta_e beyond that (Conty
 * Estevez & Kulla 2018). Depth-first order: an inner node's first child is the next node, its
 * second child node `second`. The first info.light_infinite_count nodes are not in the tree: they
 * are leaves of the infinite (directional) lights, chosen apart with their own probability; the
 * tree's root follows them. */
typedef struct {
  vrc_float4 lo;   /* w: phi */
  vrc_float4 hi;   /* w: cos(theta_o) */
  vrc_float4 axis; /* unit; w: cos(theta_e) */
  int second;      /* inner: the second child; leaf: -1 */
  int light;       /* leaf: the light's index; inner: -1 */
  int parent;      /* -1: the root (or an infinite light's leaf) */
  int pad;
} vrc_light_node;

typedef struct {
  vrc_float4 cam_origin;
  vrc_float4 cam_right;   /* scaled by tan(fov/2) */
  vrc_float4 cam_up;      /* scaled by tan(fov/2) * height / width */
  vrc_float4 cam_forward; /* unit */
  vrc_float4 bounds_lo, bounds_hi; /* scene bounding box (directional lights, ray offsets) */
  int width, height;
  int camera_medium; /* medium containing the camera, -1: vacuum */
  int light_count;
  int triangle_count;
  int node_count;
  int medium_count;
  float ray_epsilon; /* offset for secondary rays, scaled to the scene */
  /* Light transmittance volumes (lib/scene/light_volumes.h): byte offset in the grid buffer of an
   * int table [light_count x medium_count] of vrc_light_volume offsets (-1: none), or -1 without
   * any; use_light_volumes: set per launch by the integrators that read them (rc), 0 for pt. */
  int light_volumes;
  int use_light_volumes;
  int environment; /* index into the lights of the constant environment, -1: none */
  int light_sampler;        /* VRC_LIGHT_SAMPLER_*: set per launch from the renderer's light_sampler */
  int light_infinite_count; /* directional lights and the environment: the first nodes of the light hierarchy's buffer */
  int pad_info[3];
} vrc_scene_info;

/* A light transmittance volume: the density integral D(p) from every node p of a lattice over a
 * grid medium's box toward one point-like or directional light (to the box's exit), nodes at
 * lo + (i, j, k) / inv_cell, followed in the grid buffer by dims[0] x dims[1] x dims[2] floats,
 * x fastest. The transmittance through the medium between two points a, b of one connection to
 * the light is exp(-sigma_t (D(a) - D(b))). */
typedef struct {
  vrc_float4 lo;       /* w unused */
  vrc_float4 inv_cell; /* nodes per world unit along each axis; w unused */
  int dims[4];         /* [3] unused */
} vrc_light_volume;

#endif
