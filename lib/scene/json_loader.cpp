// The JSON scene loader (docs/scene-format.md). Strict: unknown keys, duplicate keys and wrong
// types are VRC_ERROR_PARSE naming the key path; bad values are VRC_ERROR_INVALID_ARGUMENT naming
// the item. Everything is built into a copy of the scene that replaces it only at the end.
#include <cmath>
#include <filesystem>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include "core/error.h"
#include "math/transform.h"
#include "scene/checks.h"
#include "scene/scene.h"

namespace vrc {
namespace {

using json = nlohmann::json;
using scene_detail::fmt;
using scene_detail::fmt_colour;
using scene_detail::squote;

// ---- paths and messages -------------------------------------------------------------------

std::string child_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
std::string element_path(const std::string& path, size_t index) { return path + "[" + std::to_string(index) + "]"; }
std::string where(const std::string& path) { return path.empty() ? "at top level" : "in " + path; }

// A JSON number as read (double precision; integers print without a fraction).
std::string fmt_number(double v) {
  if (!std::isfinite(v)) return fmt(static_cast<float>(v));
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, result.ptr);
}

std::string type_text(const json& v) {
  if (v.is_array()) return "an array of " + std::to_string(v.size());
  if (v.is_object()) return "an object";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_null()) return "null";
  return "a number";
}

[[noreturn]] void type_error(const std::string& path, const std::string& expected, const json& got) {
  fail(VRC_ERROR_PARSE, path + ": expected " + expected + ", got " + type_text(got));
}

[[noreturn]] void bad_value(const std::string& label, const std::string& what) {
  fail(VRC_ERROR_INVALID_ARGUMENT, label + ": " + what);
}

// ---- strict parsing -------------------------------------------------------------------------

// "line L, column C (byte B)" of a byte offset into the text (1-based line and column).
std::string location(const std::string& text, size_t byte) {
  const size_t end = std::min(byte, text.size());
  size_t line = 1, line_start = 0;
  for (size_t i = 0; i < end; ++i)
    if (text[i] == '\n') ++line, line_start = i + 1;
  const size_t column = end - line_start + (byte > text.size() ? 1 : 0);
  return "line " + std::to_string(line) + ", column " + std::to_string(column == 0 ? 1 : column) + " (byte " +
         std::to_string(byte) + ")";
}

// Builds the DOM from nlohmann's SAX events. Unlike json::parse it rejects duplicate keys (which
// nlohmann would resolve silently to the last one) and locates every error, number overflow
// ("1e400") included.
class StrictDomBuilder : public nlohmann::json_sax<json> {
 public:
  explicit StrictDomBuilder(const std::string& text) : text_(text) {}
  json result;

  bool null() override { return put(json(nullptr)) != nullptr; }
  bool boolean(bool v) override { return put(json(v)) != nullptr; }
  bool number_integer(number_integer_t v) override { return put(json(v)) != nullptr; }
  bool number_unsigned(number_unsigned_t v) override { return put(json(v)) != nullptr; }
  bool number_float(number_float_t v, const string_t&) override { return put(json(v)) != nullptr; }
  bool string(string_t& v) override { return put(json(std::move(v))) != nullptr; }
  bool binary(binary_t& v) override { return put(json::binary(std::move(v))) != nullptr; }
  bool start_object(std::size_t) override {
    frames_.push_back(Frame{put(json::object()), {}, 0});
    return true;
  }
  bool key(string_t& k) override {
    Frame& top = frames_.back();
    if (top.value->contains(k)) fail(VRC_ERROR_PARSE, "duplicate key " + squote(k) + " " + where(container_path()));
    top.key = k;
    return true;
  }
  bool end_object() override {
    frames_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    frames_.push_back(Frame{put(json::array()), {}, 0});
    return true;
  }
  bool end_array() override {
    frames_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const json::exception& e) override {
    // e.what(): "[json.exception.parse_error.101] parse error at line L, column C: <detail>" or
    // "[json.exception.out_of_range.406] number overflow parsing '1e400'".
    std::string detail = e.what();
    const size_t bracket = detail.find("] ");
    if (bracket != std::string::npos) detail = detail.substr(bracket + 2);
    if (detail.rfind("parse error", 0) == 0) {
      const size_t colon = detail.find(": ");
      if (colon != std::string::npos) detail = detail.substr(colon + 2);
    }
    for (char& c : detail)
      if (c == '\n' || c == '\r') c = ' ';
    fail(VRC_ERROR_PARSE, "malformed scene JSON at " + location(text_, position) + ": " + detail);
  }

