// The Mitsuba 3 XML scene loader (docs/scene-format.md, "Mitsuba 3 scenes"). It builds the same
// Scene the JSON loader builds, in Mitsuba's units and conventions. Strict: every element and
// parameter is either represented, or represented by a documented approximation with one warning
// line on stderr, or refused with the element and its line; a parameter nothing reads is an error,
// so nothing is dropped silently. XML by tinyxml2 (Debian's libtinyxml2-dev), which keeps lines.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include <tinyxml2.h>
#include "core/error.h"
#include "math/mat4.h"
#include "scene/checks.h"
#include "scene/mitsuba_vol.h"
#include "scene/scene.h"

namespace vrc {
namespace {

using scene_detail::fmt;
using scene_detail::squote;
using tinyxml2::XMLElement;

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

const std::set<std::string> kPropertyTags = {"float", "integer", "boolean", "string", "rgb",
                                             "spectrum", "point", "vector", "transform"};

// What the whole load shares: the documents (includes too), the defaults, the ids, the warnings.
struct Context {
  Scene scene;
  std::vector<std::unique_ptr<tinyxml2::XMLDocument>> documents;
  std::map<const tinyxml2::XMLDocument*, std::string> file_of;  // for messages and relative paths
  std::string main_file;
  std::map<std::string, std::string> defaults;  // <default name value>: $name
  std::map<std::string, const XMLElement*> ids;
  std::set<std::string> warned;  // one warning line per kind of approximation

  // "line 12" in the main file, "'other.xml' line 12" in an included one.
  std::string where(const XMLElement* e) const {
    const std::string& file = file_of.at(e->GetDocument());
    return (file == main_file ? std::string() : squote(file) + " ") + "line " + std::to_string(e->GetLineNum());
  }
  std::string dir_of(const XMLElement* e) const { return fs::path(file_of.at(e->GetDocument())).parent_path().string(); }

  // An attribute with $name replaced by the defaults; "" when absent.
  std::string attr(const XMLElement* e, const char* name) const {
    const char* raw = e->Attribute(name);
    if (!raw) return {};
    std::string s = raw, out;
    for (size_t i = 0; i < s.size(); ++i) {
      if (s[i] != '$') {
        out += s[i];
        continue;
      }
      size_t j = i + 1;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      const std::string key = s.substr(i + 1, j - i - 1);
      const auto it = defaults.find(key);
      if (key.empty() || it == defaults.end())
        fail(VRC_ERROR_PARSE, where(e) + ": <" + e->Name() + "> uses $" + key + ", which no <default> defines");
      out += it->second;
      i = j - 1;
    }
    return out;
  }
};

std::string resolve(const std::string& file, const std::string& dir) {
  const fs::path p(file);
  return (p.is_absolute() || dir.empty() ? p : fs::path(dir) / p).string();
}

// Comma- or space-separated numbers.
std::vector<double> numbers(const std::string& text) {
  std::vector<double> out;
  std::string s = text;
  for (char& c : s)
    if (c == ',') c = ' ';
  std::istringstream in(s);
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() + tok.size()) return {};
    out.push_back(v);
  }
  return out;
}

// One object element (<shape>, <bsdf>, ...) and its children: parameters by name and nested
// objects (refs resolved). Reading a parameter marks it; finish() refuses any left unread.
class Node {
 public:
  Node(Context& c, const XMLElement* e) : c_(c), e_(e) {
    tag = e->Name();
    type = c.attr(e, "type");
    for (const XMLElement* k = e->FirstChildElement(); k; k = k->NextSiblingElement()) {
      const std::string t = k->Name();
      if (kPropertyTags.count(t)) {
        const std::string name = c.attr(k, "name");
        if (name.empty()) fail(VRC_ERROR_PARSE, c.where(k) + ": <" + t + "> needs a name");
        if (props_.count(name)) fail(VRC_ERROR_PARSE, c.where(k) + ": parameter " + squote(name) + " given twice in " + label());
        props_[name] = k;
      } else if (t == "ref") {
        const std::string id = c.attr(k, "id");
        const auto it = c.ids.find(id);
        if (it == c.ids.end()) fail(VRC_ERROR_PARSE, c.where(k) + ": <ref id=" + squote(id) + ">: no object has this id");
        children_.push_back({c.attr(k, "name"), it->second, k, false});
      } else {
        children_.push_back({c.attr(k, "name"), k, k, false});
      }
    }
  }

  std::string tag, type;
  const XMLElement* element() const { return e_; }
  Context& context() const { return c_; }
  std::string label() const { return "<" + tag + (type.empty() ? "" : " type=\"" + type + "\"") + ">"; }
  std::string at() const { return c_.where(e_) + ": " + label(); }
  [[noreturn]] void refuse(const std::string& why) const { fail(VRC_ERROR_INVALID_ARGUMENT, at() + ": " + why); }
  void warn(const std::string& kind, const std::string& what) const {
    if (c_.warned.insert(kind).second) std::fprintf(stderr, "vrc: warning: %s: %s\n", at().c_str(), what.c_str());
  }

  bool has(const std::string& name) const { return props_.count(name) != 0; }

