// The Mitsuba 3 XML loader (lib/scene/mitsuba_loader.cpp), the PLY reader and the .vol reader: one
// test per supported element (the Scene it builds, in Mitsuba's conventions) and one per refusal
// (the message names the element and its line).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <unistd.h>
#include <gtest/gtest.h>
#include "core/error.h"
#include "scene/checks.h"
#include "scene/mitsuba_vol.h"
#include "scene/scene.h"
#include "temp_dir.h"

namespace vrc {
namespace {

namespace fs = std::filesystem;

// f.write(name, text) puts a file in the test's own folder.
using Folder = test::TempDir;

const char* kSensor = R"(
  <sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 1, 4" target="0, 1, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="32"/>
      <rfilter type="box"/></film>
  </sensor>)";

// A scene file: the sensor above plus `body`.
std::string scene_xml(const std::string& body) { return std::string("<scene version=\"3.0.0\">") + kSensor + body + "</scene>"; }

Scene load(const Folder& f, const std::string& body) {
  Scene s;
  load_scene_file(s, f.write("scene.xml", scene_xml(body)), 0);
  return s;
}

// The message of the error loading `body` throws (fails the test if it loads).
std::string refusal(const Folder& f, const std::string& body) {
  Scene s;
  try {
    load_scene_file(s, f.write("scene.xml", scene_xml(body)), 0);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "loaded: " << body;
  return "";
}

// The XML line of the first occurrence of `text` in the scene file scene_xml(body) (1-based).
int line_of(const std::string& body, const std::string& text) {
  const std::string xml = scene_xml(body);
  // Written "<tag ...>" or "<tag .../>" in the file.
  const size_t at = xml.find(text.back() == '>' ? text.substr(0, text.size() - 1) : text);
  if (at == std::string::npos) {
    ADD_FAILURE() << text << " is not in the scene";
    return -1;
  }
  return 1 + int(std::count(xml.begin(), xml.begin() + long(at), '\n'));
}

void expect_near(const vec3& a, const vec3& b, float tol = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

bool same_positions(const std::vector<vec3>& a, const std::vector<vec3>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].x != b[i].x || a[i].y != b[i].y || a[i].z != b[i].z) return false;
  return true;
}

vec3 lo_of(const Mesh& m) {
  vec3 lo(1e30f);
  for (const vec3& p : m.positions) lo = min(lo, p);
  return lo;
}
vec3 hi_of(const Mesh& m) {
  vec3 hi(-1e30f);
  for (const vec3& p : m.positions) hi = max(hi, p);
  return hi;
}
vec3 normal_of(const Mesh& m, size_t t) {
  const vec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]], c = m.positions[m.indices[3 * t + 2]];
  return normalize(cross(b - a, c - a));
}

TEST(MitsubaLoader, SensorLookatFovAndFilm) {
  Folder f;
  const Scene s = load(f, "");
  expect_near(s.camera.origin, vec3(0, 1, 4));
  expect_near(normalize(s.camera.target - s.camera.origin), vec3(0, 0, -1));
  expect_near(s.camera.up, vec3(0, 1, 0));
  EXPECT_NEAR(s.camera.fov_degrees, 40.0f, 1e-4f);
  EXPECT_EQ(s.camera.width, 64);
  EXPECT_EQ(s.camera.height, 32);
}

TEST(MitsubaLoader, FovAxisBecomesHorizontal) {
  Folder f;
  Scene s;
  const std::string xml = R"(<scene version="3.0.0"><sensor type="perspective">
      <float name="fov" value="30"/><string name="fov_axis" value="y"/>
      <film type="hdrfilm"><integer name="width" value="200"/><integer name="height" value="100"/><rfilter type="box"/></film>
    </sensor></scene>)";
  load_scene_file(s, f.write("y.xml", xml), 0);
  const double expect = 2 * std::atan(std::tan(15 * M_PI / 180) * 2.0) * 180 / M_PI;
  EXPECT_NEAR(s.camera.fov_degrees, expect, 1e-4);
  // Mitsuba's default camera frame (identity to_world) looks down +z.
  expect_near(s.camera.origin, vec3(0.0f));
  expect_near(s.camera.target, vec3(0, 0, 1));
}

TEST(MitsubaLoader, DefaultsAndSubstitution) {
  Folder f;
  const Scene s = load(f, R"(<default name="r" value="0.25"/>
    <shape type="rectangle"><bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="$r, 0.5, $r"/></bsdf></bsdf></shape>)");
  ASSERT_EQ(s.materials.size(), 1u);
  expect_near(s.materials[0].albedo, vec3(0.25f, 0.5f, 0.25f));
}

