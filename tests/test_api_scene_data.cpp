// The typed scene calls of the C API (vrcSceneAdd*Light, vrcSceneAddHomogeneousMedium), as a user
// sees them: a scene built through them is the scene the JSON loader builds from the same data
// (same query results and image, bit for bit), and every bad argument is an error with a message
// that leaves the scene as it was.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <unistd.h>
#include <filesystem>
#include <string>
#include <vector>

#include "api_helpers.h"
#include "vrc.h"

namespace fs = std::filesystem;

namespace {

const float kUp[3] = {0, 1, 0};
// A box [-1,1]^3 with outward-facing triangles (counter-clockwise seen from outside).
const float kBox[] = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1, -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1};
const uint32_t kBoxIndices[] = {0, 3, 2, 0, 2, 1, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5};
// A floor below the box.
const float kFloor[] = {-3, -1.5f, -3, 3, -1.5f, -3, 3, -1.5f, 3, -3, -1.5f, 3};
const uint32_t kFloorIndices[] = {0, 2, 1, 0, 3, 2};
const float kGrey[3] = {0.6f, 0.6f, 0.6f}, kBlack[3] = {0, 0, 0};

// The same box as an OBJ file (1-based indices), so the JSON scene gets the very same triangles.
std::string write_box_obj() {
  const fs::path path = fs::temp_directory_path() / ("vrc_typed_box_" + std::to_string(::getpid()) + ".obj");
  FILE* f = std::fopen(path.c_str(), "w");
  EXPECT_NE(f, nullptr);
  for (int v = 0; v < 8; ++v) std::fprintf(f, "v %g %g %g\n", kBox[3 * v], kBox[3 * v + 1], kBox[3 * v + 2]);
  for (int t = 0; t < 12; ++t)
    std::fprintf(f, "f %u %u %u\n", kBoxIndices[3 * t] + 1, kBoxIndices[3 * t + 1] + 1, kBoxIndices[3 * t + 2] + 1);
  std::fclose(f);
  return path.string();
}

// Media and lights of every kind the JSON format has, from JSON.
std::string json_scene(const std::string& box_obj) {
  return R"({"media": [{"sigma_t": [0.5, 0.8, 1.1], "albedo": [0.8, 0.7, 0.9], "g": 0.3,
                        "shape": {"type": "obj", "file": ")" + box_obj + R"("}}],
             "lights": [{"type": "point", "position": [0.2, 0.3, -0.1], "intensity": [3, 2, 1]},
                        {"type": "cosine", "position": [-0.5, 0.8, 0.1], "direction": [0.2, -1, 0.1], "intensity": 4},
                        {"type": "spot", "position": [0, 2, 0], "direction": [0, -3, 0.3], "intensity": 10,
                         "cutoff_angle": 40, "beam_width": 25},
                        {"type": "directional", "direction": [0.3, -1, 0.2], "irradiance": [1, 0.8, 0.6]}]})";
}

// The same through the typed calls.
void add_typed(VRCScene scene) {
  const float sigma[3] = {0.5f, 0.8f, 1.1f}, albedo[3] = {0.8f, 0.7f, 0.9f};
  ASSERT_EQ(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 0.3f, kBox, 8, kBoxIndices, 12), VRC_ERROR_NONE)
      << last_message();
  const float p0[3] = {0.2f, 0.3f, -0.1f}, i0[3] = {3, 2, 1};
  ASSERT_EQ(vrcSceneAddPointLight(scene, p0, i0), VRC_ERROR_NONE) << last_message();
  const float p1[3] = {-0.5f, 0.8f, 0.1f}, d1[3] = {0.2f, -1, 0.1f}, i1[3] = {4, 4, 4};
  ASSERT_EQ(vrcSceneAddCosineLight(scene, p1, d1, i1), VRC_ERROR_NONE) << last_message();
  const float p2[3] = {0, 2, 0}, d2[3] = {0, -3, 0.3f}, i2[3] = {10, 10, 10};
  ASSERT_EQ(vrcSceneAddSpotLight(scene, p2, d2, i2, 40, 25), VRC_ERROR_NONE) << last_message();
  const float d3[3] = {0.3f, -1, 0.2f}, e3[3] = {1, 0.8f, 0.6f};
  ASSERT_EQ(vrcSceneAddDirectionalLight(scene, d3, e3), VRC_ERROR_NONE) << last_message();
}

// A floor and a 12x12 camera looking at the box, common to both scenes.
void add_floor_and_camera(VRCScene scene) {
  const float origin[3] = {0.3f, 0.4f, 3.5f}, target[3] = {0, 0, 0};
  ASSERT_EQ(vrcSceneAddMesh(scene, kFloor, 4, kFloorIndices, 2, kGrey, kBlack), VRC_ERROR_NONE);
  ASSERT_EQ(vrcSceneSetCamera(scene, origin, target, kUp, 45, 12, 12), VRC_ERROR_NONE);
}

