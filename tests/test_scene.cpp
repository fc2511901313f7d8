// Scene description: JSON loader (strictness, value checks, transactional failure), shape helpers
// (winding, areas, closedness), the OBJ reader and Scene::validate().
#include <gtest/gtest.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>
#include "core/error.h"
#include "scene/checks.h"
#include "scene/scene.h"
#include "temp_dir.h"

namespace fs = std::filesystem;
using namespace vrc;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Exact, complete text form of a scene (hex floats), to compare scenes bit for bit.
std::string dump(const Scene& s) {
  std::ostringstream o;
  o << std::hexfloat;
  auto v = [&o](const vec3& a) { o << '(' << a.x << ',' << a.y << ',' << a.z << ')'; };
  const Camera& c = s.camera;
  o << "camera ";
  v(c.origin), v(c.target), v(c.up);
  o << c.fov_degrees << ' ' << c.width << 'x' << c.height << '\n';
  for (const Material& m : s.materials) {
    o << "material ";
    v(m.albedo), v(m.emission);
    o << '\n';
  }
  for (const Mesh& m : s.meshes) {
    o << "mesh '" << m.name << "' material " << m.material << " medium " << m.medium << " positions";
    for (const vec3& p : m.positions) v(p);
    o << " indices";
    for (uint32_t i : m.indices) o << ' ' << i;
    o << '\n';
  }
  for (const Medium& m : s.media) {
    o << "medium '" << m.name << "' " << static_cast<int>(m.kind) << ' ';
    v(m.sigma_t), v(m.albedo);
    o << ' ' << m.g << ' ' << m.boundary << '\n';
  }
  for (const Light& l : s.lights) {
    o << "light " << static_cast<int>(l.type) << ' ';
    v(l.position), v(l.direction), v(l.intensity);
    o << ' ' << l.cutoff_angle << ' ' << l.beam_width << '\n';
  }
  return o.str();
}

// A scene with something of every kind in it, so "unchanged" is a meaningful check.
const char* const kBaseScene = R"({
  "camera": {"origin": [0, 1, 6], "target": [0, 1, 0], "fov": 50, "width": 32, "height": 24},
  "shapes": [{"type": "box", "min": [-3, -1, -3], "max": [3, 0, 3], "albedo": [0.2, 0.4, 0.6]}],
  "media": [{"name": "haze", "sigma_t": 0.1, "shape": {"type": "sphere", "center": [0, 1, 0], "radius": 1, "segments": 8}}],
  "lights": [{"type": "point", "position": [0, 3, 0], "intensity": 2}]
})";

Scene base_scene() {
  Scene s;
  load_scene_json(s, kBaseScene, "");
  return s;
}

bool one_line(const std::string& m) { return m.find('\n') == std::string::npos && m.find('\r') == std::string::npos; }

// Runs f, which must throw vrc::Error with `code`; checks the message is one line and contains
// every needle. Returns the message.
std::string expect_error(const std::function<void()>& f, VRCError code, const std::vector<std::string>& needles) {
  try {
    f();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code, code) << msg;
    EXPECT_TRUE(one_line(msg)) << msg;
    for (const std::string& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
    return msg;
  }
  ADD_FAILURE() << "no vrc::Error thrown";
  return "";
}

// Loading `json` into the base scene fails with `code` and a message naming the culprit, and the
// scene is left exactly as it was.
std::string expect_load_error(const std::string& json, VRCError code, const std::vector<std::string>& needles,
                              const std::string& base_dir = "") {
  Scene s = base_scene();
  const std::string before = dump(s);
  const std::string msg = expect_error([&] { load_scene_json(s, json, base_dir); }, code, needles);
  EXPECT_EQ(dump(s), before) << "scene changed by a failed load: " << msg;
  return msg;
}

// Validating a scene that `mutate` broke fails with the message naming the culprit.
std::string expect_invalid(const std::function<void(Scene&)>& mutate, const std::vector<std::string>& needles) {
  Scene s = base_scene();
  s.validate();
  mutate(s);
  return expect_error([&] { s.validate(); }, VRC_ERROR_INVALID_ARGUMENT, needles);
}

vec3 tri_normal(const Mesh& m, size_t t) {
  const vec3 p0 = m.positions[m.indices[3 * t]], p1 = m.positions[m.indices[3 * t + 1]],
             p2 = m.positions[m.indices[3 * t + 2]];
  return cross(p1 - p0, p2 - p0);
}
vec3 tri_centroid(const Mesh& m, size_t t) {
  return (m.positions[m.indices[3 * t]] + m.positions[m.indices[3 * t + 1]] + m.positions[m.indices[3 * t + 2]]) /
         3.0f;
}

// Every triangle's normal points away from `center`.
void expect_outward(const Mesh& m, const vec3& center) {
  for (size_t t = 0; t < m.triangle_count(); ++t)
    EXPECT_GT(dot(tri_normal(m, t), tri_centroid(m, t) - center), 0.0f) << "triangle " << t;
}

using test::TempDir;

// A unit quad in z = 0 facing +z, written with negative (relative) indices and v/vt/vn forms.
const char* const kQuadObj =
    "# unit quad\n"
    "mtllib quad.mtl\n"
    "o quad\n"
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 1 1 0\n"
    "v 0 1 0\n"
    "vt 0 0\n"
    "vn 0 0 1\n"
    "usemtl white\n"
    "s off\n"
    "f -4/1/1 -3//1 -2/1 -1\n";

// A unit cube as an OBJ: 8 vertices, 6 quads counter-clockwise seen from outside.
const char* const kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
    "f 1 5 7 3\nf 2 4 8 6\nf 1 2 6 5\nf 3 7 8 4\nf 1 3 4 2\nf 5 6 8 7\n";

}  // namespace

// ================================ malformed input: VRC_ERROR_PARSE ================================

TEST(SceneJson, MalformedJsonReportsLineAndColumn) {
  const std::string msg = expect_load_error("{\n  \"camera\": {\n    \"fov\": 40,,\n  }\n}", VRC_ERROR_PARSE,
                                            {"malformed scene JSON", "line 3", "column"});
  EXPECT_NE(msg.find("byte"), std::string::npos) << msg;
}

