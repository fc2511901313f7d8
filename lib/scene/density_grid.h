// The density of a heterogeneous medium: a sparse float grid in the layout the kernels read
// (NanoVDB, one flat buffer) with a coarse grid of majorants for tracking.
//
// Values are sampled trilinearly between voxel centres in the grid's index space (OpenVDB's
// convention: voxel (i, j, k) is centred at index position (i, j, k)); positions with no voxel give
// the grid's background. The majorant of a block of B^3 index cells is the largest value any
// trilinear sample inside the block can take: the maximum over the (B + 1)^3 voxels its samples
// read, so tracking against it never meets a density above its bound.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>
#include "math/transform.h"
#include "math/vec3.h"
#include "scene/majorant_levels.h"

namespace vrc {

// index = A world + b, row-major 3 x 4 ([r][0..2] = A, [r][3] = b).
using Affine = std::array<float, 12>;

struct DensityGrid {
  std::string label;              // names the grid in messages: "smoke.vdb, grid 'density'"
  std::vector<uint8_t> nanovdb;   // one NanoVDB float grid (kernels/device/nanovdb.h reads it)
  Affine world_to_index{};        // after the user's transform
  Affine index_to_world{};
  // The medium's default boundary, in index space: the cells [lo - 1/2, hi + 1/2] of the active voxels.
  vec3 bound_lo{0.0f}, bound_hi{0.0f};
  float background = 0.0f;
  float max_value = 0.0f;         // over every voxel and tile (and the background)
  size_t active_voxels = 0;
  // Majorants at several block sizes, finest first (scene/majorant_levels.h): each medium tracks
  // against the level of least expected cost for its extinction.
  std::vector<MajorantLevel> majorants;
  // The smallest world-space voxel edge (the deterministic quadratures' step scale).
  float min_voxel_world = 1.0f;

  size_t device_bytes() const { return nanovdb.size() + majorants.front().max.size() * sizeof(float); }
};

// The user's placement (the medium's "transform") applied after the grid's own transform:
// world = to_world(p). Any affine map: the kernels read the grid through a full world-to-index map.
struct GridPlacement {
  Transform to_world;
};

// Reads float grid `grid_name` (empty: the first float grid) from an OpenVDB file. Throws vrc::Error
// naming the file: missing/unreadable file (VRC_ERROR_IO); no such grid, a non-float grid, a
// transform that is not affine, an empty grid, NaN or negative values (VRC_ERROR_INVALID_ARGUMENT).
std::shared_ptr<const DensityGrid> load_density_grid(const std::string& path, const std::string& grid_name,
                                                     const GridPlacement& placement);

// load_density_grid, sharing the grid already loaded from the same file (path, modification time,
// grid name and placement) while any scene still holds it: an animation whose frames name the
// same file loads it once, and its frames' scenes hold the same grid (the renderer keeps its
// caches across such frames).
std::shared_ptr<const DensityGrid> load_density_grid_shared(const std::string& path, const std::string& grid_name,
                                                            const GridPlacement& placement);

// A dense array from a caller: values[x + nx * (y + ny * z)], voxel (x, y, z) centred at
// origin + voxel_size * (x + 1/2, y + 1/2, z + 1/2), so the array fills the box
// [origin, origin + voxel_size * (nx, ny, nz)], which is its default boundary. Zeros stay sparse.
std::shared_ptr<const DensityGrid> density_grid_from_dense(const float* values, int nx, int ny, int nz,
                                                           const vec3& origin, float voxel_size,
                                                           const GridPlacement& placement, const std::string& label);

// Writes `values` (layout as above) as an OpenVDB file holding one float grid named `grid_name`
// (zeros left inactive); for the procedural-smoke example and the tests.
void write_dense_vdb(const std::string& path, const std::string& grid_name, const float* values, int nx, int ny,
                     int nz, const vec3& origin, float voxel_size);

// The grid's value at world position x, trilinear between voxel centres (host twin of the
// kernels' vrc_grid_density; tests compare the two).
float sample_density(const DensityGrid& g, const vec3& x);

}  // namespace vrc
