/* Reference volumetric path tracer (integrator "pt"): unbiased, one work item per pixel.
 *
 * Per medium segment [0, tmax] of a ray:
 *  - free-flight distance sampling (one RGB channel chosen uniformly, pdf averaged over channels:
 *    chromatic media stay unbiased);
 *  - one light chosen by power; a point-like light (point, cosine, spot) is connected to the segment
 *    with two techniques, the distance-sampled point and an equiangular point (Kulla & Fajardo 2012),
 *    combined by the balance heuristic; area and directional lights are connected from the
 *    distance-sampled scattering point, area lights with MIS against phase sampling.
 * Surfaces are diffuse: NEE (MIS for area lights) plus cosine-weighted continuation.
 * Path filter: max_scatter >= 0 keeps only paths with at most that many medium scattering events;
 * once a path has used them all it crosses media with their transmittance only.
 */
#include "shared/types.h"
#include "shared/rng.h"
#include "shared/streams.h"
#include "shared/stratify.h"
#include "shared/phase.h"
#include "device/math.h"
#include "device/sampling.h"
#include "device/bvh.h"
#include "device/medium.h"
#include "device/lights.h"
#include "device/path.h"

typedef struct {
  int max_scatter;   /* < 0: unlimited */
  int max_depth;     /* interactions (surface bounces + medium scatterings) per path */
  int rr_depth;      /* Russian roulette from this many interactions on */
  /* 1: the first interaction must be at a surface (media before it only attenuate); 2: also the
   * segments after that first surface only attenuate in isotropic media (the radiance cache gathers
   * their in-scattering, lib/render/camera_pass.h); 3: in every medium with |g| <= cache_max_g
   * (the cache's spherical-harmonic records serve the gather rays there too). */
  int surface_first;
  int skip_direct_emission; /* 1: emitters hit before the first interaction do not count */
  /* > 0: the segments that surface_first makes only attenuate still collect single scattering from
   * the lights, with that many light connections per segment (the radiance cache evaluates that
   * component directly, here, instead of caching it: a light connection costs less than a cache
   * lookup, docs/rc.md). */
  int direct_lights;
  /* surface_first applies only in media with |g| <= this: in more anisotropic media the radiance
   * cache does not hold the in-scattered light (its lobe images what lies behind at a scale no
   * world-space record resolves), so their camera segments are path traced here. */
  float cache_max_g;
  float start_tmin; /* tmin of the first ray (a path that starts on a surface: its plane's rounding) */
} vrc_path_limits;

/* Contribution to the segment integral at distance t from point-like light l (before 1/pdf):
 * Tr(o -> x) sigma_s(x) p(d, wi) I(-wi) / r^2 Tr(x -> light). */
VRC_FN float3 vrc_segment_light(const vrc_scene* s, float3 o, float3 d, float t, __global const vrc_light* l,
                                int medium, float3 tr_t, float g, vrc_rng* rng) {
  float3 x = o + t * d;
  float3 sigma_s = vrc_sigma_s_at(s, medium, x);
  float3 y = vrc_f3(l->position);
  float3 v = y - x;
  float r = vrc_light_distance(v, x, y);
  float3 wi = v / r;
  float3 I = vrc_point_light_intensity(l, -wi);
  if (vrc_max3(I) <= 0.0f) return (float3)(0.0f);
  float3 tr_light = vrc_transmittance(s, x, wi, r - vrc_point_light_clearance(x, y, r), medium, rng);
  return tr_t * sigma_s * vrc_hg_eval(dot(d, wi), g) * I / (r * r) * tr_light;
}

/* Single scattering from point-like light l over the medium segment [0, tmax] of o + t d, before
 * 1/pmf: the distance-sampled point (at ta when `scatter`, with its transmittance tr_a and pdf_a)
 * and an equiangular point, combined by the balance heuristic. */
