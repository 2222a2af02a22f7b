// Frame codecs of the session file (core/record/frame_codec.h): bit-exact lossless round trips,
// JPEG equal to OpenCV's own, camera JPEGs kept as they came, and bad bytes refused with one
// line rather than a crash. The Middlebury photograph is in frame_codec_data_test.cpp.
#include "core/record/frame_codec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <random>

#include "core/config/config.h"
#include "core/sim/pair_simulator.h"

namespace qs {
namespace {

using ::testing::HasSubstr;

// Every lossless codec the grammar in frame_codec.h names, the default among them.
std::vector<std::string> AllLosslessCodecs() {
  std::vector<std::string> c = {"raw-bgr8", "png"};
  for (const char* e : {"zstd", "lz4"})
    for (const char* p : {"", "-sub", "-up", "-avg", "-paeth", "-med"})
      for (const char* l : {"", "-planar", "-gdiff", "-gdiff-planar"})
        c.push_back(std::string(e) + p + l + "-bgr8");
  return c;
}

// A stereo pair of the default configuration: default scene and sensor (read and shot noise,
// vignetting), 1.65 m over the carpet, slightly tilted.
const FramePair& RenderedPair() {
  static const FramePair pair = [] {
    const Config config;
    const StereoRig rig = config.MakeStereoRig();
    const StereoPairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
    return sim.Render(Scene::FromConfig(config),
                      BodyPoseForRigHeight(rig.X_BS, 0.05, 0.02, 1.65, 0.02, -0.01, 0.3), 0, 7);
  }();
  return pair;
}

cv::Mat RandomImage(int rows, int cols, unsigned seed) {
  cv::Mat m(rows, cols, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

double MaxDiff(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  return cv::norm(a, b, cv::NORM_INF);
}

FrameEncoding Jpeg(int quality) {
  FrameEncoding e;
  e.kind = FrameEncoding::Kind::kJpeg;
  e.jpeg_quality = quality;
  return e;
}

// Expects DecodeImage to throw std::runtime_error whose one line names the codec.
void ExpectRefused(const EncodedImage& e, const std::string& what) {
  try {
    const cv::Mat m = DecodeImage(e);
    ADD_FAILURE() << what << ": decoded " << m.cols << "x" << m.rows << " instead of throwing";
  } catch (const std::runtime_error& err) {
    const std::string msg = err.what();
    EXPECT_THAT(msg, HasSubstr("frame codec '" + e.codec + "': ")) << what;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << what;
  }
}

TEST(FrameEncoding, ParseAcceptsTheDocumentedForms) {
  EXPECT_EQ(FrameEncoding::Parse("lossless").kind, FrameEncoding::Kind::kLossless);
  EXPECT_EQ(FrameEncoding::Parse("none").kind, FrameEncoding::Kind::kNone);
  const FrameEncoding j = FrameEncoding::Parse("jpeg");
  EXPECT_EQ(j.kind, FrameEncoding::Kind::kJpeg);
  EXPECT_EQ(j.jpeg_quality, 90);
  const FrameEncoding j75 = FrameEncoding::Parse("jpeg:75");
  EXPECT_EQ(j75.kind, FrameEncoding::Kind::kJpeg);
  EXPECT_EQ(j75.jpeg_quality, 75);
  EXPECT_EQ(FrameEncoding::Parse("jpeg:1").jpeg_quality, 1);
  EXPECT_EQ(FrameEncoding::Parse("jpeg:100").jpeg_quality, 100);
  for (const char* text : {"lossless", "none", "jpeg:75", "jpeg:100"})
    EXPECT_EQ(FrameEncoding::Parse(text).ToString(), text);
  EXPECT_EQ(FrameEncoding::Parse("jpeg").ToString(), "jpeg:90");
}

TEST(FrameEncoding, ParseRejectsEverythingElseNamingTheForms) {
  for (const char* text :
       {"jpeg:0", "jpeg:101", "jpeg:abc", "png", "", "jpeg:", "jpeg:75x", "jpeg:-5", "jpeg:+5",
        "jpeg:0075", "JPEG", " lossless", "lossless ", "raw"}) {
    try {
      FrameEncoding::Parse(text);
      ADD_FAILURE() << "accepted '" << text << "'";
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      EXPECT_THAT(msg, HasSubstr("lossless")) << text;
      EXPECT_THAT(msg, HasSubstr("jpeg:Q")) << text;
      EXPECT_THAT(msg, HasSubstr("none")) << text;
      EXPECT_EQ(msg.find('\n'), std::string::npos);
    }
  }
}

TEST(FrameCodec, LosslessRoundTripIsBitExactOnARenderedNoisyPair) {
  const FramePair& pair = RenderedPair();
  for (const cv::Mat* image : {&pair.left, &pair.right}) {
    ASSERT_EQ(image->type(), CV_8UC3);
    ASSERT_EQ(image->size(), cv::Size(640, 480));
    const EncodedImage e = EncodeImage(*image, FrameEncoding{});
    EXPECT_EQ(e.codec, kDefaultLosslessCodec);
    EXPECT_EQ(e.width, 640);
    EXPECT_EQ(e.height, 480);
    EXPECT_EQ(MaxDiff(DecodeImage(e), *image), 0.0);
    // Noise bounds what any lossless codec can do; the measurement gave about 1.85x here.
    EXPECT_LT(e.bytes.size(), 640u * 480u * 3u * 2u / 3u);
  }
  // The two cameras have their own noise: the codec is not being handed one image twice.
  EXPECT_GT(MaxDiff(pair.left, pair.right), 0.0);
}

TEST(FrameCodec, EveryLosslessCodecRoundTripsBitExactly) {
  const cv::Mat& rendered = RenderedPair().left;
  const cv::Mat big = RandomImage(40, 50, 3);
  const std::vector<cv::Mat> images = {
      rendered,
      RandomImage(1, 1, 1),
      RandomImage(3, 641, 2),  // 641x3 (width x height)
      RandomImage(641, 3, 4),
      RandomImage(2, 2, 5),
      big(cv::Rect(3, 5, 31, 17)),  // a ROI view: rows not contiguous
      cv::Mat(7, 9, CV_8UC3, cv::Scalar(255, 0, 128)),
  };
  ASSERT_FALSE(images[5].isContinuous());
  for (const std::string& codec : AllLosslessCodecs())
    for (const cv::Mat& m : images) {
      const EncodedImage e = EncodeLossless(m, codec);
      EXPECT_EQ(e.codec, codec);
      EXPECT_EQ(e.width, m.cols);
      EXPECT_EQ(e.height, m.rows);
      EXPECT_EQ(MaxDiff(DecodeImage(e), m), 0.0) << codec << " " << m.cols << "x" << m.rows;
    }
  // The default path handles ROI views too, and other zstd levels decode the same way.
  EXPECT_EQ(MaxDiff(DecodeImage(EncodeImage(images[5], FrameEncoding{})), images[5]), 0.0);
  for (int level : {-5, 3, 19})
    EXPECT_EQ(
        MaxDiff(DecodeImage(EncodeLossless(rendered, kDefaultLosslessCodec, level)), rendered), 0.0)
        << level;
}

TEST(FrameCodec, IncompressibleNoiseStaysExactAndBarelyGrows) {
  const cv::Mat noise = RandomImage(480, 640, 9);
  const EncodedImage e = EncodeImage(noise, FrameEncoding{});
  EXPECT_EQ(MaxDiff(DecodeImage(e), noise), 0.0);
  EXPECT_LT(e.bytes.size(), 640u * 480u * 3u * 101u / 100u);
}

TEST(FrameCodec, JpegIsOpenCvsOwnEncodingAndDecoding) {
  const cv::Mat& image = RenderedPair().left;
  for (int quality : {90, 75, 30}) {
    const EncodedImage e = EncodeImage(image, Jpeg(quality));
    EXPECT_EQ(e.codec, "jpeg");
    std::vector<std::uint8_t> ref;
    ASSERT_TRUE(cv::imencode(".jpg", image, ref, {cv::IMWRITE_JPEG_QUALITY, quality}));
    EXPECT_EQ(e.bytes, ref) << quality;
    const cv::Mat decoded = DecodeImage(e);
    EXPECT_EQ(MaxDiff(decoded, cv::imdecode(ref, cv::IMREAD_COLOR)), 0.0) << quality;
    // And it is the image, within what the quality allows.
    EXPECT_GT(cv::PSNR(decoded, image), quality >= 75 ? 30.0 : 25.0) << quality;
  }
  EXPECT_THROW(EncodeImage(image, Jpeg(0)), std::invalid_argument);
  EXPECT_THROW(EncodeImage(image, Jpeg(101)), std::invalid_argument);
}

TEST(FrameCodec, StoreJpegKeepsTheCamerasBytesExactly) {
  const cv::Mat& image = RenderedPair().right;
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80}));
  const EncodedImage e = StoreJpeg(jpeg, 640, 480);
  EXPECT_EQ(e.codec, "jpeg");
  EXPECT_EQ(e.bytes, jpeg);
  EXPECT_EQ(MaxDiff(DecodeImage(e), cv::imdecode(jpeg, cv::IMREAD_COLOR)), 0.0);

