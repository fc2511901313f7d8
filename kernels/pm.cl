/* Photon tracing for the photon-mapping integrator "pm" (Jensen & Christensen, "Efficient
 * Simulation of Light Transport in Scenes with Participating Media using Photon Maps", 1998).
 *
 * One work item per photon path: a light chosen by power (the scene's light pmf), a point and a
 * direction from its emission (below), then the same random walk as pt.cl — free-flight sampling
 * with one RGB channel chosen uniformly and the pdf averaged over the channels, index-matched
 * boundaries, diffuse surfaces with cosine-weighted continuation, Russian roulette on the
 * throughput. A photon is recorded where the walk interacts after at least one earlier interaction:
 *  - at a medium scattering vertex: its fluence weight (the emitted power over the photon count
 *    times the walk's throughput up to the vertex's 1 / pdf, before its sigma_s) and its travel
 *    direction;
 *  - at a diffuse surface it arrives at: its power before the albedo, its travel direction and the
 *    surface normal on the side it arrives from.
 * Light that reaches a point straight from its emitter is not recorded: "pm" evaluates it directly
 * (the path-traced surface term with its single scattering from the lights, as rc does), so the
 * maps hold exactly what rc's caches hold — the light that interacted at least once.
 *
 * Two passes over the same random numbers (each photon's stream depends on its index alone): the
 * first counts each path's records, the host turns the counts into offsets, the second writes
 * them there. The maps are then the same, record for record, whatever the device's scheduling. */
#include "shared/types.h"
#include "shared/rng.h"
#include "shared/phase.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/path.h"

/* A photon record: position (w: the medium for volume photons, -1 for surface photons), power
 * (RGB), travel direction, and for surface photons the normal on the arrival side. */
typedef struct {
  float4 position;
  float4 power;
  float4 direction;
  float4 normal;
} vrc_photon;

/* The start of photon path i: origin, direction, the medium it starts in, the tmin of its first
 * ray and its power (before 1 / photon count). Returns false when the sample carries nothing. */
