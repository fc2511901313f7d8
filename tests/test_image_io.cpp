// lib/io/image_io: EXR round trips (float written, half/float/RGBA/Y read), PNG tonemapping, the
// refusal of non-finite pixels, error codes and messages; and the C API entry points over them.
#include <gtest/gtest.h>

#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <png.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/image_io.h"
#include "vrc.h"

namespace fs = std::filesystem;

namespace {

class ImageIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("vrc-image-io-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::vector<float> ramp(int w, int h) {
  std::vector<float> rgb(size_t(3) * w * h);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2.0f, 50.0f);
  for (auto& v : rgb) v = u(rng);
  rgb[0] = 0.0f;
  rgb[1] = 1e-30f;  // a tiny value survives in float, not in half
  rgb[2] = 3.0e38f;
  return rgb;
}

// Expects fn to throw vrc::Error with `code` and a message containing `part`.
template <class F>
void expect_error(F&& fn, VRCError code, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "no exception; expected code " << code;
  } catch (const vrc::Error& e) {
    EXPECT_EQ(e.code, code) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

std::vector<unsigned char> read_png_rgb(const std::string& path, int& w, int& h) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return {};
  image.format = PNG_FORMAT_RGB;
  std::vector<unsigned char> bytes(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, bytes.data(), 0, nullptr)) return {};
  w = int(image.width);
  h = int(image.height);
  return bytes;
}

TEST_F(ImageIoTest, ExrFloatRoundTripIsExact) {
  const int w = 7, h = 3;
  const std::vector<float> rgb = ramp(w, h);
  vrc::write_exr(path("a.exr"), w, h, rgb);
  int rw = 0, rh = 0;
  std::vector<float> back;
  vrc::read_exr(path("a.exr"), rw, rh, back);
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
  ASSERT_EQ(back.size(), rgb.size());
  for (size_t i = 0; i < rgb.size(); ++i) EXPECT_EQ(back[i], rgb[i]) << i;
  vrc::read_exr_size(path("a.exr"), rw, rh);
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
}

TEST_F(ImageIoTest, ExrRowOrderIsTopFirst) {
  const int w = 2, h = 2;
  std::vector<float> rgb(12, 0.0f);
  rgb[0] = 1.0f;   // top-left R
  rgb[11] = 2.0f;  // bottom-right B
  vrc::write_exr(path("order.exr"), w, h, rgb);
  // Read through OpenEXR's own RGBA interface: pixel (0, 0) is the top-left one.
  Imf::RgbaInputFile in(path("order.exr").c_str());
  Imf::Array2D<Imf::Rgba> px(h, w);
  in.setFrameBuffer(&px[0][0], 1, w);
  in.readPixels(0, h - 1);
  EXPECT_EQ(float(px[0][0].r), 1.0f);
  EXPECT_EQ(float(px[1][1].b), 2.0f);
  EXPECT_EQ(float(px[1][1].r), 0.0f);
}

TEST_F(ImageIoTest, ReadsHalfRgbaWithOffsetDataWindow) {
  // Like a Mitsuba RGBA output: half channels R, G, B, A; here also a data window not at (0, 0).
  const int w = 4, h = 3;
  Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(9, 9));
  Imath::Box2i data(Imath::V2i(5, 2), Imath::V2i(5 + w - 1, 2 + h - 1));
  Imf::Header header(display, data);
  Imf::Array2D<Imf::Rgba> px(h, w);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) px[y][x] = Imf::Rgba(half(x + 0.5f), half(y + 0.25f), half(x * y * 1.5f), half(0.5f));
  {
    Imf::RgbaOutputFile out(path("rgba.exr").c_str(), header, Imf::WRITE_RGBA);
    out.setFrameBuffer(&px[0][0] - data.min.x - data.min.y * w, 1, w);
    out.writePixels(h);
  }
  int rw = 0, rh = 0;
  std::vector<float> rgb;
  vrc::read_exr(path("rgba.exr"), rw, rh, rgb);
  ASSERT_EQ(rw, w);
  ASSERT_EQ(rh, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = &rgb[3 * (size_t(y) * w + x)];
      EXPECT_EQ(p[0], float(half(x + 0.5f)));
      EXPECT_EQ(p[1], float(half(y + 0.25f)));
      EXPECT_EQ(p[2], float(half(x * y * 1.5f)));
    }
}