  double number(const std::string& name, double fallback) {
    const XMLElement* p = take(name);
    if (!p) return fallback;
    const std::string t = p->Name();
    if (t != "float" && t != "integer") bad(p, "expected a <float>");
    return scalar(p);
  }
  int integer(const std::string& name, int fallback) {
    const XMLElement* p = take(name);
    if (!p) return fallback;
    const double v = scalar(p);
    if (std::string(p->Name()) != "integer" || v != std::floor(v) || std::fabs(v) > 2e9) bad(p, "expected an <integer>");
    return int(v);
  }
  bool boolean(const std::string& name, bool fallback) {
    const XMLElement* p = take(name);
    if (!p) return fallback;
    const std::string v = c_.attr(p, "value");
    if (std::string(p->Name()) != "boolean" || (v != "true" && v != "false")) bad(p, "expected <boolean value=\"true|false\">");
    return v == "true";
  }
  std::string string(const std::string& name, const std::string& fallback) {
    const XMLElement* p = take(name);
    if (!p) return fallback;
    if (std::string(p->Name()) != "string") bad(p, "expected a <string>");
    return c_.attr(p, "value");
  }
  // A colour: <rgb>, <float> (grey) or a <spectrum> with one value; textures and spectral data are refused.
  vec3 colour(const std::string& name, const vec3& fallback) {
    const XMLElement* p = take(name);
    if (!p) {
      for (Child& k : children_)
        if (k.name == name && !k.used)
          fail(VRC_ERROR_INVALID_ARGUMENT, c_.where(k.ref) + ": <" + k.element->Name() + " type=\"" +
                                               c_.attr(k.element, "type") + "\"> as " + squote(name) + " of " + label() +
                                               ": textures are not supported (vrc's coefficients are constant colours)");
      return fallback;
    }
    const std::string t = p->Name();
    const std::string value = c_.attr(p, "value");
    std::vector<double> v = numbers(value);
    if (t == "spectrum" && v.empty() && value.find(':') != std::string::npos)
      bad(p, "spectral data (wavelength:value pairs) is not supported; give an <rgb>");
    if (t == "spectrum" && c_.attr(p, "filename") != "") bad(p, "spectral data from a file is not supported; give an <rgb>");
    if ((t != "rgb" && t != "float" && t != "spectrum") || !(v.size() == 1 || (v.size() == 3 && t == "rgb")))
      bad(p, "expected <rgb value=\"r, g, b\">, <float> or <spectrum value=\"v\">");
    if (v.size() == 1) v = {v[0], v[0], v[0]};
    const vec3 out{float(v[0]), float(v[1]), float(v[2])};
    if (!all_finite(out)) bad(p, "not finite");
    return out;
  }
  dvec3 point(const std::string& name, const dvec3& fallback) {
    const XMLElement* p = take(name);
    if (!p) return fallback;
    const std::string t = p->Name();
    if (t != "point" && t != "vector") bad(p, "expected a <point> or <vector>");
    return xyz(c_, p, 0.0);
  }
  Mat4 transform(const std::string& name) {
    const XMLElement* p = take(name);
    if (!p) return Mat4();
    if (std::string(p->Name()) != "transform") bad(p, "expected a <transform>");
    return parse_transform(c_, p);
  }

  // The nested object of this tag (optionally named), or none; two of one kind are refused.
  std::unique_ptr<Node> object(const std::string& child_tag, const std::string& name = "") {
    Child* found = nullptr;
    for (Child& k : children_)
      if (!k.used && k.element->Name() == child_tag && (name.empty() || k.name == name || k.name.empty())) {
        if (!name.empty() && k.name.empty() && child_tag == "medium") continue;  // media are always named
        if (found) fail(VRC_ERROR_INVALID_ARGUMENT, c_.where(k.ref) + ": a second <" + child_tag + "> in " + label());
        found = &k;
      }
    if (!found) return nullptr;
    found->used = true;
    return std::make_unique<Node>(c_, found->element);
  }
  const XMLElement* ref_line(const std::string& child_tag) const {
    for (const Child& k : children_)
      if (k.element->Name() == child_tag) return k.ref;
    return e_;
  }

  // Refuses the first parameter or nested object nothing read.
  void finish() const {
    for (const auto& [name, p] : props_)
      if (!read_.count(name))
        fail(VRC_ERROR_INVALID_ARGUMENT, c_.where(p) + ": <" + p->Name() + " name=\"" + name + "\"> in " + label() +
                                             ": not a parameter vrc reads (not supported)");
    for (const Child& k : children_)
      if (!k.used)
        fail(VRC_ERROR_INVALID_ARGUMENT, c_.where(k.ref) + ": <" + k.element->Name() +
                                             (c_.attr(k.element, "type").empty() ? "" : " type=\"" + c_.attr(k.element, "type") + "\"") +
                                             ">" + (k.name.empty() ? "" : " as " + squote(k.name)) + " in " + label() +
                                             " is not supported");
  }

