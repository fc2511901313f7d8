/* Media: transmittance, free flights, medium changes at boundaries, shadow rays through media and
 * the optical depth's gradient, per medium segment; a grid medium's estimators live in device/grid.h. */
#ifndef VRC_DEVICE_MEDIUM_H
#define VRC_DEVICE_MEDIUM_H
#include "device/bvh.h"
#include "device/grid.h"
#include "shared/rng.h"

#define VRC_MAX_CROSSINGS 64

/* Transmittance over a length t inside medium m (m < 0: vacuum). */
VRC_FN float3 vrc_medium_tr(const vrc_scene* s, int m, float t) {
  if (m < 0) return (float3)(1.0f);
  float3 sigma_t = vrc_f3(s->media[m].sigma_t);
  /* exp underflows to exactly 0 for sigma_t t > ~88: the intended answer, no NaN (0 * inf avoided). */
  return (float3)(sigma_t.x > 0.0f ? exp(-sigma_t.x * t) : 1.0f, sigma_t.y > 0.0f ? exp(-sigma_t.y * t) : 1.0f,
                  sigma_t.z > 0.0f ? exp(-sigma_t.z * t) : 1.0f);
}

/* Density of free-flight sampling at distance t, averaged over the three channel choices. */
VRC_FN float vrc_distance_pdf(float3 sigma_t, float3 tr) { return vrc_mean3(sigma_t * tr); }

VRC_FN int vrc_is_grid(const vrc_scene* s, int m) { return m >= 0 && s->media[m].kind == VRC_MEDIUM_GRID; }

/* sigma_t and sigma_s of medium m at x (vacuum: 0). */
VRC_FN float3 vrc_sigma_t_at(const vrc_scene* s, int m, float3 x) {
  if (m < 0) return (float3)(0.0f);
  __global const vrc_medium* M = &s->media[m];
  if (M->kind != VRC_MEDIUM_GRID) return vrc_f3(M->sigma_t);
  vrc_grid_sampler gs = vrc_grid_sampler_make(s, M);
  return vrc_f3(M->sigma_t) * vrc_grid_density(&gs, x, 0);
}

VRC_FN float3 vrc_sigma_s_at(const vrc_scene* s, int m, float3 x) {
  if (m < 0) return (float3)(0.0f);
  __global const vrc_medium* M = &s->media[m];
  if (M->kind != VRC_MEDIUM_GRID) return vrc_f3(M->sigma_s);
  vrc_grid_sampler gs = vrc_grid_sampler_make(s, M);
  return vrc_f3(M->sigma_s) * vrc_grid_density(&gs, x, 0);
}

/* Transmittance of [t0, t1] along o + t d inside medium m: exact when homogeneous, ratio tracking
 * (unbiased, random) in a grid. */
VRC_FN float3 vrc_tr_segment(const vrc_scene* s, int m, float3 o, float3 d, float t0, float t1, vrc_rng* rng) {
  if (m < 0) return (float3)(1.0f);
  if (s->media[m].kind == VRC_MEDIUM_GRID) return vrc_grid_transmittance(s, &s->media[m], o, d, t0, t1, rng);
  return vrc_medium_tr(s, m, t1 - t0);
}

/* The free-flight density at t along o + t d that the balance heuristics weigh with (homogeneous:
 * exact, from the transmittance tr to t; grid: vrc_grid_distance_pdf, deterministic). */
VRC_FN float vrc_flight_pdf(const vrc_scene* s, int m, float3 o, float3 d, float t, float3 tr) {
  __global const vrc_medium* M = &s->media[m];
  if (M->kind == VRC_MEDIUM_GRID) return vrc_grid_distance_pdf(s, M, o, d, t);
  return vrc_distance_pdf(vrc_f3(M->sigma_t), tr);
}

/* The extinction of medium m averaged over [0, tmax] of o + t d (homogeneous: sigma_t; grid:
 * vrc_grid_mean_density): the scale of the truncated-exponential distances of extended lights. */