TEST(SceneJson, TruncatedAndEmptyJson) {
  expect_load_error(R"({"shapes": [)", VRC_ERROR_PARSE, {"malformed scene JSON", "line 1"});
  expect_load_error("", VRC_ERROR_PARSE, {"malformed scene JSON"});
  expect_load_error(R"({"lights": []} trailing)", VRC_ERROR_PARSE, {"malformed scene JSON"});
}

TEST(SceneJson, TopLevelMustBeAnObject) {
  expect_load_error("[1, 2, 3]", VRC_ERROR_PARSE, {"scene", "expected an object", "array"});
}

TEST(SceneJson, UnknownTopLevelKey) {
  const std::string msg = expect_load_error(R"({"camera": {"fov": 30}, "foo": 1})", VRC_ERROR_PARSE,
                                            {"unknown key 'foo' at top level"});
  EXPECT_NE(msg.find("camera, shapes, media, lights"), std::string::npos) << msg;
}

TEST(SceneJson, UnknownNestedKeys) {
  expect_load_error(R"({"lights": [
      {"type": "point", "position": [0, 1, 0]},
      {"type": "point", "position": [0, 2, 0]},
      {"type": "point", "position": [0, 3, 0], "foo": true}]})",
                    VRC_ERROR_PARSE, {"unknown key 'foo' in lights[2]"});
  expect_load_error(R"({"camera": {"fov": 30, "aperture": 2}})", VRC_ERROR_PARSE, {"unknown key 'aperture' in camera"});
  expect_load_error(R"({"shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "min": [0, 0, 0]}]})",
                    VRC_ERROR_PARSE, {"unknown key 'min' in shapes[0]", "sphere"});
  // A medium's shape takes no material keys.
  expect_load_error(R"({"media": [{"shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "albedo": 0.5}}]})",
                    VRC_ERROR_PARSE, {"unknown key 'albedo' in media[0].shape"});
  // Keys of one light type are unknown for another.
  expect_load_error(R"({"lights": [{"type": "point", "position": [0, 1, 0], "cutoff_angle": 30}]})", VRC_ERROR_PARSE,
                    {"unknown key 'cutoff_angle' in lights[0]"});
}

TEST(SceneJson, DuplicateKeys) {
  expect_load_error(R"({"camera": {"fov": 30, "fov": 40}})", VRC_ERROR_PARSE, {"duplicate key 'fov' in camera"});
  expect_load_error(R"({"lights": [{"type": "point", "position": [0, 1, 0]},
                                   {"type": "point", "position": [0, 1, 0], "intensity": 1, "intensity": 2}]})",
                    VRC_ERROR_PARSE, {"duplicate key 'intensity' in lights[1]"});
  expect_load_error(R"({"lights": [], "lights": []})", VRC_ERROR_PARSE, {"duplicate key 'lights' at top level"});
}

TEST(SceneJson, WrongTypesNameTheKeyPath) {
  expect_load_error(R"({"camera": {"fov": "wide"}})", VRC_ERROR_PARSE, {"camera.fov", "expected a number", "string"});
  expect_load_error(R"({"camera": {"width": 12.5}})", VRC_ERROR_PARSE, {"camera.width", "integer"});
  expect_load_error(R"({"shapes": [{"type": "box", "min": [0, 0], "max": [1, 1, 1]}]})", VRC_ERROR_PARSE,
                    {"shapes[0].min", "array of 3 numbers", "array of 2"});
  expect_load_error(R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "albedo": "red"}]})",
                    VRC_ERROR_PARSE, {"shapes[0].albedo", "a number or an array of 3 numbers"});
  expect_load_error(R"({"media": [{"g": null, "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
                    VRC_ERROR_PARSE, {"media[0].g", "null"});
  expect_load_error(R"({"lights": {"type": "point"}})", VRC_ERROR_PARSE, {"lights", "expected an array"});
  expect_load_error(R"({"shapes": [3]})", VRC_ERROR_PARSE, {"shapes[0]", "expected an object"});
  expect_load_error(R"({"lights": [{"type": "point", "position": [0, true, 0]}]})", VRC_ERROR_PARSE,
                    {"lights[0].position[1]", "expected a number", "boolean"});
  expect_load_error(R"({"shapes": [{"type": "obj", "file": "x.obj", "scale": "big"}]})", VRC_ERROR_PARSE,
                    {"shapes[0].scale", "a number or an array of 3 numbers"});
}

TEST(SceneJson, UnknownTypesAndMissingKeys) {
  expect_load_error(R"({"shapes": [{"type": "cylinder"}]})", VRC_ERROR_PARSE, {"shapes[0].type", "'cylinder'"});
  expect_load_error(R"({"shapes": [{"center": [0, 0, 0]}]})", VRC_ERROR_PARSE, {"missing key 'type' in shapes[0]"});
  expect_load_error(R"({"shapes": [{"type": "sphere", "center": [0, 0, 0]}]})", VRC_ERROR_PARSE,
                    {"missing key 'radius' in shapes[0]"});
  expect_load_error(R"({"lights": [{"type": "laser", "position": [0, 0, 0]}]})", VRC_ERROR_PARSE,
                    {"lights[0].type", "'laser'"});
  expect_load_error(R"({"media": [{"type": "grid", "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
                    VRC_ERROR_PARSE, {"media[0].type", "'grid'"});
  expect_load_error(R"({"media": [{"name": "fog"}]})", VRC_ERROR_PARSE, {"missing key 'shape' in media[0]"});
  expect_load_error(R"({"lights": [{"type": "spot", "position": [0, 1, 0]}]})", VRC_ERROR_PARSE,
                    {"missing key 'direction'", "lights[0]"});
  expect_load_error(R"({"lights": [{"type": "cosine", "position": [0, 1, 0], "direction": [0, -1, 0],
                                    "target": [0, 0, 0]}]})",
                    VRC_ERROR_PARSE, {"'direction' and 'target'", "lights[0]"});
}