  static dvec3 xyz(const Context& c, const XMLElement* p, double fallback) {
    if (p->Attribute("value")) {
      const std::vector<double> v = numbers(c.attr(p, "value"));
      if (v.size() == 3) return {v[0], v[1], v[2]};
      if (v.size() == 1) return {v[0], v[0], v[0]};
      bad(c, p, "value must hold 1 or 3 numbers");
    }
    dvec3 out(fallback);
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a)
      if (p->Attribute(axes[a])) {
        const std::vector<double> v = numbers(c.attr(p, axes[a]));
        if (v.size() != 1) bad(c, p, std::string(axes[a]) + " must be a number");
        (a == 0 ? out.x : a == 1 ? out.y : out.z) = v[0];
      }
    return out;
  }

  static Mat4 parse_transform(const Context& c, const XMLElement* t) {
    Mat4 m;
    for (const XMLElement* op = t->FirstChildElement(); op; op = op->NextSiblingElement()) {
      const std::string n = op->Name();
      Mat4 step;
      if (n == "translate") {
        step = translation(xyz(c, op, 0.0));
      } else if (n == "scale") {
        step = scaling(xyz(c, op, 1.0));
      } else if (n == "rotate") {
        const dvec3 axis = xyz(c, op, 0.0);
        const std::vector<double> angle = numbers(c.attr(op, "angle"));
        if (angle.size() != 1 || !(length(axis) > 0)) bad(c, op, "needs a non-zero axis and an angle");
        step = rotation(axis, angle[0]);
      } else if (n == "matrix") {
        const std::vector<double> v = numbers(c.attr(op, "value"));
        if (v.size() != 16 && v.size() != 9) bad(c, op, "value must hold 16 (4 x 4) or 9 (3 x 3) numbers");
        const int k = v.size() == 16 ? 4 : 3;
        for (int r = 0; r < k; ++r)
          for (int col = 0; col < k; ++col) step.m[r][col] = v[size_t(r * k + col)];
      } else if (n == "lookat") {
        auto vec = [&](const char* key, bool required) {
          const std::vector<double> v = numbers(c.attr(op, key));
          if (v.size() != 3) {
            if (!required) return dvec3(0, 1, 0);
            bad(c, op, std::string(key) + " must hold 3 numbers");
          }
          return dvec3(v[0], v[1], v[2]);
        };
        const dvec3 origin = vec("origin", true), target = vec("target", true), up = vec("up", false);
        if (!(length(target - origin) > 0) || !(length(cross(up, normalize(target - origin))) > 1e-9))
          bad(c, op, "origin equals target, or up is parallel to the view");
        step = look_at(origin, target, up);
      } else {
        bad(c, op, "not a transform operation (translate, rotate, scale, matrix, lookat)");
      }
      m = step * m;
    }
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col)
        if (!std::isfinite(m.m[r][col])) bad(c, t, "not finite");
    if (!m.affine()) bad(c, t, "a projective matrix (its last row is not 0 0 0 1)");
    return m;
  }

 private:
  struct Child {
    std::string name;
    const XMLElement* element;  // the object (a ref's target)
    const XMLElement* ref;      // where it is written (the <ref> itself)
    bool used;
  };

  const XMLElement* take(const std::string& name) {
    const auto it = props_.find(name);
    if (it == props_.end()) return nullptr;
    read_.insert(name);
    return it->second;
  }
  double scalar(const XMLElement* p) const {
    const std::vector<double> v = numbers(c_.attr(p, "value"));
    if (v.size() != 1 || !std::isfinite(v[0])) bad(p, "value must be one finite number");
    return v[0];
  }
  [[noreturn]] void bad(const XMLElement* p, const std::string& why) const {
    fail(VRC_ERROR_PARSE, c_.where(p) + ": <" + p->Name() + " name=" + squote(c_.attr(p, "name")) + "> in " + label() +
                              ": " + why);
  }
  [[noreturn]] static void bad(const Context& c, const XMLElement* p, const std::string& why) {
    fail(VRC_ERROR_PARSE, c.where(p) + ": <" + p->Name() + ">: " + why);
  }

  Context& c_;
  const XMLElement* e_;
  std::map<std::string, const XMLElement*> props_;
  std::set<std::string> read_;
  std::vector<Child> children_;
};

// ---- shapes -----------------------------------------------------------------------------------

void transform_mesh(Mesh& mesh, const Mat4& m) {
  for (vec3& p : mesh.positions) p = vec3(m.point(dvec3(p)));
}

