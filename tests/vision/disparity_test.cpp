// Dense disparity on synthetic rectified pairs made here (no data files): a textured plane at a
// constant sub-pixel disparity, a slanted plane, a foreground block whose left-hand occlusion the
// left-right check must remove; degenerate inputs; the PFM format and the bad-pixel metric.
#include "core/vision/disparity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/io/middlebury.h"
#include "core/io/pfm.h"
#include "tests/vision/poc_test_util.h"

namespace qs {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
const DisparityMethod kMethods[] = {DisparityMethod::kPoc, DisparityMethod::kBm,
                                    DisparityMethod::kSgbm};

// Lightly smoothed noise, float in [0, 255].
cv::Mat Texture(cv::Size size, int seed) {
  cv::Mat noise(size, CV_32F);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REFLECT);
  cv::normalize(noise, noise, 10, 245, cv::NORM_MINMAX);
  return noise;
}

cv::Mat To8U(const cv::Mat& f) {
  cv::Mat u;
  f.convertTo(u, CV_8U);
  return u;
}

struct Pair {
  cv::Mat left, right;
};

// Right image of a plane at constant disparity d: R(x) = L(x + d), by the Fourier shift theorem
// (exact for any d; periodic, so the last d columns of R wrap around).
Pair ConstantShift(cv::Size size, double d, int seed) {
  const cv::Mat base = Texture(size, seed);
  return {To8U(base), To8U(testing_util::FourierShift(base, -d, 0.0))};
}

// Slanted plane d(x) = a + b x of the left image: R(x_r) = L(x_l) with x_l - d(x_l) = x_r.
Pair SlantedPlane(cv::Size size, double a, double b, int seed) {
  const cv::Mat base = Texture(size, seed);
  cv::Mat map_x(size, CV_32F), map_y(size, CV_32F), right;
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      map_x.at<float>(y, x) = static_cast<float>((x + a) / (1.0 - b));
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  }
  cv::remap(base, right, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return {To8U(base), To8U(right)};
}

// A background plane at disparity 4 and a foreground block at 20 over left columns
// [kFg0, kFg1): left columns [kFg0 - 16, kFg0) of the background are hidden in the right image.
constexpr int kFg0 = 120, kFg1 = 200, kDb = 4, kDf = 20;
Pair OccludingBlock(cv::Size size) {
  const cv::Mat bg = Texture(cv::Size(size.width + 32, size.height), 11);
  const cv::Mat fg = Texture(cv::Size(size.width + 32, size.height), 12);
  cv::Mat left(size, CV_32F), right(size, CV_32F);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const bool in_fg = x >= kFg0 && x < kFg1;
      left.at<float>(y, x) = in_fg ? fg.at<float>(y, x) : bg.at<float>(y, x);
      const int xf = x + kDf;  // the left column seen at right column x, if it is foreground
      right.at<float>(y, x) =
          xf >= kFg0 && xf < kFg1 ? fg.at<float>(y, xf) : bg.at<float>(y, x + kDb);
    }
  }
  return {To8U(left), To8U(right)};
}

bool HasNaN(const cv::Mat& m) {
  return !m.empty() && cv::countNonZero(m != m) > 0;
}

// Share of pixels in `roi` with an estimate, and the largest and median error of those.
struct RoiStats {
  double valid_fraction = 0;
  double median_error = 0;
  double max_error = 0;
};
template <typename Truth>
RoiStats Stats(const cv::Mat& d, const cv::Rect& roi, Truth truth) {
  std::vector<double> errors;
  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const float v = d.at<float>(y, x);
      if (v < kInf) errors.push_back(std::abs(v - truth(x)));
    }
  }
  RoiStats s;
  s.valid_fraction = static_cast<double>(errors.size()) / roi.area();
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    s.median_error = errors[errors.size() / 2];
    s.max_error = errors.back();
  }
  return s;
}

TEST(Disparity, MethodNamesRoundTrip) {
  for (DisparityMethod m : kMethods) EXPECT_EQ(ParseDisparityMethod(DisparityMethodName(m)), m);
  EXPECT_FALSE(ParseDisparityMethod("census").has_value());
  EXPECT_FALSE(ParseDisparityMethod("POC").has_value());
}

