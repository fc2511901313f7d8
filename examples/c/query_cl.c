/* query_cl.c: vrc on a caller's OpenCL context. The program owns the context, queue and buffers;
 * vrc's batched in-scatter query reads points from one of its buffers and writes radiance and
 * gradients into others on its queue, without a trip through host memory. Checks the result
 * against the host-array query (same bits) and prints the radiance of the first point.
 * Exit 1 on any error, 2 when the two queries differ.
 */
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <stdio.h>
#include <string.h>

#include <vrc.h>

enum { N = 4 };

static int fail_vrc(const char* what) {
  const char* message = NULL;
  vrcGetError(NULL, &message);
  fprintf(stderr, "query_cl: %s: %s\n", what, message ? message : "");
  return 1;
}

int main(void) {
  cl_platform_id platform;
  cl_device_id cl_device;
  cl_int err = CL_SUCCESS;
  if (clGetPlatformIDs(1, &platform, NULL) != CL_SUCCESS ||
      clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &cl_device, NULL) != CL_SUCCESS) {
    fprintf(stderr, "query_cl: no OpenCL device\n");
    return 1;
  }
  cl_context context = clCreateContext(NULL, 1, &cl_device, NULL, NULL, &err);
  cl_command_queue queue = clCreateCommandQueue(context, cl_device, 0, &err);

  VRCDevice device = vrcNewDeviceFromCL(context, cl_device, queue);
  if (!device) return fail_vrc("vrcNewDeviceFromCL");
  VRCScene scene = vrcNewScene(device);
  static const float box[24] = {-1, -1, -1, 1, -1, -1, -1, 1, -1, 1, 1, -1, -1, -1, 1, 1, -1, 1, -1, 1, 1, 1, 1, 1};
  static const uint32_t faces[36] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                     2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  static const float sigma_t[3] = {1, 1, 1}, albedo[3] = {0.9f, 0.9f, 0.9f};
  static const float light[3] = {0, 0.5f, 0}, intensity[3] = {5, 5, 5};
  if (vrcSceneAddHomogeneousMedium(scene, sigma_t, albedo, 0.2f, box, 8, faces, 12) ||
      vrcSceneAddPointLight(scene, light, intensity) || vrcCommitScene(scene))
    return fail_vrc("building the scene");

  float points[3 * N] = {0, 0, 0, 0.5f, -0.3f, 0.2f, -0.6f, 0.1f, 0.4f, 0, -0.8f, -0.5f};
  float dirs[3 * N] = {0, 0, -1, 1, 0, 0, 0, 1, 0, 0.5f, 0.5f, 0};
  cl_mem points_buf = clCreateBuffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof points, points, &err);
  cl_mem dirs_buf = clCreateBuffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, sizeof dirs, dirs, &err);
  cl_mem radiance_buf = clCreateBuffer(context, CL_MEM_READ_WRITE, sizeof(float) * 3 * N, NULL, &err);
  cl_mem gradient_buf = clCreateBuffer(context, CL_MEM_READ_WRITE, sizeof(float) * 9 * N, NULL, &err);
  const unsigned all = VRC_COMPONENT_SS_LIGHTS | VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS;
  if (vrcQueryInScatteringCL(scene, points_buf, dirs_buf, N, all, 32, 7, radiance_buf, gradient_buf))
    return fail_vrc("vrcQueryInScatteringCL");

  /* The caller's own read of its buffer, ordered after vrc's commands on the same queue. */
  float radiance[3 * N], gradient[9 * N], host_radiance[3 * N], host_gradient[9 * N];
  clEnqueueReadBuffer(queue, radiance_buf, CL_TRUE, 0, sizeof radiance, radiance, 0, NULL, NULL);
  clEnqueueReadBuffer(queue, gradient_buf, CL_TRUE, 0, sizeof gradient, gradient, 0, NULL, NULL);
  if (vrcQueryInScattering(scene, points, dirs, N, all, 32, 7, host_radiance, host_gradient))
    return fail_vrc("vrcQueryInScattering");
  const int same = memcmp(radiance, host_radiance, sizeof radiance) == 0 &&
                   memcmp(gradient, host_gradient, sizeof gradient) == 0;
  printf("query_cl: Li(0) = %g %g %g, dLi_R/dx = %g; %s the host query\n", radiance[0], radiance[1], radiance[2],
         gradient[0], same ? "equals" : "DIFFERS FROM");

  clReleaseMemObject(points_buf);
  clReleaseMemObject(dirs_buf);
  clReleaseMemObject(radiance_buf);
  clReleaseMemObject(gradient_buf);
  vrcReleaseScene(scene);
  vrcReleaseDevice(device);
  clReleaseCommandQueue(queue);
  clReleaseContext(context);
  return same ? 0 : 2;
}