VRC_FN float3 vrc_point_light_segment(const vrc_scene* s, float3 o, float3 d, float tmax, __global const vrc_light* l,
                                      int medium, float g, int scatter, float ta, float3 tr_a, float pdf_a, float ul,
                                      vrc_rng* rng) {
  float3 y = vrc_f3(l->position);
  /* h is clamped at the float32 resolution of the points (any h_min > 0 keeps the pdf exact). */
  vrc_equiangular e = vrc_equiangular_setup(o, d, y, tmax, fmax(VRC_ULP * fmax(vrc_mag3(o), vrc_mag3(y)), 1e-18f));
  float3 sum = (float3)(0.0f);
  if (scatter) {
    float3 f = vrc_segment_light(s, o, d, ta, l, medium, tr_a, g, rng);
    sum += f / (pdf_a + vrc_equiangular_pdf(&e, ta));
  }
  float tb = vrc_equiangular_sample(&e, ul);
  if (tb >= 0.0f && tb <= tmax) {
    float3 tr_b = vrc_tr_segment(s, medium, o, d, 0.0f, tb, rng);
    float3 f = vrc_segment_light(s, o, d, tb, l, medium, tr_b, g, rng);
    sum += f / (vrc_flight_pdf(s, medium, o, d, tb, tr_b) + vrc_equiangular_pdf(&e, tb));
  }
  return sum;
}

/* Density on [0, tmax] of the distance sampled by vrc_sample_segment: one channel's exponential
 * truncated to the segment, averaged over the three channel choices. */
VRC_FN float vrc_segment_pdf(float3 sigma_t, float tmax, float t) {
  float sum = 0.0f;
  for (int c = 0; c < 3; ++c) {
    float sc = vrc_channel(sigma_t, c);
    float mass = -expm1(-sc * tmax); /* 1 - e^(-sigma tmax) */
    sum += mass > 1e-6f ? sc * exp(-sc * t) / mass : 1.0f / tmax;
  }
  return sum / 3.0f;
}

/* A distance in [0, tmax] with the density of vrc_segment_pdf. */
VRC_FN float vrc_sample_segment(float3 sigma_t, float tmax, float u_channel, float u) {
  float sc = vrc_channel(sigma_t, min((int)(u_channel * 3.0f), 2));
  float mass = -expm1(-sc * tmax);
  if (mass <= 1e-6f) return u * tmax;
  return fmin(-log1p(-u * mass) / sc, tmax);
}

/* Single scattering from an area or directional light l over the medium segment [0, tmax] of
 * o + t d, before 1/pmf: a distance from the truncated exponential of the segment and, for area
 * lights, one from equiangular sampling about the triangle's centroid (balance heuristic), each
 * connected to a point sampled on the light (u1, u2). */
VRC_FN float3 vrc_extended_light_segment(const vrc_scene* s, float3 o, float3 d, float tmax,
                                         __global const vrc_light* l, int medium, float3 sigma_t, float g,
                                         float u_channel, float ut, float ue, float u1, float u2, vrc_rng* rng) {
  const int area = l->type == VRC_LIGHT_AREA;
  vrc_equiangular e;
  if (area) {
    __global const vrc_triangle* tri = &s->tris[l->triangle];
    float3 centroid = vrc_f3(tri->v0) + (vrc_f3(tri->e1) + vrc_f3(tri->e2)) * (1.0f / 3.0f);
    /* h clamped at the float32 resolution of the points, as for point lights. */
    e = vrc_equiangular_setup(o, d, centroid, tmax, fmax(VRC_ULP * fmax(vrc_mag3(o), vrc_mag3(centroid)), 1e-18f));
  }
  float3 sum = (float3)(0.0f);
  for (int technique = 0; technique < 1 + area; ++technique) {
    float t = technique == 0 ? vrc_sample_segment(sigma_t, tmax, u_channel, ut) : vrc_equiangular_sample(&e, ue);
    if (!(t >= 0.0f && t <= tmax)) continue;
    float pdf = vrc_segment_pdf(sigma_t, tmax, t) + (area ? vrc_equiangular_pdf(&e, t) : 0.0f);
    float3 x = o + t * d;
    vrc_light_sample ls = vrc_sample_light(s, l, x, u1, u2);
    if (vrc_max3(ls.L) <= 0.0f || !(pdf > 0.0f)) continue;
    /* The connection stops short of the light's own plane by its rounding (as pt's NEE does). */
    float dist = vrc_shadow_length(s, l, &ls, x);
    float3 tr_l = vrc_transmittance(s, x, ls.wi, dist, medium, rng);
    sum += vrc_tr_segment(s, medium, o, d, 0.0f, t, rng) * vrc_sigma_s_at(s, medium, x) * vrc_hg_eval(dot(d, ls.wi), g) *
           ls.L * tr_l / pdf;
  }
  return sum;
}