void reverse_winding(Mesh& mesh) {
  for (size_t t = 0; t < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
}

// Whether the linear part is a rotation times one positive scale (within rounding); *scale receives it.
bool similarity(const Mat4& m, double* scale) {
  const dvec3 a = m.column(0), b = m.column(1), c = m.column(2);
  const double s = length(a), tol = 1e-5 * s;
  *scale = s;
  return s > 0 && std::fabs(length(b) - s) <= tol && std::fabs(length(c) - s) <= tol && std::fabs(dot(a, b)) <= tol * s &&
         std::fabs(dot(a, c)) <= tol * s && std::fabs(dot(b, c)) <= tol * s && m.det3() > 0;
}

// A mesh file's text (OBJ or PLY) and whether it carries vertex normals Mitsuba would shade with.
Mesh mesh_from_file(Node& n, bool* has_normals) {
  const std::string file = n.string("filename", "");
  if (file.empty()) n.refuse("needs <string name=\"filename\">");
  const std::string path = resolve(file, n.context().dir_of(n.element()));
  if (n.type == "obj") {
    const std::string text = scene_detail::read_text_file(path, "OBJ file", scene_detail::kMaxObjFileBytes);
    *has_normals = text.rfind("vn ", 0) == 0 || text.find("\nvn ") != std::string::npos;
    return parse_obj(text, path);
  }
  const std::string text = scene_detail::read_text_file(path, "PLY file", scene_detail::kMaxObjFileBytes);
  const size_t header = text.find("end_header");
  *has_normals = text.substr(0, header).find("property float nx") != std::string::npos ||
                 text.substr(0, header).find("property double nx") != std::string::npos;
  return parse_ply(text, path);
}

Mesh shape_geometry(Node& n) {
  const Mat4 to_world = n.transform("to_world");
  Mesh mesh;
  if (n.type == "obj" || n.type == "ply") {
    bool has_normals = false;
    mesh = mesh_from_file(n, &has_normals);
    const bool face_normals = n.boolean("face_normals", false);
    if (has_normals && !face_normals)
      n.warn("normals", "the mesh's vertex normals are not used: vrc shades triangles with their face normals "
                        "(<boolean name=\"face_normals\" value=\"true\"> is exact)");
    transform_mesh(mesh, to_world);
    if (n.boolean("flip_normals", false)) reverse_winding(mesh);
    return mesh;
  }
  if (n.type == "rectangle" || n.type == "disk") {
    mesh = n.type == "rectangle" ? make_rectangle(vec3(0.0f), vec3(1, 0, 0), vec3(0, 1, 0)) : make_disk(vec3(0.0f), 1.0f);
    transform_mesh(mesh, to_world);
    // The front is where Mitsuba's normal points: to_world applied to +z as a normal.
    if (to_world.det3() < 0) reverse_winding(mesh);
    if (n.boolean("flip_normals", false)) reverse_winding(mesh);
    return mesh;
  }
  if (n.type == "cube") {
    mesh = make_box(vec3(-1.0f), vec3(1.0f));
    transform_mesh(mesh, to_world);
    if (n.boolean("flip_normals", false)) reverse_winding(mesh);
    return mesh;
  }
  if (n.type == "sphere") {
    const dvec3 center = n.point("center", dvec3(0.0));
    const double radius = n.number("radius", 1.0);
    if (!(radius > 0)) n.refuse("radius = " + fmt(float(radius)) + " must be > 0");
    double s = 1;
    if (!similarity(to_world, &s)) n.refuse("to_world must rotate, translate and scale uniformly (a sphere stays a sphere)");
    if (n.boolean("flip_normals", false)) n.refuse("flip_normals on a sphere is not supported");
    if (!to_world.rotates()) return make_sphere(vec3(to_world.point(center)), float(radius * s));
    mesh = make_sphere(vec3(0.0f), 1.0f);
    transform_mesh(mesh, to_world * translation(center) * scaling(dvec3(radius)));
    return mesh;
  }
  n.refuse("this shape type is not supported (obj, ply, rectangle, cube, sphere, disk)");
}

struct Surface {
  bool null = false;  // medium boundaries and invisible shapes
  vec3 albedo{0.5f};
};

Surface read_bsdf(Node& shape) {
  Surface out;
  std::unique_ptr<Node> b = shape.object("bsdf");
  if (!b) {
    shape.warn("one-sided", "no BSDF: Mitsuba's default one-sided diffuse 0.5 is used as vrc's two-sided diffuse "
                            "(the same wherever no light reaches the back faces)");
    return out;
  }
  bool two_sided = false;
  if (b->type == "twosided") {
    std::unique_ptr<Node> inner = b->object("bsdf");
    if (!inner) b->refuse("needs a nested <bsdf>");
    b->finish();
    b = std::move(inner);
    two_sided = true;
  }
  if (b->type == "null" && !two_sided) {
    out.null = true;
  } else if (b->type == "diffuse") {
    out.albedo = b->colour("reflectance", vec3(0.5f));
    if (!two_sided)
      b->warn("one-sided", "a one-sided diffuse BSDF is used as vrc's two-sided diffuse (the same wherever no light "
                           "reaches the back faces; wrap it in <bsdf type=\"twosided\"> to say so)");
  } else {
    b->refuse("not supported: vrc's surfaces are diffuse (diffuse, twosided diffuse, null)");
  }
  b->finish();
  return out;
}

// ---- media ------------------------------------------------------------------------------------

float read_phase(Node& medium) {
  std::unique_ptr<Node> p = medium.object("phase");
  if (!p || p->type == "isotropic") {
    if (p) p->finish();
    return 0.0f;
  }
  if (p->type != "hg") p->refuse("not supported (isotropic, hg)");
  const double g = p->number("g", 0.8);  // Mitsuba's default
  if (!(std::fabs(g) < 1.0)) p->refuse("g = " + fmt(float(g)) + " must satisfy |g| < 1");
  p->finish();
  return float(g);
}

// A gridvolume's density with Mitsuba's placement and filtering: the grid fills the unit cube
// [0, 1]^3 mapped by to_world (the box stored in the .vol is not used, as in Mitsuba 3), voxel
// centres at the cell centres, trilinear, clamped at the edges (one replicated layer reproduces
// the clamp inside the box). RGB grids must be one density times a colour: *colour receives it.
std::shared_ptr<const DensityGrid> read_gridvolume(Node& v, vec3* colour, vec3* box_lo, vec3* box_hi) {
  if (v.type != "gridvolume") v.refuse("not supported as sigma_t (gridvolume, or a constant <float>/<rgb>)");
  const std::string file = v.string("filename", "");
  if (file.empty()) v.refuse("needs <string name=\"filename\">");
  const std::string path = resolve(file, v.context().dir_of(v.element()));
  const Mat4 to_world = v.transform("to_world");
  if (to_world.rotates()) v.refuse("a rotated or sheared to_world is not supported (vrc's grids are axis-aligned)");
  const dvec3 lo = to_world.point(dvec3(0.0)), size(to_world.m[0][0], to_world.m[1][1], to_world.m[2][2]);
  if (!(size.x > 0 && size.y > 0 && size.z > 0)) v.refuse("to_world must scale by positive factors");
  const std::string filter = v.string("filter_type", "trilinear");
  if (filter != "trilinear") v.refuse("filter_type " + squote(filter) + " is not supported (trilinear)");
  const std::string wrap = v.string("wrap_mode", "clamp");
  if (wrap != "clamp") v.refuse("wrap_mode " + squote(wrap) + " is not supported (clamp)");
  v.boolean("raw", false);  // RGB variants read grid values as they are either way
  v.finish();

  *box_lo = vec3(lo);
  *box_hi = vec3(lo + size);
  *colour = vec3(1.0f);
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".vdb") {
    // vrc's grid path (not Mitsuba's: it reads only .vol): the file's own transform, then to_world's
    // scale and translation.
    GridPlacement place;
    place.to_world = Transform::scaling(size).then(Transform::translation(lo));
    // Outside its voxels the density is the grid's background, as in JSON: any boundary will do.
    *box_lo = vec3(-INFINITY), *box_hi = vec3(INFINITY);
    return load_density_grid_shared(path, "", place);
  }
  const VolGrid g = load_mitsuba_vol(path);
  if (g.channels != 1 && g.channels != 3)
    v.refuse(squote(path) + " has " + std::to_string(g.channels) + " channels (1 or 3 for sigma_t)");
  // RGB: the channel with the largest sum is the density, the others must be proportional to it.
  int ref = 0;
  if (g.channels == 3) {
    double sum[3] = {0, 0, 0};
    for (size_t i = 0; i < g.values.size(); ++i) sum[i % 3] += g.values[i];
    for (int ch = 1; ch < 3; ++ch)
      if (sum[ch] > sum[ref]) ref = ch;
    if (!(sum[ref] > 0)) v.refuse(squote(path) + " is zero everywhere");
    float ratio[3];
    for (int ch = 0; ch < 3; ++ch) ratio[ch] = float(sum[ch] / sum[ref]);
    float peak = 0;
    for (float x : g.values) peak = std::max(peak, x);
    for (size_t i = 0; i < g.values.size(); ++i)
      if (std::fabs(g.values[i] - ratio[i % 3] * g.values[i - i % 3 + size_t(ref)]) > 1e-5f * peak)
        v.refuse(squote(path) + ": its colour channels are not proportional (a colour that varies in space), "
                 "which vrc's sigma_t * density cannot represent");
    *colour = vec3(ratio[0], ratio[1], ratio[2]);
  }
  const int px = g.nx + 2, py = g.ny + 2, pz = g.nz + 2;
  std::vector<float> padded(size_t(px) * py * pz);
  auto clampi = [](int i, int n) { return i < 0 ? 0 : i >= n ? n - 1 : i; };
  for (int z = 0; z < pz; ++z)
    for (int y = 0; y < py; ++y)
      for (int x = 0; x < px; ++x)
        padded[size_t(x) + size_t(px) * (size_t(y) + size_t(py) * z)] =
            g.at(clampi(x - 1, g.nx), clampi(y - 1, g.ny), clampi(z - 1, g.nz), ref);
  GridPlacement place;
  place.to_world = Transform::scaling(dvec3(size.x / g.nx, size.y / g.ny, size.z / g.nz))
                       .then(Transform::translation(lo));
  return density_grid_from_dense(padded.data(), px, py, pz, vec3(-1.0f), 1.0f, place,
                                 fs::path(path).filename().string());
}

