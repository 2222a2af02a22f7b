// Threshold suggestion on images drawn here: anti-aliased disks over a grey textured background,
// with per-pixel colour noise, so that a red's hues straddle 0. The masks the tests check are
// computed independently, with cv::cvtColor + cv::inRange.
#include "core/vision/threshold_suggestion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

const cv::Scalar kRedBgr(40, 30, 200);      // hue about 178 (356 deg): noise takes it across 0
const cv::Scalar kOrangeBgr(20, 100, 235);  // hue about 11
const cv::Scalar kGreenBgr(40, 180, 30);    // hue about 62

// Grey (B = G = R) texture: stripes, then blocks and blobs of random grey levels in 50..210.
cv::Mat TexturedGrey(cv::Size size, std::uint64_t seed) {
  cv::Mat1b grey(size);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      grey(y, x) = cv::saturate_cast<uchar>(128 + 40 * std::sin(0.11 * x + 0.05 * y) +
                                            20 * std::sin(0.31 * y));
    }
  }
  cv::RNG rng(seed);
  for (int i = 0; i < 40; ++i) {
    const cv::Point p(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const int level = rng.uniform(50, 211);
    if (i % 2 == 0) {
      cv::rectangle(grey, p, p + cv::Point(rng.uniform(5, 40), rng.uniform(5, 40)), level,
                    cv::FILLED);
    } else {
      cv::circle(grey, p, rng.uniform(3, 20), level, cv::FILLED, cv::LINE_AA);
    }
  }
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

// Independent Gaussian noise on each channel of each pixel.
void AddColourNoise(cv::Mat* bgr, double sigma, std::uint64_t seed) {
  cv::Mat noise(bgr->size(), CV_32FC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  bgr->convertTo(f, CV_32FC3);
  f += noise;
  f.convertTo(*bgr, CV_8UC3);  // rounds and saturates
}

// The pixels a disk drawn with cv::LINE_AA covers at least half.
cv::Mat DiskMask(cv::Size size, cv::Point center, int radius) {
  cv::Mat1b m = cv::Mat1b::zeros(size);
  cv::circle(m, center, radius, 255, cv::FILLED, cv::LINE_AA);
  return m >= 128;
}

// The thresholds' mask by cv::inRange, two ranges OR-ed when the hue window wraps through 0.
cv::Mat ThresholdMask(const cv::Mat& bgr, const HsvThresholds& t) {
  cv::Mat hsv, mask;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  if (t.h_lo > t.h_hi) {
    cv::Mat upper, lower;
    cv::inRange(hsv, cv::Scalar(t.h_lo, t.s_lo, t.v_lo), cv::Scalar(179, t.s_hi, t.v_hi), upper);
    cv::inRange(hsv, cv::Scalar(0, t.s_lo, t.v_lo), cv::Scalar(t.h_hi, t.s_hi, t.v_hi), lower);
    mask = upper | lower;
  } else {
    cv::inRange(hsv, cv::Scalar(t.h_lo, t.s_lo, t.v_lo), cv::Scalar(t.h_hi, t.s_hi, t.v_hi), mask);
  }
  return mask;
}

double IoU(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 0.0;
}

// Fraction of the pixels of `where` that `mask` holds.
double FractionIn(const cv::Mat& mask, const cv::Mat& where) {
  return static_cast<double>(cv::countNonZero(mask & where)) / cv::countNonZero(where);
}

// Measured numbers go into the test report (--gtest_output=xml) for reference.
void Record(const std::string& key, double value) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
}

std::string Str(const HsvThresholds& t) {
  return "h " + std::to_string(t.h_lo) + ".." + std::to_string(t.h_hi) + " s " +
         std::to_string(t.s_lo) + ".." + std::to_string(t.s_hi) + " v " + std::to_string(t.v_lo) +
         ".." + std::to_string(t.v_hi);
}

TEST(ThresholdSuggestion, RedDiskWrapsThroughZeroAndMatchesTheDisk) {
  const cv::Size size(320, 240);
  const cv::Point c(160, 120);
  const int radius = 50;
  cv::Mat img = TexturedGrey(size, 1);
  cv::circle(img, c, radius, kRedBgr, cv::FILLED, cv::LINE_AA);
  AddColourNoise(&img, 8.0, 2);
  const cv::Mat disk = DiskMask(size, c, radius);

  // The premise: the disk's hues straddle 0.
  cv::Mat hsv;
  cv::cvtColor(img, hsv, cv::COLOR_BGR2HSV);
  cv::Mat high_hue, low_hue;
  cv::inRange(hsv, cv::Scalar(178, 100, 100), cv::Scalar(179, 255, 255), high_hue);
  cv::inRange(hsv, cv::Scalar(0, 100, 100), cv::Scalar(3, 255, 255), low_hue);
  Record("disk_fraction_hue_178_179", FractionIn(high_hue, disk));
  Record("disk_fraction_hue_0_3", FractionIn(low_hue, disk));
  ASSERT_GT(FractionIn(high_hue, disk), 0.2);
  ASSERT_GT(FractionIn(low_hue, disk), 0.05);

  const ThresholdSuggestion s = SuggestThresholds(img, cv::Point2d(c), 0.7 * radius);
  SCOPED_TRACE(Str(s.thresholds));
  EXPECT_TRUE(s.thresholds.WrapsHue());
  EXPECT_GT(s.thresholds.h_lo, s.thresholds.h_hi);
  const cv::Mat mask = ThresholdMask(img, s.thresholds);
  Record("iou", IoU(mask, disk));
  Record("inside_fraction", s.inside_fraction);
  Record("outside_fraction", s.outside_fraction);
  ::testing::Test::RecordProperty("thresholds", Str(s.thresholds));
  EXPECT_GT(IoU(mask, disk), 0.95);
  EXPECT_GT(s.inside_fraction, 0.97);
  EXPECT_GT(s.outside_fraction, 0.99);
  EXPECT_DOUBLE_EQ(s.separability, s.inside_fraction * s.outside_fraction);

  // A dragged square inside the disk gives a mask as good.
  const ThresholdSuggestion r = SuggestThresholds(img, cv::Rect(c.x - 25, c.y - 25, 50, 50));
  SCOPED_TRACE(Str(r.thresholds));
  const double rect_iou = IoU(ThresholdMask(img, r.thresholds), disk);
  Record("rect_iou", rect_iou);
  EXPECT_TRUE(r.thresholds.WrapsHue());
  EXPECT_GT(rect_iou, 0.95);

  // Deterministic.
  const ThresholdSuggestion again = SuggestThresholds(img, cv::Point2d(c), 0.7 * radius);
  EXPECT_EQ(Str(again.thresholds), Str(s.thresholds));
  EXPECT_EQ(again.separability, s.separability);
}

TEST(ThresholdSuggestion, OrangeNextToRedIsRejectedAndViceVersa) {
  const cv::Size size(320, 240);
  const cv::Point red_c(100, 120), orange_c(195, 120);  // 5 px apart at the rims
  const int radius = 45;
  cv::Mat img = TexturedGrey(size, 3);
  cv::circle(img, red_c, radius, kRedBgr, cv::FILLED, cv::LINE_AA);
  cv::circle(img, orange_c, radius, kOrangeBgr, cv::FILLED, cv::LINE_AA);
  AddColourNoise(&img, 8.0, 4);
  const cv::Mat red = DiskMask(size, red_c, radius), orange = DiskMask(size, orange_c, radius);

  const ThresholdSuggestion on_red = SuggestThresholds(img, cv::Point2d(red_c), 0.7 * radius);
  {
    SCOPED_TRACE(Str(on_red.thresholds));
    const cv::Mat mask = ThresholdMask(img, on_red.thresholds);
    Record("red_iou", IoU(mask, red));
    Record("orange_accepted_by_red", FractionIn(mask, orange));
    ::testing::Test::RecordProperty("red_thresholds", Str(on_red.thresholds));
    EXPECT_TRUE(on_red.thresholds.WrapsHue());
    EXPECT_LT(FractionIn(mask, orange), 0.01);
    EXPECT_GT(IoU(mask, red), 0.95);
    EXPECT_FALSE(on_red.thresholds.Contains(11, 230, 230));  // the orange's own colour
  }
  const ThresholdSuggestion on_orange = SuggestThresholds(img, cv::Point2d(orange_c), 0.7 * radius);
  {
    SCOPED_TRACE(Str(on_orange.thresholds));
    const cv::Mat mask = ThresholdMask(img, on_orange.thresholds);
    Record("orange_iou", IoU(mask, orange));
    Record("red_accepted_by_orange", FractionIn(mask, red));
    ::testing::Test::RecordProperty("orange_thresholds", Str(on_orange.thresholds));
    EXPECT_FALSE(on_orange.thresholds.WrapsHue());
    EXPECT_LT(FractionIn(mask, red), 0.01);
    EXPECT_GT(IoU(mask, orange), 0.95);
  }
}

TEST(ThresholdSuggestion, GreenDiskDoesNotWrapAndExcludesRed) {
  const cv::Size size(320, 240);
  const cv::Point green_c(110, 120), red_c(210, 120);
  const int radius = 45;
  cv::Mat img = TexturedGrey(size, 5);
  cv::circle(img, green_c, radius, kGreenBgr, cv::FILLED, cv::LINE_AA);
  cv::circle(img, red_c, radius, kRedBgr, cv::FILLED, cv::LINE_AA);
  AddColourNoise(&img, 8.0, 6);
  const cv::Mat green = DiskMask(size, green_c, radius), red = DiskMask(size, red_c, radius);

  const ThresholdSuggestion s = SuggestThresholds(img, cv::Point2d(green_c), 0.7 * radius);
  SCOPED_TRACE(Str(s.thresholds));
  EXPECT_FALSE(s.thresholds.WrapsHue());
  EXPECT_LE(s.thresholds.h_lo, 62);
  EXPECT_GE(s.thresholds.h_hi, 62);
  EXPECT_GT(s.thresholds.h_lo, 30);  // no orange, yellow or red
  const cv::Mat mask = ThresholdMask(img, s.thresholds);
  Record("green_iou", IoU(mask, green));
  Record("red_accepted_by_green", FractionIn(mask, red));
  ::testing::Test::RecordProperty("green_thresholds", Str(s.thresholds));
  EXPECT_EQ(cv::countNonZero(mask & red), 0);
  EXPECT_GT(IoU(mask, green), 0.95);
}

// A pale red (same hue, lower saturation) fills the background ring. Loose bounds from a wide
// saturation margin accept it; the background search must raise s_lo between the two.
TEST(ThresholdSuggestion, BackgroundSearchTightensAgainstASimilarColour) {
  const cv::Size size(240, 240);
  const cv::Point c(120, 120);
  const int radius = 40;
  cv::Mat img(size, CV_8UC3, cv::Scalar(140, 130, 210));  // pale red: hue about 177, S about 95
  cv::circle(img, c, radius, kRedBgr, cv::FILLED, cv::LINE_AA);
  AddColourNoise(&img, 6.0, 7);
  const cv::Mat disk = DiskMask(size, c, radius);

  SuggestOptions loose_only;
  loose_only.s_margin = 200;  // s_lo falls to min_saturation
  loose_only.max_search_passes = 0;
  const ThresholdSuggestion loose = SuggestThresholds(img, cv::Point2d(c), 30, loose_only);
  EXPECT_EQ(loose.thresholds.s_lo, loose_only.min_saturation);
  EXPECT_LT(loose.outside_fraction, 0.3);

  SuggestOptions searched = loose_only;
  searched.max_search_passes = 10;
  const ThresholdSuggestion s = SuggestThresholds(img, cv::Point2d(c), 30, searched);
  SCOPED_TRACE(Str(s.thresholds));
  Record("loose_separability", loose.separability);
  Record("separability", s.separability);
  ::testing::Test::RecordProperty("thresholds", Str(s.thresholds));
  EXPECT_GT(s.outside_fraction, 0.99);
  EXPECT_GT(s.inside_fraction, 0.99);
  EXPECT_GT(s.separability, loose.separability);
  EXPECT_GT(s.thresholds.s_lo, 120);
  EXPECT_LT(s.thresholds.s_lo, 190);
  EXPECT_GT(IoU(ThresholdMask(img, s.thresholds), disk), 0.95);
}

// A white disk on a blue texture: most of the region has no meaningful hue, so the hue window
// is the whole circle and saturation does the work.
TEST(ThresholdSuggestion, AchromaticRegionUsesTheWholeHueCircle) {
  const cv::Size size(240, 240);
  const cv::Point c(120, 120);
  const int radius = 40;
  cv::Mat img = TexturedGrey(size, 8);
  cv::multiply(img, cv::Scalar(1.0, 0.5, 0.3), img);  // bluish: S about 180
  cv::circle(img, c, radius, cv::Scalar(235, 235, 235), cv::FILLED, cv::LINE_AA);
  AddColourNoise(&img, 5.0, 9);

  const ThresholdSuggestion s = SuggestThresholds(img, cv::Point2d(c), 30);
  SCOPED_TRACE(Str(s.thresholds));
  Record("iou", IoU(ThresholdMask(img, s.thresholds), DiskMask(size, c, radius)));
  Record("separability", s.separability);
  ::testing::Test::RecordProperty("thresholds", Str(s.thresholds));
  EXPECT_EQ(s.thresholds.h_lo, 0);
  EXPECT_EQ(s.thresholds.h_hi, 179);
  EXPECT_LT(s.thresholds.s_hi, 100);
  EXPECT_LT(s.region_chromatic_pixels, s.region_pixels / 2);
  EXPECT_GT(s.inside_fraction, 0.97);
  EXPECT_GT(s.outside_fraction, 0.99);
  EXPECT_GT(IoU(ThresholdMask(img, s.thresholds), DiskMask(size, c, radius)), 0.95);
}

// The documented split and scores, recounted pixel by pixel.
struct Recount {
  int region = 0, background = 0, accepted = 0, rejected = 0, chromatic = 0;
};

bool InWindow(const cv::Vec3b& p, const HsvThresholds& t) {
  const int h = p[0], s = p[1], v = p[2];
  const bool hue = t.h_lo <= t.h_hi ? (h >= t.h_lo && h <= t.h_hi) : (h >= t.h_lo || h <= t.h_hi);
  return hue && s >= t.s_lo && s <= t.s_hi && v >= t.v_lo && v <= t.v_hi;
}

Recount BruteForce(const cv::Mat& bgr, const std::function<double(int, int)>& d,
                   const HsvThresholds& t) {
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  Recount n;
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      const double dist = d(x, y);
      if (dist <= 1.0) {
        ++n.region;
        n.accepted += InWindow(p, t);
        n.chromatic += p[1] >= 40;
      } else if (dist > 1.5 && dist <= 3.0) {
        ++n.background;
        n.rejected += !InWindow(p, t);
      }
    }
  }
  return n;
}