/* Paths that did not finish, counted when `counters` is not null: [0] reached lim.max_depth
 * interactions (the light of their further interactions is not estimated), [1] were ended by the
 * crossing guard (4 VRC_MAX_CROSSINGS boundaries between two interactions). */
#define VRC_PT_COUNT_MAX_DEPTH 0
#define VRC_PT_COUNT_CROSSINGS 1
#define VRC_PT_COUNTERS 2

VRC_FN float3 vrc_pt_radiance(const vrc_scene* s, float3 o, float3 d, int medium, vrc_rng* rng,
                              vrc_path_limits lim, __global int* counters) {
  const int light_count = s->info->light_count;
  float3 L = (float3)(0.0f), beta = (float3)(1.0f);
  /* crossings: boundaries crossed since the last interaction (a bound on a ray stuck between
   * boundaries, not on the walk: a dense-medium walk may cross its boundary any number of times). */
  int n_scatter = 0, depth = 0, crossings = 0;
  float tmin = lim.start_tmin;
  float prev_pdf = 0.0f; /* solid-angle pdf of the last sampled direction; 0: camera ray, no MIS */
  float travelled = 0.0f; /* distance from the last scattering vertex to the current ray origin */

  for (;;) {
    vrc_hit hit = vrc_intersect_tie(s, o, d, tmin, INFINITY, 1);
    if (hit.tri < 0) medium = -1; /* every medium is bounded: a miss means we have left them all */

    if (medium >= 0) {
      __global const vrc_medium* M = &s->media[medium];
      float g = M->g, tmax = hit.t;
      /* A scattering vertex here would be interaction depth + 1: with none left to spend (either
       * limit), the segment only attenuates. */
      bool limited = (lim.max_scatter >= 0 && n_scatter >= lim.max_scatter) || depth >= lim.max_depth;
      bool filtered = (lim.surface_first >= 1 && depth == 0 && fabs(g) <= lim.cache_max_g) ||
                      (lim.surface_first >= 2 && depth == 1 &&
                       (vrc_hg_is_isotropic(g) || (lim.surface_first >= 3 && fabs(g) <= lim.cache_max_g)));
      if (limited || filtered) {
        if (lim.direct_lights > 0 && !limited && light_count > 0) {
          /* A segment the surface filter excluded still takes its single scattering from the lights,
           * with direct_lights connections stratified in the light choice and the equiangular
           * distance. Nothing scatters there: the sampled distances only place the connections. */
          const int n = lim.direct_lights;
          float u_light = vrc_rng_float(rng), u_angle = vrc_rng_float(rng);
          for (int j = 0; j < n; ++j) {
            float pmf;
            __global const vrc_light* l =
                &s->lights[vrc_pick_light(s, fmin(((float)j + u_light) / (float)n, 0.99999994f), &pmf)];
            /* The equiangular number: a rotated Weyl sequence, well spread for any n. */
            float ul = u_angle + 0.61803399f * (float)j;
            ul -= floor(ul);
            if (!vrc_light_is_point_like(l->type)) {
              float uc = vrc_rng_float(rng), ut = vrc_rng_float(rng), u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
              L += beta *
                   vrc_extended_light_segment(s, o, d, tmax, l, medium, vrc_segment_sigma_t(s, medium, o, d, tmax), g, uc,
                                              ut, ul, u1, u2, rng) /
                   (pmf * (float)n);
              continue;
            }
            vrc_free_flight f = vrc_sample_free_flight(s, medium, o, d, tmax, rng);
            L += beta * vrc_point_light_segment(s, o, d, tmax, l, medium, g, f.scatter, f.t, f.tr, f.pdf, ul, rng) /
                 (pmf * (float)n);
          }
        }
        beta *= vrc_tr_segment(s, medium, o, d, 0.0f, tmax, rng);
      } else {
        vrc_free_flight f = vrc_sample_free_flight(s, medium, o, d, tmax, rng);
        const bool scatter = f.scatter;
        const float ta = f.t, pdf_a = f.pdf;
        const float3 tr_a = f.tr;

        if (light_count > 0) {
          float pmf;
          __global const vrc_light* l = &s->lights[vrc_pick_light(s, vrc_rng_float(rng), &pmf)];
          float ul = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
          if (vrc_light_is_point_like(l->type)) {
            L += beta * vrc_point_light_segment(s, o, d, tmax, l, medium, g, scatter, ta, tr_a, pdf_a, ul, rng) / pmf;
          } else if (scatter) {
            float3 x = o + ta * d;
            vrc_light_sample ls = vrc_sample_light(s, l, x, ul, u2);
            if (vrc_max3(ls.L) > 0.0f) {
              float ph = vrc_hg_eval(dot(d, ls.wi), g);
              float w = ls.pdf > 0.0f ? vrc_balance(pmf * ls.pdf, ph) : 1.0f;
              /* An area light: stop short of its own plane's rounding. */
              float dist = vrc_shadow_length(s, l, &ls, x);
              float3 tr_l = vrc_transmittance(s, x, ls.wi, dist, medium, rng);
              L += beta * (tr_a * f.sigma_s / pdf_a) * ph * ls.L * tr_l * (w / pmf);
            }
          }
        }

        if (scatter) {
          beta *= tr_a * f.sigma_s / pdf_a;
          o += ta * d;
          ++n_scatter;
          if (++depth == lim.max_depth && counters) atomic_inc(&counters[VRC_PT_COUNT_MAX_DEPTH]);
          float3 nd = vrc_sample_hg(vrc_rng_float(rng), vrc_rng_float(rng), d, g);
          prev_pdf = vrc_hg_eval(dot(d, nd), g);
          d = nd;
          tmin = 0.0f;
          travelled = 0.0f;
          crossings = 0;
          if (!vrc_russian_roulette_throughput(&beta, depth, lim.rr_depth, rng)) break;
          continue;
        }
        float p_pass = f.p_pass;
        if (p_pass <= 0.0f || vrc_max3(tr_a) <= 0.0f) break; /* the ray cannot get through: nothing to carry on */
        beta *= tr_a / p_pass;
      }
    }

    if (hit.tri < 0) break;
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    float3 x = vrc_hit_point(tri, o, d, hit);
    if (tri->medium >= 0) { /* index-matched boundary: only the medium changes */
      travelled += hit.t;
      if (!vrc_cross_boundary(s, tri, x, d, &o, &medium, &tmin, &crossings)) {
        if (counters) atomic_inc(&counters[VRC_PT_COUNT_CROSSINGS]);
        break;
      }
      continue;
    }

    float3 n = vrc_triangle_normal(tri);
    bool front = dot(d, n) < 0.0f;
    __global const vrc_material* mat = &s->materials[tri->material];
    if (tri->light >= 0 && front && !(lim.skip_direct_emission && depth == 0)) {
      float w = prev_pdf > 0.0f ? vrc_balance(prev_pdf, vrc_area_light_pdf(s, tri, d, travelled + hit.t)) : 1.0f;
      L += beta * vrc_f3(mat->emission) * w;
    }
    float3 albedo = vrc_f3(mat->albedo);
    if (vrc_max3(albedo) <= 0.0f) break;
    if (++depth > lim.max_depth) break;
    if (depth == lim.max_depth && counters) atomic_inc(&counters[VRC_PT_COUNT_MAX_DEPTH]);
    float3 ns = front ? n : -n;
    /* Rays leave x itself (not a point offset along ns): the light's distance and cosine are those
     * of the surface point (a point light 1e-6 m above a floor is above it), and only hits within
     * the rounding of x's plane are skipped (vrc_leave_tmin). */

    if (light_count > 0) {
      float pmf;
      __global const vrc_light* l = &s->lights[vrc_pick_light(s, vrc_rng_float(rng), &pmf)];
      float u1 = vrc_rng_float(rng), u2 = vrc_rng_float(rng);
      vrc_light_sample ls = vrc_sample_light(s, l, x, u1, u2);
      float cos_i = dot(ns, ls.wi);
      if (cos_i > 0.0f && vrc_max3(ls.L) > 0.0f) {
        float bsdf_pdf = cos_i * VRC_INV_PI;
        float w = ls.pdf > 0.0f ? vrc_balance(pmf * ls.pdf, bsdf_pdf) : 1.0f;
        float dist = vrc_shadow_length(s, l, &ls, x);
        float3 tr_l = vrc_transmittance_from(s, x, ls.wi, vrc_leave_tmin(tri, ls.wi), dist, medium, rng);
        L += beta * albedo * (VRC_INV_PI * cos_i) * ls.L * tr_l * (w / pmf);
      }
    }

    float3 nd = vrc_sample_cosine_hemisphere(vrc_rng_float(rng), vrc_rng_float(rng), ns);
    prev_pdf = fmax(dot(ns, nd), 1e-8f) * VRC_INV_PI;
    beta *= albedo;
    o = x;
    d = nd;
    tmin = vrc_leave_tmin(tri, nd);
    travelled = 0.0f;
    crossings = 0;
    if (!vrc_russian_roulette_throughput(&beta, depth, lim.rr_depth, rng)) break;
  }
  return L;
}