TEST(Disparity, InvalidOptionsThrowNamingTheField) {
  auto expect_field = [](DisparityOptions o, const std::string& field) {
    try {
      o.Validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field, 0), 0u) << e.what();
    }
  };
  DisparityOptions o;
  o.max_disparity_px = 0;
  expect_field(o, "max_disparity_px");
  o = {};
  o.method = DisparityMethod::kBm;
  o.block_size_px = 8;
  expect_field(o, "block_size_px");
  o = {};
  o.poc_window_rows = 4;
  expect_field(o, "poc_window_rows");
  o = {};
  o.poc_band_limit = 0;
  expect_field(o, "poc_band_limit");
  o = {};
  o.left_right_tolerance_px = -1;
  expect_field(o, "left_right_tolerance_px");
  o = {};
  o.poc_search_radius_px = 40;
  expect_field(o, "poc_search_radius_px");
  o = {};
  o.max_disparity_px = 0;
  const Pair p = ConstantShift(cv::Size(64, 48), 3, 1);
  EXPECT_THROW(ComputeDisparity(p.left, p.right, o), std::invalid_argument);
  EXPECT_THROW(DisparityMatcher{o}, std::invalid_argument);
}

TEST(Disparity, PocRecoversAConstantSubpixelDisparity) {
  const cv::Size size(320, 240);
  const cv::Rect inner(40, 16, 240, 208);  // away from the periodic wrap at the borders
  // Search ranges 32 (three pyramid levels) and 12 (two). (Not 0 px: a map of zeros everywhere is
  // identical images, not a measurement; IdenticalImagesAreNotAFullyValidMap.)
  for (const auto& [d, range] :
       {std::pair(0.25, 32), std::pair(3.25, 32), std::pair(7.5, 32), std::pair(12.8, 32),
        std::pair(27.4, 32), std::pair(0.5, 12), std::pair(6.25, 12)}) {
    const Pair p = ConstantShift(size, d, 5);
    DisparityOptions o;
    o.max_disparity_px = range;
    const DisparityMap m = ComputeDisparity(p.left, p.right, o);
    ASSERT_TRUE(m.valid) << m.reason;
    ASSERT_EQ(m.disparity_px.type(), CV_32FC1);
    ASSERT_EQ(m.disparity_px.size(), size);
    EXPECT_FALSE(HasNaN(m.disparity_px) || HasNaN(m.confidence));
    const double truth = d;  // (a structured binding cannot be captured in C++17)
    const RoiStats s = Stats(m.disparity_px, inner, [truth](int) { return truth; });
    EXPECT_GT(s.valid_fraction, 0.98) << d;
    EXPECT_LT(s.median_error, 0.05) << d;
    EXPECT_LT(s.max_error, 0.5) << d;
    double lo = 0, hi = 0;
    cv::minMaxLoc(m.confidence, &lo, &hi);
    EXPECT_GE(lo, 0.0);
    EXPECT_LE(hi, 1.0);
    EXPECT_GT(cv::mean(m.confidence(inner))[0], 0.5) << "a clean shift is a strong POC peak";
  }
}

TEST(Disparity, PocFollowsASlantedPlane) {
  // d = 6 + 0.06 x: from 6 px at the left edge to 25 px at the right.
  const cv::Size size(320, 240);
  const double a = 6.0, b = 0.06;
  const Pair p = SlantedPlane(size, a, b, 7);
  DisparityOptions o;
  o.max_disparity_px = 32;
  const DisparityMap m = ComputeDisparity(p.left, p.right, o);
  ASSERT_TRUE(m.valid) << m.reason;
  const RoiStats s =
      Stats(m.disparity_px, cv::Rect(40, 16, 260, 208), [a, b](int x) { return a + b * x; });
  EXPECT_GT(s.valid_fraction, 0.97);
  EXPECT_LT(s.median_error, 0.1);
  EXPECT_LT(s.max_error, 1.0);
}