void ExpectMatches(const ThresholdSuggestion& s, const Recount& n) {
  EXPECT_EQ(s.region_pixels, n.region);
  EXPECT_EQ(s.background_pixels, n.background);
  EXPECT_EQ(s.region_chromatic_pixels, n.chromatic);
  const double inside = static_cast<double>(n.accepted) / n.region;
  const double outside = static_cast<double>(n.rejected) / n.background;
  EXPECT_DOUBLE_EQ(s.inside_fraction, inside);
  EXPECT_DOUBLE_EQ(s.outside_fraction, outside);
  EXPECT_DOUBLE_EQ(s.separability, inside * outside);
  EXPECT_GE(s.separability, 0.0);
  EXPECT_LE(s.separability, 1.0);
}

void ExpectSameScores(const ThresholdSuggestion& a, const ThresholdSuggestion& b) {
  EXPECT_EQ(Str(a.thresholds), Str(b.thresholds));
  EXPECT_EQ(a.region_pixels, b.region_pixels);
  EXPECT_EQ(a.background_pixels, b.background_pixels);
  EXPECT_EQ(a.region_chromatic_pixels, b.region_chromatic_pixels);
  EXPECT_EQ(a.inside_fraction, b.inside_fraction);
  EXPECT_EQ(a.outside_fraction, b.outside_fraction);
  EXPECT_EQ(a.separability, b.separability);
}