 private:
  struct Frame {
    json* value;      // the open object or array (stable: only the innermost container grows)
    std::string key;  // objects: the key of the value being read
    size_t count;     // arrays: elements started so far
  };

  // Stores a value where the parser is (root, array element or object member).
  json* put(json&& v) {
    if (frames_.empty()) {
      result = std::move(v);
      return &result;
    }
    Frame& top = frames_.back();
    if (top.value->is_array()) {
      top.value->push_back(std::move(v));
      ++top.count;
      return &top.value->back();
    }
    json& slot = (*top.value)[top.key];
    slot = std::move(v);
    return &slot;
  }

  // Path of the innermost open container ("lights[2]", "" for the top level).
  std::string container_path() const {
    std::string path;
    for (size_t i = 0; i + 1 < frames_.size(); ++i)
      path = frames_[i].value->is_array() ? element_path(path, frames_[i].count - 1) : child_path(path, frames_[i].key);
    return path;
  }

  const std::string& text_;
  std::vector<Frame> frames_;
};

json parse_strict(const std::string& text) {
  // nlohmann's lexer reads a NUL byte as the end of the input ("unexpected end of input"), which
  // hides what is wrong with the file: JSON text never contains one outside a \u0000 escape.
  const size_t nul = text.find('\0');
  // location() takes the 1-based count of bytes read, as nlohmann reports positions.
  if (nul != std::string::npos)
    fail(VRC_ERROR_PARSE, "malformed scene JSON at " + location(text, nul + 1) + ": a NUL byte (JSON text cannot contain one)");
  StrictDomBuilder builder(text);
  const bool ok = json::sax_parse(text, &builder, json::input_format_t::json, /*strict=*/true,
                                  /*ignore_comments=*/false);
  if (!ok) fail(VRC_ERROR_PARSE, "malformed scene JSON");
  return std::move(builder.result);
}

// ---- typed access to one JSON object ----------------------------------------------------------

class Fields {
 public:
  // `path` names the object ("lights[2]"; "" for the top level).
  Fields(const json& value, std::string path) : obj_(value), path_(std::move(path)) {
    if (!obj_.is_object()) type_error(path_.empty() ? std::string("scene") : path_, "an object", obj_);
  }

  const std::string& path() const { return path_; }
  std::string at(const char* key) const { return child_path(path_, key); }
  bool has(const char* key) const { return obj_.contains(key); }
  const json& raw(const char* key) const { return obj_.at(key); }