TEST(Disparity, LeftRightCheckRemovesTheOccludedStrip) {
  const cv::Size size(320, 240);
  const Pair p = OccludingBlock(size);
  DisparityOptions o;
  o.max_disparity_px = 32;
  const DisparityMap with = ComputeDisparity(p.left, p.right, o);
  o.left_right_check = false;
  const DisparityMap without = ComputeDisparity(p.left, p.right, o);
  ASSERT_TRUE(with.valid && without.valid) << with.reason << without.reason;
  // The occluded strip, left columns [104, 120), away from its ends.
  const cv::Rect strip(kFg0 - (kDf - kDb) + 2, 16, kDf - kDb - 4, 208);
  const auto bg = [](int) { return static_cast<double>(kDb); };
  const auto fg = [](int) { return static_cast<double>(kDf); };
  const RoiStats strip_with = Stats(with.disparity_px, strip, bg),
                 strip_without = Stats(without.disparity_px, strip, bg);
  // Measured 0.34: what survives is the foreground's fattening into the strip (window matching
  // gives the strip's right part the block's disparity, which the right image confirms).
  EXPECT_LT(strip_with.valid_fraction, 0.5) << "occluded pixels should fail the left-right check";
  EXPECT_GT(strip_without.valid_fraction, 0.9) << "without the check every pixel gets a value";
  // The visible parts keep their estimates.
  const RoiStats back = Stats(with.disparity_px, cv::Rect(24, 16, 64, 208), bg);
  const RoiStats block =
      Stats(with.disparity_px, cv::Rect(kFg0 + 16, 16, kFg1 - kFg0 - 32, 208), fg);
  const RoiStats right_back = Stats(with.disparity_px, cv::Rect(kFg1 + 24, 16, 64, 208), bg);
  for (const RoiStats* s : {&back, &block, &right_back}) {
    EXPECT_GT(s->valid_fraction, 0.95);
    EXPECT_LT(s->median_error, 0.1);
  }
  EXPECT_FALSE(HasNaN(with.disparity_px) || HasNaN(without.disparity_px));
}