// *grid_lo / *grid_hi (optional) receive a grid medium's world box.
Medium read_medium(Node& m, vec3* grid_lo = nullptr, vec3* grid_hi = nullptr) {
  Medium medium;
  medium.name = m.context().attr(m.element(), "id");
  if (m.type != "homogeneous" && m.type != "heterogeneous")
    m.refuse("not supported (homogeneous, heterogeneous)");
  const double scale = m.number("scale", 1.0);
  if (!(scale >= 0)) m.refuse("scale must be >= 0");
  medium.g = read_phase(m);
  m.boolean("sample_emitters", true);  // a sampling choice: no effect on the image's expectation
  m.boolean("has_spectral_extinction", true);
  if (m.type == "homogeneous") {
    if (m.has("sigma_a") || m.has("sigma_s")) {
      // Mitsuba 0.6's form (Mitsuba 3 reads sigma_t and albedo): sigma_t = sigma_a + sigma_s.
      if (m.has("sigma_t") || m.has("albedo")) m.refuse("give sigma_t and albedo, or sigma_a and sigma_s, not both");
      const vec3 a = m.colour("sigma_a", vec3(0.0f)), s = m.colour("sigma_s", vec3(0.0f));
      medium.sigma_t = a + s;
      for (int ch = 0; ch < 3; ++ch)
        medium.albedo[ch] = medium.sigma_t[ch] > 0 ? s[ch] / medium.sigma_t[ch] : 0.0f;
    } else {
      medium.sigma_t = m.colour("sigma_t", vec3(1.0f));
      medium.albedo = m.colour("albedo", vec3(0.75f));
    }
    medium.kind = MediumKind::Homogeneous;
  } else {
    medium.albedo = m.colour("albedo", vec3(0.75f));
    if (m.has("sigma_t")) {
      medium.sigma_t = m.colour("sigma_t", vec3(1.0f));
      medium.kind = MediumKind::Homogeneous;  // a constant sigma_t
    } else {
      std::unique_ptr<Node> grid = m.object("volume", "sigma_t");
      if (!grid) m.refuse("needs sigma_t (a <volume type=\"gridvolume\" name=\"sigma_t\"> or a constant)");
      vec3 colour, lo, hi;
      medium.density = read_gridvolume(*grid, &colour, &lo, &hi);
      if (grid_lo) *grid_lo = lo, *grid_hi = hi;
      medium.sigma_t = colour;
      medium.kind = MediumKind::Heterogeneous;
    }
    if (m.object("volume", "albedo")) m.refuse("an albedo grid is not supported (vrc's albedo is constant)");
  }
  medium.sigma_t = medium.sigma_t * float(scale);
  m.finish();
  scene_detail::check_medium(medium, m.at());
  return medium;
}