TEST_F(ImageIoTest, ReadsLuminanceOnlyAsGrey) {
  const int w = 3, h = 2;
  std::vector<float> y(w * h);
  for (int i = 0; i < w * h; ++i) y[i] = 0.1f * i;
  Imf::Header header(w, h);
  header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
  Imf::FrameBuffer fb;
  fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y.data()), sizeof(float), w * sizeof(float)));
  {
    Imf::OutputFile out(path("y.exr").c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
  }
  int rw = 0, rh = 0;
  std::vector<float> rgb;
  vrc::read_exr(path("y.exr"), rw, rh, rgb);
  ASSERT_EQ(rgb.size(), size_t(3 * w * h));
  for (int i = 0; i < w * h; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(rgb[3 * i + c], y[i]);
}

TEST_F(ImageIoTest, ReadErrorsAreIoErrors) {
  int w = 0, h = 0;
  std::vector<float> rgb;
  expect_error([&] { vrc::read_exr(path("missing.exr"), w, h, rgb); }, VRC_ERROR_IO,
               "cannot read '" + path("missing.exr") + "': ");
  std::ofstream(path("not.exr")) << "this is not an EXR file";
  expect_error([&] { vrc::read_exr(path("not.exr"), w, h, rgb); }, VRC_ERROR_IO, "cannot read '");
  expect_error([&] { vrc::read_exr_size(path("not.exr"), w, h); }, VRC_ERROR_IO, "cannot read '");

  // An EXR without R, G, B or Y channels.
  Imf::Header header(2, 2);
  header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
  std::vector<float> z(4, 1.0f);
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float), 2 * sizeof(float)));
  {
    Imf::OutputFile out(path("z.exr").c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(2);
  }
  expect_error([&] { vrc::read_exr(path("z.exr"), w, h, rgb); }, VRC_ERROR_IO, "found: Z");
}

TEST_F(ImageIoTest, WriteErrors) {
  const std::vector<float> rgb(12, 0.5f);
  const std::string nowhere = path("no/such/folder/x.exr");
  expect_error([&] { vrc::write_exr(nowhere, 2, 2, rgb); }, VRC_ERROR_IO,
               "cannot write '" + nowhere + "': No such file or directory");
  const std::string nowhere_png = path("no/such/folder/x.png");
  expect_error([&] { vrc::write_png(nowhere_png, 2, 2, rgb); }, VRC_ERROR_IO,
               "cannot write '" + nowhere_png + "': No such file or directory");
  expect_error([&] { vrc::write_exr(path("size.exr"), 3, 2, rgb); }, VRC_ERROR_INVALID_ARGUMENT, "expected 18 floats");
  expect_error([&] { vrc::write_exr(path("zero.exr"), 0, 2, {}); }, VRC_ERROR_INVALID_ARGUMENT, "not positive");
  EXPECT_FALSE(fs::exists(path("size.exr")));
}

TEST_F(ImageIoTest, NonFinitePixelsAreNeverWritten) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()}) {
    std::vector<float> rgb(3 * 4 * 2, 0.25f);
    rgb[3 * 5 + 1] = bad;  // pixel (1, 1), G
    expect_error([&] { vrc::write_exr(path("bad.exr"), 4, 2, rgb); }, VRC_ERROR_INVALID_ARGUMENT,
                 "pixel (1, 1) channel G");
    expect_error([&] { vrc::write_png(path("bad.png"), 4, 2, rgb); }, VRC_ERROR_INVALID_ARGUMENT,
                 "pixel (1, 1) channel G");
    EXPECT_FALSE(fs::exists(path("bad.exr")));
    EXPECT_FALSE(fs::exists(path("bad.png")));
  }
  const std::vector<float> ok(12, 0.5f);
  expect_error([&] { vrc::write_png(path("exp.png"), 2, 2, ok, std::numeric_limits<float>::quiet_NaN()); },
               VRC_ERROR_INVALID_ARGUMENT, "exposure");
}

TEST_F(ImageIoTest, SrgbEncoding) {
  EXPECT_EQ(vrc::srgb_encode_8bit(0.0f), 0);
  EXPECT_EQ(vrc::srgb_encode_8bit(-1.0f), 0);
  EXPECT_EQ(vrc::srgb_encode_8bit(1.0f), 255);
  EXPECT_EQ(vrc::srgb_encode_8bit(7.0f), 255);
  EXPECT_EQ(vrc::srgb_encode_8bit(0.5f), 188);          // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354
  EXPECT_EQ(vrc::srgb_encode_8bit(0.002f), 7);          // linear segment: 12.92 * 0.002 * 255 = 6.59
  EXPECT_EQ(vrc::srgb_encode_8bit(0.18f), 118);         // middle grey
  for (int i = 1; i < 256; ++i)                         // monotonic
    EXPECT_LE(vrc::srgb_encode_8bit((i - 1) / 255.0f), vrc::srgb_encode_8bit(i / 255.0f));
}