TEST(MitsubaLoader, IncludeAddsTheOtherFilesElements) {
  Folder f;
  f.write("lights.xml", R"(<scene version="3.0.0"><emitter type="point"><point name="position" x="1" y="2" z="3"/>
    <rgb name="intensity" value="5"/></emitter></scene>)");
  const Scene s = load(f, R"(<include filename="lights.xml"/>)");
  ASSERT_EQ(s.lights.size(), 1u);
  expect_near(s.lights[0].position, vec3(1, 2, 3));
  expect_near(s.lights[0].intensity, vec3(5.0f));
}

TEST(MitsubaLoader, RectangleToWorldTranslateRotateScale) {
  Folder f;
  // scale, then rotate -90 degrees about x (local +z normal -> +y), then translate: a floor at y = 1.
  const Scene s = load(f, R"(<shape type="rectangle"><transform name="to_world"><scale x="2" y="3" z="1"/>
      <rotate x="1" angle="-90"/><translate y="1"/></transform>
      <bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>)");
  const Mesh& m = s.meshes.at(0);
  expect_near(lo_of(m), vec3(-2, 1, -3));
  expect_near(hi_of(m), vec3(2, 1, 3));
  for (size_t t = 0; t < m.triangle_count(); ++t) expect_near(normal_of(m, t), vec3(0, 1, 0));
  expect_near(s.materials[0].albedo, vec3(0.5f));  // diffuse's default reflectance
}

TEST(MitsubaLoader, CubeMatrixAndOutwardNormals) {
  Folder f;
  const Scene s = load(f, R"(<shape type="cube"><transform name="to_world">
      <matrix value="0.5 0 0 1  0 1 0 0  0 0 2 0  0 0 0 1"/></transform>
      <bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>)");
  const Mesh& m = s.meshes.at(0);
  expect_near(lo_of(m), vec3(0.5f, -1, -2));
  expect_near(hi_of(m), vec3(1.5f, 1, 2));
  EXPECT_GT(scene_detail::mesh_signed_volume(m), 0.0);
  EXPECT_NEAR(scene_detail::mesh_signed_volume(m), 8.0, 1e-4);
}

TEST(MitsubaLoader, SphereCenterRadiusAndToWorld) {
  Folder f;
  const Scene s = load(f, R"(<shape type="sphere"><point name="center" x="1" y="0" z="0"/><float name="radius" value="0.5"/>
      <transform name="to_world"><scale value="2"/><translate z="1"/></transform>
      <bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>)");
  const Mesh& m = s.meshes.at(0);
  // to_world applies after center and radius: centre (2, 0, 1), radius 1.
  for (const vec3& p : m.positions) EXPECT_NEAR(length(p - vec3(2, 0, 1)), 1.0f, 1e-5f);
  const Mesh ref = make_sphere(vec3(2, 0, 1), 1.0f);
  EXPECT_EQ(m.positions.size(), ref.positions.size());
}

TEST(MitsubaLoader, DiskFacesPlusZ) {
  Folder f;
  const Scene s = load(f, R"(<shape type="disk"><transform name="to_world"><scale value="0.5"/></transform>
      <bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>)");
  const Mesh& m = s.meshes.at(0);
  double area = scene_detail::mesh_area(m);
  EXPECT_NEAR(area, M_PI * 0.25, 0.002);
  for (size_t t = 0; t < m.triangle_count(); ++t) expect_near(normal_of(m, t), vec3(0, 0, 1));
}