  // Unknown keys are errors; `allowed` lists every key this object may have ("allowed for a
  // sphere: ..." when `kind` is given).
  void allow(const std::vector<const char*>& allowed, const std::string& kind = "") const {
    for (auto it = obj_.begin(); it != obj_.end(); ++it) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || it.key() == a;
      if (ok) continue;
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(VRC_ERROR_PARSE, "unknown key " + squote(it.key()) + " " + where(path_) + " (allowed" +
                                (kind.empty() ? "" : " for a " + kind) + ": " + list + ")");
    }
  }

  void need(const char* key) const {
    if (!has(key)) fail(VRC_ERROR_PARSE, "missing key " + squote(key) + " " + where(path_));
  }

  // Each getter leaves `out` unchanged when the key is absent and returns whether it was present.
  bool number(const char* key, float& out) const {
    if (!has(key)) return false;
    const json& v = raw(key);
    if (!v.is_number()) type_error(at(key), "a number", v);
    out = static_cast<float>(v.get<double>());
    return true;
  }
  bool integer(const char* key, double& out) const {
    if (!has(key)) return false;
    const json& v = raw(key);
    if (!v.is_number()) type_error(at(key), "an integer", v);
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::floor(d) != d) fail(VRC_ERROR_PARSE, at(key) + ": expected an integer, got " + fmt_number(d));
    out = d;
    return true;
  }
  bool string(const char* key, std::string& out) const {
    if (!has(key)) return false;
    const json& v = raw(key);
    if (!v.is_string()) type_error(at(key), "a string", v);
    out = v.get<std::string>();
    return true;
  }
  bool vector3(const char* key, vec3& out) const {
    if (!has(key)) return false;
    out = three_numbers(key, "an array of 3 numbers");
    return true;
  }
  // A number s (meaning [s, s, s]) or an array of 3 numbers.
  bool colour(const char* key, vec3& out) const {
    if (!has(key)) return false;
    const json& v = raw(key);
    out = v.is_number() ? vec3(static_cast<float>(v.get<double>())) : three_numbers(key, "a number or an array of 3 numbers");
    return true;
  }
  const json& array(const char* key) const {
    const json& v = raw(key);
    if (!v.is_array()) type_error(at(key), "an array", v);
    return v;
  }

 private:
  vec3 three_numbers(const char* key, const char* expected) const {
    const json& v = raw(key);
    if (!v.is_array() || v.size() != 3) type_error(at(key), expected, v);
    float c[3];
    for (size_t i = 0; i < 3; ++i) {
      if (!v[i].is_number()) type_error(element_path(at(key), i), "a number", v[i]);
      c[i] = static_cast<float>(v[i].get<double>());
    }
    return vec3(c[0], c[1], c[2]);
  }

  const json& obj_;
  std::string path_;
};

std::string labelled(const std::string& path, const std::string& name) {
  return name.empty() ? path : path + " " + squote(name);
}

void require_finite(const vec3& v, const std::string& label, const char* key) {
  if (!all_finite(v)) bad_value(label, std::string(key) + " = " + fmt(v) + " must be finite");
}

// ---- transforms ---------------------------------------------------------------------------------

// "transform": {"matrix": [16 numbers, row-major 4 x 4, last row 0 0 0 1], "scale": s or [sx, sy, sz],
// "rotate": {"axis": [x, y, z], "angle": degrees} or an array of those, "translate": [x, y, z]}, every
// key optional. A JSON object has no order, so the order is fixed: matrix first, then scale, then the
// rotations in their array's order, then translate (world = T R_n ... R_1 S M p).
Transform read_transform(const Fields& t, const std::string& label) {
  t.allow({"matrix", "scale", "rotate", "translate"}, "transform");
  Transform out;
  if (t.has("matrix")) {
    const json& v = t.raw("matrix");
    if (!v.is_array() || v.size() != 16) type_error(t.at("matrix"), "an array of 16 numbers (a row-major 4 x 4 matrix)", v);
    double m[16];
    for (size_t i = 0; i < 16; ++i) {
      if (!v[i].is_number()) type_error(element_path(t.at("matrix"), i), "a number", v[i]);
      m[i] = v[i].get<double>();
      if (!std::isfinite(m[i])) bad_value(label, "transform matrix element " + std::to_string(i) + " must be finite");
    }
    if (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0)
      bad_value(label, "transform matrix's last row must be [0, 0, 0, 1] (an affine map, no projection)");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) out.m[r][c] = m[4 * r + c];
    if (!(std::fabs(out.determinant()) > 0.0)) bad_value(label, "transform matrix is singular (determinant 0)");
  }
  if (t.has("scale")) {
    vec3 s(1.0f);
    t.colour("scale", s);
    if (!all_finite(s) || s.x == 0.0f || s.y == 0.0f || s.z == 0.0f)
      bad_value(label, "transform scale = " + fmt_colour(s) + " must be finite and non-zero in every component");
    out = out.then(Transform::scaling(dvec3(s)));
  }
  if (t.has("rotate")) {
    const json& v = t.raw("rotate");
    const bool many = v.is_array();
    const size_t n = many ? v.size() : 1;
    for (size_t i = 0; i < n; ++i) {
      const std::string at = many ? element_path(t.at("rotate"), i) : t.at("rotate");
      const Fields r(many ? v[i] : v, at);
      r.allow({"axis", "angle"}, "rotation");
      r.need("axis"), r.need("angle");
      vec3 axis;
      float angle = 0.0f;
      r.vector3("axis", axis), r.number("angle", angle);
      if (!all_finite(axis) || !(length(dvec3(axis)) > 0.0))
        bad_value(label, at.substr(at.find("rotate")) + " axis = " + fmt(axis) + " must be finite and non-zero");
      if (!std::isfinite(angle)) bad_value(label, at.substr(at.find("rotate")) + " angle must be finite (degrees)");
      out = out.then(Transform::rotation(dvec3(axis), r.raw("angle").get<double>()));
    }
  }
  if (t.has("translate")) {
    vec3 d;
    t.vector3("translate", d);
    require_finite(d, label, "transform translate");
    out = out.then(Transform::translation(dvec3(d)));
  }
  return out;
}

