// vrc-smoke: writes procedural smoke as OpenVDB files (one frame or an evolving sequence), and turns
// a float grid into Mitsuba 3's .vol format (the reference renders read that).
//
//   vrc-smoke -o smoke.vdb [--res 40] [--no-fade] [--time 0]
//   vrc-smoke -o smoke_%04d.vdb --frames 24 [--time-step 0.02]
//   vrc-smoke --to-vol smoke.vdb -o smoke.vol [--grid density]
#include <CLI/CLI.hpp>
#include <openvdb/openvdb.h>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>
#include "scene/density_grid.h"
#include "smoke_field.h"

namespace {

std::string frame_path(const std::string& pattern, int frame) {
  if (pattern.find('%') == std::string::npos) return pattern;
  std::vector<char> buf(pattern.size() + 32);
  std::snprintf(buf.data(), buf.size(), pattern.c_str(), frame);
  return buf.data();
}

// One frame on the unit cube, res^3 voxels (voxel centres at (i + 1/2) / res).
void write_frame(const std::string& path, int res, float time, bool fade) {
  std::vector<float> v(size_t(res) * res * res);
  for (int z = 0; z < res; ++z)
    for (int y = 0; y < res; ++y)
      for (int x = 0; x < res; ++x)
        v[size_t(x) + size_t(res) * (size_t(y) + size_t(res) * z)] =
            vrc_smoke::density((x + 0.5f) / res, (y + 0.5f) / res, (z + 0.5f) / res, time, fade);
  vrc::write_dense_vdb(path, "density", v.data(), res, res, res, vrc::vec3(0.0f), 1.0f / float(res));
}

// Mitsuba's .vol: "VOL", version 3, encoding 1 (float32), x/y/z resolution, channel count, the
// world bounding box (6 floats), then the values with x fastest. The box here is that of the grid's
// cells [lo - 1/2, hi + 1/2] around its active voxels, for axis-aligned transforms.
void to_vol(const std::string& in, const std::string& grid_name, const std::string& out) {
  openvdb::initialize();
  openvdb::io::File file(in);
  file.open(false);
  openvdb::GridBase::Ptr base = grid_name.empty() ? file.getGrids()->front() : file.readGrid(grid_name);
  file.close();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid) throw std::runtime_error(in + ": not a float grid");
  const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
  const openvdb::math::Mat4d m = grid->transform().baseMap()->getAffineMap()->getMat4();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (r != c && m(r, c) != 0.0) throw std::runtime_error(in + ": only axis-aligned grids convert to .vol");
  const openvdb::Vec3d lo = grid->transform().indexToWorld(box.min().asVec3d() - openvdb::Vec3d(0.5));
  const openvdb::Vec3d hi = grid->transform().indexToWorld(box.max().asVec3d() + openvdb::Vec3d(0.5));
  const openvdb::Coord dim = box.dim();
  std::ofstream f(out, std::ios::binary);
  if (!f) throw std::runtime_error(out + ": cannot write");
  f.write("VOL", 3);
  const uint8_t version = 3;
  f.write(reinterpret_cast<const char*>(&version), 1);
  const int32_t header[5] = {1, dim.x(), dim.y(), dim.z(), 1};
  f.write(reinterpret_cast<const char*>(header), sizeof(header));
  const float bbox[6] = {float(lo.x()), float(lo.y()), float(lo.z()), float(hi.x()), float(hi.y()), float(hi.z())};
  f.write(reinterpret_cast<const char*>(bbox), sizeof(bbox));
  auto acc = grid->getConstAccessor();
  for (int z = box.min().z(); z <= box.max().z(); ++z)
    for (int y = box.min().y(); y <= box.max().y(); ++y)
      for (int x = box.min().x(); x <= box.max().x(); ++x) {
        const float v = acc.getValue(openvdb::Coord(x, y, z));
        f.write(reinterpret_cast<const char*>(&v), sizeof(v));
      }
  if (!f) throw std::runtime_error(out + ": write failed");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vrc-smoke: procedural smoke as OpenVDB files; OpenVDB float grids to Mitsuba .vol"};
  std::string out, to_vol_in, grid_name;
  int res = 40, frames = 0;
  float time = 0.0f, time_step = 0.02f;
  bool no_fade = false;
  app.add_option("-o,--output", out, "output file (a printf pattern such as smoke_%04d.vdb with --frames)")->required();
  app.add_option("--res", res, "voxels per axis")->check(CLI::Range(2, 1024));
  app.add_option("--frames", frames, "write this many frames of a slowly evolving sequence")->check(CLI::Range(0, 10000));
  app.add_option("--time", time, "the time of a single frame");
  app.add_option("--time-step", time_step, "time between frames");
  app.add_flag("--no-fade", no_fade, "let the density reach the grid's faces (for a medium shape to cut)");
  app.add_option("--to-vol", to_vol_in, "convert this .vdb file's float grid to Mitsuba's .vol instead");
  app.add_option("--grid", grid_name, "the grid to convert (default: the first)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!to_vol_in.empty()) {
      to_vol(to_vol_in, grid_name, out);
    } else if (frames > 0) {
      for (int i = 0; i < frames; ++i) write_frame(frame_path(out, i), res, time + time_step * float(i), !no_fade);
    } else {
      write_frame(out, res, time, !no_fade);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vrc-smoke: %s\n", e.what());
    return 1;
  }
  return 0;
}