// 1e400 does not fit a double: nlohmann reports a number overflow, which becomes a located parse error.
TEST(SceneJson, NumberOverflowIsALocatedParseError) {
  expect_load_error("{\"media\": [{\"sigma_t\": 1e400,\n \"shape\": {\"type\": \"box\", \"min\": [0, 0, 0], \"max\": [1, 1, 1]}}]}",
                    VRC_ERROR_PARSE, {"1e400", "line 1", "column"});
}

// =============================== bad values: VRC_ERROR_INVALID_ARGUMENT ===============================

TEST(SceneJson, NegativeSigmaT) {
  const std::string msg = expect_load_error(
      R"({"media": [{"name": "fog", "sigma_t": [1, -0.5, 1], "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
      VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'fog'", "sigma_t = [1, -0.5, 1]", ">= 0"});
  EXPECT_EQ(msg, "media[0] 'fog': sigma_t = [1, -0.5, 1] must be finite and >= 0");
}

// JSON has no NaN or Inf literal; 1e39 is a finite double that overflows float to +inf.
TEST(SceneJson, InfiniteCoefficient) {
  expect_load_error(R"({"media": [{"name": "fog", "sigma_t": 1e39, "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'fog'", "sigma_t = inf", "finite"});
  expect_load_error(R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "emission": [1, 1e39, 1]}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"shapes[0]", "emission = [1, inf, 1]"});
}

TEST(SceneValidate, NaNCoefficient) {
  expect_invalid([](Scene& s) { s.media[0].sigma_t.y = std::numeric_limits<float>::quiet_NaN(); },
                 {"media[0] 'haze'", "sigma_t", "nan"});
  expect_invalid([](Scene& s) { s.media[0].g = std::numeric_limits<float>::quiet_NaN(); }, {"media[0] 'haze'", "g = nan"});
  expect_invalid([](Scene& s) { s.materials[0].albedo.z = std::numeric_limits<float>::quiet_NaN(); },
                 {"materials[0]", "albedo"});
  expect_invalid([](Scene& s) { s.lights[0].intensity.x = std::numeric_limits<float>::quiet_NaN(); },
                 {"lights[0]", "intensity"});
}

TEST(SceneJson, AsymmetryOutOfRange) {
  const char* fmt = R"({"media": [{"name": "fog", "g": %s, "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})";
  char json[256];
  std::snprintf(json, sizeof json, fmt, "1");
  EXPECT_EQ(expect_load_error(json, VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'fog'"}),
            "media[0] 'fog': g = 1 must satisfy |g| < 1");
  std::snprintf(json, sizeof json, fmt, "-1.5");
  expect_load_error(json, VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'fog'", "g = -1.5", "|g| < 1"});
  // 0.99999999 rounds to 1 in single precision, which is what the renderer would use.
  std::snprintf(json, sizeof json, fmt, "0.99999999");
  expect_load_error(json, VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'fog'", "g = 1"});
  expect_invalid([](Scene& s) { s.media[0].g = -1.0f; }, {"media[0] 'haze'", "g = -1", "|g| < 1"});
}

TEST(SceneJson, AlbedoOutOfRange) {
  expect_load_error(R"({"shapes": [{"type": "box", "name": "crate", "min": [0, 0, 0], "max": [1, 1, 1], "albedo": 1.2}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"shapes[0] 'crate'", "albedo = 1.2", "[0, 1]"});
  expect_load_error(R"({"media": [{"albedo": [0.5, -0.1, 0.5], "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"media[0]", "albedo = [0.5, -0.1, 0.5]"});
}

TEST(SceneJson, ZeroAreaRectangleLight) {
  // u parallel to v: no area. The first shape is valid and must be rolled back too.
  expect_load_error(R"({"shapes": [
      {"type": "rectangle", "center": [0, 0, 0], "u": [1, 0, 0], "v": [0, 0, 1]},
      {"type": "rectangle", "name": "lamp", "center": [0, 2, 0], "u": [1, 0, 0], "v": [2, 0, 0], "emission": 10}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"shapes[1] 'lamp'", "zero-area"});
  // The same for a rectangle that emits nothing: a zero-area rectangle is always a mistake.
  expect_load_error(R"({"shapes": [{"type": "rectangle", "center": [0, 0, 0], "u": [0, 0, 0], "v": [0, 0, 1]}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"shapes[0]", "zero-area"});
}

TEST(SceneValidate, ZeroAreaAreaLight) {
  Scene s = base_scene();
  Mesh lamp = make_rectangle(vec3(0, 2, 0), vec3(0.5f, 0, 0), vec3(0, 0, -0.5f));
  lamp.name = "lamp";
  lamp.positions.push_back(vec3(3, 3, 3));
  lamp.indices.insert(lamp.indices.end(), {4, 4, 0});  // degenerate third triangle
  lamp.material = static_cast<int>(s.materials.size());
  s.materials.push_back(Material{vec3(0.5f), vec3(4.0f)});
  s.meshes.push_back(lamp);
  const std::string msg = expect_error([&] { s.validate(); }, VRC_ERROR_INVALID_ARGUMENT,
                                       {"'lamp'", "zero-area area light", "triangle 2"});
  // Not emissive: a degenerate triangle is harmless.
  s.materials.back().emission = vec3(0.0f);
  EXPECT_NO_THROW(s.validate());
}

TEST(SceneJson, ShapeGeometryValues) {
  expect_load_error(R"({"shapes": [{"type": "sphere", "name": "ball", "center": [0, 0, 0], "radius": 0}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"shapes[0] 'ball'", "radius = 0", "> 0"});
  expect_load_error(R"({"shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": -2}]})", VRC_ERROR_INVALID_ARGUMENT,
                    {"shapes[0]", "radius = -2"});
  expect_load_error(R"({"shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "segments": 2}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"shapes[0]", "segments = 2"});
  expect_load_error(R"({"shapes": [{"type": "box", "min": [0, 0, 0], "max": [1, 0, 1]}]})", VRC_ERROR_INVALID_ARGUMENT,
                    {"shapes[0]", "min = [0, 0, 0]", "max = [1, 0, 1]"});
  expect_load_error(R"({"media": [{"name": "sheet", "shape": {"type": "rectangle", "center": [0, 0, 0], "u": [1, 0, 0], "v": [0, 1, 0]}}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'sheet'", "rectangle", "closed"});
}

