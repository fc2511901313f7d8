/* Portability layer for code shared by host C++ and OpenCL C kernels. */
#ifndef VRC_SHARED_COMMON_H
#define VRC_SHARED_COMMON_H

#ifdef __OPENCL_VERSION__
typedef ulong vrc_ulong;
/* static: OpenCL C follows C99, where a plain `inline` function the compiler chooses not to inline
 * needs an external definition that no kernel source has. Intel's CPU compiler, which leaves the
 * larger helpers (vrc_grid_density) as calls, computed wrong values through them. */
#define VRC_FN static inline
/* Always inlined: helpers that return structs (dual numbers with their gradients and Hessians,
 * accumulators), whose unused parts the compiler drops only where it sees the caller (the
 * single-scattering kernels without a metric ran 1.3x faster so). Not for everything: inlining
 * every helper made the kernels' first build 4x longer. */
/* Every kernel's qualifier. Intel's CPU compiler (2026.2) vectorizes a kernel across work items;
 * so vectorized, its grid lookups and trackers returned wrong densities and transmittances (ctest
 * -L opencl-impls: GridMedium.DeviceLookupsAndTrackingAgreeWithTheHost; pt images with NaN), and
 * with its vectorizer off (CL_CONFIG_USE_VECTORIZER=False) every kernel test passes. Its extension
 * cl_intel_vec_len_hint turns the vectorizer off per kernel; other compilers do not define it. */
#ifdef cl_intel_vec_len_hint
#define VRC_KERNEL __kernel __attribute__((intel_vec_len_hint(1)))
#else
#define VRC_KERNEL __kernel
#endif
#ifndef VRC_NO_FORCED_INLINE
#define VRC_FN_INLINE static inline __attribute__((always_inline))
#else /* scripts/oclgrind.sh: Oclgrind 21.10 cannot run the llvm.experimental.noalias.scope.decl
       * calls that inlining a struct argument leaves, and it builds with -cl-opt-disable there */
#define VRC_FN_INLINE static inline
#endif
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
