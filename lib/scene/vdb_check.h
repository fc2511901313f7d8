// A bounded reader of an OpenVDB file's structure, run before OpenVDB reads the file: OpenVDB trusts
// the lengths and counts it reads (a string of 538 MB of spaces from one corrupted byte, a delayed-load
// table of 18 GB from a file cut at 250 bytes) and reads on past the end of a truncated file. This walks
// everything OpenVDB will read of the chosen grid (header, file metadata, every grid descriptor, the
// grid's metadata, transform, topology and voxel buffers), checks each length and count against the
// bytes that are left, and adds up what the grid's tree will take in memory.
#pragma once
#include <cstdint>
#include <string>

namespace vrc::scene_detail {

// The most a grid's OpenVDB tree may take in host memory (its nodes and voxel buffers, as counted
// from the file before reading it); the device copy and the majorants come on top.
constexpr uint64_t kMaxGridTreeBytes = uint64_t(4) << 30;

struct VdbGridLayout {
  std::string name;         // the grid's unique name in the file (OpenVDB's readGrid takes it)
  std::string value_type;   // "float", "vec3s", ... (from the descriptor's grid type)
  bool half = false;        // stored as half floats
  uint64_t leaves = 0, lower_nodes = 0, upper_nodes = 0, root_tiles = 0;
  uint64_t tree_bytes = 0;  // what the tree will take in memory (nodes, buffers)
};

// Checks the file at `path` (an opened, regular file of `size` bytes, read through `fd` with pread)
// and chooses grid `grid_name` (empty: the first float grid). Throws vrc::Error naming the file:
// VRC_ERROR_IO for a file that is not a well-formed OpenVDB file (what is wrong and at which byte),
// VRC_ERROR_INVALID_ARGUMENT for no such grid, no float grid, a non-affine transform or a tree above
// kMaxGridTreeBytes. Only the chosen grid's topology and buffers are walked, and only when it is a
// float grid.
VdbGridLayout check_vdb_file(int fd, uint64_t size, const std::string& path, const std::string& grid_name);

}  // namespace vrc::scene_detail