VRC_FN bool vrc_pm_emit(const vrc_scene* s, vrc_rng* rng, float3* o, float3* d, int* medium, float* tmin,
                        float3* power) {
  float pmf;
  __global const vrc_light* l = &s->lights[vrc_pick_light(s, vrc_rng_float(rng), &pmf)];
  float u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng), u3 = vrc_rng_float(rng), u4 = vrc_rng_float(rng);
  *tmin = 0.0f;
  if (l->type == VRC_LIGHT_AREA) {
    /* Uniform point (pdf 1 / A), cosine-weighted direction about the front normal (pdf cos / pi):
     * radiance L cos / (pdf_A pdf_w) = L pi A. */
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    float3 e1 = vrc_f3(tri->e1), e2 = vrc_f3(tri->e2);
    float3 n = cross(e1, e2);
    float area = 0.5f * length(n);
    n = normalize(n);
    *o = vrc_sample_triangle(u1, u2, vrc_f3(tri->v0), e1, e2);
    *d = vrc_sample_cosine_hemisphere(u3, u4, n);
    *tmin = vrc_leave_tmin(tri, *d);
    *medium = vrc_locate_medium(s, *o + *d * (2.0f * *tmin));
    *power = vrc_f3(l->intensity) * (VRC_PI * area / pmf);
    return true;
  }
  if (l->type == VRC_LIGHT_DIRECTIONAL || l->type == VRC_LIGHT_CONSTANT) {
    /* Parallel rays through a disc that covers the scene's bounding sphere, started outside it:
     * irradiance E times the disc's area. The constant environment first picks the direction
     * uniformly (pdf 1 / 4 pi): its irradiance on a plane facing one direction is L per steradian,
     * so a photon carries L times the disc's area over that pdf. */
    float3 lo = vrc_f3(s->info->bounds_lo), hi = vrc_f3(s->info->bounds_hi);
    float3 centre = 0.5f * (lo + hi);
    float radius = 0.5f * length(hi - lo) * 1.01f + 1e-6f;
    const int environment = l->type == VRC_LIGHT_CONSTANT;
    float3 w = environment ? vrc_sample_uniform_sphere(u3, u4) : vrc_f3(l->direction), t, b;
    vrc_basis(w, &t, &b);
    float r = radius * sqrt(u1), phi = 2.0f * VRC_PI * u2;
    *o = centre - w * (2.0f * radius) + t * (r * cos(phi)) + b * (r * sin(phi));
    *d = w;
    *medium = -1;
    *power = vrc_f3(l->intensity) * (VRC_PI * radius * radius / pmf) * (environment ? 1.0f / VRC_ENVIRONMENT_PDF : 1.0f);
    return true;
  }
  /* Point-like: uniform on the sphere (point), on the cutoff cone (spot), cosine-weighted about the
   * axis (cosine); power = intensity toward the direction / its pdf. */
  float3 axis = vrc_f3(l->direction);
  float pdf;
  if (l->type == VRC_LIGHT_COSINE) {
    *d = vrc_sample_cosine_hemisphere(u1, u2, axis);
    pdf = fmax(dot(*d, axis), 0.0f) * VRC_INV_PI;
  } else {
    /* The cone's 1 - cos(cutoff) as 2 sin^2(cutoff / 2): exact for cones far narrower than float32
     * resolves cos(cutoff) (a whole sphere: 2). */
    float sin_half = l->type == VRC_LIGHT_SPOT ? sin(0.5f * fmin(l->cutoff, VRC_PI)) : 1.0f;
    float h = 2.0f * sin_half * sin_half, uh = u1 * h;
    float c = 1.0f - uh, sn = sqrt(fmax(0.0f, uh * (2.0f - uh))), phi = 2.0f * VRC_PI * u2;
    float3 w = (float3)(sn * cos(phi), sn * sin(phi), c);
    *d = l->type == VRC_LIGHT_SPOT ? vrc_from_local(w, axis) : w;
    pdf = 1.0f / (2.0f * VRC_PI * h);
  }
  if (!(pdf > 0.0f)) return false;
  *o = vrc_f3(l->position);
  if (l->medium == VRC_LIGHT_ON_BOUNDARY) {
    /* The side of the boundary this direction leaves into, found past the crossing at t ~ 0. */
    *tmin = VRC_SIDE_PROBE_EPSILONS * s->info->ray_epsilon;
    *medium = vrc_locate_medium(s, *o + *d * *tmin);
  } else {
    *medium = l->medium;
  }
  *power = vrc_point_light_intensity(l, *d) / (pdf * pmf);
  return vrc_max3(*power) > 0.0f;
}

/* Traces photon path i. With `out` null, returns how many records it makes; else writes them from
 * out[0] on (exactly as many). */