TEST_F(ImageIoTest, PngIsTonemapped) {
  const int w = 3, h = 2;
  const std::vector<float> rgb = {0.0f, 0.5f, 1.0f, 2.0f, -1.0f, 0.18f,
                                  0.25f, 0.25f, 0.25f, 1.0f, 0.0f, 0.0f,
                                  0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f};
  vrc::write_png(path("t.png"), w, h, rgb);
  int rw = 0, rh = 0;
  std::vector<unsigned char> px = read_png_rgb(path("t.png"), rw, rh);
  ASSERT_EQ(px.size(), rgb.size());
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
  for (size_t i = 0; i < rgb.size(); ++i) EXPECT_EQ(px[i], vrc::srgb_encode_8bit(rgb[i])) << i;

  // Exposure -1 halves every value first: 1.0 becomes 0.5.
  vrc::write_png(path("e.png"), w, h, rgb, -1.0f);
  px = read_png_rgb(path("e.png"), rw, rh);
  ASSERT_EQ(px.size(), rgb.size());
  EXPECT_EQ(px[2], vrc::srgb_encode_8bit(0.5f));
  EXPECT_EQ(px[3], 255);  // 2.0 * 0.5 = 1.0
}

TEST_F(ImageIoTest, CApiWriteAndRead) {
  const int w = 5, h = 4;
  std::vector<float> rgb = ramp(w, h);
  for (auto& v : rgb) v = std::fabs(v);
  const std::string exr = path("c.exr"), png = path("c.png");
  ASSERT_EQ(vrcWriteImage(exr.c_str(), rgb.data(), w, h), VRC_ERROR_NONE);
  ASSERT_EQ(vrcWriteImage(png.c_str(), rgb.data(), w, h), VRC_ERROR_NONE);
  EXPECT_TRUE(fs::exists(png));

  int rw = 0, rh = 0;
  ASSERT_EQ(vrcReadImage(exr.c_str(), nullptr, 0, &rw, &rh), VRC_ERROR_NONE);
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
  std::vector<float> back(size_t(3) * w * h, -1.0f);
  ASSERT_EQ(vrcReadImage(exr.c_str(), back.data(), back.size(), &rw, &rh), VRC_ERROR_NONE);
  EXPECT_EQ(back, rgb);

  // Too small a buffer: an error, and the buffer is untouched.
  std::vector<float> small(3 * w * h - 1, -1.0f);
  EXPECT_EQ(vrcReadImage(exr.c_str(), small.data(), small.size(), &rw, &rh), VRC_ERROR_INVALID_ARGUMENT);
  const char* message = nullptr;
  EXPECT_EQ(vrcGetError(nullptr, &message), VRC_ERROR_INVALID_ARGUMENT);
  for (float v : small) EXPECT_EQ(v, -1.0f);

  EXPECT_EQ(vrcWriteImage(path("c.tiff").c_str(), rgb.data(), w, h), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcGetError(nullptr, &message), VRC_ERROR_INVALID_ARGUMENT);
  ASSERT_NE(message, nullptr);
  EXPECT_NE(std::string(message).find("c.tiff"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(path("c.tiff")));

  EXPECT_EQ(vrcWriteImage(nullptr, rgb.data(), w, h), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcGetError(nullptr, nullptr), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcWriteImage(exr.c_str(), nullptr, w, h), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcGetError(nullptr, nullptr), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcWriteImage(exr.c_str(), rgb.data(), 0, h), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcGetError(nullptr, nullptr), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcReadImage(exr.c_str(), nullptr, 0, nullptr, &rh), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcGetError(nullptr, nullptr), VRC_ERROR_INVALID_ARGUMENT);

  rgb[4] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(vrcWriteImage(path("nan.exr").c_str(), rgb.data(), w, h), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vrcGetError(nullptr, nullptr), VRC_ERROR_INVALID_ARGUMENT);
  EXPECT_FALSE(fs::exists(path("nan.exr")));

  EXPECT_EQ(vrcReadImage(path("missing.exr").c_str(), nullptr, 0, &rw, &rh), VRC_ERROR_IO);
  EXPECT_EQ(vrcGetError(nullptr, &message), VRC_ERROR_IO);
  ASSERT_NE(message, nullptr);
  EXPECT_NE(std::string(message).find("cannot read '"), std::string::npos) << message;
}

}  // namespace