  // A grey camera (one component, like the OpenCV chessboard photos) decodes to BGR.
  cv::Mat grey;
  cv::extractChannel(image, grey, 1);
  std::vector<std::uint8_t> grey_jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", grey, grey_jpeg, {cv::IMWRITE_JPEG_QUALITY, 80}));
  EXPECT_EQ(MaxDiff(DecodeImage(StoreJpeg(grey_jpeg, 640, 480)),
                    cv::imdecode(grey_jpeg, cv::IMREAD_COLOR)),
            0.0);

  // Progressive JPEGs are read too.
  std::vector<std::uint8_t> progressive;
  ASSERT_TRUE(cv::imencode(".jpg", image, progressive,
                           {cv::IMWRITE_JPEG_QUALITY, 80, cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  EXPECT_EQ(MaxDiff(DecodeImage(StoreJpeg(progressive, 640, 480)),
                    cv::imdecode(progressive, cv::IMREAD_COLOR)),
            0.0);

  // The header is checked: its size, that it is a JPEG at all.
  EXPECT_THROW(StoreJpeg(jpeg, 641, 480), std::runtime_error);
  EXPECT_THROW(StoreJpeg(jpeg, 640, 240), std::runtime_error);
  EXPECT_THROW(StoreJpeg({}, 640, 480), std::runtime_error);
  EXPECT_THROW(StoreJpeg(EncodeLossless(image, "png").bytes, 640, 480), std::runtime_error);
  EXPECT_THROW(StoreJpeg(std::vector<std::uint8_t>(jpeg.begin(), jpeg.begin() + 20), 640, 480),
               std::runtime_error);
  EXPECT_THROW(StoreJpeg(jpeg, 0, 480), std::runtime_error);
  EXPECT_THROW(StoreJpeg(jpeg, 640, kMaxImageSide + 1), std::runtime_error);
}

TEST(FrameCodec, NoneStoresOnlyTheSizeAndCannotBeDecoded) {
  const EncodedImage e = EncodeImage(RenderedPair().left, FrameEncoding::Parse("none"));
  EXPECT_EQ(e.codec, "none");
  EXPECT_TRUE(e.bytes.empty());
  EXPECT_EQ(e.width, 640);
  EXPECT_EQ(e.height, 480);
  ExpectRefused(e, "none");
}

TEST(FrameCodec, EncodeRefusesWhatIsNotAn8BitBgrImage) {
  for (const cv::Mat& m :
       {cv::Mat(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)), cv::Mat(4, 4, CV_16UC3, cv::Scalar(0)),
        cv::Mat(4, 4, CV_8UC4, cv::Scalar(0))}) {
    EXPECT_THROW(EncodeImage(m, FrameEncoding{}), std::invalid_argument);
    EXPECT_THROW(EncodeImage(m, Jpeg(90)), std::invalid_argument);
  }
  EXPECT_THROW(EncodeLossless(RandomImage(4, 4, 1), "zstd-nope-bgr8"), std::invalid_argument);
  EXPECT_THROW(EncodeLossless(RandomImage(4, 4, 1), "jpeg"), std::invalid_argument);
}

// The codecs of a session file, each given bytes that are not what it wrote.
std::vector<EncodedImage> EncodingsOfOneFrame() {
  const cv::Mat& image = RenderedPair().left;
  std::vector<EncodedImage> out;
  for (const std::string& codec : AllLosslessCodecs()) out.push_back(EncodeLossless(image, codec));
  out.push_back(EncodeImage(image, Jpeg(90)));
  return out;
}

TEST(FrameCodec, TruncatedGarbageAndWronglySizedBytesThrowForEveryCodec) {
  std::mt19937 rng(11);
  for (const EncodedImage& good : EncodingsOfOneFrame()) {
    if (good.codec != "jpeg") {
      ASSERT_EQ(MaxDiff(DecodeImage(good), RenderedPair().left), 0.0) << good.codec;
    }
    const std::size_t n = good.bytes.size();
    EncodedImage e = good;
    e.bytes.clear();
    ExpectRefused(e, good.codec + " empty");
    for (std::size_t keep : {std::size_t{1}, std::size_t{8}, n / 2, n - 1}) {
      e.bytes.assign(good.bytes.begin(), good.bytes.begin() + static_cast<std::ptrdiff_t>(keep));
      ExpectRefused(e, good.codec + " truncated to " + std::to_string(keep));
    }
    e.bytes = good.bytes;
    e.bytes.push_back(0);                             // one byte too many
    if (good.codec != "jpeg" && good.codec != "png")  // both formats allow trailing bytes
      ExpectRefused(e, good.codec + " extended");
    e.bytes.resize(n);
    for (auto& b : e.bytes) b = static_cast<std::uint8_t>(rng());
    if (good.codec != "raw-bgr8")
      ExpectRefused(e, good.codec + " garbage");  // raw: any bytes are pixels
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{641, 480},
                                                               {640, 479},
                                                               {320, 960},
                                                               {0, 480},
                                                               {640, -1},
                                                               {kMaxImageSide + 1, 1},
                                                               {1 << 30, 1 << 30}}) {
      e = good;
      e.width = w;
      e.height = h;
      if (good.codec == "raw-bgr8" && static_cast<long long>(w) * h == 640 * 480)
        continue;  // raw: only the pixel count is known
      ExpectRefused(e, good.codec + " as " + std::to_string(w) + "x" + std::to_string(h));
    }
  }
  EncodedImage unknown = EncodingsOfOneFrame().front();
  unknown.codec = "zstd-sub-bgr16";
  ExpectRefused(unknown, "unknown codec");
  unknown.codec = "";
  ExpectRefused(unknown, "empty codec");
}

TEST(FrameCodec, CorruptBytesThrowWhereTheFormatCanTell) {
  // zstd carries a content checksum, PNG its chunk CRCs, JPEG is decoded strictly; lz4 and
  // raw-bgr8 cannot tell a changed byte from a pixel (frame_codec.h: Integrity).
  for (const EncodedImage& good : EncodingsOfOneFrame()) {
    if (good.codec.rfind("lz4", 0) == 0 || good.codec == "raw-bgr8") continue;
    std::mt19937 rng(5);
    for (std::size_t at :
         {good.bytes.size() / 3, good.bytes.size() / 2, good.bytes.size() * 4 / 5}) {
      EncodedImage e = good;
      for (std::size_t i = at; i < at + 64 && i < e.bytes.size(); ++i)
        e.bytes[i] = static_cast<std::uint8_t>(rng());
      ExpectRefused(e, good.codec + " corrupt at " + std::to_string(at));
    }
  }
}

TEST(FrameCodec, RandomMutationsNeverCrashAndDecodeOnlyToTheStoredSize) {
  // A small fuzzer: bit flips, byte runs and cuts of valid streams. Decoding must either throw
  // std::runtime_error or give a width x height BGR image; the sanitizer build checks bounds.
  std::mt19937 rng(2024);
  const cv::Mat small = RenderedPair().left(cv::Rect(100, 100, 64, 48)).clone();
  std::vector<EncodedImage> goods;
  for (const std::string& codec : AllLosslessCodecs())
    goods.push_back(EncodeLossless(small, codec));
  goods.push_back(EncodeImage(small, Jpeg(80)));
  int threw = 0, decoded = 0;
  for (const EncodedImage& good : goods)
    for (int trial = 0; trial < 60; ++trial) {
      EncodedImage e = good;
      const int kind = trial % 3;
      if (kind == 0) {
        e.bytes[rng() % e.bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      } else if (kind == 1) {
        const std::size_t at = rng() % e.bytes.size();
        for (std::size_t i = at; i < std::min(e.bytes.size(), at + 1 + rng() % 16); ++i)
          e.bytes[i] = static_cast<std::uint8_t>(rng());
      } else {
        e.bytes.resize(rng() % e.bytes.size());
      }
      try {
        const cv::Mat m = DecodeImage(e);
        EXPECT_EQ(m.size(), small.size()) << e.codec;
        EXPECT_EQ(m.type(), CV_8UC3) << e.codec;
        ++decoded;
      } catch (const std::runtime_error&) {
        ++threw;
      }
    }
  EXPECT_GT(threw, 0);
  EXPECT_GT(decoded, 0);  // lz4 and raw-bgr8 let some changes through as pixels
}

}  // namespace
}  // namespace qs
