/* Heterogeneous media: density lookups in a NanoVDB grid (device/nanovdb.h), a walk over the blocks of
 * majorants along a ray, and the estimators built on them — ratio tracking (transmittance),
 * weighted delta tracking (free flights) and a deterministic quadrature of the optical depth and its
 * gradient (the cache's kernels, which need a smooth, noise-free answer to differentiate). */
#ifndef VRC_DEVICE_GRID_H
#define VRC_DEVICE_GRID_H
#include "device/bvh.h"
#include "device/nanovdb.h"
#include "shared/rng.h"

typedef struct {
  vrc_nvdb_accessor acc; /* caches the last nodes visited: neighbouring lookups stay cheap */
  __global const vrc_medium* M;
} vrc_grid_sampler;

VRC_FN vrc_grid_sampler vrc_grid_sampler_make(const vrc_scene* s, __global const vrc_medium* M) {
  vrc_grid_sampler gs;
  gs.M = M;
  gs.acc = vrc_nvdb_accessor_make(s->grids + M->grid);
  return gs;
}

VRC_FN float3 vrc_grid_to_index(__global const vrc_medium* M, float3 x) {
  return (float3)(dot(M->to_index[0].xyz, x) + M->to_index[0].w, dot(M->to_index[1].xyz, x) + M->to_index[1].w,
                  dot(M->to_index[2].xyz, x) + M->to_index[2].w);
}

VRC_FN float3 vrc_grid_dir_to_index(__global const vrc_medium* M, float3 d) {
  return (float3)(dot(M->to_index[0].xyz, d), dot(M->to_index[1].xyz, d), dot(M->to_index[2].xyz, d));
}

VRC_FN float vrc_grid_voxel(vrc_grid_sampler* gs, int i, int j, int k) {
  return vrc_nvdb_value(&gs->acc, i, j, k);
}

/* The density at world position x, trilinear between voxel centres (OpenVDB's convention), and,
 * when grad is not null, its world-space gradient: the index-space gradient through the transform,
 * d(density)/dx_j = sum_i d(density)/dp_i A_ij. */
VRC_FN float vrc_grid_density(vrc_grid_sampler* gs, float3 x, float3* grad) {
  float3 p = vrc_grid_to_index(gs->M, x);
  float3 f = floor(p);
  float3 w = p - f;
  int i = (int)f.x, j = (int)f.y, k = (int)f.z;
  float v000 = vrc_grid_voxel(gs, i, j, k), v100 = vrc_grid_voxel(gs, i + 1, j, k);
  float v010 = vrc_grid_voxel(gs, i, j + 1, k), v110 = vrc_grid_voxel(gs, i + 1, j + 1, k);
  float v001 = vrc_grid_voxel(gs, i, j, k + 1), v101 = vrc_grid_voxel(gs, i + 1, j, k + 1);
  float v011 = vrc_grid_voxel(gs, i, j + 1, k + 1), v111 = vrc_grid_voxel(gs, i + 1, j + 1, k + 1);
  float x00 = mix(v000, v100, w.x), x10 = mix(v010, v110, w.x);
  float x01 = mix(v001, v101, w.x), x11 = mix(v011, v111, w.x);
  float y0 = mix(x00, x10, w.y), y1 = mix(x01, x11, w.y);
  if (grad) {
    float dx0 = mix(v100 - v000, v110 - v010, w.y), dx1 = mix(v101 - v001, v111 - v011, w.y);
    float3 gi = (float3)(mix(dx0, dx1, w.z), mix(x10 - x00, x11 - x01, w.z), y1 - y0);
    __global const vrc_medium* M = gs->M;
    *grad = gi.x * M->to_index[0].xyz + gi.y * M->to_index[1].xyz + gi.z * M->to_index[2].xyz;
  }
  return mix(y0, y1, w.z);
}

/* The pieces of a ray o + t d, t in [t0, t1], over the majorant blocks, in order: each piece
 * [ta, tb] with the largest density any sample in it can read (its block's majorant; the
 * background outside every block). A 3D DDA in block coordinates q = (index - origin) / B. */
typedef struct {
  float3 q0, dq;
  float3 t_next, t_delta;
  int3 cell, step;
  float t, t1, t_in, t_out; /* t_in > t_out: the ray misses the blocks */
  int inside;               /* the DDA has been set up at t_in */
  __global const float* majorants;
  int nx, ny, nz;
  float background;
} vrc_block_walk;