TEST(MitsubaLoader, ObjFileWithToWorld) {
  Folder f;
  f.write("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const Scene s = load(f, R"(<shape type="obj"><string name="filename" value="quad.obj"/>
      <transform name="to_world"><translate x="1"/></transform><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>)");
  const Mesh& m = s.meshes.at(0);
  EXPECT_EQ(m.triangle_count(), 2u);
  expect_near(lo_of(m), vec3(1, 0, 0));
  expect_near(hi_of(m), vec3(2, 1, 0));
}

TEST(MitsubaLoader, PlyAsciiAndBinaryReadTheSameMesh) {
  Folder f;
  const std::string header_tail =
      "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string ascii = "ply\nformat ascii 1.0\ncomment a quad\n" + header_tail +
                            "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n4 0 1 2 3\n";
  std::string binary = "ply\nformat binary_little_endian 1.0\n" + header_tail;
  const float v[4][4] = {{0, 0, 0, 1}, {1, 0, 0, 1}, {1, 1, 0, 1}, {0, 1, 0, 1}};
  binary.append(reinterpret_cast<const char*>(v), sizeof v);
  binary += char(4);
  const int32_t idx[4] = {0, 1, 2, 3};
  binary.append(reinterpret_cast<const char*>(idx), sizeof idx);
  std::string big = "ply\nformat binary_big_endian 1.0\n" + header_tail;
  auto put_be = [&](const void* p) {
    const char* b = static_cast<const char*>(p);
    for (int i = 3; i >= 0; --i) big += b[i];
  };
  for (const auto& row : v)
    for (float x : row) put_be(&x);
  big += char(4);
  for (int32_t i : idx) put_be(&i);
  const Mesh a = parse_ply(ascii, "a.ply"), b = parse_ply(binary, "b.ply"), c = parse_ply(big, "c.ply");
  ASSERT_EQ(a.triangle_count(), 2u);
  EXPECT_TRUE(same_positions(a.positions, b.positions));
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_TRUE(same_positions(a.positions, c.positions));
  EXPECT_EQ(a.indices, c.indices);
  EXPECT_EQ(a.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  // Through the loader, with face normals (exact, no warning).
  f.write("quad.ply", binary);
  const Scene s = load(f, R"(<shape type="ply"><string name="filename" value="quad.ply"/><boolean name="face_normals" value="true"/>
      <bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>)");
  EXPECT_TRUE(same_positions(s.meshes.at(0).positions, a.positions));
}

TEST(MitsubaLoader, PlyRefusesTruncatedAndBadIndices) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_THROW(parse_ply(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "bad.ply"), Error);
  EXPECT_THROW(parse_ply(head + "0 0 0\n1 0 0\n", "short.ply"), Error);
  EXPECT_THROW(parse_ply("not a ply", "x.ply"), Error);
}

TEST(MitsubaLoader, AreaEmitterOnDiffuseShape) {
  Folder f;
  const Scene s = load(f, R"(<shape type="rectangle"><bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.2"/></bsdf></bsdf>
      <emitter type="area"><rgb name="radiance" value="4, 5, 6"/></emitter></shape>)");
  expect_near(s.materials.at(0).emission, vec3(4, 5, 6));
  expect_near(s.materials.at(0).albedo, vec3(0.2f));
  expect_near(normal_of(s.meshes.at(0), 0), vec3(0, 0, 1));  // emits toward +z, Mitsuba's rectangle normal
}

TEST(MitsubaLoader, PointSpotDirectionalConstantEmitters) {
  Folder f;
  const Scene s = load(f, R"(
    <emitter type="point"><transform name="to_world"><translate x="1" y="2" z="3"/></transform></emitter>
    <emitter type="spot"><transform name="to_world"><lookat origin="0, 3, 0" target="0, 0, 0" up="0, 0, 1"/></transform>
      <rgb name="intensity" value="7"/><float name="cutoff_angle" value="30"/></emitter>
    <emitter type="directional"><vector name="direction" x="0" y="-2" z="0"/><rgb name="irradiance" value="3"/></emitter>
    <emitter type="constant"><rgb name="radiance" value="0.5, 0.25, 2"/></emitter>)");
  ASSERT_EQ(s.lights.size(), 4u);
  EXPECT_EQ(s.lights[3].type, LightType::Constant);
  expect_near(s.lights[3].intensity, vec3(0.5f, 0.25f, 2.0f));
  EXPECT_EQ(s.lights[0].type, LightType::Point);
  expect_near(s.lights[0].position, vec3(1, 2, 3));
  expect_near(s.lights[0].intensity, vec3(1.0f));
  EXPECT_EQ(s.lights[1].type, LightType::Spot);
  expect_near(s.lights[1].position, vec3(0, 3, 0));
  expect_near(s.lights[1].direction, vec3(0, -1, 0));
  EXPECT_FLOAT_EQ(s.lights[1].cutoff_angle, 30.0f);
  EXPECT_FLOAT_EQ(s.lights[1].beam_width, 22.5f);  // Mitsuba's default: 3/4 of the cutoff
  EXPECT_EQ(s.lights[2].type, LightType::Directional);
  expect_near(s.lights[2].direction, vec3(0, -1, 0));
  expect_near(s.lights[2].intensity, vec3(3.0f));
}

TEST(MitsubaLoader, HomogeneousMediumBoundaryAndPhase) {
  Folder f;
  const Scene s = load(f, R"(
    <medium type="homogeneous" id="fog"><rgb name="sigma_t" value="0.5, 0.25, 1"/><rgb name="albedo" value="0.9"/>
      <float name="scale" value="2"/><phase type="hg"/></medium>
    <shape type="cube"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
    <shape type="sphere"><bsdf type="null"/><float name="radius" value="0.1"/>
      <medium type="homogeneous" name="interior"><rgb name="sigma_a" value="1"/><rgb name="sigma_s" value="3"/></medium>
      <ref name="exterior" id="fog"/></shape>)");
  ASSERT_EQ(s.media.size(), 2u);
  expect_near(s.media[0].sigma_t, vec3(1.0f, 0.5f, 2.0f));
  expect_near(s.media[0].albedo, vec3(0.9f));
  EXPECT_FLOAT_EQ(s.media[0].g, 0.8f);  // Mitsuba's hg default
  EXPECT_EQ(s.meshes[s.media[0].boundary].medium, 0);
  EXPECT_EQ(s.meshes[s.media[0].boundary].material, -1);
  expect_near(s.media[1].sigma_t, vec3(4.0f));
  expect_near(s.media[1].albedo, vec3(0.75f));
  EXPECT_FLOAT_EQ(s.media[1].g, 0.0f);
  EXPECT_TRUE(s.materials.empty());
}

// A .vol file: res^3 values with x fastest, the given channel count.
void write_vol(const std::string& path, int nx, int ny, int nz, int channels, const std::vector<float>& v) {
  std::ofstream o(path, std::ios::binary);
  o.write("VOL", 3);
  o.put(char(3));
  const int32_t h[5] = {1, nx, ny, nz, channels};
  o.write(reinterpret_cast<const char*>(h), sizeof h);
  const float box[6] = {7, 7, 7, 8, 8, 8};  // not used: Mitsuba 3 places grids by to_world
  o.write(reinterpret_cast<const char*>(box), sizeof box);
  o.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
}

TEST(MitsubaLoader, GridVolumePlacementClampAndScale) {
  Folder f;
  // 2 x 1 x 1 voxels: 1 and 3, filling [0, 2] x [0, 1] x [0, 1] (to_world scale 2, 1, 1).
  write_vol((fs::path(f.write("x", "")).parent_path() / "g.vol").string(), 2, 1, 1, 1, {1.0f, 3.0f});
  const Scene s = load(f, R"(
    <shape type="cube"><bsdf type="null"/><transform name="to_world"><scale value="0.5"/><translate value="0.5, 0.5, 0.5"/>
      <scale x="2"/></transform>
      <medium type="heterogeneous" name="interior"><float name="scale" value="4"/><rgb name="albedo" value="0.6"/>
        <volume type="gridvolume" name="sigma_t"><string name="filename" value="g.vol"/>
          <transform name="to_world"><scale x="2" y="1" z="1"/></transform></volume></medium></shape>)");
  ASSERT_EQ(s.media.size(), 1u);
  const Medium& m = s.media[0];
  ASSERT_EQ(m.kind, MediumKind::Heterogeneous);
  expect_near(m.sigma_t, vec3(4.0f));
  expect_near(m.albedo, vec3(0.6f));
  // Voxel centres at the cell centres (0.5 and 1.5 in x), trilinear between, clamped outside.
  EXPECT_NEAR(sample_density(*m.density, vec3(0.5f, 0.5f, 0.5f)), 1.0f, 1e-5f);
  EXPECT_NEAR(sample_density(*m.density, vec3(1.5f, 0.5f, 0.5f)), 3.0f, 1e-5f);
  EXPECT_NEAR(sample_density(*m.density, vec3(1.0f, 0.5f, 0.5f)), 2.0f, 1e-5f);
  EXPECT_NEAR(sample_density(*m.density, vec3(0.1f, 0.95f, 0.02f)), 1.0f, 1e-5f);
  EXPECT_NEAR(sample_density(*m.density, vec3(1.9f, 0.5f, 0.99f)), 3.0f, 1e-5f);
}

TEST(MitsubaLoader, GridVolumeRgbProportionalChannels) {
  Folder f;
  const std::string dir = fs::path(f.write("x", "")).parent_path().string();
  write_vol(dir + "/rgb.vol", 1, 1, 2, 3, {1, 0.5f, 0.25f, 2, 1, 0.5f});
  write_vol(dir + "/bad.vol", 1, 1, 2, 3, {1, 0.5f, 0.25f, 2, 2, 0.5f});
  const std::string body = R"(<shape type="cube"><bsdf type="null"/><transform name="to_world"><scale value="0.5"/><translate value="0.5, 0.5, 0.5"/></transform>
      <medium type="heterogeneous" name="interior"><volume type="gridvolume" name="sigma_t"><string name="filename" value="FILE"/></volume></medium></shape>)";
  std::string good = body;
  good.replace(good.find("FILE"), 4, "rgb.vol");
  const Scene s = load(f, good);
  expect_near(s.media.at(0).sigma_t, vec3(1.0f, 0.5f, 0.25f));
  EXPECT_NEAR(sample_density(*s.media[0].density, vec3(0.5f, 0.5f, 0.75f)), 2.0f, 1e-5f);
  std::string bad = body;
  bad.replace(bad.find("FILE"), 4, "bad.vol");
  EXPECT_NE(refusal(f, bad).find("not proportional"), std::string::npos);
}

