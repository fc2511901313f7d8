/* host_renderer.c: "link vrc from another renderer". A renderer of its own, in C99, that traces its
 * camera rays and integrates the medium along them itself, and asks vrc only for what is expensive:
 * the in-scattered radiance Li(x, omega) at its march points, in one batched query.
 *
 * The scene (examples/scenes/host_fog.json describes the same one for vrc-render) is handed to vrc
 * through the typed calls: a homogeneous fog box and a point, a spot and a directional light.
 * No surfaces: along a camera ray the image is L = integral over the box of Tr(t) sigma_s Li(x(t)) dt.
 *
 *   vrc-host-renderer OUT.exr [REFERENCE.exr MAX_ERROR]
 *
 * With a reference (vrc-render's image of host_fog.json) it prints the relative L1 difference of
 * 4x4-pixel block means and exits 2 when it exceeds MAX_ERROR. Exit 1 on any vrc error.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <vrc.h>

enum { WIDTH = 32, HEIGHT = 32, RAYS = 2, STEPS = 12, SAMPLES = 16 }; /* RAYS x RAYS per pixel */

static const float kBoxMin[3] = {-1, -1, -1}, kBoxMax[3] = {1, 1, 1};
static const float kSigmaT[3] = {0.6f, 0.8f, 1.0f}, kAlbedo[3] = {0.85f, 0.85f, 0.85f}, kG = 0.3f;
static const float kOrigin[3] = {0, 0.5f, 4}, kTarget[3] = {0, 0, 0}, kUp[3] = {0, 1, 0}, kFov = 40;

static VRCDevice g_device = NULL;