VRC_FN void vrc_block_walk_init(vrc_block_walk* w, const vrc_scene* s, __global const vrc_medium* M, float3 o,
                                float3 d, float t0, float t1) {
  float inv_b = M->block_origin.w;
  w->q0 = (vrc_grid_to_index(M, o) - M->block_origin.xyz) * inv_b;
  w->dq = vrc_grid_dir_to_index(M, d) * inv_b;
  w->nx = M->block_dims[0];
  w->ny = M->block_dims[1];
  w->nz = M->block_dims[2];
  float3 dims = (float3)((float)w->nx, (float)w->ny, (float)w->nz);
  /* Slab test against [0, dims]; an axis the ray runs parallel to either holds it or not. */
  float lo = t0, hi = t1;
  for (int a = 0; a < 3; ++a) {
    float q = vrc_channel(w->q0, a), dqa = vrc_channel(w->dq, a), n = vrc_channel(dims, a);
    if (fabs(dqa) < 1e-30f) {
      if (q < 0.0f || q > n) hi = -INFINITY;
    } else {
      float ta = (0.0f - q) / dqa, tb = (n - q) / dqa;
      lo = fmax(lo, fmin(ta, tb));
      hi = fmin(hi, fmax(ta, tb));
    }
  }
  w->t = t0;
  w->t1 = t1;
  w->t_in = lo;
  w->t_out = hi;
  w->inside = 0;
  w->majorants = (__global const float*)(s->grids + M->majorants);
  w->background = M->background;
}

VRC_FN bool vrc_block_walk_next(vrc_block_walk* w, float* ta, float* tb, float* majorant) {
  if (!(w->t < w->t1)) return false;
  *ta = w->t;
  if (w->t_in > w->t_out || w->t >= w->t_out) { /* past (or never in) the blocks: background to the end */
    *tb = w->t = w->t1;
    *majorant = w->background;
    return true;
  }
  if (w->t < w->t_in) { /* before the blocks */
    *tb = w->t = w->t_in;
    *majorant = w->background;
    return true;
  }
  if (!w->inside) {
    w->inside = 1;
    float tm = 0.5f * (w->t_in + w->t_out) - w->t_in; /* a nudge into the first block, against rounding */
    float3 q = w->q0 + (w->t_in + fmin(1e-4f * tm, 1e-3f)) * w->dq;
    w->cell = clamp(convert_int3(floor(q)), (int3)(0), (int3)(w->nx - 1, w->ny - 1, w->nz - 1));
    for (int a = 0; a < 3; ++a) {
      float dqa = vrc_channel(w->dq, a);
      int c = a == 0 ? w->cell.x : a == 1 ? w->cell.y : w->cell.z;
      float tn = INFINITY, td = INFINITY;
      int st = 0;
      if (dqa > 1e-30f) {
        st = 1;
        tn = ((float)(c + 1) - vrc_channel(w->q0, a)) / dqa;
        td = 1.0f / dqa;
      } else if (dqa < -1e-30f) {
        st = -1;
        tn = ((float)c - vrc_channel(w->q0, a)) / dqa;
        td = -1.0f / dqa;
      }
      if (a == 0) { w->step.x = st; w->t_next.x = tn; w->t_delta.x = td; }
      else if (a == 1) { w->step.y = st; w->t_next.y = tn; w->t_delta.y = td; }
      else { w->step.z = st; w->t_next.z = tn; w->t_delta.z = td; }
    }
  }
  *majorant = w->majorants[w->cell.x + w->nx * (w->cell.y + w->ny * w->cell.z)];
  float t_exit = fmin(w->t_next.x, fmin(w->t_next.y, w->t_next.z));
  float end = fmin(w->t_out, w->t1);
  *tb = fmax(fmin(t_exit, end), w->t);
  w->t = *tb;
  if (t_exit < end) {
    if (w->t_next.x <= w->t_next.y && w->t_next.x <= w->t_next.z) {
      w->cell.x += w->step.x;
      w->t_next.x += w->t_delta.x;
    } else if (w->t_next.y <= w->t_next.z) {
      w->cell.y += w->step.y;
      w->t_next.y += w->t_delta.y;
    } else {
      w->cell.z += w->step.z;
      w->t_next.z += w->t_delta.z;
    }
    if (w->cell.x < 0 || w->cell.y < 0 || w->cell.z < 0 || w->cell.x >= w->nx || w->cell.y >= w->ny ||
        w->cell.z >= w->nz)
      w->t_out = w->t; /* left the blocks (rounding at the far face): background from here */
  }
  return true;
}

/* Tentative collisions along o + t d over [t0, t1] (pbrt-v4's SampleT_maj, as an iterator): per
 * piece of the block walk, exponential steps at the rate mu = max(sigma_t) * the piece's majorant,
 * started afresh at each piece (the exponential is memoryless). Ratio tracking and delta tracking
 * read the same collisions, so they draw the same random numbers in the same order. */
typedef struct {
  vrc_grid_sampler gs;
  vrc_block_walk w;
  float kmax, t, tb, mu;
  int live; /* t lies in the current piece [., tb] */
} vrc_majorant_tracker;

VRC_FN void vrc_majorant_tracker_init(vrc_majorant_tracker* m, const vrc_scene* s, __global const vrc_medium* M,
                                      float3 o, float3 d, float t0, float t1) {
  m->gs = vrc_grid_sampler_make(s, M);
  vrc_block_walk_init(&m->w, s, M, o, d, t0, t1);
  m->kmax = vrc_max3(vrc_f3(M->sigma_t));
  m->live = 0;
}

/* The next tentative collision: its distance *t, the density there and the rate *mu it was drawn
 * at. false: none before t1 (or no extinction at all). */
