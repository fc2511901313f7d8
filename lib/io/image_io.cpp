#include "io/image_io.h"

#include <png.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStdIO.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstring>
#include <exception>
#include <fstream>

#include "core/error.h"
#include "core/quote.h"

namespace vrc {
namespace {

// Corrupt headers can claim absurd sizes; refuse them before allocating.
constexpr size_t kMaxPixels = size_t(1) << 30;

std::string quoted(const std::string& path) { return squote(path); }

std::string errno_text(int err, const char* fallback) {
  return err != 0 ? std::string(std::strerror(err)) : std::string(fallback);
}

// Size and content checks shared by the writers.
void check_image(const std::string& path, int w, int h, const std::vector<float>& rgb) {
  const std::string prefix = "cannot write " + quoted(path) + ": ";
  require(w > 0 && h > 0, prefix + "image size " + std::to_string(w) + "x" + std::to_string(h) +
                              " is not positive");
  require(size_t(w) * size_t(h) <= kMaxPixels, prefix + "image is too large");
  const size_t n = size_t(3) * size_t(w) * size_t(h);
  require(rgb.size() == n, prefix + "expected " + std::to_string(n) + " floats for " + std::to_string(w) +
                               "x" + std::to_string(h) + " RGB, got " + std::to_string(rgb.size()));
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(rgb[i])) {
      const size_t pixel = i / 3;
      static const char* const kChannel[] = {"R", "G", "B"};
      fail(VRC_ERROR_INVALID_ARGUMENT,
           prefix + "pixel (" + std::to_string(pixel % size_t(w)) + ", " + std::to_string(pixel / size_t(w)) +
               ") channel " + kChannel[i % 3] + " is " + (std::isnan(rgb[i]) ? "NaN" : "infinite") +
               "; non-finite images are never written");
    }
  }
}

// Opens the file itself (rather than letting OpenEXR do it) so that errors name the OS reason.
std::ifstream open_for_reading(const std::string& path) {
  errno = 0;
  std::ifstream is(path, std::ios::binary);
  if (!is) fail(VRC_ERROR_IO, "cannot read " + quoted(path) + ": " + errno_text(errno, "cannot open file"));
  return is;
}

Imath::Box2i checked_data_window(const std::string& path, const Imf::Header& header) {
  const Imath::Box2i dw = header.dataWindow();
  const long long w = static_cast<long long>(dw.max.x) - dw.min.x + 1;
  const long long h = static_cast<long long>(dw.max.y) - dw.min.y + 1;
  if (w <= 0 || h <= 0 || w > (1LL << 30) || h > (1LL << 30) ||
      static_cast<unsigned long long>(w) * static_cast<unsigned long long>(h) > kMaxPixels)
    fail(VRC_ERROR_IO, "cannot read " + quoted(path) + ": unsupported data window " + std::to_string(w) + "x" +
                           std::to_string(h));
  return dw;
}

}  // namespace

void write_exr(const std::string& path, int w, int h, const std::vector<float>& rgb) {
  check_image(path, w, h, rgb);
  const std::string prefix = "cannot write " + quoted(path) + ": ";
  errno = 0;
  std::ofstream os(path, std::ios::binary | std::ios::trunc);
  if (!os) fail(VRC_ERROR_IO, prefix + errno_text(errno, "cannot open file"));
  std::string reason;
  try {
    Imf::StdOFStream stream(os, path.c_str());
    Imf::Header header(w, h);
    header.compression() = Imf::ZIP_COMPRESSION;
    const char* const names[3] = {"R", "G", "B"};
    Imf::FrameBuffer fb;
    const size_t xstride = 3 * sizeof(float), ystride = size_t(w) * xstride;
    for (int c = 0; c < 3; ++c) {
      header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
      // The data window starts at (0, 0), so the base pointer is the first pixel's channel.
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(rgb.data() + c)),
                                     xstride, ystride));
    }
    {
      Imf::OutputFile file(stream, header);
      file.setFrameBuffer(fb);
      file.writePixels(h);
    }  // the destructor writes the line offset table; it swallows errors, so check the stream below
    os.flush();
    if (!os) reason = errno_text(errno, "write failed");
  } catch (const std::exception& e) {
    reason = e.what();
  }
  if (reason.empty()) {
    os.close();
    if (!os) reason = errno_text(errno, "close failed");
  }
  if (!reason.empty()) {
    os.close();
    std::remove(path.c_str());  // never leave a truncated image behind
    fail(VRC_ERROR_IO, prefix + reason);
  }
}