VRC_FN int vrc_pm_trace(const vrc_scene* s, int i, uint seed, float scale, int max_depth, int rr_depth,
                        __global vrc_photon* out) {
  vrc_rng rng = vrc_rng_seed((vrc_ulong)i, 0, (vrc_ulong)seed);
  float3 o, d, power;
  int medium;
  float tmin;
  if (s->info->light_count == 0 || !vrc_pm_emit(s, &rng, &o, &d, &medium, &tmin, &power)) return 0;
  /* The walk's throughput starts at 1, so Russian roulette (on the throughput, as in pt.cl) sees the
   * path's attenuation, not the scale of the light's power; a record carries power * beta. */
  power *= scale;
  float3 beta = (float3)(1.0f);
  int depth = 0, crossings = 0, stored = 0;
  for (;;) {
    vrc_hit hit = vrc_intersect_tie(s, o, d, tmin, INFINITY, 1);
    if (hit.tri < 0) medium = -1; /* every medium is bounded: a miss means we have left them all */
    if (medium >= 0) {
      __global const vrc_medium* M = &s->media[medium];
      if (depth >= max_depth) {
        beta *= vrc_tr_segment(s, medium, o, d, 0.0f, hit.t, &rng); /* no interaction left to spend: the segment only attenuates */
      } else {
        vrc_free_flight f = vrc_sample_free_flight(s, medium, o, d, hit.t, &rng);
        if (f.scatter) {
          /* The photon records its fluence weight, its power over sigma_s at its own point: the
           * estimate then averages the fluence over the ball, which is smooth, instead of the
           * scattered power, which jumps with a grid's density (x's sigma_s against the ball's
           * photons' read +69 % at the edge of a sigma_t 5000 smoke). */
          float3 fluence = beta * f.tr / f.pdf;
          beta = fluence * f.sigma_s;
          o += f.t * d;
          if (depth > 0) {
            if (out) {
              out[stored].position = (float4)(o, (float)medium);
              out[stored].power = (float4)(power * fluence, 0.0f);
              out[stored].direction = (float4)(d, 0.0f);
              out[stored].normal = (float4)(0.0f);
            }
            ++stored;
          }
          ++depth;
          d = vrc_sample_hg(vrc_rng_float(&rng), vrc_rng_float(&rng), d, M->g);
          tmin = 0.0f;
          crossings = 0;
          if (!vrc_russian_roulette_throughput(&beta, depth, rr_depth, &rng)) break;
          continue;
        }
        float p_pass = f.p_pass;
        if (p_pass <= 0.0f || vrc_max3(f.tr) <= 0.0f) break;
        beta *= f.tr / p_pass;
      }
    }
    if (hit.tri < 0) break;
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    float3 x = vrc_hit_point(tri, o, d, hit);
    if (tri->medium >= 0) { /* index-matched boundary: only the medium changes */
      if (!vrc_cross_boundary(s, tri, x, d, &o, &medium, &tmin, &crossings)) break;
      continue;
    }
    float3 albedo = vrc_f3(s->materials[tri->material].albedo);
    if (vrc_max3(albedo) <= 0.0f) break;
    float3 n = vrc_triangle_normal(tri);
    float3 ns = dot(d, n) < 0.0f ? n : -n;
    if (depth > 0) {
      if (out) {
        out[stored].position = (float4)(x, -1.0f);
        out[stored].power = (float4)(power * beta, 0.0f);
        out[stored].direction = (float4)(d, 0.0f);
        out[stored].normal = (float4)(ns, 0.0f);
      }
      ++stored;
    }
    if (++depth > max_depth) break;
    beta *= albedo;
    o = x;
    d = vrc_sample_cosine_hemisphere(vrc_rng_float(&rng), vrc_rng_float(&rng), ns);
    tmin = vrc_leave_tmin(tri, d);
    crossings = 0;
    if (!vrc_russian_roulette_throughput(&beta, depth, rr_depth, &rng)) break;
  }
  return stored;
}

/* Pass 1: counts[k] = records of photon path first + k. */
VRC_KERNEL void vrc_pm_count(VRC_SCENE_PARAMS, int first, int count,
                           uint seed, float scale, int max_depth, int rr_depth, __global int* counts) {
  int k = get_global_id(0);
  if (k >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  counts[k] = vrc_pm_trace(&s, first + k, seed, scale, max_depth, rr_depth, 0);
}

/* Pass 2: path first + k writes its records from photons[offsets[k]] on. */
VRC_KERNEL void vrc_pm_store(VRC_SCENE_PARAMS, int first, int count,
                           uint seed, float scale, int max_depth, int rr_depth, __global const int* offsets,
                           __global vrc_photon* photons) {
  int k = get_global_id(0);
  if (k >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  vrc_pm_trace(&s, first + k, seed, scale, max_depth, rr_depth, photons + offsets[k]);
}