TEST(SceneJson, CameraValues) {
  expect_load_error(R"({"camera": {"fov": 180}})", VRC_ERROR_INVALID_ARGUMENT, {"camera", "fov = 180", "(0, 180)"});
  expect_load_error(R"({"camera": {"fov": 0}})", VRC_ERROR_INVALID_ARGUMENT, {"camera", "fov = 0"});
  expect_load_error(R"({"camera": {"width": 20000}})", VRC_ERROR_INVALID_ARGUMENT, {"camera", "width = 20000", "16384"});
  expect_load_error(R"({"camera": {"origin": [1, 2, 3], "target": [1, 2, 3]}})", VRC_ERROR_INVALID_ARGUMENT,
                    {"camera", "origin and target"});
  expect_load_error(R"({"camera": {"origin": [0, 5, 0], "target": [0, 0, 0], "up": [0, 2, 0]}})",
                    VRC_ERROR_INVALID_ARGUMENT, {"camera", "up = [0, 2, 0]", "parallel"});
}

TEST(SceneJson, ZeroResolution) {
  expect_load_error(R"({"camera": {"width": 0}})", VRC_ERROR_INVALID_ARGUMENT, {"camera", "width = 0", "[1, 16384]"});
  expect_load_error(R"({"camera": {"height": -4}})", VRC_ERROR_INVALID_ARGUMENT, {"camera", "height = -4"});
  // Range-checked before conversion to int: no wrap-around.
  expect_load_error(R"({"camera": {"width": 4294967297}})", VRC_ERROR_INVALID_ARGUMENT, {"camera", "width = 4294967297"});
}

TEST(SceneValidate, ZeroResolution) {
  expect_invalid([](Scene& s) { s.camera.height = 0; }, {"camera", "height = 0"});
  expect_invalid([](Scene& s) { s.camera.width = 0; }, {"camera", "width = 0"});
}

TEST(SceneJson, LightValues) {
  expect_load_error(R"({"lights": [{"type": "point", "position": [0, 1, 0], "intensity": [1, -1, 1]}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[0]", "intensity = [1, -1, 1]", ">= 0"});
  expect_load_error(R"({"lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": -3}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[0]", "irradiance = -3"});
  expect_load_error(R"({"lights": [{"type": "directional", "direction": [0, 0, 0]}]})", VRC_ERROR_INVALID_ARGUMENT,
                    {"lights[0]", "direction = [0, 0, 0]", "non-zero"});
  expect_load_error(R"({"lights": [{"type": "cosine", "position": [1, 2, 3], "target": [1, 2, 3]}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[0]", "target", "position"});
  expect_load_error(R"({"lights": [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "cutoff_angle": 95}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[0]", "cutoff_angle = 95", "(0, 90]"});
  expect_load_error(R"({"lights": [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "cutoff_angle": 0}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[0]", "cutoff_angle = 0"});
  expect_load_error(R"({"lights": [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "cutoff_angle": 30,
                                    "beam_width": 31}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[0]", "beam_width = 31", "cutoff_angle = 30"});
}

TEST(SceneJson, MissingObjFile) {
  TempDir dir;
  const std::string msg = expect_load_error(R"({"shapes": [{"type": "obj", "name": "bunny", "file": "meshes/bunny.obj"}]})",
                                            VRC_ERROR_IO, {"shapes[0] 'bunny'", "bunny.obj", "cannot open"},
                                            dir.path().string());
  EXPECT_NE(msg.find(dir.path().string()), std::string::npos) << "the path is resolved against base_dir: " << msg;
  expect_error([] { load_obj("/nonexistent/vrc/none.obj"); }, VRC_ERROR_IO, {"/nonexistent/vrc/none.obj"});
}

TEST(SceneJson, MissingSceneFile) {
  Scene s = base_scene();
  const std::string before = dump(s);
  expect_error([&] { load_scene_file(s, "/nonexistent/vrc/scene.json"); }, VRC_ERROR_IO, {"/nonexistent/vrc/scene.json"});
  EXPECT_EQ(dump(s), before);
}

TEST(SceneJson, ObjMediumBoundaryMustBeClosedAndOutward) {
  TempDir dir;
  dir.write("quad.obj", kQuadObj);
  dir.write("cube.obj", kCubeObj);
  expect_load_error(R"({"media": [{"name": "slab", "shape": {"type": "obj", "file": "quad.obj"}}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'slab' shape", "closed"}, dir.path().string());
  // The cube reversed (every face listed clockwise) is closed but inside-out.
  std::string reversed;
  std::istringstream in(kCubeObj);
  for (std::string line; std::getline(in, line);) {
    if (line[0] == 'f') {
      std::istringstream f(line.substr(2));
      std::vector<std::string> ids{std::istream_iterator<std::string>(f), {}};
      line = "f " + ids[3] + " " + ids[2] + " " + ids[1] + " " + ids[0];
    }
    reversed += line + "\n";
  }
  dir.write("inverted.obj", reversed);
  expect_load_error(R"({"media": [{"name": "inv", "shape": {"type": "obj", "file": "inverted.obj"}}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'inv' shape", "inward"}, dir.path().string());
}

TEST(SceneJson, FailedLoadAfterValidItemsLeavesSceneUnchanged) {
  // The camera, the first shape, the medium and the first light are all valid; the last light is not.
  expect_load_error(R"({
      "camera": {"origin": [9, 9, 9], "width": 100},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}],
      "media": [{"shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}],
      "lights": [{"type": "point", "position": [0, 1, 0]},
                 {"type": "point", "position": [0, 1, 0], "intensity": -1}]})",
                    VRC_ERROR_INVALID_ARGUMENT, {"lights[1]", "intensity = -1"});
}