/* Primary ray through a jittered point of pixel (px, py); row 0 is the top of the image. */
VRC_FN float3 vrc_camera_dir(__constant const vrc_scene_info* info, int px, int py, float u1, float u2) {
  float sx = 2.0f * ((float)px + u1) / (float)info->width - 1.0f;
  float sy = 1.0f - 2.0f * ((float)py + u2) / (float)info->height;
  return normalize(vrc_f3(info->cam_forward) + sx * vrc_f3(info->cam_right) + sy * vrc_f3(info->cam_up));
}

/* Adds samples [sample_begin, sample_begin + sample_count) of every pixel to accum, one sample at a
 * time, so the sum is the same however the samples are split into launches. */
__kernel void vrc_pt(VRC_SCENE_PARAMS, __global float4* accum,
                     __global int* invalid_samples, __global int* counters, uint seed, int sample_begin,
                     int sample_count,
                     int max_scatter, int max_depth, int rr_depth, int surface_first,
                     int direct_lights, float cache_max_g) {
  int pixel = get_global_id(0);
  if (pixel >= info->width * info->height) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  vrc_path_limits lim;
  lim.max_scatter = max_scatter;
  lim.max_depth = max_depth;
  lim.rr_depth = rr_depth;
  lim.surface_first = surface_first;
  lim.skip_direct_emission = 0;
  lim.direct_lights = direct_lights;
  lim.cache_max_g = cache_max_g;
  lim.start_tmin = 0.0f;
  int px = pixel % info->width, py = pixel / info->width;
  float4 sum = accum[pixel];
  for (int k = 0; k < sample_count; ++k) {
    vrc_rng rng = vrc_rng_seed((vrc_ulong)pixel, (vrc_ulong)(sample_begin + k), (vrc_ulong)seed ^ VRC_STREAM_PT_CAMERA);
    float u1 = vrc_rng_float(&rng), u2 = vrc_rng_float(&rng);
    float3 d = vrc_camera_dir(info, px, py, u1, u2);
    float3 L = vrc_pt_radiance(&s, vrc_f3(info->cam_origin), d, info->camera_medium, &rng, lim, counters);
    if (!vrc_finite3(L)) { /* never let one bad sample poison an image: drop it and count it */
      atomic_inc(invalid_samples);
      L = (float3)(0.0f);
    }
    sum += (float4)(L, 0.0f);
  }
  accum[pixel] = sum;
}

