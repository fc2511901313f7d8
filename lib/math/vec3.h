// Host-side 3-vector, templated so the FP64 reference and the FP32 scene share one definition.
#pragma once
#include <algorithm>
#include <cmath>

namespace vrc {

template <class T>
struct Vec3 {
  T x = 0, y = 0, z = 0;
  constexpr Vec3() = default;
  constexpr Vec3(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
  constexpr explicit Vec3(T s) : x(s), y(s), z(s) {}
  template <class U>
  constexpr explicit Vec3(const Vec3<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)) {}
  T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  Vec3 operator-() const { return {-x, -y, -z}; }
  Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  Vec3& operator*=(T s) { x *= s; y *= s; z *= s; return *this; }
};

template <class T> inline Vec3<T> operator+(Vec3<T> a, const Vec3<T>& b) { return a += b; }
template <class T> inline Vec3<T> operator-(Vec3<T> a, const Vec3<T>& b) { return a -= b; }
template <class T> inline Vec3<T> operator*(Vec3<T> a, T s) { return a *= s; }
template <class T> inline Vec3<T> operator*(T s, Vec3<T> a) { return a *= s; }
template <class T> inline Vec3<T> operator/(Vec3<T> a, T s) { return a *= T(1) / s; }
template <class T> inline Vec3<T> operator*(const Vec3<T>& a, const Vec3<T>& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
template <class T> inline T dot(const Vec3<T>& a, const Vec3<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> inline Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T> inline T length(const Vec3<T>& a) { return std::sqrt(dot(a, a)); }
template <class T> inline Vec3<T> normalize(const Vec3<T>& a) { return a / length(a); }
template <class T> inline Vec3<T> min(const Vec3<T>& a, const Vec3<T>& b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
template <class T> inline Vec3<T> max(const Vec3<T>& a, const Vec3<T>& b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
template <class T> inline T max_component(const Vec3<T>& a) { return std::max(a.x, std::max(a.y, a.z)); }
template <class T> inline T min_component(const Vec3<T>& a) { return std::min(a.x, std::min(a.y, a.z)); }
template <class T> inline bool all_finite(const Vec3<T>& a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

using vec3 = Vec3<float>;
using dvec3 = Vec3<double>;

}  // namespace vrc