// ---- emitters, sensor, integrator ---------------------------------------------------------------

void read_emitter(Context& c, Node& e) {
  Light light;
  const Mat4 to_world = e.transform("to_world");
  if (e.type == "point") {
    light.type = LightType::Point;
    light.position = vec3(e.has("position") ? e.point("position", dvec3(0.0)) : to_world.point(dvec3(0.0)));
    light.intensity = e.colour("intensity", vec3(1.0f));
  } else if (e.type == "spot") {
    light.type = LightType::Spot;
    light.position = vec3(to_world.point(dvec3(0.0)));
    const dvec3 axis = to_world.vector(dvec3(0, 0, 1));
    if (!(length(axis) > 0)) e.refuse("to_world leaves no direction");
    light.direction = vec3(normalize(axis));
    light.intensity = e.colour("intensity", vec3(1.0f));
    light.cutoff_angle = float(e.number("cutoff_angle", 20.0));
    light.beam_width = float(e.number("beam_width", 0.75 * light.cutoff_angle));
    if (!(light.cutoff_angle > 0 && light.cutoff_angle <= 90))
      e.refuse("cutoff_angle = " + fmt(light.cutoff_angle) + " must be in (0, 90] degrees");
  } else if (e.type == "directional") {
    light.type = LightType::Directional;
    const dvec3 d = e.has("direction") ? e.point("direction", dvec3(0.0)) : to_world.vector(dvec3(0, 0, 1));
    if (!(length(d) > 0)) e.refuse("direction must be non-zero");
    light.direction = vec3(normalize(d));
    light.intensity = e.colour("irradiance", vec3(1.0f));
  } else if (e.type == "constant") {
    // vrc's constant environment: the same radiance from every direction (at most one per scene).
    light.type = LightType::Constant;
    light.intensity = e.colour("radiance", vec3(1.0f));
    for (const Light& other : c.scene.lights)
      if (other.type == LightType::Constant)
        e.refuse("a scene has at most one constant environment (add their radiances into one)");
  } else if (e.type == "envmap") {
    e.refuse("an environment map is not supported (a 'constant' emitter is)");
  } else if (e.type == "area") {
    e.refuse("an area emitter belongs inside a <shape>");
  } else {
    e.refuse("not supported (point, spot, directional; area inside a shape)");
  }
  e.finish();
  scene_detail::check_light(light, e.at());
  c.scene.lights.push_back(light);
}

