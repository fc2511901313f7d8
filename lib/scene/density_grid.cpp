#include "scene/density_grid.h"

// OpenVDB's grid registry breaks when its templates are compiled with hidden visibility (libvrc's
// default): initialize() crashes. Its headers keep default visibility.
#pragma GCC visibility push(default)
#include <openvdb/openvdb.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/GridDescriptor.h>
#pragma GCC visibility pop
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <cstdio>
#include <mutex>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include "core/error.h"
#include "core/quote.h"
#include "scene/vdb_check.h"

namespace vrc {
namespace {

void init_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] {
    openvdb::initialize();
    // OpenVDB's delayed-load table (metadata "file_delayed_load") is sized by counts and blosc headers
    // in the file that nothing bounds: a file cut at 250 bytes made it allocate 18 GB. vrc never loads
    // lazily, so the type is dropped: OpenVDB then skips the table by its byte count, which
    // scene/vdb_check.cpp has checked against the file's length.
    openvdb::Metadata::unregisterType(openvdb::io::DelayedLoadMetadata::staticTypeName());
  });
}

// The finest majorant level has blocks of the smallest power-of-two edge that keeps it within this
// many blocks (8 MB on the host); the pyramid above it stops at 64-voxel blocks.
constexpr size_t kMaxFineBlocks = size_t(1) << 21;
constexpr int kCoarsestBlock = 64;

// The smallest voxel edge of a caller's array: OpenVDB's scale map needs |s^3| >= 3e-15.
constexpr float kMinVoxelSize = 1.5e-5f;

void check_value(float v, const std::string& label) {
  if (std::isnan(v)) fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the density grid holds NaN");
  if (std::isinf(v)) fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the density grid holds an infinite value");
  if (v < 0.0f) fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the density grid holds a negative value");
}

Affine affine_from(const openvdb::math::Mat4d& m, const GridPlacement& place) {
  // OpenVDB maps row vectors: world = index * M (M's last row the translation).
  Transform grid;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) grid.m[r][c] = m(c, r);
  const Transform world = grid.then(place.to_world);
  Affine index_to_world{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) index_to_world[4 * r + c] = float(world.m[r][c]);
  return index_to_world;
}

Affine inverse(const Affine& a, const std::string& label) {
  const double m[3][3] = {{a[0], a[1], a[2]}, {a[4], a[5], a[6]}, {a[8], a[9], a[10]}};
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                     m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  if (!(std::fabs(det) > 1e-30) || !std::isfinite(det))
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the grid's transform is singular");
  double inv[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
      inv[r][c] = (m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]) / det;
    }
  Affine out{};
  for (int r = 0; r < 3; ++r) {
    double b = 0.0;
    for (int c = 0; c < 3; ++c) {
      out[4 * r + c] = float(inv[r][c]);
      b -= inv[r][c] * a[4 * c + 3];
    }
    out[4 * r + 3] = float(b);
  }
  return out;
}

// Calls f(block, voxels) for each block of `level` that the index box [lo, hi] (inclusive)
// overlaps, with the number of the box's voxels inside it.
template <class F>
void for_each_block(const MajorantLevel& level, const openvdb::Coord& lo, const openvdb::Coord& hi, F f) {
  int b0[3], b1[3], l[3], h[3];
  for (int a = 0; a < 3; ++a) {
    l[a] = std::max(lo[a] - level.origin[a], 0);
    h[a] = std::min(hi[a] - level.origin[a], level.dims[a] * level.block - 1);
    if (l[a] > h[a]) return;
    b0[a] = l[a] / level.block;
    b1[a] = h[a] / level.block;
  }
  auto overlap = [&](int a, int b) {
    return double(std::min(h[a], (b + 1) * level.block - 1) - std::max(l[a], b * level.block) + 1);
  };
  for (int z = b0[2]; z <= b1[2]; ++z)
    for (int y = b0[1]; y <= b1[1]; ++y)
      for (int x = b0[0]; x <= b1[0]; ++x)
        f(size_t(x) + size_t(level.dims[0]) * (size_t(y) + size_t(level.dims[1]) * z),
          overlap(0, x) * overlap(1, y) * overlap(2, z));
}

