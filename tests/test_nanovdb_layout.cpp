// The kernels' NanoVDB reader (kernels/device/nanovdb.h): its byte offsets
// (kernels/shared/nanovdb_layout.h) against NanoVDB.h's own structs, and the device's voxel values
// against the host's nanovdb::ReadAccessor at every level a value can live at: leaf voxels, tiles of
// lower and upper internal nodes, a root tile and the background.
#include <gtest/gtest.h>

#pragma GCC visibility push(default)
#include <openvdb/openvdb.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#pragma GCC visibility pop
#include <cstddef>
#include <vector>
#include "device/device.h"
#include "scene_builders.h"
#include "shared/nanovdb_layout.h"

using namespace vrc;
using namespace vrc::test;

namespace {

using Grid = nanovdb::NanoGrid<float>;
using RootData = nanovdb::NanoRoot<float>::DataType;
using UpperData = nanovdb::NanoUpper<float>::DataType;
using LowerData = nanovdb::NanoLower<float>::DataType;
using LeafData = nanovdb::NanoLeaf<float>::DataType;

TEST(NanoVdbLayout, OffsetsAreNanoVdbs) {
  EXPECT_EQ(sizeof(nanovdb::GridData), size_t(VRC_NVDB_GRID_SIZE));
  EXPECT_EQ(offsetof(nanovdb::TreeData<3>, mNodeOffset) + 3 * sizeof(uint64_t), size_t(VRC_NVDB_TREE_ROOT_OFFSET));
  EXPECT_EQ(offsetof(RootData, mTableSize), size_t(VRC_NVDB_ROOT_TABLE_SIZE));
  EXPECT_EQ(offsetof(RootData, mBackground), size_t(VRC_NVDB_ROOT_BACKGROUND));
  EXPECT_EQ(sizeof(RootData), size_t(VRC_NVDB_ROOT_SIZE));
  EXPECT_EQ(offsetof(RootData::Tile, key), size_t(VRC_NVDB_TILE_KEY));
  EXPECT_EQ(sizeof(RootData::Tile::key), sizeof(uint64_t));  // NanoVDB built with USE_SINGLE_ROOT_KEY
  EXPECT_EQ(offsetof(RootData::Tile, child), size_t(VRC_NVDB_TILE_CHILD));
  EXPECT_EQ(offsetof(RootData::Tile, value), size_t(VRC_NVDB_TILE_VALUE));
  EXPECT_EQ(sizeof(RootData::Tile), size_t(VRC_NVDB_TILE_SIZE));
  EXPECT_EQ(offsetof(UpperData, mChildMask), size_t(VRC_NVDB_UPPER_CHILD_MASK));
  EXPECT_EQ(offsetof(UpperData, mTable), size_t(VRC_NVDB_UPPER_TABLE));
  EXPECT_EQ(offsetof(LowerData, mChildMask), size_t(VRC_NVDB_LOWER_CHILD_MASK));
  EXPECT_EQ(offsetof(LowerData, mTable), size_t(VRC_NVDB_LOWER_TABLE));
  EXPECT_EQ(sizeof(UpperData::Tile), size_t(8));
  EXPECT_EQ(offsetof(LeafData, mValues), size_t(VRC_NVDB_LEAF_VALUES));
  EXPECT_EQ(int(nanovdb::NanoLeaf<float>::TOTAL), VRC_NVDB_LEAF_TOTAL);
  EXPECT_EQ(int(nanovdb::NanoLower<float>::TOTAL), VRC_NVDB_LOWER_TOTAL);
  EXPECT_EQ(int(nanovdb::NanoUpper<float>::TOTAL), VRC_NVDB_UPPER_TOTAL);
}

const char* kLookupKernel = R"CL(
VRC_KERNEL void vrc_test_nvdb(__global const uchar* grid, __global const int4* ijk, __global float* out, int n) {
  int i = get_global_id(0);
  if (i >= n) return;
  /* One accessor over the 8 corners of a cell, as a trilinear sample reads them: the cached nodes
   * must give the same values as a fresh walk from the root. */
  vrc_nvdb_accessor cached = vrc_nvdb_accessor_make(grid);
  const int4 c = ijk[i];
  for (int r = 0; r < 8; ++r) {
    vrc_nvdb_accessor fresh = vrc_nvdb_accessor_make(grid);
    const int x = c.x + (r & 1), y = c.y + ((r >> 1) & 1), z = c.z + (r >> 2);
    out[16 * i + 2 * r] = vrc_nvdb_value(&cached, x, y, z);
    out[16 * i + 2 * r + 1] = vrc_nvdb_value(&fresh, x, y, z);
  }
}
)CL";

