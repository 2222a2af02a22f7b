// EstimateJpegQuality on JPEGs made outside this project: OpenCV's chessboard sample pairs
// (QS_DATA_DIR, stereo/opencv_chessboard_pairs, 26 grey 640x480 files). Their luminance table is
// table K.1 itself, libjpeg's quality 50 (checked apart, in Python, on the bytes of all 26); and a
// file re-encoded by OpenCV at q reads q.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "core/io/jpeg_quality.h"

namespace qs {
namespace {

TEST(JpegQualityData, TheOpenCvChessboardJpegsAreQuality50) {
  const std::filesystem::path dir =
      std::filesystem::path(QS_DATA_DIR) / "stereo/opencv_chessboard_pairs";
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".jpg") continue;
    std::ifstream in(e.path(), std::ios::binary);
    ASSERT_TRUE(in) << e.path();
    const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
    EXPECT_EQ(EstimateJpegQuality(b.data(), b.size()), 50) << e.path();
    ++files;
    if (files == 1) {
      const cv::Mat image = cv::imdecode(b, cv::IMREAD_COLOR);
      ASSERT_FALSE(image.empty());
      std::vector<std::uint8_t> again;
      cv::imencode(".jpg", image, again, {cv::IMWRITE_JPEG_QUALITY, 77});
      EXPECT_EQ(EstimateJpegQuality(again.data(), again.size()), 77);
    }
  }
  EXPECT_EQ(files, 26);
}

}  // namespace
}  // namespace qs