// Applies a shape's transform to its vertices; a mirroring one (negative determinant) would turn
// the faces inside out, so their winding is restored.
void transform_mesh(Mesh& mesh, const Transform& t, const std::string& label) {
  if (t.is_identity()) return;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    vec3& p = mesh.positions[i];
    p = vec3(t.point(dvec3(p)));
    if (!all_finite(p)) bad_value(label, "vertex " + std::to_string(i) + " is not finite after the transform");
  }
  if (t.determinant() < 0.0)
    for (size_t k = 0; k < mesh.triangle_count(); ++k) std::swap(mesh.indices[3 * k + 1], mesh.indices[3 * k + 2]);
}

// ---- shapes -----------------------------------------------------------------------------------

const char* const kShapeTypes = "rectangle, box, sphere, obj";
constexpr int kMaxSegments = 1024;

std::filesystem::path resolve(const std::string& file, const std::string& base_dir) {
  std::filesystem::path p(file);
  if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
  return p;
}

// Reads the geometry of a shape object whose type is known and whose keys have been checked,
// before its "transform".
Mesh build_primitive(const Fields& f, const std::string& type, const std::string& label, const std::string& base_dir) {
  if (type == "rectangle") {
    vec3 center, u, v;
    f.need("center"), f.need("u"), f.need("v");
    f.vector3("center", center), f.vector3("u", u), f.vector3("v", v);
    require_finite(center, label, "center"), require_finite(u, label, "u"), require_finite(v, label, "v");
    if (!(length(cross(dvec3(u), dvec3(v))) > 0.0))
      bad_value(label, "u = " + fmt(u) + " and v = " + fmt(v) + " span a zero-area rectangle");
    return make_rectangle(center, u, v);
  }
  if (type == "box") {
    vec3 lo, hi;
    f.need("min"), f.need("max");
    f.vector3("min", lo), f.vector3("max", hi);
    require_finite(lo, label, "min"), require_finite(hi, label, "max");
    if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
      bad_value(label, "min = " + fmt(lo) + " must be < max = " + fmt(hi) + " in every component");
    return make_box(lo, hi);
  }
  if (type == "sphere") {
    vec3 center;
    float radius = 0.0f;
    double segments = 48;
    f.need("center"), f.need("radius");
    f.vector3("center", center), f.number("radius", radius), f.integer("segments", segments);
    require_finite(center, label, "center");
    if (!(std::isfinite(radius) && radius > 0.0f)) bad_value(label, "radius = " + fmt(radius) + " must be > 0");
    if (!(segments >= 3 && segments <= kMaxSegments))
      bad_value(label, "segments = " + fmt_number(segments) + " must be in [3, " + std::to_string(kMaxSegments) + "]");
    return make_sphere(center, radius, static_cast<int>(segments));
  }
  // obj
  std::string file;
  vec3 translate(0.0f), scale(1.0f);
  f.need("file");
  f.string("file", file);
  f.vector3("translate", translate);
  f.colour("scale", scale);  // a number or a vec3, read like a colour
  require_finite(translate, label, "translate");
  if (!all_finite(scale) || scale.x == 0.0f || scale.y == 0.0f || scale.z == 0.0f)
    bad_value(label, "scale = " + fmt_colour(scale) + " must be finite and non-zero in every component");
  if (file.empty()) bad_value(label, "file must not be empty");
  Mesh mesh;
  try {
    mesh = load_obj(resolve(file, base_dir).string());
  } catch (const Error& e) {
    fail(e.code, label + ": " + e.what());
  }
  // The OBJ's own scale and translate (in float, as before transforms existed: the same vertex bits)
  // come before the shape's transform.
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    vec3& p = mesh.positions[i];
    p = p * scale + translate;
    if (!all_finite(p)) bad_value(label, "vertex " + std::to_string(i) + " of the OBJ mesh is not finite after scale and translate");
  }
  // A mirroring scale would turn the faces inside out: restore the winding.
  if (scale.x * scale.y * scale.z < 0.0f)
    for (size_t t = 0; t < mesh.triangle_count(); ++t) std::swap(mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]);
  return mesh;
}