/* Reference for the in-scattered radiance at medium points (tests of the cached components):
 * Li_rest(x, omega) = E[L(x, wi)] with wi drawn from the phase function about omega (uniform on the
 * sphere without directions or for |g| < VRC_HG_ISOTROPIC_EPS), L path traced as by vrc_pt with
 * emitters hit before the first interaction excluded (that light is single scattering from lights,
 * which the kernels estimate separately). So with surface_first = 1 and max_depth = 1 it is exactly
 * single scattering from surfaces; with surface_first = 0 and a large max_depth it is single
 * scattering from surfaces plus multiple scattering. The signature is that of every point-batch kernel
 * (lib/render/scene_kernel.h); it estimates no gradient, so out_gradient and out_metric are not
 * written. */
__kernel void vrc_pt_inscatter(VRC_SCENE_PARAMS,
                               __global const float4* points, __global const float4* directions, int has_directions,
                               int count, int samples, uint seed, __global float4* out_value,
                               __global float4* out_gradient, __global float4* out_metric, int max_depth,
                               int surface_first) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float3 x = points[i].xyz;
  int medium = vrc_locate_medium(&s, x);
  float3 sum = (float3)(0.0f);
  if (medium >= 0) {
    float g = media[medium].g;
    float3 omega = has_directions ? normalize(directions[i].xyz) : (float3)(0.0f, 0.0f, 1.0f);
    if (!has_directions) g = 0.0f;
    vrc_path_limits lim;
    lim.max_scatter = -1;
    lim.max_depth = max_depth;
    lim.rr_depth = 5;
    lim.surface_first = surface_first;
    lim.skip_direct_emission = 1;
    lim.direct_lights = 0;
    lim.cache_max_g = 2.0f;
    lim.start_tmin = 0.0f;
    for (int k = 0; k < samples; ++k) {
      vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)seed ^ VRC_STREAM_PT_INSCATTER);
      float3 wi = vrc_sample_hg(vrc_rng_float(&rng), vrc_rng_float(&rng), omega, g);
      float3 L = vrc_pt_radiance(&s, x, wi, medium, &rng, lim, 0);
      if (vrc_finite3(L)) sum += L;
    }
    sum /= (float)samples;
  }
  out_value[i] = (float4)(sum, 0.0f);
}