void read_exr_size(const std::string& path, int& w, int& h) {
  std::ifstream is = open_for_reading(path);
  try {
    Imf::StdIFStream stream(is, path.c_str());
    Imf::InputFile file(stream);
    const Imath::Box2i dw = checked_data_window(path, file.header());
    w = dw.max.x - dw.min.x + 1;
    h = dw.max.y - dw.min.y + 1;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(VRC_ERROR_IO, "cannot read " + quoted(path) + ": " + e.what());
  }
}

void read_exr(const std::string& path, int& w, int& h, std::vector<float>& rgb) {
  std::ifstream is = open_for_reading(path);
  const std::string prefix = "cannot read " + quoted(path) + ": ";
  try {
    Imf::StdIFStream stream(is, path.c_str());
    Imf::InputFile file(stream);
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = checked_data_window(path, header);
    const int width = dw.max.x - dw.min.x + 1, height = dw.max.y - dw.min.y + 1;
    const Imf::ChannelList& channels = header.channels();

    // Mitsuba and OpenEXR write "R", "G", "B" (often with "A"); luminance-only files have "Y".
    const char* sources[3] = {"R", "G", "B"};
    const bool has_rgb = channels.findChannel("R") && channels.findChannel("G") && channels.findChannel("B");
    if (!has_rgb) {
      if (channels.findChannel("Y")) {
        sources[0] = sources[1] = sources[2] = "Y";
      } else {
        std::string names;
        for (auto it = channels.begin(); it != channels.end(); ++it) names += std::string(names.empty() ? "" : ", ") + it.name();
        fail(VRC_ERROR_IO, prefix + "no R, G, B (or Y) channels (found: " + (names.empty() ? "none" : names) + ")");
      }
    }
    for (const char* name : sources) {
      const Imf::Channel* ch = channels.findChannel(name);
      if (ch->xSampling != 1 || ch->ySampling != 1)
        fail(VRC_ERROR_IO, prefix + "channel " + name + " is subsampled; not supported");
    }

    std::vector<float> pixels(size_t(3) * size_t(width) * size_t(height));
    const size_t xstride = 3 * sizeof(float), ystride = size_t(width) * xstride;
    Imf::FrameBuffer fb;
    if (sources[0] == sources[1]) {
      // One source channel for all three: read it once into R, copy afterwards (a FrameBuffer
      // holds one slice per channel name).
      fb.insert(sources[0], Imf::Slice::Make(Imf::FLOAT, pixels.data(), dw, xstride, ystride));
    } else {
      for (int c = 0; c < 3; ++c)
        fb.insert(sources[c], Imf::Slice::Make(Imf::FLOAT, pixels.data() + c, dw, xstride, ystride));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    if (sources[0] == sources[1])
      for (size_t i = 0; i < pixels.size(); i += 3) pixels[i + 1] = pixels[i + 2] = pixels[i];

    w = width;
    h = height;
    rgb = std::move(pixels);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(VRC_ERROR_IO, prefix + e.what());
  }
}

unsigned char srgb_encode_8bit(float linear) {
  const double v = std::min(1.0, std::max(0.0, static_cast<double>(linear)));  // NaN -> 0 by the max
  const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  return static_cast<unsigned char>(std::lround(std::min(1.0, std::max(0.0, s)) * 255.0));
}

void write_png(const std::string& path, int w, int h, const std::vector<float>& rgb, float exposure) {
  check_image(path, w, h, rgb);
  const std::string prefix = "cannot write " + quoted(path) + ": ";
  require(std::isfinite(exposure), prefix + "exposure is not finite");
  const float scale = std::exp2(exposure);
  std::vector<unsigned char> bytes(rgb.size());
  for (size_t i = 0; i < rgb.size(); ++i) bytes[i] = srgb_encode_8bit(rgb[i] * scale);

  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) fail(VRC_ERROR_IO, prefix + errno_text(errno, "cannot open file"));
  // The simplified libpng API does its own setjmp error handling; no longjmp crosses C++ frames here.
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(w);
  image.height = static_cast<png_uint_32>(h);
  image.format = PNG_FORMAT_RGB;  // 8-bit, sRGB-encoded: libpng writes the sRGB chunk
  std::string reason;
  if (!png_image_write_to_stdio(&image, f, 0, bytes.data(), 3 * w, nullptr))
    reason = image.message[0] ? image.message : "libpng failed";
  png_image_free(&image);
  errno = 0;
  if (std::fflush(f) != 0 && reason.empty()) reason = errno_text(errno, "write failed");
  errno = 0;
  if (std::fclose(f) != 0 && reason.empty()) reason = errno_text(errno, "close failed");
  if (!reason.empty()) {
    std::remove(path.c_str());
    fail(VRC_ERROR_IO, prefix + reason);
  }
}

}  // namespace vrc