TEST(ThresholdSuggestion, ScoresEqualABruteForceRecount) {
  // 30x24: a reddish blob, a few other colours, and noise; the split is clipped by the border.
  cv::Mat img(24, 30, CV_8UC3, cv::Scalar(120, 120, 120));
  cv::circle(img, cv::Point(12, 10), 4, kRedBgr, cv::FILLED, cv::LINE_AA);
  cv::rectangle(img, cv::Point(22, 2), cv::Point(27, 8), kOrangeBgr, cv::FILLED);
  cv::rectangle(img, cv::Point(2, 16), cv::Point(8, 22), cv::Scalar(120, 110, 190), cv::FILLED);
  AddColourNoise(&img, 12.0, 10);

  const cv::Point2d c(12.3, 9.6);
  const double r = 4.7;
  auto disk_d = [&](int x, int y) { return std::hypot(x - c.x, y - c.y) / r; };
  const ThresholdSuggestion s = SuggestThresholds(img, c, r);
  SCOPED_TRACE(Str(s.thresholds));
  ASSERT_GT(s.region_pixels, 50);
  ExpectMatches(s, BruteForce(img, disk_d, s.thresholds));
  ExpectSameScores(ScoreThresholds(img, c, r, s.thresholds), s);

  HsvThresholds other;  // any thresholds score the same way
  other.h_lo = 160;
  other.h_hi = 20;
  other.s_lo = 60;
  other.v_lo = 90;
  other.v_hi = 240;
  const ThresholdSuggestion scored = ScoreThresholds(img, c, r, other);
  ExpectMatches(scored, BruteForce(img, disk_d, other));

  // Rectangle (x 8..15, y 6..12): d = max(|x - 11.5| / 4, |y - 9| / 3.5).
  const cv::Rect rect(8, 6, 8, 7);
  auto rect_d = [](int x, int y) {
    return std::max(std::abs(x - 11.5) / 4.0, std::abs(y - 9.0) / 3.5);
  };
  const ThresholdSuggestion sr = SuggestThresholds(img, rect, SuggestOptions{});
  SCOPED_TRACE(Str(sr.thresholds));
  EXPECT_EQ(sr.region_pixels, 8 * 7);
  ExpectMatches(sr, BruteForce(img, rect_d, sr.thresholds));
  ExpectSameScores(ScoreThresholds(img, rect, sr.thresholds), sr);
  ExpectMatches(ScoreThresholds(img, rect, other), BruteForce(img, rect_d, other));
}