TEST(NanoVdbLayout, DeviceValuesAreTheHostAccessors) {
  openvdb::initialize();
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.25f);  // background
  auto& tree = grid->tree();
  for (int i = -20; i < 20; i += 3)
    for (int j = -9; j < 30; j += 5)
      for (int k = 0; k < 12; ++k) tree.setValue(openvdb::Coord(i, j, k), 0.5f + 0.01f * float(i + 2 * j + 3 * k));
  tree.addTile(1, openvdb::Coord(64, 0, 0), 2.0f, true);       // an 8^3 tile in a lower node
  tree.addTile(2, openvdb::Coord(512, 0, 0), 3.0f, true);      // a 128^3 tile in an upper node
  tree.addTile(3, openvdb::Coord(-8192, 0, 0), 4.0f, true);    // a 4096^3 tile of the root
  auto handle = nanovdb::openToNanoVDB(*grid);
  const Grid* nano = handle.grid<float>();
  ASSERT_NE(nano, nullptr);
  auto acc = nano->getAccessor();

  std::vector<cl_int4> ijk;
  for (int i = -24; i < 24; ++i)
    for (int j = -12; j < 34; j += 3)
      for (int k = -2; k < 14; k += 5) ijk.push_back({{i, j, k, 0}});
  for (int x : {60, 64, 70, 500, 512, 600, -8192, -5000, -4097, 5000, 100000})
    for (int y : {-3, 0, 5, 127, 129}) ijk.push_back({{x, y, 3, 0}});

  Device& dev = *shared_device();
  const std::string source = Device::expand_source("device/nanovdb.h") + kLookupKernel;
  cl_program program = dev.program_from_source(source, "", "test_nanovdb");
  cl_int err = CL_SUCCESS;
  cl_kernel k = clCreateKernel(program, "vrc_test_nvdb", &err);
  check_cl(err, "clCreateKernel(vrc_test_nvdb)");
  std::vector<uint8_t> bytes(handle.data(), handle.data() + handle.size());
  Buffer gb = Buffer::upload(dev, bytes), cb = Buffer::upload(dev, ijk);
  Buffer out(dev, 16 * ijk.size() * sizeof(float));
  const cl_int n = cl_int(ijk.size());
  check_cl(clSetKernelArg(k, 0, sizeof(cl_mem), gb.arg()), "clSetKernelArg");
  check_cl(clSetKernelArg(k, 1, sizeof(cl_mem), cb.arg()), "clSetKernelArg");
  check_cl(clSetKernelArg(k, 2, sizeof(cl_mem), out.arg()), "clSetKernelArg");
  check_cl(clSetKernelArg(k, 3, sizeof(cl_int), &n), "clSetKernelArg");
  const size_t global = ijk.size();
  check_cl(clEnqueueNDRangeKernel(dev.queue(), k, 1, nullptr, &global, nullptr, 0, nullptr, nullptr), "enqueue");
  std::vector<float> got(16 * ijk.size());
  out.read(dev, got.data(), got.size() * sizeof(float));
  clReleaseKernel(k);

  int tiles = 0;
  for (size_t i = 0; i < ijk.size(); ++i)
    for (int r = 0; r < 8; ++r) {
      const nanovdb::Coord c(ijk[i].s[0] + (r & 1), ijk[i].s[1] + ((r >> 1) & 1), ijk[i].s[2] + (r >> 2));
      const float want = acc.getValue(c);
      tiles += want >= 2.0f;
      EXPECT_EQ(got[16 * i + 2 * r], want) << c[0] << " " << c[1] << " " << c[2] << " (cached accessor)";
      EXPECT_EQ(got[16 * i + 2 * r + 1], want) << c[0] << " " << c[1] << " " << c[2] << " (fresh accessor)";
    }
  EXPECT_GT(tiles, 20);  // the tiles were reached, not only voxels and background
}

}  // namespace
