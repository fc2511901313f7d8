// The PLY reader (Stanford polygon format, ASCII and binary of either byte order): vertex
// positions x, y, z and the faces' vertex index lists; every other element and property is skipped
// by its declared type, so files with normals, colours or texture coordinates read too.
// Polygons are fanned from their first vertex, like the OBJ reader's.
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>
#include "core/error.h"
#include "scene/checks.h"
#include "scene/scene.h"

namespace vrc {
namespace {

using scene_detail::squote;

enum class Format { Ascii, Little, Big };

// A scalar type of the format and its size in bytes (0: not a PLY type name).
int type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

struct Property {
  std::string name;
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // non-empty: a list with this count type
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> properties;
};

class Reader {
 public:
  Reader(const std::string& data, size_t pos, Format format, const std::string& path)
      : data_(data), pos_(pos), format_(format), path_(path) {}

  // The next value of scalar type `type`, as a double.
  double value(const std::string& type) {
    if (format_ == Format::Ascii) return ascii_value();
    const int n = type_size(type);
    if (pos_ + size_t(n) > data_.size()) fail(VRC_ERROR_PARSE, "PLY file " + squote(path_) + ": ends inside its data");
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, size_t(n));
    pos_ += size_t(n);
    const bool host_little = [] {
      const uint16_t one = 1;
      unsigned char c;
      std::memcpy(&c, &one, 1);
      return c == 1;
    }();
    if ((format_ == Format::Little) != host_little)
      for (int i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    auto as = [&](auto v) {
      std::memcpy(&v, b, sizeof v);
      return double(v);
    };
    if (type == "char" || type == "int8") return as(int8_t());
    if (type == "uchar" || type == "uint8") return as(uint8_t());
    if (type == "short" || type == "int16") return as(int16_t());
    if (type == "ushort" || type == "uint16") return as(uint16_t());
    if (type == "int" || type == "int32") return as(int32_t());
    if (type == "uint" || type == "uint32") return as(uint32_t());
    if (type == "float" || type == "float32") return as(float());
    return as(double());
  }

 private:
  double ascii_value() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    const size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (start == pos_) fail(VRC_ERROR_PARSE, "PLY file " + squote(path_) + ": ends inside its data");
    const std::string token = data_.substr(start, pos_ - start);
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size())
      fail(VRC_ERROR_PARSE, "PLY file " + squote(path_) + ": " + squote(token) + " is not a number");
    return v;
  }

  const std::string& data_;
  size_t pos_;
  Format format_;
  const std::string& path_;
};

}  // namespace