void ExpectThrowsNaming(const std::function<void()>& f, const std::string& name) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one naming " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(name + ":", 0), 0u) << e.what();
  }
}

TEST(ThresholdSuggestion, BadInputThrowsNamingTheArgument) {
  const cv::Mat img(40, 50, CV_8UC3, cv::Scalar(40, 30, 200));
  const cv::Point2d c(25, 20);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const HsvThresholds t;

  ExpectThrowsNaming([&] { SuggestThresholds(cv::Mat(), c, 5); }, "bgr");
  ExpectThrowsNaming([&] { SuggestThresholds(cv::Mat(40, 50, CV_8UC1, cv::Scalar(0)), c, 5); },
                     "bgr");
  ExpectThrowsNaming([&] { SuggestThresholds(cv::Mat(40, 50, CV_8UC4, cv::Scalar(0)), c, 5); },
                     "bgr");
  ExpectThrowsNaming([&] { SuggestThresholds(cv::Mat(40, 50, CV_32FC3, cv::Scalar(0)), c, 5); },
                     "bgr");
  ExpectThrowsNaming([&] { ScoreThresholds(cv::Mat(), c, 5, t); }, "bgr");
  ExpectThrowsNaming([&] { SuggestThresholds(cv::Mat(), cv::Rect(0, 0, 5, 5)); }, "bgr");

  for (const double r : {0.0, -3.0, nan, inf}) {
    ExpectThrowsNaming([&] { SuggestThresholds(img, c, r); }, "radius_px");
    ExpectThrowsNaming([&] { ScoreThresholds(img, c, r, t); }, "radius_px");
  }
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Point2d(nan, 3), 5); }, "center_px");
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Point2d(3, inf), 5); }, "center_px");
  // No pixel centre inside the image, or none inside a disk smaller than a pixel.
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Point2d(-20, 10), 5); }, "center_px");
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Point2d(10.5, 10.5), 0.3); }, "center_px");
  ExpectThrowsNaming([&] { ScoreThresholds(img, cv::Point2d(60, 50), 5, t); }, "center_px");
  // The region covers the image: no background left.
  ExpectThrowsNaming([&] { SuggestThresholds(img, c, 100); }, "radius_px");

  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Rect(5, 5, 0, 5)); }, "region");
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Rect(5, 5, 5, -1)); }, "region");
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Rect(50, 0, 5, 5)); }, "region");
  ExpectThrowsNaming([&] { SuggestThresholds(img, cv::Rect(-10, -10, 80, 70)); }, "region");
  ExpectThrowsNaming([&] { ScoreThresholds(img, cv::Rect(0, 40, 5, 5), t); }, "region");

  SuggestOptions o;
  o.coverage = 0;
  ExpectThrowsNaming([&] { SuggestThresholds(img, c, 5, o); }, "options.coverage");
  o = SuggestOptions{};
  o.min_saturation = 256;
  ExpectThrowsNaming([&] { SuggestThresholds(img, c, 5, o); }, "options.min_saturation");
  o = SuggestOptions{};
  o.background_outer_scale = 1.5;
  ExpectThrowsNaming([&] { SuggestThresholds(img, c, 5, o); }, "options.background_outer_scale");
  ExpectThrowsNaming([&] { ScoreThresholds(img, c, 5, t, o); }, "options.background_outer_scale");

  HsvThresholds bad;
  bad.h_hi = 180;
  ExpectThrowsNaming([&] { ScoreThresholds(img, c, 5, bad); }, "thresholds.h_hi");

  // Valid input still works at the edges: a region clipped by the border.
  EXPECT_NO_THROW(SuggestThresholds(img, cv::Point2d(0, 0), 5));
  EXPECT_NO_THROW(SuggestThresholds(img, cv::Rect(-3, -3, 6, 6)));
}

}  // namespace
}  // namespace qs