std::vector<float> render_pt(VRCDevice device, VRCScene scene) {
  VRCRenderer r = vrcNewRenderer(device, "pt");
  EXPECT_NE(r, nullptr);
  EXPECT_EQ(vrcSetRendererScene(r, scene), VRC_ERROR_NONE) << last_message();
  EXPECT_EQ(vrcSetRenderer1i(r, "spp", 2), VRC_ERROR_NONE);
  EXPECT_EQ(vrcRender(r), VRC_ERROR_NONE) << last_message();
  std::vector<float> rgb(3 * 12 * 12, -1.0f);
  EXPECT_EQ(vrcGetFramebuffer(r, rgb.data(), rgb.size()), VRC_ERROR_NONE);
  vrcReleaseRenderer(r);
  return rgb;
}

struct Query {
  std::vector<float> radiance, gradient;
};

// Every component at points inside and outside the medium.
Query query_all(VRCScene scene) {
  const std::vector<float> points = {0, 0, 0, 0.5f, -0.4f, 0.3f, -0.7f, 0.6f, -0.2f, 2, 0, 0};
  const std::vector<float> dirs = {0, 0, -1, 0.3f, 0.1f, -1, 1, 0, 0, 0, 1, 0};
  Query q{std::vector<float>(12), std::vector<float>(36)};
  const unsigned all = VRC_COMPONENT_SS_LIGHTS | VRC_COMPONENT_SS_SURFACES | VRC_COMPONENT_MS;
  EXPECT_EQ(vrcQueryInScattering(scene, points.data(), dirs.data(), 4, all, 8, 77, q.radiance.data(),
                                 q.gradient.data()),
            VRC_ERROR_NONE)
      << last_message();
  return q;
}

class ApiSceneData : public ::testing::Test {
 protected:
  void SetUp() override {
    clear_error();
    device = vrcNewDevice(nullptr);
    ASSERT_NE(device, nullptr) << last_message();
  }
  void TearDown() override {
    if (device) vrcReleaseDevice(device);
  }
  VRCDevice device = nullptr;
};

}  // namespace

