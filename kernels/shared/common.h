/* Portability layer for code shared by host C++ and OpenCL C kernels. */
#ifndef VRC_SHARED_COMMON_H
#define VRC_SHARED_COMMON_H

#ifdef __OPENCL_VERSION__
typedef ulong vrc_ulong;
#define VRC_FN inline
/* Always inlined: helpers that return structs (dual numbers with their gradients and Hessians,
 * accumulators), whose unused parts the compiler drops only where it sees the caller (the
 * single-scattering kernels without a metric ran 1.3x faster so). Not for everything: inlining
 * every helper made the kernels' first build 4x longer. */
#define VRC_FN_INLINE inline __attribute__((always_inline))
#else
#include <cmath>
#include <cstdint>
typedef uint64_t vrc_ulong;
typedef uint32_t vrc_u32;
#define VRC_FN inline
#define VRC_FN_INLINE inline
#endif

#ifdef __OPENCL_VERSION__
#define VRC_PI 3.14159265358979323846f
#define VRC_INV_PI 0.31830988618379067154f
#define VRC_INV_4PI 0.07957747154594766788f
#else /* double on the host, where the FP64 reference uses them */
#define VRC_PI 3.14159265358979323846
#define VRC_INV_PI 0.31830988618379067154
#define VRC_INV_4PI 0.07957747154594766788
#endif

#endif
