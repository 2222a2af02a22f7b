#include "core/io/image_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "tests/io/image_test_images.h"

namespace qs {
namespace {

using test::Encode;
using test::TestPattern;

std::string Message(const std::vector<std::uint8_t>& b, ImageMode mode = ImageMode::kColour) {
  try {
    DecodeImageBytes(b.data(), b.size(), mode, "left image x.png");
  } catch (const ImageError& e) {
    return e.what();
  }
  return "";
}

class ImageFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("qs_image_file_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::vector<std::uint8_t>& b) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()),
                                              static_cast<std::streamsize>(b.size()));
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(ImageFileTest, DecodesEveryFormatLikeOpenCv) {
  const cv::Mat bgr = TestPattern();
  for (const std::string ext : {".png", ".jpg", ".ppm", ".bmp"}) {
    const std::string path = Write("a" + ext, Encode(ext, bgr));
    for (const auto& [mode, flag] : {std::pair{ImageMode::kColour, cv::IMREAD_COLOR},
                                     std::pair{ImageMode::kGrey, cv::IMREAD_GRAYSCALE}}) {
      const cv::Mat ours = ReadImage(path, mode, "left image");
      const cv::Mat theirs = cv::imread(path, flag);
      ASSERT_EQ(ours.type(), theirs.type()) << ext;
      ASSERT_EQ(ours.size(), theirs.size()) << ext;
      // libpng's and OpenCV's grey conversions round differently by at most one level.
      EXPECT_LE(cv::norm(ours, theirs, cv::NORM_INF), mode == ImageMode::kGrey ? 1.0 : 0.0) << ext;
    }
  }
  cv::Mat deep;
  bgr.convertTo(deep, CV_16U, 257);
  const cv::Mat d = ReadImage(Write("d.png", Encode(".png", deep)), ImageMode::kUnchanged, "map");
  ASSERT_EQ(d.type(), CV_16UC3);
  EXPECT_EQ(cv::norm(d, deep, cv::NORM_INF), 0.0);
  cv::Mat grey;
  cv::extractChannel(bgr, grey, 0);
  EXPECT_EQ(ReadImage(Write("g.png", Encode(".png", grey)), ImageMode::kUnchanged, "").type(), CV_8UC1);
  EXPECT_EQ(ReadImage(Write("g.jpg", Encode(".jpg", grey)), ImageMode::kUnchanged, "").type(), CV_8UC1);
  EXPECT_EQ(ReadImage(Write("g.jpg", Encode(".jpg", grey)), ImageMode::kColour, "").type(), CV_8UC3);
}

// The case: a small PNG that claims 20000x20000 px. Refused from the header, at once.
TEST_F(ImageFileTest, HugeHeaderIsRefusedBeforeAnyDecode) {
  const std::vector<std::uint8_t> png = test::PngWithSize(Encode(".png", TestPattern()), 20000, 20000);
  const std::string m = Message(png);
  EXPECT_NE(m.find("left image x.png: 20000x20000 px exceeds the budget of 16384 px a side"),
            std::string::npos)
      << m;
  // The message comes from the header check (a decode would have failed differently on the
  // partial pixel data); how fast is the soak's and the benches' business, not a test's.
  ImageBudget small;
  small.max_pixels = 1000;
  EXPECT_THROW(DecodeImageBytes(Encode(".png", TestPattern()).data(), Encode(".png", TestPattern()).size(),
                                ImageMode::kColour, "x", small),
               ImageError);
  const std::vector<std::uint8_t> j = Encode(".jpg", TestPattern());
  std::vector<std::uint8_t> big = j;
  const std::size_t at = test::JpegSofSizeAt(big);
  big[at] = big[at + 1] = big[at + 2] = big[at + 3] = 0xFF;  // 65535x65535
  EXPECT_NE(Message(big).find("exceeds the budget"), std::string::npos);
}

TEST_F(ImageFileTest, ZeroAndNegativeSizesAreOneLineInputErrors) {
  const std::vector<std::uint8_t> png = Encode(".png", TestPattern());
  EXPECT_NE(Message(test::PngWithSize(png, 0, 10)).find("x.png: zero width"), std::string::npos);
  EXPECT_NE(Message(test::PngWithSize(png, 10, 0)).find("zero height"), std::string::npos);
  EXPECT_NE(Message(test::PngWithSize(png, 0x80000000U, 10)).find("negative"), std::string::npos);
}

// A decoder that stops early would hand back a picture with a grey lower half; ours refuses.
TEST_F(ImageFileTest, TruncatedFilesAreRefusedNotMeasuredAsWhole) {
  for (const std::string ext : {".png", ".jpg", ".ppm", ".bmp"}) {
    std::vector<std::uint8_t> b = Encode(ext, TestPattern());
    b.resize(b.size() * 3 / 4);
    const std::string m = Message(b);
    EXPECT_NE(m.find("truncated"), std::string::npos) << ext << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos);
  }
  // A JPEG cut just before EOI: libjpeg alone would warn "premature end" and fill in grey.
  std::vector<std::uint8_t> j = Encode(".jpg", TestPattern());
  j.resize(j.size() - 2);
  EXPECT_NE(Message(j).find("truncated"), std::string::npos);
}

// Corrupt data that keeps the structure intact reaches the decoder, whose warning is an error.
TEST_F(ImageFileTest, DecoderWarningsAreErrors) {
  // A JPEG whose entropy-coded data is garbage but whose markers are intact.
  std::vector<std::uint8_t> j = Encode(".jpg", TestPattern(256, 256));
  std::size_t sos = 0;
  for (std::size_t i = 2; i + 1 < j.size(); ++i)
    if (j[i] == 0xFF && j[i + 1] == 0xDA) sos = i;
  ASSERT_GT(sos, 0U);
  const std::size_t data = sos + 2 + (std::size_t{j[sos + 2]} << 8 | j[sos + 3]);
  for (std::size_t i = data + 10; i + 2 < j.size(); i += 7) j[i] = 0xFF, j[i + 1] = 0xD3;  // stray RSTs
  const std::string m = Message(j);
  EXPECT_NE(m.find("corrupt JPEG"), std::string::npos) << m;
  // A PNG with its IDAT damaged and its CRC recomputed: only zlib can tell.
  std::vector<std::uint8_t> png = Encode(".png", TestPattern());
  const std::size_t idat = 33;  // OpenCV writes IHDR then IDAT
  ASSERT_EQ(std::string(png.begin() + idat + 4, png.begin() + idat + 8), "IDAT");
  const std::uint32_t len = (std::uint32_t{png[idat]} << 24) | (png[idat + 1] << 16) | (png[idat + 2] << 8) | png[idat + 3];
  for (std::size_t i = idat + 8 + 2; i < idat + 8 + len; i += 3) png[i] = 0x55;
  test::PutBe32(&png, idat + 8 + len, test::PngCrc(png.data() + idat + 4, len + 4));
  const std::string pm = Message(png);
  EXPECT_NE(pm.find("corrupt PNG"), std::string::npos) << pm;
  EXPECT_EQ(pm.find('\n'), std::string::npos);
}

TEST_F(ImageFileTest, FileLevelErrorsNameTheRole) {
  try {
    ReadImage((dir_ / "missing.png").string(), ImageMode::kColour, "right image");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("right image"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
  EXPECT_THROW(ReadImage(dir_.string(), ImageMode::kColour, "left image"), InputError);
  EXPECT_THROW(ReadImage("/dev/zero", ImageMode::kColour, "left image"), InputError);
  const std::string text = Write("t.png", {'h', 'i', '\n'});
  try {
    ReadImage(text, ImageMode::kColour, "left image");
    FAIL();
  } catch (const ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("left image " + text + ": not an image; expected PNG"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NE(Message({'G', 'I', 'F', '8', '9', 'a', 0, 0}).find("GIF image, which is not supported"),
            std::string::npos);
}

TEST_F(ImageFileTest, StrictJpegChecksTheExpectedSize) {
  const std::vector<std::uint8_t> j = Encode(".jpg", TestPattern());
  cv::Mat out;
  EXPECT_EQ(DecodeStrictJpeg(j.data(), j.size(), ImageMode::kColour, 64, 48, &out), "");
  EXPECT_EQ(out.type(), CV_8UC3);
  EXPECT_NE(DecodeStrictJpeg(j.data(), j.size(), ImageMode::kColour, 640, 480, nullptr).find("expected 640x480"),
            std::string::npos);
}

}  // namespace
}  // namespace qs