TEST(SceneJson, NamesWithControlCharactersStayOneLine) {
  expect_load_error(
      R"({"media": [{"name": "bad\nname", "g": 2, "shape": {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1]}}]})",
      VRC_ERROR_INVALID_ARGUMENT, {"media[0] 'bad\\nname'", "g = 2"});
}

// ======================================= Scene::validate =======================================

TEST(SceneValidate, BaseSceneIsValid) { EXPECT_NO_THROW(base_scene().validate()); }

TEST(SceneValidate, MeshStructure) {
  expect_invalid([](Scene& s) { s.meshes[0].indices.push_back(0); }, {"meshes[0]", "multiple of 3"});
  expect_invalid([](Scene& s) { s.meshes[0].indices.clear(); }, {"meshes[0]", "no triangles"});
  expect_invalid([](Scene& s) { s.meshes[0].indices[4] = 99; }, {"meshes[0]", "triangle 1", "vertex 99", "8 vertices"});
  expect_invalid([](Scene& s) { s.meshes[0].positions[3].y = std::numeric_limits<float>::infinity(); },
                 {"meshes[0]", "vertex 3", "not finite"});
  expect_invalid([](Scene& s) { s.meshes[0].material = 5; }, {"meshes[0]", "material index 5", "1 materials"});
  expect_invalid([](Scene& s) { s.meshes[0].material = -1; }, {"meshes[0]", "material index -1"});
}

TEST(SceneValidate, MediumReferences) {
  // The base scene: meshes[1] is the boundary of media[0] 'haze'.
  expect_invalid([](Scene& s) { s.media[0].boundary = 0; }, {"meshes[1] 'haze'", "media[0]", "boundary is meshes[0]"});
  expect_invalid([](Scene& s) { s.media[0].boundary = 7; }, {"meshes[1] 'haze'"});
  expect_invalid([](Scene& s) { s.meshes[1].medium = 3; }, {"meshes[1] 'haze'", "medium index 3"});
  expect_invalid([](Scene& s) { s.meshes[1].material = 0; }, {"meshes[1] 'haze'", "material -1"});
  expect_invalid(
      [](Scene& s) {
        s.meshes[1].medium = -1;  // now a surface: material -1 is invalid
        s.meshes[1].material = 0;
      },
      {"media[0] 'haze'", "does not point back"});
  {
    // Removing a triangle opens the surface; the message names an edge of the removed triangle.
    Scene s = base_scene();
    std::vector<uint32_t>& idx = s.meshes[1].indices;
    const uint32_t removed[3] = {idx[idx.size() - 3], idx[idx.size() - 2], idx[idx.size() - 1]};
    idx.resize(idx.size() - 3);
    const std::string msg = expect_error([&] { s.validate(); }, VRC_ERROR_INVALID_ARGUMENT, {"meshes[1] 'haze'", "closed"});
    int named = 0;
    for (uint32_t v : removed) named += msg.find("vertex " + std::to_string(v) + " [") != std::string::npos;
    EXPECT_EQ(named, 2) << msg;
  }
  expect_invalid(
      [](Scene& s) {
        auto& idx = s.meshes[1].indices;
        for (size_t t = 0; t < idx.size(); t += 3) std::swap(idx[t + 1], idx[t + 2]);
      },
      {"meshes[1] 'haze'", "inward"});
}

TEST(SceneValidate, Camera) {
  expect_invalid([](Scene& s) { s.camera.target = s.camera.origin; }, {"camera", "origin and target"});
  expect_invalid([](Scene& s) { s.camera.up = s.camera.target - s.camera.origin; }, {"camera", "parallel"});
  expect_invalid([](Scene& s) { s.camera.up = vec3(0.0f); }, {"camera", "up = [0, 0, 0]", "non-zero"});
  expect_invalid([](Scene& s) { s.camera.fov_degrees = -5; }, {"camera", "fov = -5"});
  expect_invalid([](Scene& s) { s.camera.origin.x = std::numeric_limits<float>::quiet_NaN(); }, {"camera", "origin"});
}

TEST(SceneValidate, Lights) {
  expect_invalid([](Scene& s) { s.lights[0].intensity = vec3(-1.0f); }, {"lights[0]", "intensity = -1"});
  expect_invalid([](Scene& s) { s.lights[0].position.z = std::numeric_limits<float>::infinity(); }, {"lights[0]", "position"});
  expect_invalid(
      [](Scene& s) {
        s.lights[0].type = LightType::Spot;
        s.lights[0].cutoff_angle = 30;
        s.lights[0].beam_width = 40;
      },
      {"lights[0]", "beam_width = 40"});
  expect_invalid(
      [](Scene& s) {
        s.lights[0].type = LightType::Cosine;
        s.lights[0].direction = vec3(0.0f);
      },
      {"lights[0]", "direction"});
  Scene s = base_scene();
  s.lights[0].intensity = vec3(0.0f);  // a light that is off is allowed
  EXPECT_NO_THROW(s.validate());
}

// ========================================= shape helpers =========================================

TEST(Shapes, RectangleFacesAlongCrossUV) {
  const vec3 c(1, 2, 3), u(2, 0, 0), v(0, 0, -0.5f);
  const Mesh m = make_rectangle(c, u, v);
  ASSERT_EQ(m.triangle_count(), 2u);
  ASSERT_EQ(m.positions.size(), 4u);
  const vec3 front = normalize(cross(u, v));
  for (size_t t = 0; t < 2; ++t) EXPECT_NEAR(dot(normalize(tri_normal(m, t)), front), 1.0f, 1e-6f);
  EXPECT_DOUBLE_EQ(scene_detail::mesh_area(m), 4.0 * 2.0 * 0.5);
  for (const vec3& p : m.positions) {
    EXPECT_FLOAT_EQ(std::fabs(p.x - c.x), 2.0f);
    EXPECT_FLOAT_EQ(p.y, c.y);
    EXPECT_FLOAT_EQ(std::fabs(p.z - c.z), 0.5f);
  }
  expect_error([] { make_rectangle(vec3(0.0f), vec3(1, 0, 0), vec3(3, 0, 0)); }, VRC_ERROR_INVALID_ARGUMENT,
               {"make_rectangle", "zero area"});
}