TEST(Disparity, OpenCvMethodsShareTheInterfaceAndAgreeWithPoc) {
  const cv::Size size(320, 240);
  const Pair p = ConstantShift(size, 9.0, 9);
  cv::Mat left_bgr, right_bgr;
  cv::cvtColor(p.left, left_bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(p.right, right_bgr, cv::COLOR_GRAY2BGR);
  const cv::Rect inner(60, 16, 220,
                       208);  // BM and SGBM leave the first max_disparity columns empty
  for (DisparityMethod method : kMethods) {
    for (bool colour : {false, true}) {
      DisparityOptions o;
      o.method = method;
      o.max_disparity_px = 32;
      const DisparityMap m =
          colour ? ComputeDisparity(left_bgr, right_bgr, o) : ComputeDisparity(p.left, p.right, o);
      ASSERT_TRUE(m.valid) << DisparityMethodName(method) << ": " << m.reason;
      EXPECT_EQ(m.disparity_px.type(), CV_32FC1);
      EXPECT_EQ(m.confidence.type(), CV_32FC1);
      EXPECT_FALSE(HasNaN(m.disparity_px) || HasNaN(m.confidence));
      const RoiStats s = Stats(m.disparity_px, inner, [](int) { return 9.0; });
      EXPECT_GT(s.valid_fraction, 0.9) << DisparityMethodName(method);
      EXPECT_LT(s.median_error, 0.25) << DisparityMethodName(method);
      // Invalid pixels have no confidence, valid ones some.
      EXPECT_EQ(cv::countNonZero((m.disparity_px == kInf) & (m.confidence > 0)), 0);
    }
  }
}

TEST(Disparity, MatcherReusedOverFramesGivesTheOneShotResult) {
  const Pair a = ConstantShift(cv::Size(256, 192), 5.5, 21),
             b = SlantedPlane(cv::Size(256, 192), 3, 0.05, 22);
  for (DisparityMethod method : kMethods) {
    DisparityOptions o;
    o.method = method;
    o.max_disparity_px = 24;
    DisparityMatcher matcher(o);
    DisparityMap out;
    for (const Pair* p : {&a, &b, &a}) {
      matcher.Compute(p->left, p->right, &out);
      const DisparityMap once = ComputeDisparity(p->left, p->right, o);
      ASSERT_TRUE(out.valid && once.valid);
      EXPECT_EQ(cv::norm(out.disparity_px != once.disparity_px, cv::NORM_L1), 0.0)
          << DisparityMethodName(method);
    }
  }
}

TEST(Disparity, DegenerateInputsGiveAnInvalidMapWithAReason) {
  const Pair p = ConstantShift(cv::Size(160, 120), 4, 3);
  const cv::Mat flat(120, 160, CV_8UC1, cv::Scalar(128));
  const cv::Mat smaller = p.right(cv::Rect(0, 0, 150, 120)).clone();
  cv::Mat right_bgr, float_left, float_right;
  cv::cvtColor(p.right, right_bgr, cv::COLOR_GRAY2BGR);
  p.left.convertTo(float_left, CV_32F);
  p.right.convertTo(float_right, CV_32F);
  const cv::Mat tiny_left = p.left(cv::Rect(0, 0, 12, 6)).clone(),
                tiny_right = p.right(cv::Rect(0, 0, 12, 6)).clone();
  struct Case {
    const char* name;
    cv::Mat left, right;
    const char* reason;
  };
  const Case cases[] = {
      {"flat left", flat, p.right, "flat"},       {"flat both", flat, flat, "flat"},
      {"sizes", p.left, smaller, "size"},         {"types", p.left, right_bgr, "type"},
      {"float", float_left, float_right, "type"}, {"empty", cv::Mat(), p.right, "empty"},
      {"tiny", tiny_left, tiny_right, "small"}};
  for (DisparityMethod method : kMethods) {
    DisparityOptions o;
    o.method = method;
    o.max_disparity_px = 16;
    for (const Case& c : cases) {
      DisparityMap m;
      ASSERT_NO_THROW(m = ComputeDisparity(c.left, c.right, o)) << c.name;
      EXPECT_FALSE(m.valid) << DisparityMethodName(method) << " " << c.name;
      EXPECT_NE(m.reason.find(c.reason), std::string::npos) << c.name << ": " << m.reason;
      EXPECT_FALSE(HasNaN(m.disparity_px) || HasNaN(m.confidence)) << c.name;
      if (!c.left.empty()) {
        EXPECT_EQ(m.disparity_px.size(), c.left.size()) << c.name;
        EXPECT_EQ(cv::countNonZero(m.disparity_px != kInf), 0) << c.name;
      }
    }
  }
}

TEST(Disparity, IdenticalImagesAreNotAFullyValidMap) {
  // The same image twice: every matcher finds disparity 0 everywhere, which the disparity
  // command reported as 100 % valid.
  const Pair p = ConstantShift(cv::Size(160, 120), 4, 13);
  for (const DisparityMethod m : {DisparityMethod::kPoc, DisparityMethod::kBm, DisparityMethod::kSgbm}) {
    DisparityOptions o;
    o.method = m;
    const DisparityMap map = ComputeDisparity(p.left, p.left, o);
    EXPECT_FALSE(map.valid) << DisparityMethodName(m);
    EXPECT_NE(map.reason.find("constant disparity"), std::string::npos) << map.reason;
    EXPECT_EQ(cv::countNonZero(map.disparity_px < std::numeric_limits<float>::infinity()), 0);
  }
  // A fronto-parallel plane (one disparity inside the range) is still a measurement.
  DisparityOptions bm;
  bm.method = DisparityMethod::kBm;
  EXPECT_TRUE(ComputeDisparity(p.left, p.right, bm).valid);
}

TEST(Disparity, UnrelatedOrSwappedImagesAreNoMatch) {
  const cv::Size size(256, 192);
  const cv::Mat a = To8U(Texture(size, 31)), b = To8U(Texture(size, 32));
  const DisparityMap m = ComputeDisparity(a, b, {});
  EXPECT_FALSE(m.valid);
  EXPECT_NE(m.reason.find("do not match"), std::string::npos) << m.reason;
  EXPECT_FALSE(HasNaN(m.disparity_px) || HasNaN(m.confidence));
  // Swapped, a pair has negative disparities: outside the search range.
  const Pair p = ConstantShift(size, 10.0, 33);
  const DisparityMap swapped = ComputeDisparity(p.right, p.left, {});
  EXPECT_FALSE(swapped.valid) << swapped.reason;
}

// ------------------------------------------------------------------------------------------------

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/qs_disparity_test_" + name;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

TEST(Pfm, RoundTripKeepsValuesInfinityAndRowOrder) {
  cv::Mat d(3, 2, CV_32F);
  d.at<float>(0, 0) = 1.5f;
  d.at<float>(0, 1) = kInf;
  d.at<float>(1, 0) = 3.0f;
  d.at<float>(1, 1) = 4.25f;
  d.at<float>(2, 0) = 5.0f;
  d.at<float>(2, 1) = 0.0f;
  const std::string path = TempPath("roundtrip.pfm");
  WritePfm(path, d);
  const cv::Mat back = ReadPfm(path);
  ASSERT_EQ(back.size(), d.size());
  ASSERT_EQ(back.type(), CV_32FC1);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 2; ++x) EXPECT_EQ(back.at<float>(y, x), d.at<float>(y, x)) << y << "," << x;
  // On disk: the header, then the BOTTOM row first, little-endian.
  const std::string bytes = ReadBytes(path);
  const std::string header = "Pf\n2 3\n-1\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 6 * sizeof(float));
  float first = 0;
  std::memcpy(&first, bytes.data() + header.size(), sizeof first);
  EXPECT_EQ(first, 5.0f);

  const cv::Mat big = Texture(cv::Size(97, 61), 2);
  WritePfm(TempPath("big.pfm"), big);
  EXPECT_EQ(cv::norm(ReadPfm(TempPath("big.pfm")), big, cv::NORM_INF), 0.0);
  EXPECT_THROW(WritePfm(TempPath("bad.pfm"), cv::Mat(2, 2, CV_8U)), std::invalid_argument);
}