static void die(const char* what) {
  const char* message = NULL;
  VRCError code = vrcGetError(g_device, &message);
  fprintf(stderr, "host_renderer: %s failed (error %d): %s\n", what, (int)code, message ? message : "");
  exit(1);
}
#define CHECK(call)                           \
  do {                                        \
    if ((call) != VRC_ERROR_NONE) die(#call); \
  } while (0)

static void sub(const float* a, const float* b, float* out) {
  for (int i = 0; i < 3; ++i) out[i] = a[i] - b[i];
}
static void cross(const float* a, const float* b, float* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
static void normalize(float* v) {
  float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (int i = 0; i < 3; ++i) v[i] /= l;
}

/* The fog box as a closed mesh, triangles counter-clockwise seen from outside. */
static void add_fog(VRCScene scene) {
  float p[24];
  for (int v = 0; v < 8; ++v) {
    p[3 * v + 0] = (v & 1) ? kBoxMax[0] : kBoxMin[0];
    p[3 * v + 1] = (v & 2) ? kBoxMax[1] : kBoxMin[1];
    p[3 * v + 2] = (v & 4) ? kBoxMax[2] : kBoxMin[2];
  }
  static const uint32_t faces[36] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                     2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  CHECK(vrcSceneAddHomogeneousMedium(scene, kSigmaT, kAlbedo, kG, p, 8, faces, 12));
}

static void add_lights(VRCScene scene) {
  static const float point[3] = {0.3f, 0.4f, 0.2f}, point_i[3] = {4, 3, 2};
  static const float spot[3] = {-0.3f, 2.5f, 0}, spot_d[3] = {0.1f, -1, 0}, spot_i[3] = {20, 20, 20};
  static const float sun_d[3] = {0.4f, -1, -0.3f}, sun_e[3] = {0.5f, 0.5f, 0.6f};
  CHECK(vrcSceneAddPointLight(scene, point, point_i));
  CHECK(vrcSceneAddSpotLight(scene, spot, spot_d, spot_i, 30, 20));
  CHECK(vrcSceneAddDirectionalLight(scene, sun_d, sun_e));
}

/* The ray's parameter interval inside the box (slab test); 0 when it misses. */
static int box_interval(const float* o, const float* d, float* t0, float* t1) {
  float lo = 0.0f, hi = INFINITY;
  for (int a = 0; a < 3; ++a) {
    float inv = 1.0f / d[a], ta = (kBoxMin[a] - o[a]) * inv, tb = (kBoxMax[a] - o[a]) * inv;
    if (ta > tb) {
      float s = ta;
      ta = tb;
      tb = s;
    }
    lo = ta > lo ? ta : lo;
    hi = tb < hi ? tb : hi;
  }
  *t0 = lo;
  *t1 = hi;
  return lo < hi;
}

/* Relative L1 difference of 4x4 block means against the reference; -1 when the sizes differ. */
static double compare(const float* image, const char* path) {
  int w = 0, h = 0;
  CHECK(vrcReadImage(path, NULL, 0, &w, &h));
  if (w != WIDTH || h != HEIGHT) return -1.0;
  float* ref = (float*)malloc(sizeof(float) * 3 * WIDTH * HEIGHT);
  if (!ref) return -1.0;
  CHECK(vrcReadImage(path, ref, 3 * WIDTH * HEIGHT, &w, &h));
  double diff = 0.0, total = 0.0;
  for (int by = 0; by < HEIGHT; by += 4)
    for (int bx = 0; bx < WIDTH; bx += 4)
      for (int c = 0; c < 3; ++c) {
        double a = 0.0, b = 0.0;
        for (int y = by; y < by + 4; ++y)
          for (int x = bx; x < bx + 4; ++x) {
            a += image[3 * (y * WIDTH + x) + c];
            b += ref[3 * (y * WIDTH + x) + c];
          }
        diff += fabs(a - b);
        total += fabs(b);
      }
  free(ref);
  return total > 0.0 ? diff / total : -1.0;
}

int main(int argc, char** argv) {
  if (argc != 2 && argc != 4) {
    fprintf(stderr, "usage: %s OUT.exr [REFERENCE.exr MAX_ERROR]\n", argv[0]);
    return 1;
  }
  g_device = vrcNewDevice(NULL);
  if (!g_device) die("vrcNewDevice");
  VRCScene scene = vrcNewScene(g_device);
  if (!scene) die("vrcNewScene");
  add_fog(scene);
  add_lights(scene);
  CHECK(vrcSceneSetCamera(scene, kOrigin, kTarget, kUp, kFov, WIDTH, HEIGHT));
  CHECK(vrcCommitScene(scene));

  /* The camera: the same frame and pixel mapping as vrc's (horizontal fov, row 0 at the top). */
  float forward[3], right[3], up[3];
  sub(kTarget, kOrigin, forward);
  normalize(forward);
  cross(forward, kUp, right);
  normalize(right);
  cross(right, forward, up);
  const float tan_half = tanf(0.5f * kFov * 3.14159265358979f / 180.0f), aspect = (float)HEIGHT / WIDTH;

  /* Pass 1: every ray's interval in the fog, and one march point in the middle of each of its steps. */
  const size_t rays = (size_t)WIDTH * HEIGHT * RAYS * RAYS, max_points = rays * STEPS;
  float* points = (float*)malloc(sizeof(float) * 3 * max_points);
  float* dirs = (float*)malloc(sizeof(float) * 3 * max_points);
  float* radiance = (float*)malloc(sizeof(float) * 3 * max_points);
  float* span = (float*)malloc(sizeof(float) * 2 * rays);
  float* image = (float*)calloc(3 * WIDTH * HEIGHT, sizeof(float));
  if (!points || !dirs || !radiance || !span || !image) {
    fprintf(stderr, "host_renderer: out of memory\n");
    return 1;
  }
  size_t count = 0;
  for (size_t r = 0; r < rays; ++r) {
    const int px = (int)(r / (RAYS * RAYS)) % WIDTH, py = (int)(r / (RAYS * RAYS)) / WIDTH, s = (int)(r % (RAYS * RAYS));
    const float sx = 2.0f * (px + (s % RAYS + 0.5f) / RAYS) / WIDTH - 1.0f;
    const float sy = 1.0f - 2.0f * (py + (s / RAYS + 0.5f) / RAYS) / HEIGHT;
    float d[3];
    for (int a = 0; a < 3; ++a) d[a] = forward[a] + sx * tan_half * right[a] + sy * tan_half * aspect * up[a];
    normalize(d);
    float t0, t1;
    if (!box_interval(kOrigin, d, &t0, &t1)) t0 = t1 = 0.0f;
    span[2 * r] = t0;
    span[2 * r + 1] = t1;
    if (t1 <= t0) continue;
    for (int k = 0; k < STEPS; ++k, ++count) {
      const float t = t0 + (t1 - t0) * (k + 0.5f) / STEPS;
      for (int a = 0; a < 3; ++a) {
        points[3 * count + a] = kOrigin[a] + t * d[a];
        dirs[3 * count + a] = d[a];
      }
    }
  }

  /* Pass 2: vrc's in-scattered radiance at all march points at once (every component). */
  const unsigned all = VRC_COMPONENT_SS_LIGHTS | VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS;
  if (count > 0) CHECK(vrcQueryInScattering(scene, points, dirs, count, all, SAMPLES, 1, radiance, NULL));

  /* Pass 3: integrate along each ray. Per step, Li is held at its midpoint value and the
   * transmittance is integrated exactly: integral of sigma_s e^(-sigma_t t) dt over the step. */
  size_t next = 0;
  for (size_t r = 0; r < rays; ++r) {
    const float t0 = span[2 * r], t1 = span[2 * r + 1];
    if (t1 <= t0) continue;
    const size_t pixel = r / (RAYS * RAYS);
    const float dt = (t1 - t0) / STEPS;
    for (int k = 0; k < STEPS; ++k, ++next)
      for (int c = 0; c < 3; ++c) {
        const float st = kSigmaT[c], a = k * dt, b = a + dt;
        const float weight = kAlbedo[c] * (expf(-st * a) - expf(-st * b));  /* sigma_s/sigma_t (e^-st*a - e^-st*b) */
        image[3 * pixel + c] += weight * radiance[3 * next + c] / (RAYS * RAYS);
      }
  }

  CHECK(vrcWriteImage(argv[1], image, WIDTH, HEIGHT));
  double mean = 0.0;
  for (int i = 0; i < 3 * WIDTH * HEIGHT; ++i) mean += image[i];
  printf("host_renderer: %dx%d, %zu march points, mean %.6f\n", WIDTH, HEIGHT, count, mean / (3.0 * WIDTH * HEIGHT));
  int status = 0;
  if (argc == 4) {
    const double error = compare(image, argv[2]), limit = atof(argv[3]);
    printf("host_renderer: block L1 difference to %s: %.4f (limit %.4f)\n", argv[2], error, limit);
    if (!(error >= 0.0 && error <= limit)) status = 2;
  }
  free(points);
  free(dirs);
  free(radiance);
  free(span);
  free(image);
  vrcReleaseScene(scene);
  vrcReleaseDevice(g_device);
  return status;
}
