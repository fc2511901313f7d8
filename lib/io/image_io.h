// Image files: linear RGB floats (3 per pixel, row-major, top row first) to and from EXR, and a
// tonemapped 8-bit sRGB PNG for viewing. Errors throw vrc::Error: VRC_ERROR_IO for anything the file
// system or the codec refused, VRC_ERROR_INVALID_ARGUMENT for bad sizes and non-finite pixels.
#pragma once
#include <string>
#include <vector>

namespace vrc {

// Writes a scanline EXR with FLOAT channels R, G, B (ZIP compression). Refuses NaN/Inf pixels.
void write_exr(const std::string& path, int w, int h, const std::vector<float>& rgb);

// Reads R, G, B (half, float or uint; any other channels such as A are ignored) of the first part
// of an EXR, over its data window. A file with only a luminance channel Y is read as grey.
void read_exr(const std::string& path, int& w, int& h, std::vector<float>& rgb);

// Only the data window size of an EXR (reads the header, not the pixels).
void read_exr_size(const std::string& path, int& w, int& h);

// Writes an 8-bit RGB PNG: each value times 2^exposure, clamped to [0, 1], sRGB-encoded.
// Refuses NaN/Inf pixels (and a non-finite exposure).
void write_png(const std::string& path, int w, int h, const std::vector<float>& rgb, float exposure = 0);

// The 8-bit sRGB code of a linear value (clamped to [0, 1]); what write_png stores.
unsigned char srgb_encode_8bit(float linear);

}  // namespace vrc