TEST(Shapes, BoxIsClosedOutwardWithExactArea) {
  const vec3 lo(-1, 0, 2), hi(2, 0.5f, 4);
  const Mesh m = make_box(lo, hi);
  ASSERT_EQ(m.triangle_count(), 12u);
  const vec3 center = (lo + hi) * 0.5f;
  expect_outward(m, center);
  const double a = 3, b = 0.5, c = 2;
  EXPECT_DOUBLE_EQ(scene_detail::mesh_area(m), 2 * (a * b + b * c + c * a));
  EXPECT_TRUE(scene_detail::mesh_is_closed(m));
  EXPECT_NEAR(scene_detail::mesh_signed_volume(m), a * b * c, 1e-9);
  // Each face normal is axis-aligned.
  for (size_t t = 0; t < 12; ++t) {
    const vec3 n = normalize(tri_normal(m, t));
    EXPECT_FLOAT_EQ(std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z), 1.0f);
  }
  expect_error([] { make_box(vec3(0.0f), vec3(1, 1, 0)); }, VRC_ERROR_INVALID_ARGUMENT, {"make_box"});
}

TEST(Shapes, SphereIsClosedOutwardWithoutDegenerateTriangles) {
  const vec3 center(0.5f, -1, 2);
  const float r = 1.5f;
  const Mesh m = make_sphere(center, r, 48);
  EXPECT_EQ(m.triangle_count(), 2u * 48u * 23u);  // two polar fans + 22 bands of quads
  expect_outward(m, center);
  for (size_t t = 0; t < m.triangle_count(); ++t) EXPECT_GT(scene_detail::triangle_area(m, t), 1e-6) << "triangle " << t;
  for (const vec3& p : m.positions) EXPECT_NEAR(length(p - center), r, 1e-5f);
  const double area = scene_detail::mesh_area(m), exact = 4 * kPi * r * r;
  EXPECT_NEAR(area / exact, 1.0, 0.01);
  EXPECT_TRUE(scene_detail::mesh_is_closed(m));
  EXPECT_GT(scene_detail::mesh_signed_volume(m), 0.0);
  EXPECT_NEAR(scene_detail::mesh_signed_volume(m) / (4.0 / 3.0 * kPi * r * r * r), 1.0, 0.02);
}

TEST(Shapes, CoarseSpheresAreStillValid) {
  for (int segments : {3, 4, 5, 7}) {
    const Mesh m = make_sphere(vec3(0.0f), 1.0f, segments);
    EXPECT_TRUE(scene_detail::mesh_is_closed(m)) << segments;
    expect_outward(m, vec3(0.0f));
    for (size_t t = 0; t < m.triangle_count(); ++t) EXPECT_GT(scene_detail::triangle_area(m, t), 1e-3) << segments;
  }
  expect_error([] { make_sphere(vec3(0.0f), 1.0f, 2); }, VRC_ERROR_INVALID_ARGUMENT, {"make_sphere", "segments = 2"});
  expect_error([] { make_sphere(vec3(0.0f), 0.0f); }, VRC_ERROR_INVALID_ARGUMENT, {"make_sphere", "radius = 0"});
}

// ============================================ OBJ ============================================

TEST(Obj, QuadIsFannedWithNegativeIndices) {
  TempDir dir;
  const Mesh m = load_obj(dir.write("quad.obj", kQuadObj));
  EXPECT_EQ(m.name, "quad");
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.positions[2].x, 1.0f);
  EXPECT_EQ(m.positions[2].y, 1.0f);
  ASSERT_EQ(m.triangle_count(), 2u);
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  for (size_t t = 0; t < 2; ++t) EXPECT_GT(tri_normal(m, t).z, 0.0f);
  EXPECT_DOUBLE_EQ(scene_detail::mesh_area(m), 1.0);
}

TEST(Obj, PositiveIndicesPolygonsAndContinuations) {
  TempDir dir;
  const std::string path = dir.write("hex.obj",
                                     "g hexagon\r\n"
                                     "v 1 0 0\r\nv 0.5 0.866 0\r\nv -0.5 0.866 0\r\n"
                                     "v -1 0 0 1.0\r\nv -0.5 -0.866 0 0.2 0.3 0.4\r\n"
                                     "v 0.5 -0.866 \\\r\n  0\r\n"
                                     "f 1/1 2/2 3/3 \\\n 4/4 5/5 6/6  # a hexagon\r\n");
  const Mesh m = load_obj(path);
  ASSERT_EQ(m.positions.size(), 6u);
  EXPECT_FLOAT_EQ(m.positions[5].y, -0.866f);
  ASSERT_EQ(m.triangle_count(), 4u);
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5}));
}

TEST(Obj, BadRecordsArePositionedParseErrors) {
  TempDir dir;
  expect_error([&] { load_obj(dir.write("a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")); }, VRC_ERROR_PARSE,
               {"a.obj", "line 4", "index 4", "3 vertices"});
  expect_error([&] { load_obj(dir.write("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")); }, VRC_ERROR_PARSE,
               {"b.obj", "line 4", "'0'"});
  expect_error([&] { load_obj(dir.write("c.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n")); }, VRC_ERROR_PARSE,
               {"c.obj", "line 3", "-3"});
  expect_error([&] { load_obj(dir.write("d.obj", "v 0 zero 0\n")); }, VRC_ERROR_PARSE, {"d.obj", "line 1", "'zero'"});
  expect_error([&] { load_obj(dir.write("e.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n")); }, VRC_ERROR_PARSE,
               {"e.obj", "line 3", "at least 3"});
  expect_error([&] { load_obj(dir.write("f.obj", "v 0 0 0\n")); }, VRC_ERROR_PARSE, {"f.obj", "no faces"});
  expect_error([&] { load_obj(dir.write("g.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ncurv 0 1 1 2\n")); }, VRC_ERROR_PARSE,
               {"g.obj", "line 4", "'curv'"});
  expect_error([&] { load_obj(dir.write("h.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n")); }, VRC_ERROR_PARSE,
               {"h.obj", "'1/2/3/4'"});
}

