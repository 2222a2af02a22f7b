// Frame codecs on real photographs (Middlebury, from QS_DATA_DIR): the lossless default and
// every other lossless codec give the photo back bit for bit; a real camera JPEG (the OpenCV
// chessboard set, grey 640x480) is kept as it came and decodes as OpenCV decodes it.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "core/record/frame_codec.h"

namespace qs {
namespace {

const std::string kStereo = std::string(QS_DATA_DIR) + "/stereo/";

TEST(FrameCodecData, LosslessRoundTripIsBitExactOnAMiddleburyPhoto) {
  const cv::Mat photo =
      cv::imread(kStereo + "middlebury2014_Q/Adirondack/im0.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(photo.empty());
  ASSERT_GE(photo.cols, 640);
  ASSERT_GE(photo.rows, 480);
  // The 640x480 centre (native pixels, a ROI view) and the whole odd-sized photo.
  const cv::Mat crop = photo(cv::Rect((photo.cols - 640) / 2, (photo.rows - 480) / 2, 640, 480));
  ASSERT_FALSE(crop.isContinuous());
  for (const cv::Mat* m : {&crop, &photo}) {
    const EncodedImage e = EncodeImage(*m, FrameEncoding{});
    EXPECT_EQ(e.codec, kDefaultLosslessCodec);
    EXPECT_EQ(cv::norm(DecodeImage(e), *m, cv::NORM_INF), 0.0);
    EXPECT_LT(e.bytes.size(), m->total() * 3 * 3 / 4);  // a photo compresses (about 1.7x measured)
    for (const char* codec :
         {"zstd-bgr8", "zstd-med-planar-bgr8", "lz4-sub-bgr8", "png", "raw-bgr8"})
      EXPECT_EQ(cv::norm(DecodeImage(EncodeLossless(*m, codec)), *m, cv::NORM_INF), 0.0) << codec;
  }
}

TEST(FrameCodecData, ACameraJpegIsStoredAsItCameAndDecodesLikeOpenCv) {
  std::ifstream in(kStereo + "opencv_chessboard_pairs/left01.jpg", std::ios::binary);
  ASSERT_TRUE(in);
  const std::vector<std::uint8_t> jpeg((std::istreambuf_iterator<char>(in)),
                                       std::istreambuf_iterator<char>());
  const EncodedImage e = StoreJpeg(jpeg, 640, 480);
  EXPECT_EQ(e.bytes, jpeg);
  EXPECT_EQ(cv::norm(DecodeImage(e), cv::imdecode(jpeg, cv::IMREAD_COLOR), cv::NORM_INF), 0.0);
  EXPECT_THROW(StoreJpeg(jpeg, 480, 640), std::runtime_error);
}

}  // namespace
}  // namespace qs