// Splats value v over every block whose samples can read the index box [lo, hi]: a sample at
// position p reads voxels floor(p) and floor(p) + 1, so voxel v feeds cells v - 1 and v.
void splat(MajorantLevel& level, const openvdb::Coord& lo, const openvdb::Coord& hi, float v) {
  for_each_block(level, lo.offsetBy(-1), hi, [&](size_t b, double) { level.max[b] = std::max(level.max[b], v); });
}

// Adds dv times the share of each block that the index box [lo, hi] fills to the block's mean.
void add_to_mean(MajorantLevel& level, const openvdb::Coord& lo, const openvdb::Coord& hi, float dv) {
  const double volume = double(level.block) * level.block * level.block;
  for_each_block(level, lo, hi, [&](size_t b, double voxels) { level.mean[b] += float(double(dv) * voxels / volume); });
}

// Validates `grid` and builds the device layout. `dense_box`: the boundary for a caller's array
// (index space), else the active voxels' cells.
std::shared_ptr<const DensityGrid> build(openvdb::FloatGrid& grid, const std::string& label,
                                         const GridPlacement& place, const openvdb::BBoxd* dense_box) {
  auto g = std::make_shared<DensityGrid>();
  g->label = label;
  if (!grid.transform().isLinear())
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the grid's transform is not affine (frustum or other "
                                             "non-linear maps are not supported)");
  g->background = grid.background();
  check_value(g->background, label + " (background)");
  g->active_voxels = size_t(grid.activeVoxelCount());
  if (g->active_voxels == 0) fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the density grid has no active voxels");
  for (auto it = grid.cbeginValueAll(); it; ++it) check_value(*it, label);

  const openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
  if (dense_box) {
    g->bound_lo = vec3(float(dense_box->min().x()), float(dense_box->min().y()), float(dense_box->min().z()));
    g->bound_hi = vec3(float(dense_box->max().x()), float(dense_box->max().y()), float(dense_box->max().z()));
  } else {
    g->bound_lo = vec3(active.min().x() - 0.5f, active.min().y() - 0.5f, active.min().z() - 0.5f);
    g->bound_hi = vec3(active.max().x() + 0.5f, active.max().y() + 0.5f, active.max().z() + 0.5f);
  }
  g->index_to_world = affine_from(grid.transform().baseMap()->getAffineMap()->getMat4(), place);
  g->world_to_index = inverse(g->index_to_world, label);
  float min_edge = std::numeric_limits<float>::max();
  for (int c = 0; c < 3; ++c) {
    const float e = std::sqrt(g->index_to_world[c] * g->index_to_world[c] + g->index_to_world[4 + c] * g->index_to_world[4 + c] +
                              g->index_to_world[8 + c] * g->index_to_world[8 + c]);
    min_edge = std::min(min_edge, e);
  }
  g->min_voxel_world = min_edge;

  // Every stored value (voxels of leaves, active or not, and tiles) can be read by a sample: the
  // blocks cover the nodes' extent, one voxel wider, and hold the maximum of what each can read.
  openvdb::CoordBBox extent = active;
  grid.tree().evalLeafBoundingBox(extent);
  extent.expand(active);
  MajorantLevel fine;
  fine.block = 1;
  for (;;) {
    size_t cells = 1;
    for (int a = 0; a < 3; ++a) {
      fine.origin[a] = extent.min()[a] - 1;
      fine.dims[a] = (extent.max()[a] + 2 - fine.origin[a] + fine.block - 1) / fine.block;
      cells *= size_t(fine.dims[a]);
    }
    if (cells <= kMaxFineBlocks) break;
    fine.block *= 2;
  }
  for (int a = 0; a < 3; ++a) fine.span[a] = fine.dims[a] * fine.block;
  fine.max.assign(size_t(fine.dims[0]) * fine.dims[1] * fine.dims[2], g->background);
  fine.mean.assign(fine.max.size(), g->background);
  float vmax = g->background;
  for (auto it = grid.cbeginValueAll(); it; ++it) {
    const float v = *it;
    vmax = std::max(vmax, v);
    openvdb::CoordBBox box(it.getCoord(), it.getCoord());
    if (!it.isVoxelValue()) it.getBoundingBox(box);
    if (v == g->background) continue;
    if (v > g->background) splat(fine, box.min(), box.max(), v);
    add_to_mean(fine, box.min(), box.max(), v - g->background);
  }
  g->majorants.push_back(std::move(fine));
  add_coarser_majorant_levels(g->majorants, std::max(kCoarsestBlock, g->majorants.front().block));
  g->max_value = vmax;

  auto handle = nanovdb::openToNanoVDB(grid);
  g->nanovdb.assign(handle.data(), handle.data() + handle.size());
  return g;
}

}  // namespace