TEST(Obj, CubeIsClosedAndOutward) {
  TempDir dir;
  const Mesh m = load_obj(dir.write("cube.obj", kCubeObj));
  ASSERT_EQ(m.triangle_count(), 12u);
  expect_outward(m, vec3(0.5f));
  EXPECT_TRUE(scene_detail::mesh_is_closed(m));
  EXPECT_NEAR(scene_detail::mesh_signed_volume(m), 1.0, 1e-9);
}

TEST(SceneJson, ObjTranslateScaleAndMirroring) {
  TempDir dir;
  dir.write("quad.obj", kQuadObj);
  Scene s;
  load_scene_json(s, R"({"shapes": [
      {"type": "obj", "name": "a", "file": "quad.obj", "translate": [10, 0, 0], "scale": 2},
      {"type": "obj", "name": "b", "file": "quad.obj", "scale": [-1, 3, 1]}]})",
                  dir.path().string());
  ASSERT_EQ(s.meshes.size(), 2u);
  const Mesh& a = s.meshes[0];
  EXPECT_EQ(a.name, "a");
  EXPECT_FLOAT_EQ(a.positions[2].x, 12.0f);
  EXPECT_FLOAT_EQ(a.positions[2].y, 2.0f);
  EXPECT_DOUBLE_EQ(scene_detail::mesh_area(a), 4.0);
  const Mesh& b = s.meshes[1];
  EXPECT_FLOAT_EQ(b.positions[2].x, -1.0f);
  EXPECT_FLOAT_EQ(b.positions[2].y, 3.0f);
  // Mirrored in x, the winding is reversed so the quad still faces +z.
  for (size_t t = 0; t < 2; ++t) EXPECT_GT(tri_normal(b, t).z, 0.0f);
  EXPECT_NO_THROW(s.validate());
  expect_load_error(R"({"shapes": [{"type": "obj", "file": "quad.obj", "scale": [1, 0, 1]}]})", VRC_ERROR_INVALID_ARGUMENT,
                    {"shapes[0]", "scale = [1, 0, 1]"}, dir.path().string());
}

// ========================================== whole scenes ==========================================

// Every scene file shipped with the project loads and validates.
TEST(SceneJson, ShippedSceneFilesLoad) {
#ifdef VRC_SOURCE_DIR
  const fs::path root(VRC_SOURCE_DIR);
#else
  const fs::path root = fs::path(__FILE__).parent_path().parent_path();
#endif
  int count = 0;
  for (const char* folder : {"examples/scenes", "tests/scenes"}) {
    if (!fs::is_directory(root / folder)) continue;
    for (const auto& entry : fs::directory_iterator(root / folder)) {
      if (entry.path().extension() != ".json") continue;
      Scene s;
      try {
        load_scene_file(s, entry.path().string());
        s.validate();
      } catch (const Error& e) {
        ADD_FAILURE() << e.what();
      }
      EXPECT_FALSE(s.meshes.empty()) << entry.path();
      ++count;
    }
  }
  EXPECT_GT(count, 0) << "no scene files under " << root;
}