// The shape with its "transform" applied (a rotated box or sphere is exactly its rotated mesh).
Mesh build_geometry(const Fields& f, const std::string& type, const std::string& label, const std::string& base_dir) {
  Mesh mesh = build_primitive(f, type, label, base_dir);
  if (f.has("transform")) transform_mesh(mesh, read_transform(Fields(f.raw("transform"), f.at("transform")), label), label);
  return mesh;
}

// Geometry keys of each shape type.
std::vector<const char*> geometry_keys(const std::string& type) {
  if (type == "rectangle") return {"type", "center", "u", "v", "transform"};
  if (type == "box") return {"type", "min", "max", "transform"};
  if (type == "sphere") return {"type", "center", "radius", "segments", "transform"};
  return {"type", "file", "translate", "scale", "transform"};
}

std::string shape_type(const Fields& f) {
  f.need("type");
  std::string type;
  f.string("type", type);
  if (type != "rectangle" && type != "box" && type != "sphere" && type != "obj")
    fail(VRC_ERROR_PARSE, f.at("type") + ": unknown shape type " + squote(type) + " (allowed: " + kShapeTypes + ")");
  return type;
}

void load_shape(Scene& s, const json& value, const std::string& path, const std::string& base_dir) {
  const Fields f(value, path);
  const std::string type = shape_type(f);
  std::vector<const char*> keys = geometry_keys(type);
  for (const char* k : {"name", "albedo", "emission"}) keys.push_back(k);
  f.allow(keys, type);
  std::string name;
  f.string("name", name);
  const std::string label = labelled(path, name);
  Material material;
  f.colour("albedo", material.albedo);
  f.colour("emission", material.emission);
  scene_detail::check_material(material, label);

  Mesh mesh = build_geometry(f, type, label, base_dir);
  mesh.name = name;
  if (max_component(material.emission) > 0.0f) scene_detail::check_emitter_areas(mesh, label);
  mesh.material = static_cast<int>(s.materials.size());
  mesh.medium = -1;
  s.materials.push_back(material);
  s.meshes.push_back(std::move(mesh));
}

// ---- media ------------------------------------------------------------------------------------