std::shared_ptr<const DensityGrid> load_density_grid(const std::string& path, const std::string& grid_name,
                                                     const GridPlacement& placement) {
  init_openvdb();
  // Non-blocking: a FIFO named as a density file must not wait for a writer (it is refused below).
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) fail(VRC_ERROR_IO, squote(path) + ": no such density file");
    fail(VRC_ERROR_IO, squote(path) + ": cannot open the density file: " + std::strerror(errno));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) fail(VRC_ERROR_IO, squote(path) + ": not a regular file");
  // Everything OpenVDB will read of the chosen grid is checked against the file's length first
  // (scene/vdb_check.h): OpenVDB itself trusts the counts it reads and reads past the end.
  const scene_detail::VdbGridLayout layout = scene_detail::check_vdb_file(fd, uint64_t(st.st_size), path, grid_name);
  const std::string label = squote(path) + ", grid " + squote(openvdb::io::GridDescriptor::stripSuffix(layout.name));
  openvdb::GridBase::Ptr base;
  try {
    openvdb::io::File file(path);
    file.open(false);
    base = file.readGrid(layout.name);
    file.close();
  } catch (const std::exception& e) {
    // OpenVDB's own text is outside text: one line, shortened.
    fail(VRC_ERROR_IO, label + ": cannot read the OpenVDB file (" + squote(e.what()) + ")");
  }
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid) fail(VRC_ERROR_INVALID_ARGUMENT, label + ": is not a float grid; a density must be a float grid");
  return build(*grid, label, placement, nullptr);
}

std::shared_ptr<const DensityGrid> load_density_grid_shared(const std::string& path, const std::string& grid_name,
                                                            const GridPlacement& placement) {
  static std::mutex mutex;
  static std::map<std::string, std::weak_ptr<const DensityGrid>> loaded;
  struct stat st {};
  std::string key;
  if (stat(path.c_str(), &st) == 0) {
    char stamp[64];
    std::snprintf(stamp, sizeof(stamp), "|%lld.%09ld|%lld|", (long long)st.st_mtim.tv_sec, (long)st.st_mtim.tv_nsec,
                  (long long)st.st_size);
    key = path + stamp;
    for (const auto& row : placement.to_world.m)
      for (double v : row) {
        char number[32];
        std::snprintf(number, sizeof(number), "%a,", v);
        key += number;
      }
    key += "|" + grid_name;
    std::lock_guard<std::mutex> lock(mutex);
    if (auto g = loaded[key].lock()) return g;
  }
  auto g = load_density_grid(path, grid_name, placement);
  if (!key.empty()) {
    std::lock_guard<std::mutex> lock(mutex);
    for (auto it = loaded.begin(); it != loaded.end();) it = it->second.expired() ? loaded.erase(it) : std::next(it);
    loaded[key] = g;
  }
  return g;
}