TEST(MitsubaLoader, GridVolumeVdbThroughVrcsGridPath) {
  Folder f;
  const std::string vdb = std::string(VRC_SOURCE_DIR) + "/tests/data/grids/smoke40.vdb";
  // smoke40.vdb fills [0, 1]^3; to_world scales it by 2 and moves it, the boundary cube lies inside.
  const Scene s = load(f, R"(<shape type="cube"><bsdf type="null"/><transform name="to_world"><scale value="0.9"/><translate value="1, 1, 1"/></transform>
      <medium type="heterogeneous" name="interior"><float name="scale" value="3"/>
        <volume type="gridvolume" name="sigma_t"><string name="filename" value=")" + vdb + R"("/>
          <transform name="to_world"><scale value="2"/></transform></volume></medium></shape>)");
  ASSERT_EQ(s.media.size(), 1u);
  GridPlacement place;
  place.to_world = Transform::scaling(dvec3(2.0));
  const auto grid = load_density_grid(vdb, "", place);
  for (const vec3& p : {vec3(1.0f, 1.0f, 1.0f), vec3(0.7f, 1.2f, 0.9f), vec3(1.5f, 0.6f, 1.3f)})
    EXPECT_FLOAT_EQ(sample_density(*s.media[0].density, p), sample_density(*grid, p));
  expect_near(s.media[0].sigma_t, vec3(3.0f));
}

