#include "core/vision/phase_correlation.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "tests/vision/poc_test_util.h"

namespace qs {
namespace {

// A textured test image: lightly smoothed noise. (Much smoother textures, e.g. a Gaussian blur of
// 1.5 px, leave POC with too little energy above a third of the band and bias it by up to 0.1 px
// towards whole pixels; natural and rendered images are not like that.)
cv::Mat Texture(int size, int seed) {
  cv::Mat noise(size, size, CV_32F);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 0.8, 0.8, cv::BORDER_REFLECT);
  return noise;
}

TEST(PhaseCorrelation, SubpixelFourierShiftsOnSyntheticTexture) {
  const cv::Mat base = Texture(256, 3);
  const PhaseCorrelator poc(cv::Size(64, 64));
  const cv::Rect win(96, 96, 64, 64);
  for (const auto& s : {cv::Point2d(0.0, 0.0), cv::Point2d(0.3, -1.7), cv::Point2d(5.25, 2.5), cv::Point2d(-12.7, 0.1),
                        cv::Point2d(3.5, -3.5), cv::Point2d(0.5, 0.5)}) {
    const cv::Mat moved = testing_util::FourierShift(base, s.x, s.y);
    const PocResult r = poc.Correlate(base(win), moved(win));
    ASSERT_TRUE(r.valid) << r.reason;
    EXPECT_NEAR(r.shift_px.x(), s.x, 0.05) << s;
    EXPECT_NEAR(r.shift_px.y(), s.y, 0.05) << s;
    EXPECT_GT(r.peak, 0.3);
    EXPECT_GT(r.sigma_px.x(), 0.0);
  }
}

TEST(PhaseCorrelation, WholePixelModeAndBandLimitAndOneDimension) {
  const cv::Mat base = Texture(256, 4);
  const cv::Rect win(64, 64, 128, 64);  // not square
  const cv::Mat moved = testing_util::FourierShift(base, 7.4, -2.2);
  PocOptions whole;
  whole.subpixel = false;
  const PocResult w = PhaseCorrelator(win.size(), whole).Correlate(base(win), moved(win));
  EXPECT_TRUE(w.valid);
  EXPECT_DOUBLE_EQ(w.shift_px.x(), 7.0);
  EXPECT_DOUBLE_EQ(w.shift_px.y(), -2.0);
  PocOptions band;
  band.band_limit = 0.6;
  const PocResult b = PhaseCorrelator(win.size(), band).Correlate(base(win), moved(win));
  EXPECT_NEAR(b.shift_px.x(), 7.4, 0.05);
  EXPECT_NEAR(b.shift_px.y(), -2.2, 0.05);
  const cv::Mat horizontal = testing_util::FourierShift(base, -4.3, 0.0);
  const PocResult one = PhaseCorrelator(win.size()).Correlate1D(base(win), horizontal(win));
  ASSERT_TRUE(one.valid) << one.reason;
  EXPECT_NEAR(one.shift_px.x(), -4.3, 0.05);
  EXPECT_EQ(one.shift_px.y(), 0.0);
}

TEST(PhaseCorrelation, SurfacePeaksAtTheShiftFromTheCentre) {
  const cv::Mat base = Texture(128, 5);
  const cv::Mat moved = testing_util::FourierShift(base, 3.0, -5.0);
  const PhaseCorrelator poc(cv::Size(64, 64));
  cv::Mat surface;
  poc.Correlate(base(cv::Rect(32, 32, 64, 64)), moved(cv::Rect(32, 32, 64, 64)), &surface);
  cv::Point best;
  cv::minMaxLoc(surface, nullptr, nullptr, nullptr, &best);
  EXPECT_EQ(best, cv::Point(32 + 3, 32 - 5));
}

TEST(PhaseCorrelation, DegenerateInputIsInvalidWithAReasonNeverNaN) {
  const PhaseCorrelator poc(cv::Size(32, 32));
  const cv::Mat flat(32, 32, CV_8UC1, cv::Scalar(128));
  const PocResult r = poc.Correlate(flat, flat);
  EXPECT_FALSE(r.valid);
  EXPECT_NE(std::string(r.reason).find("flat"), std::string::npos);
  EXPECT_TRUE(r.shift_px.allFinite());
  // Unrelated windows: no confident peak.
  const cv::Mat a = Texture(32, 6), b = Texture(32, 7);
  const PocResult u = poc.Correlate(a, b);
  EXPECT_FALSE(u.valid);
  EXPECT_TRUE(std::isfinite(u.peak));
  EXPECT_LT(u.peak, 0.2);
  EXPECT_THROW(poc.Correlate(cv::Mat(32, 31, CV_8UC1), flat), std::invalid_argument);
  EXPECT_THROW(poc.Correlate(cv::Mat(32, 32, CV_16UC1), flat), std::invalid_argument);
  EXPECT_THROW(PhaseCorrelator(cv::Size(4, 4)), std::invalid_argument);
  PocOptions bad;
  bad.band_limit = 0.0;
  EXPECT_THROW(PhaseCorrelator(cv::Size(32, 32), bad), std::invalid_argument);
}

TEST(PhaseCorrelation, AShiftTheWindowCannotSupportIsInvalid) {
  // shift --window 8 reported a 50 px shift as a valid one a few px long.
  const cv::Mat base = Texture(256, 8);
  const cv::Mat moved = testing_util::FourierShift(base, 50.0, 0.0);
  const cv::Rect small(124, 124, 8, 8);
  const PocResult r8 = PhaseCorrelator(small.size()).Correlate(base(small), moved(small));
  EXPECT_FALSE(r8.valid) << r8.shift_px.transpose();
  EXPECT_NE(std::string(r8.reason).find("window"), std::string::npos) << r8.reason;
  // Under 16 px neither the noise floor nor the sidelobe test can be trusted: even identical
  // content is no confident peak there (unrelated 8 px textures passed both in 3 of 20 seeds).
  EXPECT_FALSE(PhaseCorrelator(small.size()).Correlate(base(small), base(small)).valid);
  // A shift near half the window: as likely the other way round.
  const cv::Rect win(96, 96, 64, 64);
  const cv::Mat half = testing_util::FourierShift(base, 31.0, 0.0);
  const PocResult rh = PhaseCorrelator(win.size()).Correlate(base(win), half(win));
  EXPECT_FALSE(rh.valid) << rh.shift_px.transpose() << " peak " << rh.peak;
  // Unrelated 16 px windows: under the noise floor.
  for (int seed = 0; seed < 20; ++seed) {
    const cv::Mat a = Texture(16, 100 + seed), b = Texture(16, 200 + seed);
    EXPECT_FALSE(PhaseCorrelator(cv::Size(16, 16)).Correlate(a, b).valid) << seed;
  }
  // What the window supports stays valid.
  const cv::Mat near = testing_util::FourierShift(base, 6.0, -3.0);
  const PocResult ok = PhaseCorrelator(win.size()).Correlate(base(win), near(win));
  ASSERT_TRUE(ok.valid) << ok.reason;
  EXPECT_NEAR(ok.shift_px.x(), 6.0, 0.05);
}

}  // namespace
}  // namespace qs