namespace {
openvdb::FloatGrid::Ptr dense_to_grid(const float* values, int nx, int ny, int nz, const vec3& origin,
                                      float voxel_size, const std::string& label) {
  if (!values) fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the density array is null");
  if (nx <= 0 || ny <= 0 || nz <= 0 || int64_t(nx) * ny * nz > (int64_t(1) << 31))
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the density array's size must be positive, at most 2^31 voxels");
  if (!(voxel_size > 0.0f) || !std::isfinite(voxel_size))
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the voxel size must be positive and finite");
  // OpenVDB's scale map refuses a determinant below 3e-15 ("Non-zero scale values required").
  if (voxel_size < kMinVoxelSize) {
    char text[160];
    std::snprintf(text, sizeof text, ": the voxel size %g is below %g, the smallest an OpenVDB transform takes", voxel_size,
                  kMinVoxelSize);
    fail(VRC_ERROR_INVALID_ARGUMENT, label + text);
  }
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y) || !std::isfinite(origin.z))
    fail(VRC_ERROR_INVALID_ARGUMENT, label + ": the grid origin must be finite");
  init_openvdb();
  auto grid = openvdb::FloatGrid::create(0.0f);
  auto acc = grid->getAccessor();
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const float v = values[size_t(x) + size_t(nx) * (size_t(y) + size_t(ny) * z)];
        check_value(v, label);
        if (v != 0.0f) acc.setValue(openvdb::Coord(x, y, z), v);
      }
  auto xf = openvdb::math::Transform::createLinearTransform(double(voxel_size));
  xf->postTranslate(openvdb::Vec3d(origin.x + 0.5 * voxel_size, origin.y + 0.5 * voxel_size, origin.z + 0.5 * voxel_size));
  grid->setTransform(xf);
  return grid;
}
}  // namespace

std::shared_ptr<const DensityGrid> density_grid_from_dense(const float* values, int nx, int ny, int nz,
                                                           const vec3& origin, float voxel_size,
                                                           const GridPlacement& placement, const std::string& label) {
  auto grid = dense_to_grid(values, nx, ny, nz, origin, voxel_size, label);
  const openvdb::BBoxd box(openvdb::Vec3d(-0.5, -0.5, -0.5), openvdb::Vec3d(nx - 0.5, ny - 0.5, nz - 0.5));
  return build(*grid, label, placement, &box);
}

void write_dense_vdb(const std::string& path, const std::string& grid_name, const float* values, int nx, int ny,
                     int nz, const vec3& origin, float voxel_size) {
  auto grid = dense_to_grid(values, nx, ny, nz, origin, voxel_size, squote(path));
  grid->setName(grid_name);
  grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  try {
    openvdb::io::File file(path);
    file.write({grid});
    file.close();
  } catch (const std::exception& e) {
    fail(VRC_ERROR_IO, squote(path) + ": cannot write the OpenVDB file (" + e.what() + ")");
  }
}

float sample_density(const DensityGrid& g, const vec3& x) {
  const auto* grid = reinterpret_cast<const nanovdb::NanoGrid<float>*>(g.nanovdb.data());
  auto acc = grid->getAccessor();
  const float* A = g.world_to_index.data();
  const float p[3] = {A[0] * x.x + A[1] * x.y + A[2] * x.z + A[3], A[4] * x.x + A[5] * x.y + A[6] * x.z + A[7],
                      A[8] * x.x + A[9] * x.y + A[10] * x.z + A[11]};
  int i0[3];
  float w[3];
  for (int a = 0; a < 3; ++a) {
    const float f = std::floor(p[a]);
    i0[a] = int(f);
    w[a] = p[a] - f;
  }
  float v = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const float wt = (dx ? w[0] : 1 - w[0]) * (dy ? w[1] : 1 - w[1]) * (dz ? w[2] : 1 - w[2]);
    v += wt * acc.getValue(nanovdb::Coord(i0[0] + dx, i0[1] + dy, i0[2] + dz));
  }
  return v;
}

}  // namespace vrc