void read_sensor(Context& c, Node& s) {
  if (s.type != "perspective") s.refuse("not supported (perspective)");
  const Mat4 m = s.transform("to_world");
  const dvec3 origin = m.point(dvec3(0.0)), dir = m.vector(dvec3(0, 0, 1)), up = m.vector(dvec3(0, 1, 0)),
              left = m.vector(dvec3(1, 0, 0));
  const double tol = 1e-4 * length(dir);
  if (!(length(dir) > 0) || std::fabs(length(up) - length(dir)) > tol || std::fabs(length(left) - length(dir)) > tol ||
      std::fabs(dot(dir, up)) > tol * length(dir) || std::fabs(dot(dir, left)) > tol * length(dir) || m.det3() < 0)
    s.refuse("to_world must be a rotation and translation (no scale, shear or mirror)");
  Camera cam = c.scene.camera;
  cam.origin = vec3(origin);
  cam.target = vec3(origin + normalize(dir));
  cam.up = vec3(normalize(up));
  if (s.has("focal_length")) s.refuse("focal_length is not supported: give fov");
  if (!s.has("fov")) s.refuse("needs <float name=\"fov\"> (Mitsuba's 50 mm focal-length default is not read)");
  const double fov = s.number("fov", 45.0);
  if (!(fov > 0 && fov < 180)) s.refuse("fov = " + fmt(float(fov)) + " must be in (0, 180)");
  const std::string axis = s.string("fov_axis", "x");
  const double near_clip = s.number("near_clip", 1e-2);
  s.number("far_clip", 1e4);
  if (s.number("principal_point_offset_x", 0) != 0 || s.number("principal_point_offset_y", 0) != 0)
    s.refuse("a principal point offset is not supported");
  if (auto medium = s.object("medium")) {
    // vrc finds the medium around the camera from the media's boundaries.
    if (near_clip > 1e-3)
      s.warn("near_clip", "vrc's camera rays start at the eye, Mitsuba's at near_clip = " + fmt(float(near_clip)) +
                              " m: inside a medium Mitsuba leaves out that slab");
  }
  if (auto sampler = s.object("sampler")) {
    // Samples per pixel are a renderer option in vrc (--spp); the sampler is not part of the scene.
    sampler->number("sample_count", 4);
    sampler->number("seed", 0);
    sampler->finish();
  }
  std::unique_ptr<Node> film = s.object("film");
  cam.width = 768, cam.height = 576;  // Mitsuba's hdrfilm defaults
  if (film) {
    if (film->type != "hdrfilm") film->refuse("not supported (hdrfilm)");
    cam.width = film->integer("width", 768);
    cam.height = film->integer("height", 576);
    for (const char* k : {"crop_offset_x", "crop_offset_y", "crop_width", "crop_height"})
      if (film->has(k)) film->refuse(std::string(k) + " is not supported");
    film->string("pixel_format", "rgb");
    film->string("component_format", "float16");
    film->string("file_format", "openexr");
    film->boolean("sample_border", false);
    std::unique_ptr<Node> rfilter = film->object("rfilter");
    if (!rfilter || rfilter->type != "box")
      (rfilter ? *rfilter : *film)
          .warn("rfilter", "vrc reconstructs pixels with a box filter; Mitsuba's " +
                               (rfilter ? squote(rfilter->type) : std::string("default 'gaussian'")) +
                               " filter blurs by a pixel or so (image means are the same)");
    if (rfilter) rfilter->number("radius", 0.5), rfilter->number("stddev", 0.5), rfilter->number("B", 0), rfilter->number("C", 0), rfilter->integer("lobes", 3), rfilter->finish();
    film->finish();
  }
  if (cam.width < 1 || cam.height < 1 || cam.width > scene_detail::kMaxResolution || cam.height > scene_detail::kMaxResolution)
    s.refuse("film size " + std::to_string(cam.width) + " x " + std::to_string(cam.height) + " out of [1, " +
             std::to_string(scene_detail::kMaxResolution) + "]");
  // vrc's fov is horizontal: tan(fov_x / 2) = tan(fov_a / 2) * (width / extent along axis a).
  const double w = cam.width, h = cam.height;
  double ratio = 1;
  if (axis == "x") ratio = 1;
  else if (axis == "y") ratio = w / h;
  else if (axis == "diagonal") ratio = w / std::sqrt(w * w + h * h);
  else if (axis == "smaller") ratio = w <= h ? 1 : w / h;
  else if (axis == "larger") ratio = w >= h ? 1 : w / h;
  else s.refuse("fov_axis " + squote(axis) + " is not one of x, y, diagonal, smaller, larger");
  cam.fov_degrees = float(2.0 * std::atan(std::tan(fov * kPi / 360.0) * ratio) * 180.0 / kPi);
  s.finish();
  try {
    scene_detail::check_camera(cam);
  } catch (const Error& e) {
    s.refuse(e.what());
  }
  c.scene.camera = cam;
}

void read_integrator(Node& n) {
  if (n.type != "volpath" && n.type != "volpathmis")
    n.refuse("not supported (volpath, volpathmis: vrc's integrators solve the volume rendering equation)");
  const int max_depth = n.integer("max_depth", -1);
  if (max_depth == 0 || max_depth == 1 || max_depth < -1)
    n.refuse("max_depth = " + std::to_string(max_depth) + " (emitters seen directly only) is not supported");
  if (max_depth > 1)
    n.warn("max_depth", "max_depth = " + std::to_string(max_depth) + " is not part of a vrc scene: paths are bounded by "
                        "the renderer option max_depth (pt, default 1024); pass vrc-render --max-depth " +
                        std::to_string(max_depth - 1) + " for Mitsuba's bound");
  n.integer("rr_depth", 5);  // Russian roulette changes noise, not the expectation
  if (n.boolean("hide_emitters", false)) n.refuse("hide_emitters is not supported");
  n.finish();
}

// ---- shapes into the scene ------------------------------------------------------------------------

