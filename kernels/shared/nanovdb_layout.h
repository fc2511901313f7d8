/* Byte offsets into a NanoVDB float grid (ABI 32, the layout NanoVDB.h documents: GridData,
 * TreeData, RootData with its tiles, InternalData and LeafData, every node 32-byte aligned). The
 * kernels read the grid through these numbers (device/nanovdb.h) instead of through CNanoVDB.h,
 * whose structs use zero-length padding arrays that strict OpenCL compilers (Intel's) reject.
 * Compiled for the host too: tests/test_nanovdb_layout.cpp holds every number to NanoVDB.h. */
#ifndef VRC_SHARED_NANOVDB_LAYOUT_H
#define VRC_SHARED_NANOVDB_LAYOUT_H

#define VRC_NVDB_GRID_SIZE 672        /* sizeof(GridData): the tree follows it */
#define VRC_NVDB_TREE_ROOT_OFFSET 24  /* TreeData::mNodeOffset[3]: root, in bytes from the tree */

/* RootData<float> and its table of tiles, which follows it. */
#define VRC_NVDB_ROOT_TABLE_SIZE 24 /* uint32 mTableSize */
#define VRC_NVDB_ROOT_BACKGROUND 28 /* float mBackground */
#define VRC_NVDB_ROOT_SIZE 64       /* sizeof(RootData<float>): the first tile */
#define VRC_NVDB_TILE_KEY 0         /* uint64 key of the tile's 4096^3 block */
#define VRC_NVDB_TILE_CHILD 8       /* int64 byte offset of the upper node from the root; 0: a value */
#define VRC_NVDB_TILE_VALUE 20      /* float */
#define VRC_NVDB_TILE_SIZE 32

/* InternalData<.., LOG2DIM>: the child mask, then one 8-byte entry per child (an int64 byte offset
 * from the node when the child bit is on, else the tile's float value). */
#define VRC_NVDB_UPPER_CHILD_MASK (32 + 4096)  /* LOG2DIM 5: two masks of 32^3 bits */
#define VRC_NVDB_UPPER_TABLE 8256
#define VRC_NVDB_LOWER_CHILD_MASK (32 + 512)   /* LOG2DIM 4: two masks of 16^3 bits */
#define VRC_NVDB_LOWER_TABLE 1088
#define VRC_NVDB_LEAF_VALUES 96                /* LeafData<float, .., 3>::mValues: 8^3 floats */

/* Log2 of the voxels a node spans per axis: leaf 3, lower 3 + 4, upper 3 + 4 + 5. */
#define VRC_NVDB_LEAF_TOTAL 3
#define VRC_NVDB_LOWER_TOTAL 7
#define VRC_NVDB_UPPER_TOTAL 12

#endif
