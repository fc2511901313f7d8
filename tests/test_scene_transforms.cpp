// The scene format's "transform" (translate, scale, rotate, matrix) on shapes, medium boundaries and
// density grids: a rotated object is the same object rotated by hand (its vertices, its grid's
// densities, its image within noise), and bad transforms are refused with one line naming the key.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include "core/error.h"
#include "render_image.h"
#include "scene/density_grid.h"
#include "scene/scene.h"

using namespace vrc;
namespace fs = std::filesystem;

namespace {

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("vrc_transform_" + std::to_string(::getpid()) + "_" + name);
}

// The message of the error loading `json` throws ("" when it loads).
std::string load_error(const std::string& json) {
  Scene s;
  try {
    load_scene_json(s, json, ".");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// An OBJ file of the 8 corners of the box [lo, hi] rotated by `degrees` about y through the origin,
// each corner rotated here by hand, with make_box's faces.
std::string write_rotated_box_obj(const std::string& name, vec3 lo, vec3 hi, double degrees) {
  const double a = degrees * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  std::ofstream obj(temp_file(name));
  for (int i = 0; i < 8; ++i) {
    const double x = (i & 1) ? hi.x : lo.x, y = (i & 2) ? hi.y : lo.y, z = (i & 4) ? hi.z : lo.z;
    obj << "v " << (c * x + s * z) << " " << y << " " << (-s * x + c * z) << "\n";
  }
  // make_box's faces, counter-clockwise seen from outside, 1-based.
  const int faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& f : faces) obj << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << " " << f[3] + 1 << "\n";
  obj.close();
  return temp_file(name).string();
}

const char* kCamera = R"("camera": {"origin": [0, 1.5, 5], "target": [0, 0.4, 0], "fov": 45},)";
const char* kFloorAndLight = R"(
  {"type": "rectangle", "center": [0, 0, 0], "u": [3, 0, 0], "v": [0, 0, -3], "albedo": 0.6}],
  "lights": [{"type": "point", "position": [1, 3, 2], "intensity": 30}])";

}  // namespace

// Rotations compose as documented: world = T R_n ... R_1 S M p.
TEST(SceneTransforms, ComposeMatrixScaleRotationsTranslateInThatOrder) {
  Scene s;
  load_scene_json(s, R"({"shapes": [{"type": "rectangle", "center": [0, 0, 0], "u": [1, 0, 0], "v": [0, 1, 0],
      "transform": {"translate": [10, 0, 0], "rotate": [{"axis": [0, 0, 1], "angle": 90}, {"axis": [1, 0, 0], "angle": 90}],
                    "scale": [2, 1, 1], "matrix": [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 5,  0, 0, 0, 1]}}]})",
                  ".");
  // Corner (1, 1, 0): matrix -> (1, 1, 5), scale -> (2, 1, 5), z by 90 -> (-1, 2, 5), x by 90 ->
  // (-1, -5, 2), translate -> (9, -5, 2).
  const vec3 p = s.meshes[0].positions[2];
  EXPECT_NEAR(p.x, 9.0f, 1e-5f);
  EXPECT_NEAR(p.y, -5.0f, 1e-5f);
  EXPECT_NEAR(p.z, 2.0f, 1e-5f);
}

// A rotated box is the box whose corners were rotated by hand (an OBJ): the same vertices, the same
// outward winding; a mirroring matrix keeps the normals outward too.
TEST(SceneTransforms, RotatedBoxIsItsHandRotatedMesh) {
  const std::string obj = write_rotated_box_obj("box.obj", vec3(-0.8f, 0, -0.3f), vec3(0.8f, 0.9f, 0.3f), 35.0);
  Scene a, b;
  load_scene_json(a, R"({"shapes": [{"type": "box", "min": [-0.8, 0, -0.3], "max": [0.8, 0.9, 0.3],
                         "transform": {"rotate": {"axis": [0, 1, 0], "angle": 35}}}]})", ".");
  load_scene_json(b, R"({"shapes": [{"type": "obj", "file": ")" + obj + R"("}]})", ".");
  const Mesh &ma = a.meshes[0], &mb = b.meshes[0];
  ASSERT_EQ(ma.positions.size(), mb.positions.size());
  ASSERT_EQ(ma.indices.size(), mb.indices.size());
  for (size_t i = 0; i < ma.positions.size(); ++i) EXPECT_LT(length(ma.positions[i] - mb.positions[i]), 1e-5f) << i;
  EXPECT_EQ(ma.indices, mb.indices);
  // Mirrored in x: every face still faces away from the centre.
  Scene m;
  load_scene_json(m, R"({"shapes": [{"type": "box", "min": [1, 1, 1], "max": [2, 2, 2],
                         "transform": {"matrix": [-1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]}}]})", ".");
  const Mesh& mm = m.meshes[0];
  const vec3 centre(-1.5f, 1.5f, 1.5f);
  for (size_t t = 0; t < mm.triangle_count(); ++t) {
    const vec3 p0 = mm.positions[mm.indices[3 * t]], p1 = mm.positions[mm.indices[3 * t + 1]],
               p2 = mm.positions[mm.indices[3 * t + 2]];
    EXPECT_GT(dot(cross(p1 - p0, p2 - p0), (p0 + p1 + p2) / 3.0f - centre), 0.0f) << "triangle " << t;
  }
  fs::remove(obj);
}