TEST(SceneJson, FullExampleScene) {
  TempDir dir;
  dir.write("cube.obj", kCubeObj);
  dir.write("quad.obj", kQuadObj);
  const std::string path = dir.write("scene.json", R"({
    "camera": {"origin": [0, 1, 4], "target": [0, 0.5, 0], "up": [0, 1, 0], "fov": 40, "width": 80, "height": 60},
    "shapes": [
      {"type": "rectangle", "name": "floor", "center": [0, 0, 0], "u": [2, 0, 0], "v": [0, 0, -2], "albedo": 0.6},
      {"type": "rectangle", "name": "lamp", "center": [0, 1.9, 0], "u": [0.25, 0, 0], "v": [0, 0, 0.25],
       "albedo": 0, "emission": [8, 7, 6]},
      {"type": "box", "min": [-1, 0, -1], "max": [-0.5, 0.5, -0.5], "albedo": [0.7, 0.2, 0.2]},
      {"type": "sphere", "center": [0.5, 0.3, 0], "radius": 0.3, "segments": 16},
      {"type": "obj", "name": "tile", "file": "quad.obj", "translate": [0, 0, -1.5]}
    ],
    "media": [
      {"name": "fog", "type": "homogeneous", "sigma_t": [0.5, 0.6, 0.7], "albedo": 0.9, "g": 0.3,
       "shape": {"type": "box", "min": [-2, 0, -2], "max": [2, 2, 2]}},
      {"name": "cloud", "sigma_t": 4, "shape": {"type": "sphere", "center": [0, 1, 0], "radius": 0.4}},
      {"name": "cube", "shape": {"type": "obj", "file": "cube.obj", "scale": 0.2, "translate": [1, 1, 1]}}
    ],
    "lights": [
      {"type": "point", "position": [0, 1.5, 0], "intensity": 5},
      {"type": "cosine", "position": [0, 1.8, 0], "target": [0, 0, 0], "intensity": [1, 2, 3]},
      {"type": "spot", "position": [1, 1, 1], "direction": [0, -2, 0], "intensity": 10, "cutoff_angle": 40},
      {"type": "spot", "position": [1, 1, 1], "direction": [0, -1, 0], "cutoff_angle": 30, "beam_width": 10},
      {"type": "directional", "direction": [1, -1, 0], "irradiance": 0}
    ]
  })");
  Scene s;
  load_scene_file(s, path);
  EXPECT_NO_THROW(s.validate());

  EXPECT_FLOAT_EQ(s.camera.fov_degrees, 40.0f);
  EXPECT_EQ(s.camera.width, 80);
  EXPECT_EQ(s.camera.height, 60);
  EXPECT_FLOAT_EQ(s.camera.target.y, 0.5f);

  ASSERT_EQ(s.materials.size(), 5u);
  ASSERT_EQ(s.meshes.size(), 8u);
  ASSERT_EQ(s.media.size(), 3u);
  ASSERT_EQ(s.lights.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(s.meshes[i].material, i);
    EXPECT_EQ(s.meshes[i].medium, -1);
  }
  EXPECT_EQ(s.meshes[0].name, "floor");
  EXPECT_FLOAT_EQ(s.materials[0].albedo.y, 0.6f);
  EXPECT_FLOAT_EQ(s.materials[1].emission.z, 6.0f);
  EXPECT_FLOAT_EQ(s.materials[3].albedo.x, 0.5f);  // default albedo
  EXPECT_EQ(s.meshes[3].triangle_count(), 2u * 16u * 7u);
  EXPECT_EQ(s.meshes[4].triangle_count(), 2u);
  EXPECT_FLOAT_EQ(s.meshes[4].positions[0].z, -1.5f);
  // Rectangle front: u x v = (2,0,0) x (0,0,-2) = +y for the floor; lamp faces down.
  EXPECT_GT(tri_normal(s.meshes[0], 0).y, 0.0f);
  EXPECT_LT(tri_normal(s.meshes[1], 0).y, 0.0f);

  for (int m = 0; m < 3; ++m) {
    const Medium& med = s.media[m];
    EXPECT_EQ(med.boundary, 5 + m);
    EXPECT_EQ(s.meshes[med.boundary].medium, m);
    EXPECT_EQ(s.meshes[med.boundary].material, -1);
    EXPECT_EQ(s.meshes[med.boundary].name, med.name);
  }
  EXPECT_FLOAT_EQ(s.media[0].sigma_t.z, 0.7f);
  EXPECT_FLOAT_EQ(s.media[0].g, 0.3f);
  EXPECT_FLOAT_EQ(s.media[1].albedo.x, 0.8f);  // default albedo
  EXPECT_FLOAT_EQ(s.media[1].g, 0.0f);
  EXPECT_NEAR(scene_detail::mesh_signed_volume(s.meshes[7]), 0.008, 1e-6);

  EXPECT_EQ(s.lights[0].type, LightType::Point);
  EXPECT_FLOAT_EQ(s.lights[0].intensity.y, 5.0f);
  EXPECT_EQ(s.lights[1].type, LightType::Cosine);
  EXPECT_NEAR(s.lights[1].direction.y, -1.0f, 1e-6f);  // from target
  EXPECT_FLOAT_EQ(s.lights[1].intensity.z, 3.0f);
  EXPECT_EQ(s.lights[2].type, LightType::Spot);
  EXPECT_FLOAT_EQ(s.lights[2].direction.y, -1.0f);  // normalized
  EXPECT_FLOAT_EQ(s.lights[2].cutoff_angle, 40.0f);
  EXPECT_FLOAT_EQ(s.lights[2].beam_width, 30.0f);  // default: 3/4 of the cutoff
  EXPECT_FLOAT_EQ(s.lights[3].beam_width, 10.0f);
  EXPECT_FLOAT_EQ(s.lights[3].intensity.x, 1.0f);  // default intensity
  EXPECT_EQ(s.lights[4].type, LightType::Directional);
  EXPECT_NEAR(s.lights[4].direction.x, std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(s.lights[4].direction.y, -std::sqrt(0.5f), 1e-6f);
  EXPECT_FLOAT_EQ(s.lights[4].intensity.x, 0.0f);  // zero irradiance is allowed
}

TEST(SceneJson, LoadingAppendsWithOffsetIndices) {
  Scene s = base_scene();  // 2 meshes (box, haze boundary), 1 material, 1 medium, 1 light
  load_scene_json(s, R"({
      "camera": {"fov": 70},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}],
      "media": [{"name": "second", "shape": {"type": "box", "min": [4, 0, 0], "max": [5, 1, 1]}}]})",
                  "");
  EXPECT_NO_THROW(s.validate());
  // Only the given camera key changed.
  EXPECT_FLOAT_EQ(s.camera.fov_degrees, 70.0f);
  EXPECT_EQ(s.camera.width, 32);
  EXPECT_FLOAT_EQ(s.camera.origin.z, 6.0f);
  ASSERT_EQ(s.meshes.size(), 4u);
  EXPECT_EQ(s.meshes[2].material, 1);
  EXPECT_EQ(s.meshes[3].medium, 1);
  EXPECT_EQ(s.media[1].boundary, 3);
  EXPECT_EQ(s.lights.size(), 1u);
}

TEST(SceneJson, ColourAcceptsNumberOrArray) {
  Scene s;
  load_scene_json(s, R"({"shapes": [
      {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "albedo": 0.25, "emission": [1, 2, 3]}]})", "");
  EXPECT_EQ(s.materials[0].albedo.x, 0.25f);
  EXPECT_EQ(s.materials[0].albedo.z, 0.25f);
  EXPECT_EQ(s.materials[0].emission.y, 2.0f);
}

// The example in docs/scene-format.md must load.
TEST(SceneJson, DocumentedExampleLoads) {
#ifdef VRC_SOURCE_DIR
  const fs::path root(VRC_SOURCE_DIR);
#else
  const fs::path root = fs::path(__FILE__).parent_path().parent_path();
#endif
  const fs::path doc = root / "docs" / "scene-format.md";
  std::ifstream in(doc);
  ASSERT_TRUE(in) << "cannot read " << doc;
  std::stringstream text;
  text << in.rdbuf();
  const std::string md = text.str();
  const size_t start = md.find("```json\n");
  ASSERT_NE(start, std::string::npos) << "no ```json block in " << doc;
  const size_t end = md.find("```", start + 8);
  ASSERT_NE(end, std::string::npos);
  Scene s;
  load_scene_json(s, md.substr(start + 8, end - start - 8), doc.parent_path().string());
  EXPECT_NO_THROW(s.validate());
  EXPECT_FALSE(s.meshes.empty());
  EXPECT_FALSE(s.media.empty());
  EXPECT_FALSE(s.lights.empty());
}
