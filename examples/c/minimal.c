/* minimal.c: the smallest complete vrc program, in C99, using only vrc.h.
 *
 * Builds a scene in code (a floor mesh, then a fog box and a point light from a JSON string),
 * renders 32x32 pixels at 4 samples per pixel with the reference path tracer, prints the mean
 * pixel value and, given a path argument, writes the image there (e.g. `vrc-minimal-c minimal.exr`).
 * Every call's result is checked; on failure the vrc error message is printed and the exit status is 1.
 */
#include <stdio.h>
#include <stdlib.h>

#include <vrc.h>

static VRCDevice g_device = NULL;

/* Prints the calling thread's pending vrc error and exits. */
static void die(const char* what) {
  const char* message = NULL;
  VRCError code = vrcGetError(g_device, &message);
  fprintf(stderr, "minimal: %s failed (error %d): %s\n", what, (int)code,
          message && message[0] ? message : "no message");
  exit(1);
}

#define CHECK(call)                          \
  do {                                       \
    if ((call) != VRC_ERROR_NONE) die(#call); \
  } while (0)

int main(int argc, char** argv) {
  static const float floor_positions[] = {-2, 0, -2, 2, 0, -2, 2, 0, 2, -2, 0, 2};
  /* Counter-clockwise seen from above, so the floor's front side (and normal) faces +y. */
  static const uint32_t floor_indices[] = {0, 2, 1, 0, 3, 2};
  static const float floor_albedo[3] = {0.6f, 0.6f, 0.6f};
  static const float no_emission[3] = {0.0f, 0.0f, 0.0f};
  static const char* const fog_and_light =
      "{\"media\": [{\"name\": \"fog\", \"sigma_t\": 0.8, \"albedo\": 0.9, \"g\": 0.2,"
      "             \"shape\": {\"type\": \"box\", \"min\": [-1, 0, -1], \"max\": [1, 1.5, 1]}}],"
      " \"lights\": [{\"type\": \"point\", \"position\": [0, 1.2, 0], \"intensity\": 4}]}";
  static const float origin[3] = {0.0f, 1.0f, 4.0f};
  static const float target[3] = {0.0f, 0.5f, 0.0f};
  static const float up[3] = {0.0f, 1.0f, 0.0f};
  const int width = 32, height = 32;
  VRCScene scene;
  VRCRenderer renderer;
  float* rgb;
  size_t count, i;
  int w = 0, h = 0;
  double sum = 0.0;

  printf("vrc %s\n", vrcGetVersion());
  g_device = vrcNewDevice(NULL); /* $VRC_DEVICE, else the first OpenCL device */
  if (!g_device) die("vrcNewDevice");
  printf("device: %s\n", vrcGetDeviceString(g_device, "name"));

  scene = vrcNewScene(g_device);
  if (!scene) die("vrcNewScene");
  CHECK(vrcSceneAddMesh(scene, floor_positions, 4, floor_indices, 2, floor_albedo, no_emission));
  CHECK(vrcSceneLoadString(scene, fog_and_light, NULL));
  CHECK(vrcSceneSetCamera(scene, origin, target, up, 40.0f, width, height));
  CHECK(vrcCommitScene(scene));

  renderer = vrcNewRenderer(g_device, "pt");
  if (!renderer) die("vrcNewRenderer");
  CHECK(vrcSetRendererScene(renderer, scene));
  CHECK(vrcSetRenderer1i(renderer, "spp", 4));
  CHECK(vrcSetRenderer1i(renderer, "seed", 1));
  CHECK(vrcRender(renderer));

  CHECK(vrcGetFramebufferSize(renderer, &w, &h));
  if (w != width || h != height) {
    fprintf(stderr, "minimal: rendered %dx%d, expected %dx%d\n", w, h, width, height);
    return 1;
  }
  count = (size_t)3 * (size_t)w * (size_t)h;
  rgb = (float*)malloc(count * sizeof(float));
  if (!rgb) {
    fprintf(stderr, "minimal: out of memory\n");
    return 1;
  }
  CHECK(vrcGetFramebuffer(renderer, rgb, count));
  for (i = 0; i < count; ++i) sum += rgb[i];
  printf("mean pixel value: %.6f\n", sum / (double)count);

  if (argc > 1) {
    CHECK(vrcWriteImage(argv[1], rgb, w, h));
    printf("wrote %s\n", argv[1]);
  }

  free(rgb);
  vrcReleaseRenderer(renderer);
  vrcReleaseScene(scene);
  vrcReleaseDevice(g_device);
  return 0;
}
