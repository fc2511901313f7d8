/* Scalar and 3-vector types for math shared by the kernels (FP32) and the host reference (FP64).
 * On the device they are float / float3. The host includes the shared math inside namespace
 * vrc::fp64 after defining vrc_real = double, vrc_real3 and the vector functions (lib/math/fp64.h). */
#ifndef VRC_SHARED_REAL_H
#define VRC_SHARED_REAL_H
#ifdef __OPENCL_VERSION__
typedef float vrc_real;
typedef float3 vrc_real3;
#define VRC_REAL3(x, y, z) ((float3)((x), (y), (z)))
#endif
#endif
