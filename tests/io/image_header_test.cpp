#include "core/io/image_header.h"

#include <gtest/gtest.h>

#include "tests/io/image_test_images.h"

namespace qs {
namespace {

using test::Encode;
using test::TestPattern;

ImageHeader Parse(const std::vector<std::uint8_t>& b) { return ParseImageHeader(b.data(), b.size()); }

TEST(ImageHeader, ReadsPngJpegPnmBmpAsOpenCvWroteThem) {
  const cv::Mat bgr = TestPattern(64, 48);
  cv::Mat grey;
  cv::extractChannel(bgr, grey, 1);
  struct Case {
    std::string ext;
    cv::Mat image;
    ImageFormat format;
    int channels;
  };
  for (const Case& c : {Case{".png", bgr, ImageFormat::kPng, 3}, Case{".png", grey, ImageFormat::kPng, 1},
                        Case{".jpg", bgr, ImageFormat::kJpeg, 3}, Case{".jpg", grey, ImageFormat::kJpeg, 1},
                        Case{".ppm", bgr, ImageFormat::kPnm, 3}, Case{".pgm", grey, ImageFormat::kPnm, 1},
                        Case{".bmp", bgr, ImageFormat::kBmp, 3}}) {
    const ImageHeader h = Parse(Encode(c.ext, c.image));
    EXPECT_TRUE(h.ok()) << c.ext << ": " << h.error;
    EXPECT_TRUE(h.complete) << c.ext;
    EXPECT_EQ(h.format, c.format) << c.ext;
    EXPECT_EQ(h.width, 64) << c.ext;
    EXPECT_EQ(h.height, 48) << c.ext;
    EXPECT_EQ(h.channels, c.channels) << c.ext;
    EXPECT_EQ(h.bit_depth, 8) << c.ext;
  }
  const ImageHeader progressive = Parse(Encode(".jpg", bgr, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  EXPECT_TRUE(progressive.ok()) << progressive.error;
  cv::Mat deep;
  bgr.convertTo(deep, CV_16U, 256);
  const ImageHeader png16 = Parse(Encode(".png", deep));
  EXPECT_TRUE(png16.ok());
  EXPECT_EQ(png16.bit_depth, 16);
}

TEST(ImageHeader, EveryTruncationOfEveryFormatIsIncomplete) {
  const cv::Mat bgr = TestPattern(32, 24);
  for (const std::string ext : {".png", ".jpg", ".ppm", ".bmp"}) {
    const std::vector<std::uint8_t> whole = Encode(ext, bgr);
    ASSERT_TRUE(Parse(whole).ok()) << ext;
    // A PNM or BMP is only incomplete while its pixel data is short; trailing bytes are allowed.
    for (std::size_t n = 0; n < whole.size(); ++n) {
      const ImageHeader h = ParseImageHeader(whole.data(), n);
      EXPECT_FALSE(h.ok()) << ext << " cut to " << n << " of " << whole.size() << " bytes";
      EXPECT_FALSE(h.complete) << ext << " cut to " << n;
    }
  }
}

TEST(ImageHeader, TruncatedJpegSaysSoAndNamesTheMissingEnd) {
  const std::vector<std::uint8_t> j = Encode(".jpg", TestPattern());
  const ImageHeader h = ParseImageHeader(j.data(), j.size() * 2 / 3);
  EXPECT_EQ(h.format, ImageFormat::kJpeg);
  EXPECT_EQ(h.width, 64);  // the frame header was read before the cut
  EXPECT_NE(h.error.find("truncated"), std::string::npos) << h.error;
}

TEST(ImageHeader, PngSizesZeroNegativeAndHugeAreReadFromTheHeader) {
  const std::vector<std::uint8_t> png = Encode(".png", TestPattern());
  EXPECT_NE(Parse(test::PngWithSize(png, 0, 48)).error.find("zero width"), std::string::npos);
  EXPECT_NE(Parse(test::PngWithSize(png, 64, 0)).error.find("zero height"), std::string::npos);
  EXPECT_NE(Parse(test::PngWithSize(png, 0xFFFFFFFFU, 48)).error.find("negative"), std::string::npos);
  // 20000x20000 is a valid header: the budget, not the parser, refuses it (image_file_test).
  const ImageHeader huge = Parse(test::PngWithSize(png, 20000, 20000));
  EXPECT_TRUE(huge.ok()) << huge.error;
  EXPECT_EQ(huge.width, 20000);
  EXPECT_EQ(huge.height, 20000);
}

TEST(ImageHeader, PngChunkCrcMismatchIsCorrupt) {
  std::vector<std::uint8_t> png = Encode(".png", TestPattern());
  png[png.size() / 2] ^= 0x10;  // inside IDAT
  const ImageHeader h = Parse(png);
  EXPECT_FALSE(h.ok());
  EXPECT_NE(h.error.find("CRC"), std::string::npos) << h.error;
  std::vector<std::uint8_t> ihdr = Encode(".png", TestPattern());
  ihdr[17] ^= 1;  // width, CRC left as it was
  EXPECT_NE(Parse(ihdr).error.find("CRC"), std::string::npos);
}

TEST(ImageHeader, JpegSizeZeroIsRefused) {
  std::vector<std::uint8_t> j = Encode(".jpg", TestPattern());
  const std::size_t at = test::JpegSofSizeAt(j);
  ASSERT_GT(at, 0U);
  j[at] = 0;
  j[at + 1] = 0;  // height 0 (the DNL form)
  EXPECT_NE(Parse(j).error.find("zero height"), std::string::npos);
}

// Found by the fuzzer (tests/fuzz/corpus/image_header/found_jpeg_precision_0): a SOF with
// precision 0 was a usable header with a bit depth of 0.
TEST(ImageHeader, JpegSamplePrecisionIsChecked) {
  std::vector<std::uint8_t> j = Encode(".jpg", TestPattern());
  const std::size_t at = test::JpegSofSizeAt(j);
  ASSERT_GT(at, 0U);
  j[at - 1] = 0;
  EXPECT_NE(Parse(j).error.find("JPEG sample precision 0"), std::string::npos) << Parse(j).error;
  j[at - 1] = 12;
  EXPECT_TRUE(Parse(j).ok());
  EXPECT_EQ(Parse(j).bit_depth, 12);
}

TEST(ImageHeader, PnmAndBmpSizes) {
  const std::string pgm = "P5\n# comment\n4 3\n255\n";
  std::vector<std::uint8_t> b(pgm.begin(), pgm.end());
  b.resize(b.size() + 12, 7);
  ImageHeader h = Parse(b);
  EXPECT_TRUE(h.ok()) << h.error;
  EXPECT_EQ(h.width, 4);
  EXPECT_EQ(h.height, 3);
  b.pop_back();
  EXPECT_NE(Parse(b).error.find("truncated"), std::string::npos);
  const std::string huge = "P6 99999999 99999999 255\n";
  EXPECT_NE(Parse(std::vector<std::uint8_t>(huge.begin(), huge.end())).error.find("truncated"),
            std::string::npos);
  std::vector<std::uint8_t> bmp = Encode(".bmp", TestPattern());
  bmp[18] = bmp[19] = bmp[20] = bmp[21] = 0;
  EXPECT_NE(Parse(bmp).error.find("zero width"), std::string::npos);
  bmp = Encode(".bmp", TestPattern());
  bmp[21] = 0x80;  // width < 0
  EXPECT_NE(Parse(bmp).error.find("negative width"), std::string::npos);
  // Found by the fuzzer (corpus/image_header/found_bmp_height_min): -2^31 rows, negated, was a
  // height beyond 2^31-1.
  bmp = Encode(".bmp", TestPattern());
  bmp[22] = bmp[23] = bmp[24] = 0;
  bmp[25] = 0x80;
  EXPECT_NE(Parse(bmp).error.find("height -2^31"), std::string::npos) << Parse(bmp).error;
}

TEST(ImageHeader, OtherFormatsAreNamedAndUnsupported) {
  auto parse = [](const std::string& s) {
    return ParseImageHeader(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  };
  EXPECT_EQ(parse(std::string("II*\0rest", 8)).format_name, "TIFF");
  EXPECT_EQ(parse(std::string("RIFF\x10\0\0\0WEBPVP8 ", 16)).format_name, "WebP");
  EXPECT_EQ(parse("GIF89a...").format_name, "GIF");
  EXPECT_EQ(parse("GIF89a...").format, ImageFormat::kUnsupported);
  EXPECT_NE(parse("GIF89a...").error.find("not supported"), std::string::npos);
  EXPECT_EQ(parse("hello, world\n").format, ImageFormat::kUnknown);
  EXPECT_NE(parse("hello, world\n").error.find("not an image"), std::string::npos);
  EXPECT_NE(parse("").error.find("empty"), std::string::npos);
  EXPECT_FALSE(ParseImageHeader(nullptr, 100).ok());
}

// Every single-byte corruption of the first bytes of each format either parses to a sane
// header or says why not; none reads out of bounds (the sanitizer builds check that).
TEST(ImageHeader, ByteFlipsNearTheHeaderGiveAnAnswer) {
  for (const std::string ext : {".png", ".jpg", ".ppm", ".bmp"}) {
    const std::vector<std::uint8_t> whole = Encode(ext, TestPattern(16, 8));
    for (std::size_t i = 0; i < std::min<std::size_t>(whole.size(), 200); ++i) {
      std::vector<std::uint8_t> b = whole;
      b[i] ^= 0xFF;
      const ImageHeader h = Parse(b);
      if (h.ok()) {
        EXPECT_GT(h.width, 0);
        EXPECT_GT(h.height, 0);
        EXPECT_TRUE(h.complete);
      }
    }
  }
}

}  // namespace
}  // namespace qs