// A rotated box renders as its hand-rotated OBJ twin (pt, same seed: within 0.5 % of the mean and
// per quarter), as a rotated medium box does; the unrotated box differs by far more, so the test
// sees a rotation that was dropped.
TEST(SceneTransforms, RotatedShapeAndMediumRenderAsTheirHandRotatedTwins) {
  const std::string obj = write_rotated_box_obj("twin.obj", vec3(-0.9f, 0, -0.25f), vec3(0.9f, 0.8f, 0.25f), 50.0);
  // The box three ways (rotated, its hand-rotated OBJ, unrotated) as a diffuse shape or a medium's boundary.
  auto box = [&](int way, bool medium) {
    const std::string extra = medium ? "" : R"(, "albedo": 0.8)";
    if (way == 1) return R"({"type": "obj", "file": ")" + obj + "\"" + extra + "}";
    return R"({"type": "box", "min": [-0.9, 0, -0.25], "max": [0.9, 0.8, 0.25])" +
           std::string(way == 0 ? R"(, "transform": {"rotate": {"axis": [0, 1, 0], "angle": 50}})" : "") + extra + "}";
  };
  auto scene = [&](int way, bool medium) {
    const std::string media = medium ? R"("media": [{"sigma_t": 3, "albedo": 0.9, "shape": )" + box(way, true) + "}]," : "";
    return "{" + std::string(kCamera) + media + R"("shapes": [)" + (medium ? "" : box(way, false) + ",") + kFloorAndLight + "}";
  };
  const std::map<std::string, double> opt = {{"spp", 8}, {"seed", 3}};
  for (bool medium : {false, true}) {
    const test::Image a = test::render(test::scene_from(scene(0, medium), 48), "pt", opt);
    const test::Image b = test::render(test::scene_from(scene(1, medium), 48), "pt", opt);
    const test::Image c = test::render(test::scene_from(scene(2, medium), 48), "pt", opt);
    EXPECT_NEAR(a.mean() / b.mean(), 1.0, 0.005) << (medium ? "medium" : "shape");
    for (int q = 0; q < 4; ++q) {
      const int r0 = (q / 2) * 24, c0 = (q % 2) * 24;
      EXPECT_NEAR(a.mean(r0, r0 + 24, c0, c0 + 24) / b.mean(r0, r0 + 24, c0, c0 + 24), 1.0, 0.01)
          << (medium ? "medium" : "shape") << " quarter " << q;
    }
    double largest = 0;
    for (int q = 0; q < 4; ++q) {
      const int r0 = (q / 2) * 24, c0 = (q % 2) * 24;
      largest = std::max(largest, std::fabs(c.mean(r0, r0 + 24, c0, c0 + 24) / b.mean(r0, r0 + 24, c0, c0 + 24) - 1.0));
    }
    EXPECT_GT(largest, 0.03) << (medium ? "medium" : "shape") << ": the unrotated box should differ";
  }
  fs::remove(obj);
}

