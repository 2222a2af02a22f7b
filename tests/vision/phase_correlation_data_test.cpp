// Phase correlation on real images: the imreg_dft pair with a known integer shift, its rotated
// and scaled negative case, and the skimage camera image moved by known Fourier sub-pixel shifts.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/vision/phase_correlation.h"
#include "tests/vision/poc_test_util.h"

namespace qs {
namespace {

cv::Mat Load(const char* name) {
  const cv::Mat img = cv::imread(std::string(QS_DATA_DIR) + "/phase_correlation/" + name, cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(img.empty()) << name;
  return img;
}

TEST(PhaseCorrelationData, ImregDftPairIntegerShiftIsExact) {
  // sample2(x, y) = sample1(x - 19, y + 79): the content moves +19 px in x and -79 px in y.
  const cv::Mat a = Load("imreg_dft_sample1.png"), b = Load("imreg_dft_sample2.png");
  const PocResult r = PhaseCorrelator(a.size()).Correlate(a, b);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_NEAR(r.shift_px.x(), 19.0, 0.05);
  EXPECT_NEAR(r.shift_px.y(), -79.0, 0.05);
  EXPECT_GT(r.peak, 0.3);
  PocOptions whole;
  whole.subpixel = false;
  const PocResult w = PhaseCorrelator(a.size(), whole).Correlate(a, b);
  EXPECT_EQ(w.shift_px, Eigen::Vector2d(19.0, -79.0));
}

TEST(PhaseCorrelationData, RotatedAndScaledPairHasNoConfidentPeak) {
  const cv::Mat a = Load("imreg_dft_sample1.png"), c = Load("imreg_dft_sample3.png");
  const PhaseCorrelator poc(a.size());
  const PocResult good = poc.Correlate(a, Load("imreg_dft_sample2.png"));
  const PocResult bad = poc.Correlate(a, c);
  EXPECT_FALSE(bad.valid) << "peak " << bad.peak;
  EXPECT_LT(bad.peak, 0.25 * good.peak);
}

TEST(PhaseCorrelationData, CameraImageFourierShiftsWithin5HundredthsOfAPixel) {
  const cv::Mat img = Load("skimage_camera.png");
  const PhaseCorrelator poc(cv::Size(64, 64));
  const cv::Rect win(224, 160, 64, 64);
  double worst = 0;
  for (double s : {0.1, 0.35, 0.5, 1.25, 2.9, 6.6, 9.45, 12.7}) {
    for (const cv::Point2d& dir : {cv::Point2d(1, 0), cv::Point2d(0, -1), cv::Point2d(0.6, 0.8)}) {
      const cv::Mat moved = testing_util::FourierShift(img, s * dir.x, s * dir.y);
      const PocResult r = poc.Correlate(img(win), moved(win));
      ASSERT_TRUE(r.valid) << r.reason;
      worst = std::max({worst, std::abs(r.shift_px.x() - s * dir.x), std::abs(r.shift_px.y() - s * dir.y)});
    }
  }
  EXPECT_LT(worst, 0.05);
  std::printf("camera Fourier shifts, 64x64 windows: worst error %.4f px\n", worst);
}

}  // namespace
}  // namespace qs
