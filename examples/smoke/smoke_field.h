// A procedural smoke density on [0, 1]^3: a few soft blobs carved by fractal value noise, slowly
// advected over time. Deterministic (its own integer hash), so tests, benches and the Mitsuba
// reference script regenerate exactly the same grids.
#pragma once
#include <cmath>
#include <cstdint>

namespace vrc_smoke {

inline float hash01(int x, int y, int z, int octave) {
  uint32_t h = uint32_t(x) * 0x8da6b343u ^ uint32_t(y) * 0xd8163841u ^ uint32_t(z) * 0xcb1ab31fu ^
               uint32_t(octave) * 0x9e3779b9u;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return float(h >> 8) * (1.0f / 16777216.0f);
}

inline float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

// Value noise in [0, 1], trilinear between lattice values with a smoothstep fade.
inline float value_noise(float x, float y, float z, int octave) {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int ix = int(fx), iy = int(fy), iz = int(fz);
  const float u = smooth(x - fx), v = smooth(y - fy), w = smooth(z - fz);
  float sum = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    sum += (dx ? u : 1 - u) * (dy ? v : 1 - v) * (dz ? w : 1 - w) * hash01(ix + dx, iy + dy, iz + dz, octave);
  }
  return sum;
}

// Density at p in [0, 1]^3 and time t (frames of a sequence step t by about 0.02). `fade`: the
// density falls smoothly to exactly 0 within 0.15 of every face (a grid with no hard edge); without
// it the blobs reach the faces and a medium shape cuts them.
inline float density(float x, float y, float z, float t, bool fade) {
  // Three blobs drifting upward with time.
  const float centres[3][3] = {{0.42f, 0.40f, 0.50f}, {0.62f, 0.52f, 0.42f}, {0.48f, 0.64f, 0.60f}};
  const float radii[3] = {0.26f, 0.20f, 0.17f};
  float blob = 0.0f;
  for (int b = 0; b < 3; ++b) {
    const float dx = x - centres[b][0], dy = y - centres[b][1] - 0.05f * t, dz = z - centres[b][2];
    const float r2 = (dx * dx + dy * dy + dz * dz) / (radii[b] * radii[b]);
    blob += std::exp(-1.5f * r2);
  }
  // Fractal noise, advected along +y and swirled slowly with time.
  float n = 0.0f, amp = 0.5f, freq = 4.0f;
  for (int o = 0; o < 4; ++o) {
    n += amp * value_noise(freq * x + 0.3f * t, freq * (y - 0.1f * t), freq * z + 0.2f * t, o);
    amp *= 0.5f;
    freq *= 2.0f;
  }
  float d = blob * (0.35f + 1.3f * n) - 0.25f;
  if (d < 0.0f) d = 0.0f;
  if (fade) {
    const float edge = std::fmin(std::fmin(std::fmin(x, 1 - x), std::fmin(y, 1 - y)), std::fmin(z, 1 - z));
    const float w = edge <= 0.0f ? 0.0f : edge >= 0.15f ? 1.0f : smooth(edge / 0.15f);
    d *= w;
  }
  return d;
}

}  // namespace vrc_smoke