Mesh parse_ply(const std::string& data, const std::string& path) {
  const std::string where = "PLY file " + squote(path);
  const size_t header_end = data.find("end_header");
  if (data.compare(0, 3, "ply") != 0 || header_end == std::string::npos)
    fail(VRC_ERROR_PARSE, where + ": not a PLY file (it must start with 'ply' and hold 'end_header')");
  size_t body = data.find('\n', header_end);
  body = body == std::string::npos ? data.size() : body + 1;

  std::istringstream header(data.substr(0, header_end));
  std::string line;
  std::getline(header, line);  // "ply"
  Format format = Format::Ascii;
  bool have_format = false;
  std::vector<Element> elements;
  int line_number = 1;
  while (std::getline(header, line)) {
    ++line_number;
    std::istringstream words(line);
    std::string key;
    words >> key;
    const std::string at = where + " line " + std::to_string(line_number);
    if (key.empty() || key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      std::string name, version;
      words >> name >> version;
      if (name == "ascii") format = Format::Ascii;
      else if (name == "binary_little_endian") format = Format::Little;
      else if (name == "binary_big_endian") format = Format::Big;
      else fail(VRC_ERROR_PARSE, at + ": unknown format " + squote(name));
      have_format = true;
    } else if (key == "element") {
      Element e;
      long long count = -1;
      words >> e.name >> count;
      if (e.name.empty() || count < 0) fail(VRC_ERROR_PARSE, at + ": malformed element line");
      e.count = size_t(count);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) fail(VRC_ERROR_PARSE, at + ": a property before any element");
      Property p;
      std::string t;
      words >> t;
      if (t == "list") words >> p.count_type >> p.type >> p.name;
      else p.type = t, words >> p.name;
      if (p.name.empty() || type_size(p.type) == 0 || (!p.count_type.empty() && type_size(p.count_type) == 0))
        fail(VRC_ERROR_PARSE, at + ": malformed property line " + squote(line));
      elements.back().properties.push_back(p);
    } else {
      fail(VRC_ERROR_PARSE, at + ": unknown header line " + squote(line));
    }
  }
  if (!have_format) fail(VRC_ERROR_PARSE, where + ": no 'format' line in the header");

  Mesh mesh;
  mesh.name = std::filesystem::path(path).stem().string();
  Reader in(data, body, format, path);
  bool have_vertices = false;
  for (const Element& e : elements) {
    const bool vertex = e.name == "vertex", face = e.name == "face";
    int axis[3] = {-1, -1, -1}, index_list = -1;
    for (size_t i = 0; i < e.properties.size(); ++i) {
      const Property& p = e.properties[i];
      if (vertex && p.count_type.empty() && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z')
        axis[p.name[0] - 'x'] = int(i);
      if (face && !p.count_type.empty() && (p.name == "vertex_indices" || p.name == "vertex_index")) index_list = int(i);
    }
    if (vertex && (axis[0] < 0 || axis[1] < 0 || axis[2] < 0))
      fail(VRC_ERROR_PARSE, where + ": the vertex element lacks one of the properties x, y, z");
    if (face && index_list < 0) fail(VRC_ERROR_PARSE, where + ": the face element has no vertex_indices list");
    if (vertex) have_vertices = true, mesh.positions.reserve(e.count);
    std::vector<uint32_t> polygon;
    for (size_t item = 0; item < e.count; ++item) {
      double xyz[3] = {0, 0, 0};
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        if (p.count_type.empty()) {
          const double v = in.value(p.type);
          for (int a = 0; a < 3; ++a)
            if (vertex && axis[a] == int(i)) xyz[a] = v;
          continue;
        }
        const double n = in.value(p.count_type);
        if (!(n >= 0 && n <= 1e6 && n == std::floor(n)))
          fail(VRC_ERROR_PARSE, where + ": " + e.name + " " + std::to_string(item) + " has a list of " +
                                    std::to_string(n) + " items");
        polygon.clear();
        for (size_t k = 0; k < size_t(n); ++k) {
          const double v = in.value(p.type);
          if (face && int(i) == index_list) {
            if (!(v >= 0 && v < double(mesh.positions.size())))
              fail(VRC_ERROR_PARSE, where + ": face " + std::to_string(item) + " names vertex " +
                                        std::to_string(static_cast<long long>(v)) + " of " + std::to_string(mesh.positions.size()) +
                                        (have_vertices ? "" : " (the faces come before the vertices)"));
            polygon.push_back(uint32_t(v));
          }
        }
        if (face && int(i) == index_list) {
          if (polygon.size() < 3)
            fail(VRC_ERROR_PARSE, where + ": face " + std::to_string(item) + " has fewer than 3 vertices");
          for (size_t k = 1; k + 1 < polygon.size(); ++k)
            mesh.indices.insert(mesh.indices.end(), {polygon[0], polygon[k], polygon[k + 1]});
        }
      }
      if (vertex) {
        const vec3 p{float(xyz[0]), float(xyz[1]), float(xyz[2])};
        if (!all_finite(p)) fail(VRC_ERROR_PARSE, where + ": vertex " + std::to_string(item) + " is not finite");
        mesh.positions.push_back(p);
      }
    }
  }
  if (mesh.indices.empty()) fail(VRC_ERROR_PARSE, where + ": no faces");
  return mesh;
}

Mesh load_ply(const std::string& path) {
  return parse_ply(scene_detail::read_text_file(path, "PLY file", scene_detail::kMaxObjFileBytes), path);
}

}  // namespace vrc