void read_shape(Context& c, Node& n) {
  Mesh mesh = shape_geometry(n);
  mesh.name = c.attr(n.element(), "id");
  const Surface surface = read_bsdf(n);
  vec3 emission(0.0f);
  if (std::unique_ptr<Node> e = n.object("emitter")) {
    if (e->type != "area") e->refuse("not supported on a shape (area)");
    emission = e->colour("radiance", vec3(1.0f));
    e->finish();
    if (surface.null)
      e->refuse("an area emitter on a null BSDF lets light through it, vrc's emitters are opaque: give the shape a "
                "diffuse BSDF");
  }
  std::unique_ptr<Node> interior = n.object("medium", "interior");
  if (std::unique_ptr<Node> exterior = n.object("medium", "exterior")) {
    // vrc works out which medium surrounds each boundary from the geometry (docs: Mitsuba 3 scenes).
    read_medium(*exterior);
  }
  n.finish();
  const std::string label = n.at();
  if (interior) {
    if (!surface.null || max_component(emission) > 0)
      n.refuse("a shape that bounds a medium needs a null BSDF and no emitter in vrc (index-matched boundaries); "
               "give the surface its own shape");
    vec3 grid_lo(0.0f), grid_hi(0.0f);
    Medium medium = read_medium(*interior, &grid_lo, &grid_hi);
    if (medium.name.empty()) medium.name = mesh.name;
    scene_detail::check_closed_boundary(mesh, label);
    if (medium.kind == MediumKind::Heterogeneous) {
      // Beyond its box Mitsuba repeats a grid's edge voxels (clamp); vrc's grid ends there.
      const vec3 slack = 1e-4f * (grid_hi - grid_lo);
      for (const vec3& p : mesh.positions)
        if (!(p.x >= grid_lo.x - slack.x && p.y >= grid_lo.y - slack.y && p.z >= grid_lo.z - slack.z &&
              p.x <= grid_hi.x + slack.x && p.y <= grid_hi.y + slack.y && p.z <= grid_hi.z + slack.z))
          n.refuse("the boundary reaches outside its grid's box " + fmt(grid_lo) + " - " + fmt(grid_hi) +
                   " (where Mitsuba repeats the edge voxels): make the shape fit the grid");
    }
    mesh.material = -1;
    mesh.medium = int(c.scene.media.size());
    medium.boundary = int(c.scene.meshes.size());
    c.scene.meshes.push_back(std::move(mesh));
    c.scene.media.push_back(std::move(medium));
    return;
  }
  if (surface.null) return;  // an invisible shape that changes no medium: nothing to render
  Material material{surface.albedo, emission};
  scene_detail::check_material(material, label);
  if (max_component(emission) > 0) scene_detail::check_emitter_areas(mesh, label);
  mesh.material = int(c.scene.materials.size());
  c.scene.materials.push_back(material);
  c.scene.meshes.push_back(std::move(mesh));
}

// ---- documents ---------------------------------------------------------------------------------

const XMLElement* parse_document(Context& c, const std::string& text, const std::string& path) {
  auto doc = std::make_unique<tinyxml2::XMLDocument>(true, tinyxml2::COLLAPSE_WHITESPACE);
  if (doc->Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    fail(VRC_ERROR_PARSE, (path == c.main_file ? std::string() : squote(path) + " ") + "line " +
                              std::to_string(doc->ErrorLineNum()) + ": malformed XML (" + doc->ErrorName() + ")");
  const XMLElement* root = doc->RootElement();
  c.file_of[doc.get()] = path;
  if (!root || std::string(root->Name()) != "scene")
    fail(VRC_ERROR_PARSE, squote(path) + ": the root element must be <scene>");
  c.documents.push_back(std::move(doc));
  return root;
}

// The scene's top-level elements, <include>s replaced by their files' elements, <default>s read.
void collect(Context& c, const XMLElement* root, std::vector<const XMLElement*>& out, int depth) {
  for (const XMLElement* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    if (tag == "default") {
      const std::string name = c.attr(e, "name");
      if (name.empty()) fail(VRC_ERROR_PARSE, c.where(e) + ": <default> needs a name");
      c.defaults.emplace(name, c.attr(e, "value"));  // the first definition wins, like a -D value
      continue;
    }
    if (tag == "include") {
      if (depth > 16) fail(VRC_ERROR_PARSE, c.where(e) + ": <include> nested more than 16 deep (a cycle?)");
      const std::string path = resolve(c.attr(e, "filename"), c.dir_of(e));
      const std::string text = scene_detail::read_text_file(path, "included scene", scene_detail::kMaxSceneFileBytes);
      collect(c, parse_document(c, text, path), out, depth + 1);
      continue;
    }
    const std::string id = c.attr(e, "id");
    if (!id.empty()) {
      if (c.ids.count(id)) fail(VRC_ERROR_PARSE, c.where(e) + ": id " + squote(id) + " is used twice");
      c.ids[id] = e;
    }
    out.push_back(e);
  }
}

}  // namespace

void load_scene_mitsuba(Scene& scene, const std::string& xml_text, const std::string& path) {
  Context c;
  c.scene = scene;
  c.main_file = path;
  std::vector<const XMLElement*> top;
  collect(c, parse_document(c, xml_text, path), top, 0);
  int sensors = 0;
  for (const XMLElement* e : top) {
    Node n(c, e);
    if (n.tag == "shape") read_shape(c, n);
    else if (n.tag == "emitter") read_emitter(c, n);
    else if (n.tag == "sensor") {
      if (++sensors > 1) n.refuse("a second sensor (vrc renders one camera)");
      read_sensor(c, n);
    } else if (n.tag == "integrator") read_integrator(n);
    else if (n.tag == "bsdf" || n.tag == "medium" || n.tag == "texture" || n.tag == "phase") {
      // Declarations used through <ref>: read where they are referenced. An unreferenced medium or
      // BSDF is still checked, so that what is in the file is what vrc can render.
      if (n.tag == "medium") read_medium(n);
      else if (n.tag == "texture") n.refuse("textures are not supported (vrc's coefficients are constant colours)");
    } else n.refuse("not supported at the top level of a scene");
  }
  if (sensors == 0)
    fail(VRC_ERROR_INVALID_ARGUMENT, "no <sensor>: Mitsuba's default camera is not reproduced; add a perspective sensor");
  scene = std::move(c.scene);
}

}  // namespace vrc