TEST(MitsubaLoader, VolReaderRefusesMalformedFiles) {
  Folder f;
  const std::string dir = fs::path(f.write("x", "")).parent_path().string();
  write_vol(dir + "/short.vol", 2, 2, 2, 1, {1, 2, 3});
  EXPECT_THROW(load_mitsuba_vol(dir + "/short.vol"), Error);
  write_vol(dir + "/neg.vol", 1, 1, 1, 1, {-1});
  EXPECT_THROW(load_mitsuba_vol(dir + "/neg.vol"), Error);
  EXPECT_THROW(load_mitsuba_vol(f.write("text.vol", "hello")), Error);
}

TEST(MitsubaLoader, IntegratorVolpathAccepted) {
  Folder f;
  const Scene s = load(f, R"(<integrator type="volpath"><integer name="max_depth" value="-1"/><integer name="rr_depth" value="5"/></integrator>)");
  EXPECT_TRUE(s.meshes.empty());
  const Scene t = load(f, R"(<integrator type="volpathmis"/>)");
  EXPECT_TRUE(t.lights.empty());
}

// ---- refusals: element and line --------------------------------------------------------------

struct RefusalCase {
  const char* what;
  std::string body;
  std::string element;  // the element named in the message, found in the body for its line
};

TEST(MitsubaLoader, RefusalsNameTheElementAndLine) {
  Folder f;
  const std::vector<RefusalCase> cases = {
      {"envmap", "\n<emitter type=\"envmap\"><string name=\"filename\" value=\"sky.exr\"/></emitter>", "<emitter type=\"envmap\">"},
      {"second constant", "<emitter type=\"constant\"></emitter>\n\n<emitter type=\"constant\"/>", "<emitter type=\"constant\"/>"},
      {"conductor", "\n<shape type=\"cube\">\n<bsdf type=\"roughconductor\"/></shape>", "<bsdf type=\"roughconductor\">"},
      {"texture", "\n<shape type=\"cube\"><bsdf type=\"diffuse\">\n<texture type=\"bitmap\" name=\"reflectance\"/></bsdf></shape>",
       "<texture type=\"bitmap\">"},
      {"spectral", "\n<shape type=\"cube\"><bsdf type=\"twosided\"><bsdf type=\"diffuse\">\n<spectrum name=\"reflectance\" value=\"400:0.1, 700:0.9\"/></bsdf></bsdf></shape>",
       "<spectrum"},
      {"unknown parameter", "\n<emitter type=\"point\">\n<float name=\"power\" value=\"3\"/></emitter>", "<float name=\"power\""},
      {"null emitter", "\n<shape type=\"rectangle\"><bsdf type=\"null\"/>\n<emitter type=\"area\"/></shape>", "<emitter type=\"area\">"},
      {"diffuse boundary", "\n<shape type=\"cube\"><medium type=\"homogeneous\" name=\"interior\"/></shape>", "<shape type=\"cube\">"},
      {"shape type", "\n<shape type=\"cylinder\"/>", "<shape type=\"cylinder\">"},
      {"phase", "\n<shape type=\"cube\"><bsdf type=\"null\"/><medium type=\"homogeneous\" name=\"interior\">\n<phase type=\"rayleigh\"/></medium></shape>",
       "<phase type=\"rayleigh\">"},
      {"medium type", "\n<medium type=\"fancy\" id=\"m\"/>", "<medium type=\"fancy\">"},
      {"hide emitters", "\n<integrator type=\"volpath\"><boolean name=\"hide_emitters\" value=\"true\"/></integrator>",
       "<integrator type=\"volpath\">"},
      {"integrator", "\n<integrator type=\"path\"/>", "<integrator type=\"path\">"},
      {"undefined $", "\n<emitter type=\"point\"><rgb name=\"intensity\" value=\"$nope\"/></emitter>", "<rgb name=\"intensity\""},
      {"albedo grid", "\n<shape type=\"cube\"><bsdf type=\"null\"/><medium type=\"heterogeneous\" name=\"interior\"><float name=\"sigma_t\" value=\"1\"/>\n<volume type=\"gridvolume\" name=\"albedo\"/></medium></shape>",
       "<volume type=\"gridvolume\" name=\"albedo\""},
  };
  for (const RefusalCase& c : cases) {
    const std::string msg = refusal(f, c.body);
    const std::string line = "line " + std::to_string(line_of(c.body, c.element));
    EXPECT_NE(msg.find(line), std::string::npos) << c.what << ": '" << msg << "' lacks " << line;
    const std::string tag = c.element.substr(0, c.element.find(' '));
    EXPECT_NE(msg.find(tag), std::string::npos) << c.what << ": '" << msg << "' does not name " << tag;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << c.what << ": more than one line";
  }
}