VRC_FN float3 vrc_segment_sigma_t(const vrc_scene* s, int m, float3 o, float3 d, float tmax) {
  __global const vrc_medium* M = &s->media[m];
  if (M->kind != VRC_MEDIUM_GRID) return vrc_f3(M->sigma_t);
  return vrc_f3(M->sigma_t) * vrc_grid_mean_density(s, M, o, d, tmax);
}

/* A free flight over the medium segment [0, tmax] of the ray o + t d in medium m. scatter: a
 * collision at t inside the segment. The walkers weigh it as tr sigma_s(x) / pdf (scatter) or
 * tr / p_pass (passed), and pdf is the density their balance heuristics use.
 * Homogeneous: one RGB channel chosen uniformly, an exponential distance in its extinction (chromatic
 * media stay unbiased with the density averaged over the channel choices); tr is the transmittance
 * to t (or over the segment), pdf the channel-averaged density, p_pass = mean(tr).
 * Grid: weighted delta tracking against the blocks' majorants mu. A tentative collision is real with
 * probability mean(sigma_t(x)) / mu, and the weights that keep every channel unbiased are
 * sigma_t / mean(sigma_t) (real) and (mu - sigma_t) / mean(mu - sigma_t) (null), each at most 3, all
 * 1 when sigma_t is grey. tr then holds the null weights times pdf / mean(sigma_t(x)) (scatter), or
 * the null weights with p_pass = 1 (passed), pdf being vrc_grid_distance_pdf. sigma_s: sigma_s at the
 * collision (scatter only), from the density the tracking already read there. */
typedef struct {
  float t;
  int scatter;
  float3 tr;
  float pdf;
  float p_pass;
  float3 sigma_s;
} vrc_free_flight;

VRC_FN vrc_free_flight vrc_grid_free_flight(const vrc_scene* s, __global const vrc_medium* M, float3 o, float3 d,
                                            float tmax, vrc_rng* rng) {
  vrc_free_flight f;
  f.t = INFINITY;
  f.scatter = 0;
  f.pdf = 0.0f;
  f.p_pass = 1.0f;
  f.sigma_s = (float3)(0.0f);
  float3 k = vrc_f3(M->sigma_t), W = (float3)(1.0f);
  vrc_majorant_tracker m;
  vrc_majorant_tracker_init(&m, s, M, o, d, 0.0f, tmax);
  float t, dens, mu;
  while (vrc_next_collision(&m, o, d, rng, &t, &dens, &mu)) {
    float3 sig = k * dens;
    float mean = vrc_mean3(sig);
    if (vrc_rng_float(rng) * mu < mean) {
      f.t = t;
      f.scatter = 1;
      f.sigma_s = vrc_f3(M->sigma_s) * dens;
      f.pdf = vrc_grid_distance_pdf(s, M, o, d, t);
      f.tr = W * (f.pdf / mean);
      return f;
    }
    W *= (mu - sig) / fmax(mu - mean, 1e-30f);
  }
  f.tr = W;
  return f;
}

VRC_FN vrc_free_flight vrc_sample_free_flight(const vrc_scene* s, int m, float3 o, float3 d, float tmax, vrc_rng* rng) {
  if (s->media[m].kind == VRC_MEDIUM_GRID) return vrc_grid_free_flight(s, &s->media[m], o, d, tmax, rng);
  float3 sigma_t = vrc_f3(s->media[m].sigma_t);
  int c = min((int)(vrc_rng_float(rng) * 3.0f), 2);
  float sc = vrc_channel(sigma_t, c);
  vrc_free_flight f;
  f.t = sc > 0.0f ? -log(1.0f - vrc_rng_float(rng)) / sc : INFINITY;
  f.scatter = f.t < tmax;
  f.tr = vrc_medium_tr(s, m, f.scatter ? f.t : tmax);
  f.pdf = vrc_distance_pdf(sigma_t, f.tr);
  f.p_pass = vrc_mean3(f.tr);
  f.sigma_s = vrc_f3(s->media[m].sigma_s);
  return f;
}

/* The medium a ray travelling along d is in after crossing boundary triangle `tri` of medium m. */
VRC_FN int vrc_medium_after(const vrc_scene* s, __global const vrc_triangle* tri, float3 d) {
  float3 n = cross(vrc_f3(tri->e1), vrc_f3(tri->e2));
  return dot(d, n) < 0.0f ? tri->medium : s->media[tri->medium].parent;
}