// A grid rotated by 90 degrees about z (and moved back into place) holds the densities of the same
// grid whose voxels were permuted by hand: B[ny - 1 - y, x, z] = A[x, y, z].
TEST(SceneTransforms, RotatedGridIsItsHandPermutedTwin) {
  const int nx = 6, ny = 4, nz = 5;
  std::vector<float> A(nx * ny * nz), B(nx * ny * nz);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  for (float& v : A) v = u(rng);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) B[(ny - 1 - y) + ny * (x + nx * z)] = A[x + nx * (y + ny * z)];
  const std::string fa = temp_file("a.vdb").string(), fb = temp_file("b.vdb").string();
  write_dense_vdb(fa, "density", A.data(), nx, ny, nz, vec3(0.0f), 0.25f);
  write_dense_vdb(fb, "density", B.data(), ny, nx, nz, vec3(0.0f), 0.25f);
  Scene a, b;
  load_scene_json(a, R"({"media": [{"type": "heterogeneous", "density": {"file": ")" + fa + R"("},
      "transform": {"rotate": {"axis": [0, 0, 1], "angle": 90}, "translate": [1, 0, 0]}}]})", ".");
  load_scene_json(b, R"({"media": [{"type": "heterogeneous", "density": {"file": ")" + fb + R"("}}]})", ".");
  const DensityGrid &ga = *a.media[0].density, &gb = *b.media[0].density;
  std::uniform_real_distribution<float> px(0.0f, 1.0f), py(0.0f, 1.5f), pz(0.0f, 1.25f);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const vec3 p(px(rng), py(rng), pz(rng));
    worst = std::max(worst, double(std::fabs(sample_density(ga, p) - sample_density(gb, p))));
  }
  EXPECT_LT(worst, 1e-4);
  // Its default boundary is the rotated box of its cells: the twin's box.
  const Mesh &ba = a.meshes[0], &bb = b.meshes[0];
  vec3 lo_a(1e9f), hi_a(-1e9f), lo_b(1e9f), hi_b(-1e9f);
  for (const vec3& p : ba.positions) lo_a = min(lo_a, p), hi_a = max(hi_a, p);
  for (const vec3& p : bb.positions) lo_b = min(lo_b, p), hi_b = max(hi_b, p);
  EXPECT_LT(length(lo_a - lo_b) + length(hi_a - hi_b), 1e-5f);
  fs::remove(fa);
  fs::remove(fb);
}

TEST(SceneTransforms, BadTransformsAreRefusedNamingTheKey) {
  auto box = [](const std::string& transform) {
    return R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "transform": )" + transform + "}]}";
  };
  EXPECT_NE(load_error(box(R"({"rotate": {"axis": [0, 0, 0], "angle": 10}})")).find("shapes[0]: rotate axis"), std::string::npos)
      << load_error(box(R"({"rotate": {"axis": [0, 0, 0], "angle": 10}})"));
  EXPECT_NE(load_error(box(R"({"rotate": {"axis": [0, 1, 0]}})")).find("missing key 'angle' in shapes[0].transform.rotate"),
            std::string::npos);
  EXPECT_NE(load_error(box(R"({"rotate": [{"axis": [0, 1, 0], "angle": 5}, {"axis": [1, 0, 0], "degrees": 5}]})"))
                .find("unknown key 'degrees' in shapes[0].transform.rotate[1]"),
            std::string::npos);
  EXPECT_NE(load_error(box(R"({"rotate": {"axis": [0, 1, 0], "angle": "90"}})")).find("shapes[0].transform.rotate.angle: expected a number"),
            std::string::npos);
  EXPECT_NE(load_error(box(R"({"matrix": [1, 0, 0]})")).find("shapes[0].transform.matrix: expected an array of 16 numbers"),
            std::string::npos);
  EXPECT_NE(load_error(box(R"({"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]})")).find("last row must be [0, 0, 0, 1]"),
            std::string::npos);
  EXPECT_NE(load_error(box(R"({"matrix": [1,0,0,0, 0,1,0,0, 0,0,0,0, 0,0,0,1]})")).find("shapes[0]: transform matrix is singular"),
            std::string::npos);
  EXPECT_NE(load_error(box(R"({"scale": [1, 0, 1]})")).find("shapes[0]: transform scale"), std::string::npos);
  EXPECT_NE(load_error(box(R"({"rotation": 5})")).find("unknown key 'rotation' in shapes[0].transform (allowed for a transform: matrix, scale, rotate, translate)"),
            std::string::npos);
  // A medium's shape names the medium; every message is one line.
  const std::string m = load_error(R"({"media": [{"name": "fog", "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1,
                                      "transform": {"rotate": {"axis": [0, 0, 0], "angle": 10}}}}]})");
  EXPECT_NE(m.find("media[0] 'fog' shape: rotate axis"), std::string::npos) << m;
  for (const char* t : {R"({"rotate": {"axis": [0, 0, 0], "angle": 10}})", R"({"matrix": [1, 0, 0]})"})
    EXPECT_EQ(load_error(box(t)).find('\n'), std::string::npos);
}
