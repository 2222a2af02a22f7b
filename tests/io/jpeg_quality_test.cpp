// EstimateJpegQuality (core/io/jpeg_quality.h) against the encoders themselves: OpenCV's imencode
// and libjpeg called directly (4:4:4 and 4:2:0, baseline and 16-bit tables) at every quality give
// that quality back; tables that are no scaled IJG table get the nearest one; hostile and cut
// bytes give nullopt.
#include "core/io/jpeg_quality.h"

#include <gtest/gtest.h>

#include <jpeglib.h>
#include <cmath>
#include <cstdio>  // jpeglib.h needs FILE and size_t first
#include <opencv2/imgproc.hpp>
#include <random>

#include "tests/io/image_test_images.h"

namespace qs {
namespace {

using test::Encode;
using test::TestPattern;

std::optional<int> Estimate(const std::vector<std::uint8_t>& b) {
  return EstimateJpegQuality(b.data(), b.size());
}

// libjpeg itself: 1 or 3 components, luma sampled 2x2 (4:2:0) or 1x1 (4:4:4), force_baseline as
// given (FALSE writes 16-bit tables where an entry exceeds 255).
std::vector<std::uint8_t> LibjpegEncode(const cv::Mat& bgr, int quality, bool colour,
                                        bool subsample, bool force_baseline) {
  jpeg_compress_struct cinfo;
  jpeg_error_mgr err;
  cinfo.err = jpeg_std_error(&err);
  jpeg_create_compress(&cinfo);
  unsigned char* out = nullptr;
  unsigned long out_size = 0;
  jpeg_mem_dest(&cinfo, &out, &out_size);
  cv::Mat src;
  if (colour) {
    cv::cvtColor(bgr, src, cv::COLOR_BGR2RGB);
  } else {
    cv::cvtColor(bgr, src, cv::COLOR_BGR2GRAY);
  }
  cinfo.image_width = static_cast<JDIMENSION>(src.cols);
  cinfo.image_height = static_cast<JDIMENSION>(src.rows);
  cinfo.input_components = colour ? 3 : 1;
  cinfo.in_color_space = colour ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, force_baseline ? TRUE : FALSE);
  if (colour) {
    const int f = subsample ? 2 : 1;
    cinfo.comp_info[0].h_samp_factor = cinfo.comp_info[0].v_samp_factor = f;
  }
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = src.ptr<JSAMPLE>(static_cast<int>(cinfo.next_scanline));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  std::vector<std::uint8_t> bytes(out, out + out_size);
  jpeg_destroy_compress(&cinfo);
  std::free(out);
  return bytes;
}

// The offset of the first DQT segment's first table entry (after FF DB, length, Pq/Tq), or 0.
std::size_t FirstDqtEntries(const std::vector<std::uint8_t>& j) {
  for (std::size_t i = 2; i + 5 < j.size(); ++i)
    if (j[i] == 0xFF && j[i + 1] == 0xDB) return i + 5;
  return 0;
}

TEST(JpegQuality, OpenCvAtEveryQualityGreyAndColourGivesItBack) {
  const cv::Mat bgr = TestPattern(64, 48);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  for (int q = 1; q <= 100; ++q) {
    EXPECT_EQ(Estimate(Encode(".jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, q})), q) << "colour q " << q;
    EXPECT_EQ(Estimate(Encode(".jpg", grey, {cv::IMWRITE_JPEG_QUALITY, q})), q) << "grey q " << q;
  }
  // Progressive and optimised files carry the same tables.
  EXPECT_EQ(Estimate(Encode(".jpg", bgr,
                            {cv::IMWRITE_JPEG_QUALITY, 83, cv::IMWRITE_JPEG_PROGRESSIVE, 1})),
            83);
  EXPECT_EQ(
      Estimate(Encode(".jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, 61, cv::IMWRITE_JPEG_OPTIMIZE, 1})),
      61);
  // The luminance table decides: OpenCV's separate luma quality, with another chroma quality.
  EXPECT_EQ(Estimate(Encode(".jpg", bgr,
                            {cv::IMWRITE_JPEG_QUALITY, 90, cv::IMWRITE_JPEG_LUMA_QUALITY, 70,
                             cv::IMWRITE_JPEG_CHROMA_QUALITY, 20})),
            70);
}

TEST(JpegQuality, LibjpegWithAndWithoutChromaSubsamplingAndSixteenBitTablesGivesItBack) {
  const cv::Mat bgr = TestPattern(40, 24);
  for (int q = 1; q <= 100; ++q) {
    EXPECT_EQ(Estimate(LibjpegEncode(bgr, q, true, true, true)), q) << "4:2:0 q " << q;
    EXPECT_EQ(Estimate(LibjpegEncode(bgr, q, true, false, true)), q) << "4:4:4 q " << q;
    EXPECT_EQ(Estimate(LibjpegEncode(bgr, q, false, false, true)), q) << "grey q " << q;
    // Not baseline: below q 25 some entries exceed 255 and libjpeg writes 16-bit tables.
    const std::vector<std::uint8_t> deep = LibjpegEncode(bgr, q, true, true, false);
    EXPECT_EQ(Estimate(deep), q) << "16-bit q " << q;
    if (q == 10) {
      const std::size_t at = FirstDqtEntries(deep);
      ASSERT_GT(at, 0u);
      EXPECT_EQ(deep[at - 1] >> 4, 1) << "expected a 16-bit (Pq = 1) table at q 10";
    }
  }
}

// A table that is no scaled IJG table: each entry of libjpeg's q-table moved by a few percent
// (the rounding of another encoder, a camera's tweak) is still nearest q.
TEST(JpegQuality, ATableThatIsNoIjgTableGetsTheNearestQuality) {
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> wobble(0.97, 1.03);
  for (int q : {10, 30, 50, 75, 80, 85, 90}) {
    std::array<int, 64> t = IjgLuminanceTable(q);
    for (int& v : t) v = std::max(1, static_cast<int>(std::lround(v * wobble(rng))));
    const JpegQualityFit fit = FitJpegQuality(t);
    EXPECT_EQ(fit.quality, q);
    EXPECT_GT(fit.rms_log, 0.0);
    EXPECT_LT(fit.rms_log, 0.05);
  }
  // Twice libjpeg's q-50 table (the standard table at scale 200 %) is q 25 (5000 / 25 = 200).
  std::array<int, 64> twice = IjgLuminanceTable(50);
  for (int& v : twice) v *= 2;
  EXPECT_EQ(FitJpegQuality(twice).quality, 25);
  EXPECT_TRUE(FitJpegQuality(twice).exact);
  // A flat table of 2 is nearest q 99's 1s and 2s in log least squares (computed apart, in
  // Python), not q 100's all 1.
  std::array<int, 64> flat{};
  flat.fill(2);
  const JpegQualityFit f = FitJpegQuality(flat);
  EXPECT_FALSE(f.exact);
  EXPECT_EQ(f.quality, 99);
  // The same wobbled table written into a real file's DQT: the file's estimate is the fit's.
  std::vector<std::uint8_t> j = Encode(".jpg", TestPattern(), {cv::IMWRITE_JPEG_QUALITY, 80});
  const std::size_t at = FirstDqtEntries(j);
  ASSERT_GT(at, 0u);
  ASSERT_EQ(j[at - 1], 0x00);  // 8-bit, id 0: the luminance table
  int changed = 0;
  for (std::size_t k = 0; k < 64; ++k) {  // entry by entry: the zigzag order does not matter here
    const int v = std::max(1, static_cast<int>(std::lround(j[at + k] * wobble(rng))));
    changed += v != j[at + k];
    j[at + k] = static_cast<std::uint8_t>(std::min(255, v));
  }
  EXPECT_GT(changed, 3);
  EXPECT_EQ(Estimate(j), 80);
  // Every entry one step coarser (1-20 % at q 80's entries, 5..80): a lower quality.
  for (std::size_t k = 0; k < 64; ++k)
    j[at + k] = static_cast<std::uint8_t>(std::min(255, j[at + k] + 1));
  EXPECT_LT(*Estimate(j), 80);
}

TEST(JpegQuality, GarbageTruncatedAndHostileBytesGiveNullopt) {
  EXPECT_FALSE(EstimateJpegQuality(nullptr, 0));
  EXPECT_FALSE(EstimateJpegQuality(nullptr, 100));
  const std::vector<std::uint8_t> good =
      Encode(".jpg", TestPattern(), {cv::IMWRITE_JPEG_QUALITY, 75});
  ASSERT_EQ(Estimate(good), 75);
  // Every prefix: a file cut anywhere is refused (the DQT comes early; the rest is still cut).
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<std::uint8_t> cut(good.begin(),
                                        good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_FALSE(Estimate(cut)) << "cut at " << n;
  }
  EXPECT_FALSE(Estimate(Encode(".png", TestPattern())));
  const std::size_t at = FirstDqtEntries(good);
  ASSERT_GT(at, 0u);
  // A bad precision, a bad table id, a zero entry, a length that cuts a table: malformed DQT.
  for (const std::uint8_t pqtq : {std::uint8_t{0x20}, std::uint8_t{0x04}}) {
    std::vector<std::uint8_t> b = good;
    b[at - 1] = pqtq;
    EXPECT_FALSE(Estimate(b)) << int{pqtq};
  }
  {
    std::vector<std::uint8_t> b = good;
    b[at + 7] = 0;
    EXPECT_FALSE(Estimate(b));
  }
  {
    // 16-bit precision claimed in an 8-bit segment: the table runs past the segment.
    std::vector<std::uint8_t> b = good;
    b[at - 1] = 0x10;
    EXPECT_FALSE(Estimate(b));
  }
  {
    // No DQT at all: every DQT marker before the scan renamed to an APP segment (same length).
    std::vector<std::uint8_t> b = good;
    for (std::size_t i = 2; i + 1 < b.size() && !(b[i] == 0xFF && b[i + 1] == 0xDA); ++i)
      if (b[i] == 0xFF && b[i + 1] == 0xDB) b[i + 1] = 0xEE;
    EXPECT_FALSE(Estimate(b));
  }
  // Random bytes behind an SOI, and random flips of a good file: an answer in 1..100 or none.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> b = good;
    const int flips = 1 + trial % 8;
    for (int k = 0; k < flips; ++k) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
    if (trial % 2 == 1) {
      b.assign(2 + rng() % 400, 0);
      for (auto& v : b) v = static_cast<std::uint8_t>(rng());
      b[0] = 0xFF;
      b[1] = 0xD8;
    }
    const std::optional<int> q = Estimate(b);
    if (q) {
      EXPECT_GE(*q, 1);
      EXPECT_LE(*q, 100);
    }
  }
}

}  // namespace
}  // namespace qs