/* The light transmittance volume (lib/scene/light_volumes.h) of light `light` in medium m, when the
 * launch reads them: its byte offset in the grid buffer, or -1 (tracking). */
VRC_FN int vrc_light_volume_of(const vrc_scene* s, int light, int m) {
  if (!s->info->use_light_volumes || s->info->light_volumes < 0 || light < 0 || m < 0) return -1;
  __global const int* table = (__global const int*)(s->grids + s->info->light_volumes);
  return table[light * s->info->medium_count + m];
}

/* The volume's density integral toward its light from x: trilinear between the nodes, x clamped to
 * the lattice (the medium's box). */
VRC_FN float vrc_light_volume_depth(const vrc_scene* s, int at, float3 x) {
  __global const vrc_light_volume* v = (__global const vrc_light_volume*)(s->grids + at);
  __global const float* D = (__global const float*)(s->grids + at + sizeof(vrc_light_volume));
  const int nx = v->dims[0], ny = v->dims[1], nz = v->dims[2];
  float3 p = clamp((x - v->lo.xyz) * v->inv_cell.xyz, (float3)(0.0f), (float3)((float)(nx - 1), (float)(ny - 1), (float)(nz - 1)));
  int i = min((int)p.x, nx - 2), j = min((int)p.y, ny - 2), k = min((int)p.z, nz - 2);
  float3 w = p - (float3)((float)i, (float)j, (float)k);
  __global const float* c = D + i + nx * (j + ny * k);
  const int sy = nx, sz = nx * ny;
  float x00 = mix(c[0], c[1], w.x), x10 = mix(c[sy], c[sy + 1], w.x);
  float x01 = mix(c[sz], c[sz + 1], w.x), x11 = mix(c[sz + sy], c[sz + sy + 1], w.x);
  return mix(mix(x00, x10, w.y), mix(x01, x11, w.y), w.z);
}

/* Transmittance over [t0, t1] of o + t d in medium m on a connection toward light `light` (-1: no
 * light's, or volumes off): from the light's volume where it has one, exp(-sigma_t (D(a) - D(b)))
 * (the light lies beyond b: the rest of its ray cancels), else vrc_tr_segment. */
VRC_FN float3 vrc_tr_toward_light(const vrc_scene* s, int m, int light, float3 o, float3 d, float t0, float t1,
                                  vrc_rng* rng) {
  int at = vrc_light_volume_of(s, light, m);
  if (at < 0) return vrc_tr_segment(s, m, o, d, t0, t1, rng);
  float dD = vrc_light_volume_depth(s, at, o + t0 * d) - vrc_light_volume_depth(s, at, o + t1 * d);
  return exp(-vrc_f3(s->media[m].sigma_t) * fmax(dD, 0.0f));
}

/* Transmittance from p along unit d over distance dist, starting in `medium`: 0 if a surface blocks
 * the way, else the product over the media crossed. Hits closer than tmin are not looked for (a
 * point on a surface passes vrc_leave_tmin, a medium point 0); the transmittance still covers the
 * whole way from p. One traversal finds the blockers and the crossings (vrc_segment_clear); a way
 * through more boundaries than it lists is searched boundary by boundary, each search resuming
 * from the crossing point past the rounding of that boundary's plane only (vrc_leave_tmin), ties
 * between boundaries and surfaces broken at the same scale (vrc_intersect_tie, relative).
 * light: the light the connection goes to (its transmittance volumes, vrc_tr_toward_light), or -1. */