TEST_F(ApiSceneData, TypedCallsBuildTheSceneTheJsonLoaderBuilds) {
  const std::string obj = write_box_obj();
  VRCScene from_json = vrcNewScene(device), typed = vrcNewScene(device);
  add_floor_and_camera(from_json);
  ASSERT_EQ(vrcSceneLoadString(from_json, json_scene(obj).c_str(), nullptr), VRC_ERROR_NONE) << last_message();
  add_floor_and_camera(typed);
  add_typed(typed);
  fs::remove(obj);
  ASSERT_EQ(vrcCommitScene(from_json), VRC_ERROR_NONE) << last_message();
  ASSERT_EQ(vrcCommitScene(typed), VRC_ERROR_NONE) << last_message();

  const Query a = query_all(from_json), b = query_all(typed);
  EXPECT_EQ(std::memcmp(a.radiance.data(), b.radiance.data(), a.radiance.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(a.gradient.data(), b.gradient.data(), a.gradient.size() * sizeof(float)), 0);
  // Light reaches the medium (the four lights are on) and nothing outside it scatters.
  EXPECT_GT(a.radiance[0], 0.0f);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(a.radiance[9 + c], 0.0f);

  const std::vector<float> image_a = render_pt(device, from_json), image_b = render_pt(device, typed);
  EXPECT_EQ(std::memcmp(image_a.data(), image_b.data(), image_a.size() * sizeof(float)), 0);
  double sum = 0;
  for (float v : image_a) sum += v;
  EXPECT_GT(sum, 0.0);
  vrcReleaseScene(from_json);
  vrcReleaseScene(typed);
  EXPECT_TRUE(no_error());
}

TEST_F(ApiSceneData, BadArgumentsAreErrorsThatChangeNothing) {
  VRCScene scene = vrcNewScene(device);
  add_floor_and_camera(scene);
  add_typed(scene);
  ASSERT_EQ(vrcCommitScene(scene), VRC_ERROR_NONE) << last_message();
  const Query before = query_all(scene);
  const VRCError ARG = VRC_ERROR_INVALID_ARGUMENT;
  const float p[3] = {0, 0.5f, 0}, d[3] = {0, -1, 0}, one[3] = {1, 1, 1}, zero[3] = {0, 0, 0};
  const float nan3[3] = {NAN, 0, 0}, negative[3] = {1, -1, 1}, huge[3] = {1e21f, 1, 1};

  EXPECT_TRUE(is_error(vrcSceneAddPointLight(nullptr, p, one), ARG, "vrcSceneAddPointLight: scene is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddPointLight(scene, nullptr, one), ARG, "position is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddPointLight(scene, nan3, one), ARG, "position has a non-finite component"));
  EXPECT_TRUE(is_error(vrcSceneAddPointLight(scene, p, negative), ARG, "lights[4]: intensity = [1, -1, 1] must be finite and >= 0"));
  EXPECT_TRUE(is_error(vrcSceneAddPointLight(scene, p, huge), ARG, "is above 1e+20"));
  EXPECT_TRUE(is_error(vrcSceneAddCosineLight(scene, p, zero, one), ARG, "direction = [0, 0, 0] must be non-zero"));
  EXPECT_TRUE(is_error(vrcSceneAddCosineLight(scene, p, d, nullptr), ARG, "intensity is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddSpotLight(scene, p, d, one, 0, 0), ARG, "cutoff_angle = 0 must be in (0, 90]"));
  EXPECT_TRUE(is_error(vrcSceneAddSpotLight(scene, p, d, one, 95, 10), ARG, "cutoff_angle = 95"));
  EXPECT_TRUE(is_error(vrcSceneAddSpotLight(scene, p, d, one, 30, 31), ARG, "beam_width = 31 must be in [0, cutoff_angle = 30]"));
  EXPECT_TRUE(is_error(vrcSceneAddSpotLight(scene, p, d, one, NAN, 10), ARG, "cutoff_angle = nan"));
  EXPECT_TRUE(is_error(vrcSceneAddDirectionalLight(scene, zero, one), ARG, "must be non-zero"));
  EXPECT_TRUE(is_error(vrcSceneAddDirectionalLight(scene, d, negative), ARG, "irradiance = [1, -1, 1]"));

  const float sigma[3] = {1, 1, 1}, albedo[3] = {0.5f, 0.5f, 0.5f}, too_white[3] = {1.5f, 0.5f, 0.5f};
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 1.0f, kBox, 8, kBoxIndices, 12), ARG,
                       "media[1] 'medium 1': g = 1 must satisfy |g| < 1"));
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, sigma, too_white, 0, kBox, 8, kBoxIndices, 12), ARG,
                       "albedo = [1.5, 0.5, 0.5] must be in [0, 1]"));
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, negative, albedo, 0, kBox, 8, kBoxIndices, 12), ARG,
                       "sigma_t = [1, -1, 1] must be finite and >= 0"));
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, nullptr, albedo, 0, kBox, 8, kBoxIndices, 12), ARG,
                       "sigma_t is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 0, nullptr, 8, kBoxIndices, 12), ARG,
                       "positions is NULL"));
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 0, kBox, 7, kBoxIndices, 12), ARG,
                       "refers to vertex 7 of 7"));
  // Open (a triangle missing) and inside-out boundaries.
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 0, kBox, 8, kBoxIndices, 11), ARG,
                       "boundary: a medium boundary must be a closed, consistently oriented surface"));
  std::vector<uint32_t> inward(kBoxIndices, kBoxIndices + 36);
  for (size_t t = 0; t < 12; ++t) std::swap(inward[3 * t + 1], inward[3 * t + 2]);
  EXPECT_TRUE(is_error(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 0, kBox, 8, inward.data(), 12), ARG,
                       "must face outward"));

  // Nothing changed: the scene is still committed and answers as before.
  VRCRenderer r = vrcNewRenderer(device, "pt");
  EXPECT_EQ(vrcSetRendererScene(r, scene), VRC_ERROR_NONE) << last_message();
  vrcReleaseRenderer(r);
  const Query after = query_all(scene);
  EXPECT_EQ(std::memcmp(before.radiance.data(), after.radiance.data(), before.radiance.size() * sizeof(float)), 0);
  vrcReleaseScene(scene);
  EXPECT_TRUE(no_error());
}

TEST_F(ApiSceneData, OverlappingMediaAreRefusedAtCommit) {
  VRCScene scene = vrcNewScene(device);
  add_floor_and_camera(scene);
  add_typed(scene);
  // The same box shifted by half its size overlaps the first one partially.
  std::vector<float> shifted(kBox, kBox + 24);
  for (size_t v = 0; v < 8; ++v) shifted[3 * v] += 1.0f;
  const float sigma[3] = {1, 1, 1}, albedo[3] = {0.5f, 0.5f, 0.5f};
  ASSERT_EQ(vrcSceneAddHomogeneousMedium(scene, sigma, albedo, 0, shifted.data(), 8, kBoxIndices, 12), VRC_ERROR_NONE);
  EXPECT_TRUE(is_error(vrcCommitScene(scene), VRC_ERROR_INVALID_ARGUMENT, "overlap partially"));
  // A query needs the scene committed after its last edit.
  std::vector<float> rad(3);
  const float pt[3] = {0, 0, 0};
  EXPECT_TRUE(is_error(vrcQueryInScattering(scene, pt, nullptr, 1, VRC_COMPONENT_SS_LIGHTS, 4, 0, rad.data(), nullptr),
                       VRC_ERROR_INVALID_OPERATION, "not committed"));
  vrcReleaseScene(scene);
  EXPECT_TRUE(no_error());
}
