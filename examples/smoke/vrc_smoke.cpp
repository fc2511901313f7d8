// vrc-smoke: writes procedural smoke as OpenVDB files (one frame or an evolving sequence), and turns
// a float grid into Mitsuba 3's .vol format (the reference renders read that).
//
//   vrc-smoke -o smoke.vdb [--res 40] [--no-fade] [--time 0]
//   vrc-smoke -o smoke_%04d.vdb --frames 24 [--time-step 0.02]
//   vrc-smoke --to-vol smoke.vdb -o smoke.vol [--grid density]
//
// The grid fills the unit cube [0,1]^3 (voxel size 1/res), is named "density", and its values
// peak at about 1.2 (1.22 at --res 40, 1.26 at 128; each file's peak is printed); a medium scales
// it with sigma_t. Every failure prints
// one line, "vrc-smoke: <message>", and exits with status 1.
#include <CLI/CLI.hpp>
#include <openvdb/openvdb.h>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>
#include "scene/density_grid.h"
#include "smoke_field.h"

namespace {

bool ends_with_nocase(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
  });
}

// The number of integer conversions (%d, %04d, %5i) in a frame pattern; -1 if it holds any other
// conversion (%s, %f, a lone %), which snprintf must never see. "%%" is a literal percent.
int frame_conversions(const std::string& pattern) {
  int n = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < pattern.size() && (std::isdigit(static_cast<unsigned char>(pattern[j])) || pattern[j] == '-')) ++j;
    if (j >= pattern.size() || (pattern[j] != 'd' && pattern[j] != 'i')) return -1;
    ++n;
    i = j;
  }
  return n;
}

std::string frame_path(const std::string& pattern, int frame) {
  if (pattern.find('%') == std::string::npos) return pattern;
  std::vector<char> buf(pattern.size() + 32);
  std::snprintf(buf.data(), buf.size(), pattern.c_str(), frame);
  return buf.data();
}

// One frame on the unit cube, res^3 voxels (voxel centres at (i + 1/2) / res).
// Returns the largest density written.
float write_frame(const std::string& path, int res, float time, bool fade) {
  std::vector<float> v(size_t(res) * res * res);
  for (int z = 0; z < res; ++z)
    for (int y = 0; y < res; ++y)
      for (int x = 0; x < res; ++x)
        v[size_t(x) + size_t(res) * (size_t(y) + size_t(res) * z)] =
            vrc_smoke::density((x + 0.5f) / res, (y + 0.5f) / res, (z + 0.5f) / res, time, fade);
  vrc::write_dense_vdb(path, "density", v.data(), res, res, res, vrc::vec3(0.0f), 1.0f / float(res));
  return v.empty() ? 0.0f : *std::max_element(v.begin(), v.end());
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
  CLI::App app{"vrc-smoke: procedural smoke as OpenVDB files; OpenVDB float grids to Mitsuba .vol.\n"
               "The grid fills the unit cube [0,1]^3 (res^3 voxels of size 1/res; place it with the medium's\n"
               "\"transform\"), is named \"density\", and peaks at about 1.2 (each file's peak is printed); the\n"
               "medium's sigma_t scales it: sigma_t(x) = sigma_t * density(x).",
               "vrc-smoke"};
  std::string out, to_vol_in, grid_name;
  int res = 40, frames = 0;
  float time = 0.0f, time_step = 0.02f;
  bool no_fade = false, quiet = false;
  app.add_option("-o,--output", out, "output .vdb (with --frames a printf pattern such as smoke_%04d.vdb; with --to-vol a .vol)")
      ->required();
  app.add_option("--res", res, "voxels per axis, 2 to 1024")->check(CLI::Range(2, 1024))->capture_default_str();
  app.add_option("--frames", frames, "write this many frames of a slowly evolving sequence (0: one file)")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  app.add_option("--time", time, "the time of a single frame (of the first with --frames)")->capture_default_str();
  app.add_option("--time-step", time_step, "time between frames")->capture_default_str();
  app.add_flag("--no-fade", no_fade, "let the density reach the grid's faces (for a medium shape to cut); "
                                     "default: it fades to 0 within 0.15 of every face");
  app.add_option("--to-vol", to_vol_in, "convert this .vdb file's float grid to Mitsuba's .vol instead");
  app.add_option("--grid", grid_name, "the grid to convert (default: the first)");
  app.add_flag("-q,--quiet", quiet, "print nothing on success");
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help
      const std::string what = e.what();
      throw std::runtime_error(what.substr(0, what.find('\n')));
    }
    if (!to_vol_in.empty()) {
      if (!ends_with_nocase(out, ".vol"))
        throw std::runtime_error("--to-vol writes Mitsuba's .vol format: the output '" + out + "' must end in .vol");
      if (frames > 0) throw std::runtime_error("--frames does not apply to --to-vol (it converts one file)");
      to_vol(to_vol_in, grid_name, out);
      return 0;
    }
    if (!ends_with_nocase(out, ".vdb"))
      throw std::runtime_error("the output '" + out + "' must end in .vdb (vrc-smoke writes OpenVDB; --to-vol makes .vol)");
    const int conversions = frame_conversions(out);
    if (conversions < 0 || conversions > 1)
      throw std::runtime_error("the output '" + out + "' may hold one integer conversion (%d, %04d) and no other %");
    if (frames > 0 && conversions == 0)
      throw std::runtime_error("--frames " + std::to_string(frames) + " writes one file per frame: the output '" + out +
                               "' needs a frame number pattern, e.g. '" + out.substr(0, out.size() - 4) + "_%04d.vdb'");
    if (frames == 0 && conversions == 1)
      throw std::runtime_error("the output '" + out + "' is a frame pattern: add --frames N, or name one file");
    float peak = 0.0f;
    const int count = std::max(frames, 1);
    for (int i = 0; i < count; ++i) {
      const std::string path = frames > 0 ? frame_path(out, i) : out;
      peak = std::max(peak, write_frame(path, res, time + time_step * float(i), !no_fade));
      if (!quiet && frames == 0)
        std::printf("wrote %s: grid 'density', %d^3 voxels on [0,1]^3, peak density %.3g\n", path.c_str(), res, double(peak));
    }
    if (!quiet && frames > 0)
      std::printf("wrote %d frames %s (%s to %s): grid 'density', %d^3 voxels on [0,1]^3, peak density %.3g\n", frames,
                  out.c_str(), frame_path(out, 0).c_str(), frame_path(out, frames - 1).c_str(), res, double(peak));
  } catch (const std::exception& e) {
    const std::string what = e.what();
    std::fprintf(stderr, "vrc-smoke: %s\n", what.substr(0, what.find('\n')).c_str());
    return 1;
  }
  return 0;
}