TEST(Pfm, ReadsBigEndianFiles) {
  std::string bytes = "Pf\n1 2\n1.0\n";
  for (float v : {7.0f, -2.5f}) {  // bottom row first
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    for (int i = 3; i >= 0; --i) bytes.push_back(static_cast<char>(b[i]));
  }
  WriteBytes(TempPath("be.pfm"), bytes);
  const cv::Mat m = ReadPfm(TempPath("be.pfm"));
  ASSERT_EQ(m.size(), cv::Size(1, 2));
  EXPECT_EQ(m.at<float>(0, 0), -2.5f);
  EXPECT_EQ(m.at<float>(1, 0), 7.0f);
}

TEST(Pfm, MalformedFilesThrowNamingTheFile) {
  const std::string floats(8 * sizeof(float), '\0');
  const std::pair<const char*, std::string> cases[] = {
      {"magic.pfm", "P5\n2 2\n-1\n" + floats},
      {"colour.pfm", "PF\n2 2\n-1\n" + floats},
      {"size.pfm", "Pf\n2 x\n-1\n" + floats},
      {"negative.pfm", "Pf\n-2 2\n-1\n" + floats},
      {"scale.pfm", "Pf\n2 2\n0\n" + floats},
      {"truncated.pfm", "Pf\n2 2\n-1\n" + floats.substr(0, 12)},
      {"empty.pfm", ""}};
  for (const auto& [name, bytes] : cases) {
    const std::string path = TempPath(name);
    WriteBytes(path, bytes);
    try {
      ReadPfm(path);
      ADD_FAILURE() << name << " accepted";
    } catch (const PfmError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ReadPfm(TempPath("does_not_exist.pfm")), PfmError);
  EXPECT_THROW(WritePfm(TempPath("no_such_dir/d.pfm"), cv::Mat(2, 2, CV_32F, cv::Scalar(1))),
               PfmError);
}

TEST(Middlebury, BadPercentCountsMissingAndFarEstimatesOverTheMask) {
  MiddleburyPair pair;
  pair.gt_disparity_px = cv::Mat(2, 5, CV_32F, cv::Scalar(10));
  pair.nonocc_mask = cv::Mat(2, 5, CV_8U, cv::Scalar(255));
  pair.nonocc_mask.at<unsigned char>(1, 4) = 0;  // not evaluated: 9 pixels count
  cv::Mat d(2, 5, CV_32F, cv::Scalar(10.5));
  d.at<float>(0, 0) = kInf;   // missing: bad
  d.at<float>(0, 1) = 12.5f;  // 2.5 off: bad at 2, good at 3
  d.at<float>(0, 2) = 8.0f;   // 2.0 off: good (not more than 2)
  d.at<float>(1, 4) = kInf;   // outside the mask
  EXPECT_DOUBLE_EQ(BadPercent(d, pair, 2.0), 100.0 * 2 / 9);
  EXPECT_DOUBLE_EQ(BadPercent(d, pair, 3.0), 100.0 * 1 / 9);
  EXPECT_DOUBLE_EQ(BadPercent(d, pair, 0.25), 100.0);  // 10.5 is 0.5 off
  EXPECT_THROW(BadPercent(cv::Mat(2, 4, CV_32F), pair, 2.0), std::invalid_argument);
}

}  // namespace
}  // namespace qs