// "density": {"file": "smoke.vdb", "grid": "density"} (grid: default the first float grid) and the
// optional "transform": {"translate": [x, y, z], "scale": s or [sx, sy, sz]} applied after the grid's own.
// "frames": "smoke_%04d.vdb" instead of "file": frame f of an animation reads the file the pattern
// names for f (one printf integer conversion).
std::string frame_file(const std::string& pattern, int frame, const std::string& where) {
  // Formatted here, not by snprintf with the caller's pattern: a width is bounded (%2147483647d
  // took 10.7 s to fail), and each '%' must be "%%" or the conversion.
  constexpr int kMaxWidth = 32;
  const std::string one = "frames = " + squote(pattern) + " must hold one %d conversion (e.g. smoke_%04d.vdb)";
  std::string out;
  size_t conversions = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      out += pattern[i];
      continue;
    }
    if (i + 1 == pattern.size())
      bad_value(where, "frames = " + squote(pattern) + " ends in a lone '%' (write %% for a percent sign)");
    if (pattern[i + 1] == '%') {
      out += '%';
      ++i;
      continue;
    }
    size_t j = i + 1;
    const bool zeros = pattern[j] == '0';
    while (j < pattern.size() && pattern[j] == '0') ++j;
    long width = 0;
    const size_t digits_at = j;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j]))) {
      width = std::min<long>(width * 10 + (pattern[j] - '0'), 1000000);
      ++j;
    }
    if (j >= pattern.size() || pattern[j] != 'd') bad_value(where, one);
    if (width > kMaxWidth)
      bad_value(where, "frames = " + squote(pattern) + ": a field width of " +
                           pattern.substr(digits_at, std::min<size_t>(j - digits_at, 24)) + ", more than the " +
                           std::to_string(kMaxWidth) + " allowed");
    std::string digits = std::to_string(frame);
    if (int(digits.size()) < width) digits.insert(0, size_t(width) - digits.size(), zeros ? '0' : ' ');
    out += digits;
    ++conversions;
    i = j;
  }
  if (conversions != 1) bad_value(where, one);
  return out;
}

std::shared_ptr<const DensityGrid> load_density(const Fields& f, const std::string& label, const std::string& base_dir,
                                                int frame) {
  f.need("density");
  const Fields density(f.raw("density"), f.at("density"));
  density.allow({"file", "frames", "grid"}, "density");
  std::string file, frames, grid;
  density.string("file", file);
  density.string("frames", frames);
  density.string("grid", grid);
  if (file.empty() == frames.empty()) bad_value(label, "density needs one of 'file' and 'frames'");
  if (!frames.empty()) file = frame_file(frames, frame, label);
  GridPlacement place;
  if (f.has("transform")) place.to_world = read_transform(Fields(f.raw("transform"), f.at("transform")), label);
  // The grid's own messages name the file; the medium they belong to is named here.
  try {
    return load_density_grid_shared(resolve(file, base_dir).string(), grid, place);
  } catch (const Error& e) {
    fail(e.code, label + (frames.empty() ? "" : " frame " + std::to_string(frame)) + ": " + e.what());
  }
}

void load_medium(Scene& s, const json& value, const std::string& path, const std::string& base_dir, int frame) {
  const Fields f(value, path);
  Medium medium;
  f.string("name", medium.name);
  const std::string label = labelled(path, medium.name);
  std::string type = "homogeneous";
  f.string("type", type);
  if (type == "homogeneous") {
    // A grid's keys on a medium of the default type: the type was left out, not the grid.
    for (const char* key : {"density", "transform"})
      if (f.has(key))
        fail(VRC_ERROR_PARSE, f.at(key) + ": a density grid needs \"type\": \"heterogeneous\" in the medium " +
                                  "(without \"type\" a medium is homogeneous)");
    f.allow({"name", "type", "sigma_t", "albedo", "g", "shape"}, "homogeneous medium");
    medium.kind = MediumKind::Homogeneous;
  } else if (type == "heterogeneous") {
    f.allow({"name", "type", "sigma_t", "albedo", "g", "shape", "density", "transform"}, "heterogeneous medium");
    medium.kind = MediumKind::Heterogeneous;
  } else {
    fail(VRC_ERROR_PARSE,
         f.at("type") + ": unknown medium type " + squote(type) + " (allowed: homogeneous, heterogeneous)");
  }
  f.colour("sigma_t", medium.sigma_t);
  f.colour("albedo", medium.albedo);
  f.number("g", medium.g);
  if (medium.kind == MediumKind::Heterogeneous) medium.density = load_density(f, label, base_dir, frame);
  scene_detail::check_medium(medium, label);

  Mesh mesh;
  if (medium.density && !f.has("shape")) {
    mesh = grid_box(*medium.density);
  } else {
    f.need("shape");
    const Fields shape(f.raw("shape"), f.at("shape"));
    const std::string shape_kind = shape_type(shape);
    if (shape_kind == "rectangle")
      bad_value(label, "a rectangle is not closed and cannot bound a medium (use box, sphere or obj)");
    shape.allow(geometry_keys(shape_kind), shape_kind + " bounding a medium");
    const std::string shape_label = label + " shape";
    mesh = build_geometry(shape, shape_kind, shape_label, base_dir);
    scene_detail::check_closed_boundary(mesh, shape_label);
  }

  mesh.name = medium.name;
  mesh.material = -1;
  mesh.medium = static_cast<int>(s.media.size());
  medium.boundary = static_cast<int>(s.meshes.size());
  s.meshes.push_back(std::move(mesh));
  s.media.push_back(medium);
}