VRC_FN bool vrc_next_collision(vrc_majorant_tracker* m, float3 o, float3 d, vrc_rng* rng, float* t, float* density,
                               float* mu) {
  if (!(m->kmax > 0.0f)) return false;
  for (;;) {
    if (!m->live) {
      float ta, maj;
      if (!vrc_block_walk_next(&m->w, &ta, &m->tb, &maj)) return false;
      m->mu = m->kmax * maj;
      if (!(m->mu > 0.0f)) continue;
      m->t = ta;
      m->live = 1;
    }
    m->t -= log(1.0f - vrc_rng_float(rng)) / m->mu;
    if (!(m->t < m->tb)) {
      m->live = 0;
      continue;
    }
    *t = m->t;
    *mu = m->mu;
    *density = vrc_grid_density(&m->gs, o + m->t * d, 0);
    return true;
  }
}

/* Transmittance of [t0, t1] along o + t d by ratio tracking against the blocks' majorants
 * (unbiased; Russian roulette once every channel is below 0.1). */
VRC_FN float3 vrc_grid_transmittance(const vrc_scene* s, __global const vrc_medium* M, float3 o, float3 d, float t0,
                                     float t1, vrc_rng* rng) {
  float3 T = (float3)(1.0f);
  if (!(t1 > t0)) return T;
  float3 k = vrc_f3(M->sigma_t);
  vrc_majorant_tracker m;
  vrc_majorant_tracker_init(&m, s, M, o, d, t0, t1);
  float t, dens, mu;
  while (vrc_next_collision(&m, o, d, rng, &t, &dens, &mu)) {
    T *= fmax((float3)(0.0f), 1.0f - k * (dens / mu));
    float tmax = vrc_max3(T);
    if (tmax < 0.1f) {
      if (tmax <= 0.0f || vrc_rng_float(rng) >= tmax * 10.0f) return (float3)(0.0f);
      T /= tmax * 10.0f;
    }
  }
  return T;
}

/* The mean density over [0, t] of o + t d by an 8-point midpoint rule: the cheap deterministic
 * estimate behind the walkers' MIS density and the extended lights' distance scale. */
VRC_FN float vrc_grid_mean_density(const vrc_scene* s, __global const vrc_medium* M, float3 o, float3 d, float t) {
  vrc_grid_sampler gs = vrc_grid_sampler_make(s, M);
  float sum = 0.0f;
  for (int i = 0; i < 8; ++i) sum += vrc_grid_density(&gs, o + (((float)i + 0.5f) * t / 8.0f) * d, 0);
  return sum / 8.0f;
}

/* The density of the free-flight distance at t that the walkers' balance heuristics use for a grid
 * medium: mean over channels of sigma_t(t) exp(-tau(t)), tau from vrc_grid_mean_density. Any
 * deterministic function of the ray gives weights that sum to one (unbiased); this one is close to
 * the delta-tracking density, so the weights are close to the balance heuristic's. */
VRC_FN float vrc_grid_distance_pdf(const vrc_scene* s, __global const vrc_medium* M, float3 o, float3 d, float t) {
  vrc_grid_sampler gs = vrc_grid_sampler_make(s, M);
  float3 k = vrc_f3(M->sigma_t);
  float3 tau = k * (vrc_grid_mean_density(s, M, o, d, t) * t);
  float3 sig = k * vrc_grid_density(&gs, o + t * d, 0);
  return vrc_mean3(sig * exp(-tau));
}

/* Optical depth per channel of [t0, t1] along unit d from o, and when dtau is not null the
 * integral over it of weight(t) grad sigma_t with weight(t) = 1 - t / r (r > 0) or 1 (r = 0: a
 * direction to infinity), by the midpoint rule at half the smallest voxel edge, blocks whose
 * majorant is zero skipped (nothing to integrate there). Deterministic: the cache differentiates it. */
VRC_FN float3 vrc_grid_optical_depth(const vrc_scene* s, __global const vrc_medium* M, float3 o, float3 d, float t0,
                                     float t1, float r, float3* dtau) {
  float3 k = vrc_f3(M->sigma_t);
  float tau = 0.0f;
  float3 g = (float3)(0.0f);
  if (t1 > t0) {
    vrc_grid_sampler gs = vrc_grid_sampler_make(s, M);
    vrc_block_walk w;
    vrc_block_walk_init(&w, s, M, o, d, t0, t1);
    float ta, tb, maj;
    while (vrc_block_walk_next(&w, &ta, &tb, &maj)) {
      if (!(maj > 0.0f) || !(tb > ta)) continue;
      int n = (int)ceil((tb - ta) / M->step);
      n = clamp(n, 1, 1 << 20);
      float h = (tb - ta) / (float)n;
      for (int i = 0; i < n; ++i) {
        float t = ta + ((float)i + 0.5f) * h;
        float3 gd;
        tau += vrc_grid_density(&gs, o + t * d, dtau ? &gd : 0) * h;
        if (dtau) g += gd * (h * (r > 0.0f ? 1.0f - t / r : 1.0f));
      }
    }
  }
  if (dtau) {
    dtau[0] += g * k.x;
    dtau[1] += g * k.y;
    dtau[2] += g * k.z;
  }
  return k * tau;
}

#endif