VRC_FN float3 vrc_transmittance_from(const vrc_scene* s, float3 p, float3 d, float tmin, float dist, int medium,
                                     int light, vrc_rng* rng) {
  vrc_crossings c;
  if (!vrc_segment_clear(s, p, d, tmin, dist, &c)) return (float3)(0.0f);
  float3 tr = (float3)(1.0f);
  if (c.count >= 0) {
    float at = 0.0f;
    for (int j = 0; j < c.count; ++j) {
      tr *= vrc_tr_toward_light(s, medium, light, p, d, at, c.t[j], rng);
      medium = vrc_medium_after(s, &s->tris[c.tri[j]], d);
      at = c.t[j];
    }
    return tr * vrc_tr_toward_light(s, medium, light, p, d, at, dist, rng);
  }
  for (int i = 0; i < VRC_MAX_CROSSINGS; ++i) {
    vrc_hit hit = vrc_intersect_tie(s, p, d, tmin, dist, 1);
    if (hit.tri < 0) return tr * vrc_tr_toward_light(s, medium, light, p, d, 0.0f, dist, rng);
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    if (tri->medium < 0) return (float3)(0.0f);
    tr *= vrc_tr_toward_light(s, medium, light, p, d, 0.0f, hit.t, rng);
    medium = vrc_medium_after(s, tri, d);
    p = vrc_hit_point(tri, p, d, hit);
    dist -= hit.t;
    tmin = vrc_leave_tmin(tri, d);
  }
  return (float3)(0.0f);
}

/* The same from a point p off every surface (a medium point, or a point already offset from its
 * surface): nothing to skip. */
VRC_FN float3 vrc_transmittance(const vrc_scene* s, float3 p, float3 d, float dist, int medium, int light,
                                vrc_rng* rng) {
  return vrc_transmittance_from(s, p, d, 0.0f, dist, medium, light, rng);
}

/* sigma_t of medium m (vacuum: 0). */
VRC_FN float3 vrc_sigma_t(const vrc_scene* s, int m) { return m < 0 ? (float3)(0.0f) : vrc_f3(s->media[m].sigma_t); }

/* The medium containing x: the first boundary along a fixed ray (surfaces skipped) tells, by the
 * side it is hit from, whether x is inside that medium or in the one around it. -1: vacuum. */
VRC_FN int vrc_locate_medium(const vrc_scene* s, float3 x) {
  const float3 d = (float3)(0.57735027f, 0.58708465f, 0.56810385f);
  float3 o = x;
  float tmin = 0.0f;
  for (int i = 0; i < 4 * VRC_MAX_CROSSINGS; ++i) {
    vrc_hit hit = vrc_intersect(s, o, d, tmin, INFINITY);
    if (hit.tri < 0) return -1;
    __global const vrc_triangle* tri = &s->tris[hit.tri];
    if (tri->medium >= 0) {
      float3 n = cross(vrc_f3(tri->e1), vrc_f3(tri->e2));
      return dot(d, n) > 0.0f ? tri->medium : s->media[tri->medium].parent;
    }
    o = vrc_hit_point(tri, o, d, hit);
    tmin = vrc_leave_tmin(tri, d);
  }
  return -1;
}

/* Distance along unit d from p to the first triangle (surface or medium boundary) within tmax, or
 * tmax; *surface tells whether what was hit is a surface. */
VRC_FN float vrc_free_distance(const vrc_scene* s, float3 p, float3 d, float tmax, int* surface) {
  vrc_hit hit = vrc_intersect(s, p, d, 0.0f, tmax);
  *surface = hit.tri >= 0 && s->tris[hit.tri].medium < 0;
  return hit.tri < 0 ? tmax : hit.t;
}

/* Optical depth tau (per channel) of the connection from x toward a light along unit wi, over
 * `dist` (or to infinity when `infinite`: directional lights), and its gradient with respect to x
 * (dtau[c] for channel c), visibility held constant. For a segment to a light point y at distance r,
 *   grad tau = -(tau / r) wi + sum over boundary crossings of (1 - t_b) jump(sigma_t) n / |n.wi|,
 * the crossing term being the integral of (1 - t) grad sigma_t for a step in sigma_t at parameter t_b
 * (n oriented along wi); for a fixed direction to infinity only the crossing terms remain, without
 * the (1 - t_b). `stop_short`: how far short of dist the search for blockers ends (the rounding of
 * an area light's or a surface's own plane, vrc_leave_tmin; 0 for a point). x is a medium point
 * (nothing to skip at the start). Blockers and crossings come from one traversal, or boundary by
 * boundary, as in vrc_transmittance_from. Returns false when a surface blocks the connection. */
/* Adds boundary crossing `tri` at distance travelled along wi, from medium `from`, to tau's gradient
 * (see vrc_optical_depth); returns the medium after it. */