// ---- lights -----------------------------------------------------------------------------------

void load_light(Scene& s, const json& value, const std::string& path) {
  const Fields f(value, path);
  f.need("type");
  std::string type;
  f.string("type", type);
  Light light;
  if (type == "point") {
    light.type = LightType::Point;
    f.allow({"type", "position", "intensity"});
  } else if (type == "cosine") {
    light.type = LightType::Cosine;
    f.allow({"type", "position", "direction", "target", "intensity"});
  } else if (type == "spot") {
    light.type = LightType::Spot;
    f.allow({"type", "position", "direction", "target", "intensity", "cutoff_angle", "beam_width"});
  } else if (type == "directional") {
    light.type = LightType::Directional;
    f.allow({"type", "direction", "irradiance"});
  } else if (type == "constant") {
    light.type = LightType::Constant;
    f.allow({"type", "radiance"});
  } else {
    fail(VRC_ERROR_PARSE, f.at("type") + ": unknown light type " + squote(type) +
                              " (allowed: point, cosine, spot, directional, constant)");
  }
  const std::string& label = path;
  if (light.type == LightType::Constant) {
    for (const Light& other : s.lights)
      if (other.type == LightType::Constant)
        bad_value(label, "a scene has at most one constant environment (add their radiances into one)");
    f.colour("radiance", light.intensity);
    scene_detail::check_light(light, label);
    s.lights.push_back(light);
    return;
  }

  if (light.type != LightType::Directional) {
    f.need("position");
    f.vector3("position", light.position);
    require_finite(light.position, label, "position");
    f.colour("intensity", light.intensity);
  } else {
    f.colour("irradiance", light.intensity);
  }

  if (light.type == LightType::Cosine || light.type == LightType::Spot) {
    if (f.has("direction") && f.has("target"))
      fail(VRC_ERROR_PARSE, "keys 'direction' and 'target' exclude each other " + where(path));
    if (!f.has("direction") && !f.has("target"))
      fail(VRC_ERROR_PARSE, "missing key 'direction' (or 'target') " + where(path));
  } else if (light.type == LightType::Directional) {
    f.need("direction");
  }
  vec3 direction = light.direction, target;
  if (f.vector3("direction", direction)) {
    require_finite(direction, label, "direction");
    if (!(length(dvec3(direction)) > 0.0)) bad_value(label, "direction = " + fmt(direction) + " must be non-zero");
    light.direction = vec3(normalize(dvec3(direction)));
  } else if (f.vector3("target", target)) {
    require_finite(target, label, "target");
    const dvec3 d = dvec3(target) - dvec3(light.position);
    if (!(length(d) > 0.0))
      bad_value(label, "target = " + fmt(target) + " equals position, which leaves no direction");
    light.direction = vec3(normalize(d));
  }

  if (light.type == LightType::Spot) {
    light.cutoff_angle = 20.0f;
    f.number("cutoff_angle", light.cutoff_angle);
    if (!(std::isfinite(light.cutoff_angle) && light.cutoff_angle > 0.0f && light.cutoff_angle <= 90.0f))
      bad_value(label, "cutoff_angle = " + fmt(light.cutoff_angle) + " must be in (0, 90] degrees");
    light.beam_width = 0.75f * light.cutoff_angle;
    f.number("beam_width", light.beam_width);
  }
  scene_detail::check_light(light, label);
  s.lights.push_back(light);
}

// ---- camera -----------------------------------------------------------------------------------