/* Indirect light at points on diffuse surfaces, for the radiance cache's surface records: the
 * cosine-weighted mean radiance arriving at surface point x (point i: xyz; triangle index in w) on
 * the side of normal n (normals[i].xyz, unit), counting only light that interacted at least once
 * (scattered in a medium or reflected) after leaving its emitter: emitters hit before the first
 * interaction are left out (skip_direct_emission) — the surface term's next-event estimate at x has
 * them. Albedo / pi times the irradiance is albedo times this mean. Directions are cosine-distributed
 * and stratified over the samples; each is path traced as by vrc_pt from x, past the rounding of x's
 * plane (vrc_leave_tmin), in the medium on that side (normals[i].w, -1: vacuum). Gradient and metric
 * are not estimated (the cache fits gradients to neighbouring records). */
__kernel void vrc_surface_irradiance(VRC_SCENE_PARAMS,
                                     __global const float4* points, __global const float4* normals, int count,
                                     int samples, uint seed, __global float4* out_value) {
  int i = get_global_id(0);
  if (i >= count) return;
  vrc_scene s = vrc_scene_make(VRC_SCENE_ARGS);
  float3 x = points[i].xyz, n = normalize(normals[i].xyz);
  __global const vrc_triangle* tri = &tris[(int)points[i].w];
  int medium = (int)normals[i].w;
  vrc_path_limits lim;
  lim.max_scatter = -1;
  lim.max_depth = 1024;
  lim.rr_depth = 5;
  lim.surface_first = 0;
  lim.skip_direct_emission = 1;
  lim.direct_lights = 0;
  lim.cache_max_g = 2.0f;
  unsigned int key = (unsigned int)vrc_splitmix64(((vrc_ulong)seed << 32) ^ (vrc_ulong)i);
  float3 sum = (float3)(0.0f);
  for (int k = 0; k < samples; ++k) {
    vrc_rng rng = vrc_rng_seed((vrc_ulong)i, (vrc_ulong)k, (vrc_ulong)seed ^ VRC_STREAM_SURFACE_IRRADIANCE);
    float u1 = vrc_stratified(k, samples, key, 0, &rng), u2 = vrc_stratified(k, samples, key, 1, &rng);
    float3 wi = vrc_sample_cosine_hemisphere(u1, u2, n);
    lim.start_tmin = vrc_leave_tmin(tri, wi);
    float3 L = vrc_pt_radiance(&s, x, wi, medium, &rng, lim, 0);
    if (vrc_finite3(L)) sum += L;
  }
  out_value[i] = (float4)(sum / (float)samples, 0.0f);
}