VRC_FN int vrc_optical_depth_crossing(const vrc_scene* s, __global const vrc_triangle* tri, float3 wi,
                                      float travelled, float dist, int infinite, int from, float3 at, float3* dtau) {
  int next = vrc_medium_after(s, tri, wi);
  float3 jump = vrc_sigma_t_at(s, next, at) - vrc_sigma_t_at(s, from, at);
  float3 n = vrc_triangle_normal(tri);
  float cn = dot(n, wi);
  float3 n_along = cn > 0.0f ? n : -n;
  /* Grazing crossings make the gradient singular; the bound keeps it finite (documented). */
  float scale = (infinite ? 1.0f : fmax(0.0f, 1.0f - travelled / dist)) / fmax(fabs(cn), 1e-3f);
  dtau[0] += n_along * (jump.x * scale);
  dtau[1] += n_along * (jump.y * scale);
  dtau[2] += n_along * (jump.z * scale);
  return next;
}

/* The optical depth of [a, b] along x + t wi inside medium m; in a grid also the integral term of
 * its gradient, weight 1 - t / r (r > 0) or 1 (r = 0), added to dtau. */
VRC_FN float3 vrc_piece_optical_depth(const vrc_scene* s, int m, float3 x, float3 wi, float a, float b, float r,
                                      float3* dtau) {
  if (vrc_is_grid(s, m)) return vrc_grid_optical_depth(s, &s->media[m], x, wi, a, b, r, dtau);
  return vrc_sigma_t(s, m) * (b - a);
}

VRC_FN bool vrc_optical_depth(const vrc_scene* s, float3 x, float3 wi, float dist, int infinite, float stop_short,
                              int medium, float3* tau, float3* dtau) {
  *tau = (float3)(0.0f);
  dtau[0] = dtau[1] = dtau[2] = (float3)(0.0f);
  vrc_crossings c;
  if (!vrc_segment_clear(s, x, wi, 0.0f, infinite ? INFINITY : dist - stop_short, &c)) return false;
  float travelled = 0.0f;
  const float r = infinite ? 0.0f : dist;
  if (c.count >= 0) {
    for (int j = 0; j < c.count; ++j) {
      *tau += vrc_piece_optical_depth(s, medium, x, wi, travelled, c.t[j], r, dtau);
      travelled = c.t[j];
      medium = vrc_optical_depth_crossing(s, &s->tris[c.tri[j]], wi, travelled, dist, infinite, medium,
                                          x + travelled * wi, dtau);
    }
    /* A directional connection still inside a medium has leaked out of its bounds: block it. */
    if (infinite) return medium < 0;
    *tau += vrc_piece_optical_depth(s, medium, x, wi, travelled, dist, r, dtau);
  } else {
    /* More crossings than one traversal lists: boundary by boundary. */
    float3 p = x;
    float tmin = 0.0f;
    for (int i = 0; i <= VRC_MAX_CROSSINGS; ++i) {
      float remaining = infinite ? INFINITY : dist - travelled - stop_short;
      vrc_hit hit = vrc_intersect(s, p, wi, tmin, remaining);
      if (hit.tri < 0) {
        if (infinite) return medium < 0;
        *tau += vrc_piece_optical_depth(s, medium, x, wi, travelled, dist, r, dtau);
        break;
      }
      __global const vrc_triangle* tri = &s->tris[hit.tri];
      if (tri->medium < 0) return false;
      *tau += vrc_piece_optical_depth(s, medium, x, wi, travelled, travelled + hit.t, r, dtau);
      travelled += hit.t;
      medium = vrc_optical_depth_crossing(s, tri, wi, travelled, dist, infinite, medium, x + travelled * wi, dtau);
      p = vrc_hit_point(tri, p, wi, hit);
      tmin = vrc_leave_tmin(tri, wi);
      if (i == VRC_MAX_CROSSINGS) return false;
    }
  }
  if (!infinite) {
    float inv = 1.0f / dist;
    dtau[0] -= wi * (tau->x * inv);
    dtau[1] -= wi * (tau->y * inv);
    dtau[2] -= wi * (tau->z * inv);
  }
  return true;
}

#endif