void load_camera(Scene& s, const json& value) {
  const Fields f(value, "camera");
  f.allow({"origin", "target", "up", "fov", "width", "height"});
  Camera camera = s.camera;
  f.vector3("origin", camera.origin);
  f.vector3("target", camera.target);
  f.vector3("up", camera.up);
  f.number("fov", camera.fov_degrees);
  // Range-check as double before converting, so 1e12 is reported rather than wrapped.
  for (const char* key : {"width", "height"}) {
    double n = 0;
    if (!f.integer(key, n)) continue;
    if (!(n >= 1 && n <= scene_detail::kMaxResolution))
      bad_value("camera", std::string(key) + " = " + fmt_number(n) + " must be in [1, " +
                              std::to_string(scene_detail::kMaxResolution) + "]");
    (key[0] == 'w' ? camera.width : camera.height) = static_cast<int>(n);
  }
  scene_detail::check_camera(camera);
  s.camera = camera;
}

}  // namespace

// "animation": {"frames": N, "camera": {"origin": [...], "target": [...]}}: N frames (>= 1); the
// camera's origin and target at the last frame, reached linearly from the scene's camera.
void load_animation(Scene& s, const json& value, int frame) {
  const Fields f(value, "animation");
  f.allow({"frames", "camera"});
  double n = 1;
  f.integer("frames", n);
  if (!(n >= 1 && n <= 1e6)) bad_value("animation", "frames = " + fmt_number(n) + " must be in [1, 1000000]");
  s.frame_count = int(n);
  if (frame < 0 || frame >= s.frame_count)
    bad_value("animation", "frame " + std::to_string(frame) + " is outside [0, " + std::to_string(s.frame_count) + ")");
  if (!f.has("camera")) return;
  const Fields c(f.raw("camera"), f.at("camera"));
  c.allow({"origin", "target"}, "animation camera");
  vec3 origin = s.camera.origin, target = s.camera.target;
  c.vector3("origin", origin);
  c.vector3("target", target);
  const float u = s.frame_count > 1 ? float(frame) / float(s.frame_count - 1) : 0.0f;
  s.camera.origin = s.camera.origin + (origin - s.camera.origin) * u;
  s.camera.target = s.camera.target + (target - s.camera.target) * u;
  scene_detail::check_camera(s.camera);
}

void load_scene_json(Scene& scene, const std::string& json_text, const std::string& base_dir, int frame) {
  const json root = parse_strict(json_text);
  const Fields top(root, "");
  top.allow({"camera", "shapes", "media", "lights", "animation"});

  Scene s = scene;  // built here, assigned (no-throw move) only when everything succeeded
  if (top.has("camera")) load_camera(s, top.raw("camera"));
  s.frame_count = 1;
  s.frame = frame;
  if (top.has("animation")) load_animation(s, top.raw("animation"), frame);
  else if (frame != 0) bad_value("scene", "frame " + std::to_string(frame) + " asked of a scene without an animation");
  if (top.has("shapes")) {
    const json& shapes = top.array("shapes");
    for (size_t i = 0; i < shapes.size(); ++i) load_shape(s, shapes[i], element_path("shapes", i), base_dir);
  }
  if (top.has("media")) {
    const json& media = top.array("media");
    for (size_t i = 0; i < media.size(); ++i) load_medium(s, media[i], element_path("media", i), base_dir, frame);
  }
  if (top.has("lights")) {
    const json& lights = top.array("lights");
    for (size_t i = 0; i < lights.size(); ++i) load_light(s, lights[i], element_path("lights", i));
  }
  scene = std::move(s);
}

void load_scene_file(Scene& scene, const std::string& path, int frame) {
  const std::string text = scene_detail::read_text_file(path, "scene file", scene_detail::kMaxSceneFileBytes);
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
  try {
    if (extension == ".xml") {
      if (frame != 0) bad_value("scene", "frame " + std::to_string(frame) + " asked of a Mitsuba scene (a still scene)");
      load_scene_mitsuba(scene, text, path);
      return;
    }
    load_scene_json(scene, text, base_dir, frame);
  } catch (const Error& e) {
    fail(e.code, "scene file " + squote(path) + ": " + e.what());
  }
}

}  // namespace vrc
