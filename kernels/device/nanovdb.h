/* Reads voxel values of a NanoVDB float grid on the device, with an accessor that remembers the
 * last leaf, lower and upper node it visited (NanoVDB's ReadAccessor idea: neighbouring lookups,
 * the 8 corners of a trilinear sample, start below the root). Written over the byte offsets of
 * shared/nanovdb_layout.h rather than CNanoVDB.h's structs, whose zero-length padding arrays are
 * not OpenCL C; every value read is the same float the host's nanovdb::ReadAccessor returns. */
#ifndef VRC_DEVICE_NANOVDB_H
#define VRC_DEVICE_NANOVDB_H
#include "shared/common.h"
#include "shared/nanovdb_layout.h"

typedef __global const uchar* vrc_nvdb_ptr;

typedef struct {
  vrc_nvdb_ptr root;
  vrc_nvdb_ptr leaf, lower, upper; /* last visited; 0: none yet */
  int3 leaf_at, lower_at, upper_at; /* their first voxels (coordinates with the span's bits cleared) */
} vrc_nvdb_accessor;

VRC_FN vrc_nvdb_accessor vrc_nvdb_accessor_make(vrc_nvdb_ptr grid) {
  vrc_nvdb_accessor a;
  vrc_nvdb_ptr tree = grid + VRC_NVDB_GRID_SIZE;
  a.root = tree + *(__global const ulong*)(tree + VRC_NVDB_TREE_ROOT_OFFSET);
  a.leaf = a.lower = a.upper = 0;
  a.leaf_at = a.lower_at = a.upper_at = (int3)(0);
  return a;
}

/* The first voxel of the node of span 2^total that holds c. */
VRC_FN int3 vrc_nvdb_origin(int3 c, int total) { return c & (int3)(~((1 << total) - 1)); }

VRC_FN bool vrc_nvdb_same(int3 a, int3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

/* The index of c's child in a node whose children span 2^child_total voxels, log2dim per axis. */
VRC_FN uint vrc_nvdb_child_index(int3 c, int total, int child_total, int log2dim) {
  const int m = (1 << total) - 1;
  return ((uint)((c.x & m) >> child_total) << (2 * log2dim)) | ((uint)((c.y & m) >> child_total) << log2dim) |
         (uint)((c.z & m) >> child_total);
}

VRC_FN bool vrc_nvdb_bit(vrc_nvdb_ptr mask, uint n) {
  return ((((__global const ulong*)mask)[n >> 6] >> (n & 63u)) & 1ul) != 0ul;
}

VRC_FN float vrc_nvdb_leaf_value(vrc_nvdb_ptr leaf, int3 c) {
  const uint n = vrc_nvdb_child_index(c, VRC_NVDB_LEAF_TOTAL, 0, 3);
  return ((__global const float*)(leaf + VRC_NVDB_LEAF_VALUES))[n];
}

VRC_FN float vrc_nvdb_lower_value(vrc_nvdb_accessor* a, vrc_nvdb_ptr node, int3 c) {
  const uint n = vrc_nvdb_child_index(c, VRC_NVDB_LOWER_TOTAL, VRC_NVDB_LEAF_TOTAL, 4);
  vrc_nvdb_ptr entry = node + VRC_NVDB_LOWER_TABLE + 8u * n;
  if (!vrc_nvdb_bit(node + VRC_NVDB_LOWER_CHILD_MASK, n)) return *(__global const float*)entry;
  a->leaf = node + *(__global const long*)entry;
  a->leaf_at = vrc_nvdb_origin(c, VRC_NVDB_LEAF_TOTAL);
  return vrc_nvdb_leaf_value(a->leaf, c);
}

VRC_FN float vrc_nvdb_upper_value(vrc_nvdb_accessor* a, vrc_nvdb_ptr node, int3 c) {
  const uint n = vrc_nvdb_child_index(c, VRC_NVDB_UPPER_TOTAL, VRC_NVDB_LOWER_TOTAL, 5);
  vrc_nvdb_ptr entry = node + VRC_NVDB_UPPER_TABLE + 8u * n;
  if (!vrc_nvdb_bit(node + VRC_NVDB_UPPER_CHILD_MASK, n)) return *(__global const float*)entry;
  a->lower = node + *(__global const long*)entry;
  a->lower_at = vrc_nvdb_origin(c, VRC_NVDB_LOWER_TOTAL);
  return vrc_nvdb_lower_value(a, a->lower, c);
}

/* The root's tiles are keyed by the 4096^3 block, 21 bits per axis (NanoVDB's single 64-bit key),
 * and searched linearly as NanoVDB does: a grid has few of them. */
VRC_FN float vrc_nvdb_root_value(vrc_nvdb_accessor* a, int3 c) {
  const ulong key = (ulong)((uint)c.z >> VRC_NVDB_UPPER_TOTAL) |
                    ((ulong)((uint)c.y >> VRC_NVDB_UPPER_TOTAL) << 21) |
                    ((ulong)((uint)c.x >> VRC_NVDB_UPPER_TOTAL) << 42);
  const uint tiles = *(__global const uint*)(a->root + VRC_NVDB_ROOT_TABLE_SIZE);
  for (uint t = 0; t < tiles; ++t) {
    vrc_nvdb_ptr tile = a->root + VRC_NVDB_ROOT_SIZE + VRC_NVDB_TILE_SIZE * t;
    if (*(__global const ulong*)(tile + VRC_NVDB_TILE_KEY) != key) continue;
    const long child = *(__global const long*)(tile + VRC_NVDB_TILE_CHILD);
    if (child == 0) return *(__global const float*)(tile + VRC_NVDB_TILE_VALUE);
    a->upper = a->root + child;
    a->upper_at = vrc_nvdb_origin(c, VRC_NVDB_UPPER_TOTAL);
    return vrc_nvdb_upper_value(a, a->upper, c);
  }
  return *(__global const float*)(a->root + VRC_NVDB_ROOT_BACKGROUND);
}

/* The value at voxel (i, j, k): from the lowest cached node that holds it, else from the root. */
VRC_FN float vrc_nvdb_value(vrc_nvdb_accessor* a, int i, int j, int k) {
  const int3 c = (int3)(i, j, k);
  if (a->leaf && vrc_nvdb_same(vrc_nvdb_origin(c, VRC_NVDB_LEAF_TOTAL), a->leaf_at))
    return vrc_nvdb_leaf_value(a->leaf, c);
  if (a->lower && vrc_nvdb_same(vrc_nvdb_origin(c, VRC_NVDB_LOWER_TOTAL), a->lower_at))
    return vrc_nvdb_lower_value(a, a->lower, c);
  if (a->upper && vrc_nvdb_same(vrc_nvdb_origin(c, VRC_NVDB_UPPER_TOTAL), a->upper_at))
    return vrc_nvdb_upper_value(a, a->upper, c);
  return vrc_nvdb_root_value(a, c);
}

#endif