TEST(MitsubaLoader, RefusalLeavesTheSceneUnchanged) {
  Folder f;
  Scene s;
  load_scene_file(s, f.write("a.xml", scene_xml("<emitter type=\"point\"/>")), 0);
  EXPECT_THROW(load_scene_file(s, f.write("b.xml", scene_xml("<emitter type=\"point\"/><emitter type=\"envmap\"/>")), 0), Error);
  EXPECT_EQ(s.lights.size(), 1u);
}

TEST(MitsubaLoader, GridBoundaryOutsideTheGridIsRefused) {
  Folder f;
  write_vol((fs::path(f.write("x", "")).parent_path() / "g.vol").string(), 1, 1, 1, 1, {1.0f});
  const std::string msg = refusal(f, R"(<shape type="cube"><bsdf type="null"/>
      <medium type="heterogeneous" name="interior"><volume type="gridvolume" name="sigma_t"><string name="filename" value="g.vol"/></volume></medium></shape>)");
  EXPECT_NE(msg.find("outside its grid's box"), std::string::npos) << msg;
}

TEST(MitsubaLoader, MalformedXmlNamesTheLine) {
  Folder f;
  Scene s;
  try {
    load_scene_file(s, f.write("m.xml", "<scene>\n<shape type=\"cube\">\n</scene>"), 0);
    ADD_FAILURE() << "loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_PARSE);
    // tinyxml2 names the line of the element left open.
    EXPECT_NE(std::string(e.what()).find("line 2: malformed XML"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vrc
